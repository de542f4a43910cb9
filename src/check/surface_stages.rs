//! The surface program stage by stage: what the GL's edge pass, control and evaluation
//! stages emitted ([`crate::gpu::surface_stages`]) against the CPU twins run on the same
//! inputs, as [`super::stages`] does for glyphs and with its measures.
//!
//! - Edge pass, per grid edge: the level, bit for bit, against
//!   [`crate::surface::edge_pass::run`].
//! - Control stage, per patch: the six levels and hence the culling, bit for bit. The
//!   CPU twin reads the edge levels the GL's edge pass wrote (where the capture holds
//!   one per edge), so that a mismatch here is the control stage's own and not an echo
//!   of the edge pass's.
//! - Evaluation stage, per vertex: the CPU twin evaluated at the tessellation
//!   coordinate the GL's primitive generator chose, on the patch's corners from the
//!   CPU vertex twin; every output compared in ULPs ([`super::stages::ulps`]).
//!
//! Every count is an integer sum or maximum, so the parallel reduction gives the same
//! report whatever the thread count.

use std::fmt;

use rayon::prelude::*;

use super::stages::{LevelAgreement, UlpStats, culled, share, worst_ulps};
use crate::gpu::surface_stages::{CapturedSurfaceVertex, LEVELS_PER_PATCH, SurfaceStages};
use crate::surface::SurfaceLayer;
use crate::surface::edge_pass;
use crate::surface::evaluate::evaluate;
use crate::surface::program::{SurfaceBuffersRef, SurfaceVertex, control, vertex};

/// The edge pass compared edge by edge.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct EdgeAgreement {
    /// Edges compared (every edge of the grid).
    pub edges: usize,
    /// Edges whose level differs in any bit (or that the capture lacks).
    pub mismatched: usize,
    /// The first differing edge: its index and both paths' levels (NaN where the
    /// capture lacks it).
    pub first: Option<(usize, f32, f32)>,
}

/// The evaluation stage compared vertex by vertex.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct SurfaceVertexAgreement {
    /// Vertices captured.
    pub vertices: usize,
    /// Vertices naming a patch outside the layer (never expected: counted, not compared).
    pub stray: usize,
    /// Vertices whose every output is bit-exact.
    pub exact: usize,
    /// Clip-space position (`gl_Position`).
    pub position: UlpStats,
    /// Eye-space position.
    pub eye: UlpStats,
    /// Eye-space normal.
    pub normal: UlpStats,
    /// The normalised colour value.
    pub color: UlpStats,
    /// The surface parameter `(u, v)`.
    pub parameter: UlpStats,
}

impl SurfaceVertexAgreement {
    fn merge(self, o: SurfaceVertexAgreement) -> SurfaceVertexAgreement {
        SurfaceVertexAgreement {
            vertices: self.vertices + o.vertices,
            stray: self.stray + o.stray,
            exact: self.exact + o.exact,
            position: self.position.merge(o.position),
            eye: self.eye.merge(o.eye),
            normal: self.normal.merge(o.normal),
            color: self.color.merge(o.color),
            parameter: self.parameter.merge(o.parameter),
        }
    }
}

/// The three stages' agreement on one surface layer.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct SurfaceStageReport {
    /// The edge pass.
    pub edges: EdgeAgreement,
    /// The control stage.
    pub levels: LevelAgreement,
    /// The evaluation stage.
    pub vertices: SurfaceVertexAgreement,
}

/// The CPU vertex twin's outputs for the four corners of `patch`.
#[must_use]
pub fn corners(layer: &SurfaceLayer, patch: usize) -> [SurfaceVertex; 4] {
    std::array::from_fn(|k| vertex((4 * patch + k) as u32, &layer.grid, layer.uniforms.grid))
}

/// The CPU control twin's six levels for `patch`, reading `edge_levels`.
#[must_use]
pub fn cpu_levels(
    layer: &SurfaceLayer,
    edge_levels: &[f32],
    patch: usize,
) -> [f32; LEVELS_PER_PATCH] {
    let c = control(
        &corners(layer, patch),
        patch as u32,
        &layer.grid,
        edge_levels,
        &layer.uniforms,
    );
    [
        c.outer[0], c.outer[1], c.outer[2], c.outer[3], c.inner[0], c.inner[1],
    ]
}

fn compare_edges(cpu: &[f32], gpu: &[f32]) -> EdgeAgreement {
    let mut out = EdgeAgreement {
        edges: cpu.len(),
        ..EdgeAgreement::default()
    };
    for (k, &c) in cpu.iter().enumerate() {
        let g = gpu.get(k).copied().unwrap_or(f32::NAN);
        if c.to_bits() != g.to_bits() {
            out.mismatched += 1;
            out.first.get_or_insert((k, c, g));
        }
    }
    out
}

fn compare_levels(
    layer: &SurfaceLayer,
    edge_levels: &[f32],
    gpu: &[[f32; LEVELS_PER_PATCH]],
) -> LevelAgreement {
    let patches = layer.num_patches();
    let rows: Vec<(bool, bool, bool)> = (0..patches)
        .into_par_iter()
        .map(|p| {
            let cpu = cpu_levels(layer, edge_levels, p);
            let g = gpu.get(p).copied().unwrap_or([f32::NAN; LEVELS_PER_PATCH]);
            let same = cpu.iter().zip(&g).all(|(a, b)| a.to_bits() == b.to_bits());
            (same, culled(&cpu) != culled(&g), culled(&g))
        })
        .collect();
    let mut out = LevelAgreement {
        patches,
        ..LevelAgreement::default()
    };
    for (p, &(same, culling, gpu_culled)) in rows.iter().enumerate() {
        out.culled += usize::from(gpu_culled);
        if !same {
            out.mismatched += 1;
            out.culling_mismatched += usize::from(culling);
            if out.first.is_none() {
                let g = gpu.get(p).copied().unwrap_or([f32::NAN; LEVELS_PER_PATCH]);
                out.first = Some((p, cpu_levels(layer, edge_levels, p), g));
            }
        }
    }
    out
}

fn compare_vertices(
    layer: &SurfaceLayer,
    captured: &[CapturedSurfaceVertex],
) -> SurfaceVertexAgreement {
    let patches = layer.num_patches();
    let buffers = SurfaceBuffersRef::new(&layer.buffers);
    captured
        .par_chunks(4096)
        .map(|chunk| {
            let mut a = SurfaceVertexAgreement::default();
            // Vertices of one patch come together: its corners are made once.
            let mut current: Option<(u32, [SurfaceVertex; 4])> = None;
            for v in chunk {
                a.vertices += 1;
                if v.patch as usize >= patches {
                    a.stray += 1;
                    continue;
                }
                let cs = match current {
                    Some((p, cs)) if p == v.patch => cs,
                    _ => {
                        let cs = corners(layer, v.patch as usize);
                        current = Some((v.patch, cs));
                        cs
                    }
                };
                let [x, y] = v.tess_coord;
                let (position, varyings) = evaluate(&cs, [x, y, 0.0], &buffers, &layer.uniforms);
                let o = varyings.0;
                let d = [
                    worst_ulps(&position.to_array(), &v.position),
                    worst_ulps(&o[0..3], &v.eye),
                    worst_ulps(&o[3..6], &v.normal),
                    worst_ulps(&o[6..7], &[v.color_t]),
                    worst_ulps(&o[7..9], &v.uv),
                ];
                a.position.add(d[0]);
                a.eye.add(d[1]);
                a.normal.add(d[2]);
                a.color.add(d[3]);
                a.parameter.add(d[4]);
                a.exact += usize::from(d.iter().all(|&x| x == 0));
            }
            a
        })
        .reduce(
            SurfaceVertexAgreement::default,
            SurfaceVertexAgreement::merge,
        )
}

/// Compares what the GL's stages emitted for `layer` with the CPU twins.
#[must_use]
pub fn compare_surface_stages(layer: &SurfaceLayer, capture: &SurfaceStages) -> SurfaceStageReport {
    let cpu_edges = edge_pass::run(&layer.grid.edges, &layer.uniforms);
    let edge_levels = if capture.edge_levels.len() == cpu_edges.len() {
        &capture.edge_levels
    } else {
        &cpu_edges
    };
    SurfaceStageReport {
        edges: compare_edges(&cpu_edges, &capture.edge_levels),
        levels: compare_levels(layer, edge_levels, &capture.levels),
        vertices: compare_vertices(layer, &capture.vertices),
    }
}

impl fmt::Display for SurfaceStageReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let e = &self.edges;
        writeln!(
            f,
            "surface edge pass:    {} edges, {} with levels unequal in any bit",
            e.edges, e.mismatched
        )?;
        if let Some((k, cpu, gpu)) = e.first {
            writeln!(f, "  first: edge {k}: oracle {cpu:?}, GPU {gpu:?}")?;
        }
        let l = &self.levels;
        writeln!(
            f,
            "surface control:      {} patches ({} culled), {} with levels unequal in any bit ({} culled on one path only)",
            l.patches, l.culled, l.mismatched, l.culling_mismatched
        )?;
        if let Some((p, cpu, gpu)) = &l.first {
            writeln!(f, "  first: patch {p}: oracle {cpu:?}, GPU {gpu:?}")?;
        }
        let v = &self.vertices;
        writeln!(
            f,
            "surface evaluation:   {} vertices, {:.4}% bit-exact in every output{}",
            v.vertices,
            100.0 * share(v.exact, v.vertices),
            if v.stray > 0 {
                format!(", {} naming no patch of the layer", v.stray)
            } else {
                String::new()
            }
        )?;
        for (name, s) in [
            ("clip position", v.position),
            ("eye position", v.eye),
            ("eye normal", v.normal),
            ("colour value", v.color),
            ("parameter", v.parameter),
        ] {
            writeln!(
                f,
                "  {name:<14} max {:>3} ULP, {:.4}% of vertices bit-exact",
                s.max,
                100.0 * share(s.exact, v.vertices)
            )?;
        }
        Ok(())
    }
}
