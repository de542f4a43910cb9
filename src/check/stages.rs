//! The glyph program stage by stage: what the GL's control and evaluation stages emitted
//! ([`crate::gpu::glyph_stages`]) against the CPU twins run on the same inputs.
//!
//! - Control stage, per patch: the six levels and hence the culling, bit for bit. The
//!   CPU twin runs the vertex and control stages on the patch's four cube vertices.
//! - Evaluation stage, per vertex: the CPU twin is evaluated at the tessellation
//!   coordinate the GL's primitive generator chose for that vertex, on the CPU twin's
//!   control points, so this check measures the vertex and evaluation arithmetic alone.
//!   Each float is compared in ULPs (the distance between the two values counted in
//!   representable f32s; +0 and -0 are 0 apart, NaN against anything else is `u32::MAX`).
//!
//! Every count here is an integer sum or maximum, so the parallel reduction gives the
//! same report whatever the thread count.

use std::fmt;

use glam::Vec3;
use rayon::prelude::*;

use crate::glyph::control::control;
use crate::glyph::evaluate::evaluate;
use crate::glyph::geometry::{CUBE, PATCH_VERTICES, PATCHES_PER_GLYPH};
use crate::glyph::vertex::vertex;
use crate::glyph::{GlyphLayer, GlyphVertex};
use crate::gpu::glyph_stages::{CapturedVertex, LEVELS_PER_PATCH, StageCapture};

/// The distance between `a` and `b` in representable f32 values.
#[must_use]
pub fn ulps(a: f32, b: f32) -> u32 {
    if a.to_bits() == b.to_bits() || a == b {
        return 0;
    }
    if a.is_nan() || b.is_nan() {
        return u32::MAX;
    }
    // Sign-magnitude to a monotonic integer line: -0 and +0 both land on 0.
    let line = |x: f32| {
        let bits = x.to_bits();
        let magnitude = i64::from(bits & 0x7fff_ffff);
        if bits >> 31 == 1 {
            -magnitude
        } else {
            magnitude
        }
    };
    u32::try_from((line(a) - line(b)).unsigned_abs()).unwrap_or(u32::MAX)
}

/// The largest [`ulps`] distance between corresponding components.
#[must_use]
pub fn worst_ulps(cpu: &[f32], gpu: &[f32]) -> u32 {
    cpu.iter()
        .zip(gpu)
        .map(|(&c, &g)| ulps(c, g))
        .max()
        .unwrap_or(0)
}

/// Whether GL discards a quad patch with these outer levels: any of them not above 0
/// (NaN included).
#[must_use]
pub fn culled(levels: &[f32; LEVELS_PER_PATCH]) -> bool {
    // `!(x > 0)` so that NaN culls too, as in the generator's own test.
    #[allow(clippy::neg_cmp_op_on_partial_ord)]
    levels[..4].iter().any(|&x| !(x > 0.0))
}

/// The control stage compared patch by patch.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct LevelAgreement {
    /// Patches compared (every patch of every instance).
    pub patches: usize,
    /// Patches whose six levels differ in any bit.
    pub mismatched: usize,
    /// Patches culled on one path and not on the other (a subset of `mismatched`).
    pub culling_mismatched: usize,
    /// Patches the GPU culled.
    pub culled: usize,
    /// The first differing patch: its index and both paths' levels.
    pub first: Option<(usize, [f32; LEVELS_PER_PATCH], [f32; LEVELS_PER_PATCH])>,
}

/// ULP statistics of one quantity over the compared vertices.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct UlpStats {
    /// The largest difference of any component.
    pub max: u32,
    /// Vertices whose every component of this quantity is bit-exact.
    pub exact: usize,
}

impl UlpStats {
    /// Counts one vertex whose largest component difference is `d` ULPs.
    pub fn add(&mut self, d: u32) {
        self.max = self.max.max(d);
        self.exact += usize::from(d == 0);
    }

    /// The statistics of both sets of vertices.
    #[must_use]
    pub fn merge(self, o: UlpStats) -> UlpStats {
        UlpStats {
            max: self.max.max(o.max),
            exact: self.exact + o.exact,
        }
    }
}

/// The evaluation stage compared vertex by vertex.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct VertexAgreement {
    /// Vertices captured.
    pub vertices: usize,
    /// Vertices naming a patch outside the layer (never expected: counted, not compared).
    pub stray: usize,
    /// Vertices whose every output is bit-exact.
    pub exact: usize,
    /// Clip-space position (`gl_Position`).
    pub position: UlpStats,
    /// Eye-space position (the shading's view vector).
    pub eye: UlpStats,
    /// Eye-space normal.
    pub normal: UlpStats,
    /// The normalised colour value and certainty, the worse of the two.
    pub color: UlpStats,
}

impl VertexAgreement {
    fn merge(self, o: VertexAgreement) -> VertexAgreement {
        VertexAgreement {
            vertices: self.vertices + o.vertices,
            stray: self.stray + o.stray,
            exact: self.exact + o.exact,
            position: self.position.merge(o.position),
            eye: self.eye.merge(o.eye),
            normal: self.normal.merge(o.normal),
            color: self.color.merge(o.color),
        }
    }
}

/// Both stages' agreement on one layer.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct StageReport {
    /// The control stage.
    pub levels: LevelAgreement,
    /// The evaluation stage.
    pub vertices: VertexAgreement,
}

/// The CPU twin's control points (vertex stage outputs) of patch `patch`
/// (`instance * 10 + part`).
fn patch_vertices(layer: &GlyphLayer, patch: usize) -> [GlyphVertex; PATCH_VERTICES] {
    let instance = patch / PATCHES_PER_GLYPH as usize;
    let part = patch % PATCHES_PER_GLYPH as usize;
    std::array::from_fn(|k| {
        vertex(
            Vec3::from(CUBE[part * PATCH_VERTICES + k]),
            &layer.instances[instance],
            &layer.uniforms,
            instance as u32,
        )
    })
}

/// The CPU control twin's six levels for `patch`.
#[must_use]
pub fn cpu_levels(layer: &GlyphLayer, patch: usize) -> [f32; LEVELS_PER_PATCH] {
    let vs = patch_vertices(layer, patch);
    let part = (patch % PATCHES_PER_GLYPH as usize) as u32;
    let c = control(&vs, part, &layer.uniforms);
    [
        c.outer[0], c.outer[1], c.outer[2], c.outer[3], c.inner[0], c.inner[1],
    ]
}

fn compare_levels(layer: &GlyphLayer, gpu: &[[f32; LEVELS_PER_PATCH]]) -> LevelAgreement {
    let patches = layer.instances.len() * PATCHES_PER_GLYPH as usize;
    let rows: Vec<(usize, bool, bool, bool)> = (0..patches)
        .into_par_iter()
        .map(|p| {
            let cpu = cpu_levels(layer, p);
            let g = gpu.get(p).copied().unwrap_or([f32::NAN; LEVELS_PER_PATCH]);
            let same = cpu.iter().zip(&g).all(|(a, b)| a.to_bits() == b.to_bits());
            (p, same, culled(&cpu) != culled(&g), culled(&g))
        })
        .collect();
    let mut out = LevelAgreement {
        patches,
        ..LevelAgreement::default()
    };
    for &(p, same, culling, gpu_culled) in &rows {
        out.culled += usize::from(gpu_culled);
        if !same {
            out.mismatched += 1;
            out.culling_mismatched += usize::from(culling);
            if out.first.is_none() {
                let g = gpu.get(p).copied().unwrap_or([f32::NAN; LEVELS_PER_PATCH]);
                out.first = Some((p, cpu_levels(layer, p), g));
            }
        }
    }
    out
}

fn compare_vertices(layer: &GlyphLayer, captured: &[CapturedVertex]) -> VertexAgreement {
    let patches = layer.instances.len() * PATCHES_PER_GLYPH as usize;
    captured
        .par_chunks(4096)
        .map(|chunk| {
            let mut a = VertexAgreement::default();
            // Vertices of one patch come together: its control points are made once.
            let mut current: Option<(u32, [GlyphVertex; PATCH_VERTICES])> = None;
            for v in chunk {
                a.vertices += 1;
                if v.patch as usize >= patches {
                    a.stray += 1;
                    continue;
                }
                let vs = match current {
                    Some((p, vs)) if p == v.patch => vs,
                    _ => {
                        let vs = patch_vertices(layer, v.patch as usize);
                        current = Some((v.patch, vs));
                        vs
                    }
                };
                // The patch output (whether the glyph is a point) is the control stage's.
                let patch = control(&vs, v.patch % PATCHES_PER_GLYPH, &layer.uniforms).patch;
                let [u, w] = v.tess_coord;
                let (position, varyings) = evaluate(&vs, &patch, [u, w, 0.0], &layer.uniforms);
                let o = varyings.0;
                let d = [
                    worst_ulps(&position.to_array(), &v.position),
                    worst_ulps(&o[0..3], &v.eye),
                    worst_ulps(&o[3..6], &v.normal),
                    // The colour value and the certainty (varyings 6 and 8).
                    worst_ulps(&[o[6], o[8]], &[v.color_t, v.certainty]),
                ];
                a.position.add(d[0]);
                a.eye.add(d[1]);
                a.normal.add(d[2]);
                a.color.add(d[3]);
                a.exact += usize::from(d.iter().all(|&x| x == 0));
            }
            a
        })
        .reduce(VertexAgreement::default, VertexAgreement::merge)
}

/// Compares what the GL's stages emitted for `layer` with the CPU twins.
#[must_use]
pub fn compare_stages(layer: &GlyphLayer, capture: &StageCapture) -> StageReport {
    StageReport {
        levels: compare_levels(layer, &capture.levels),
        vertices: compare_vertices(layer, &capture.vertices),
    }
}

/// `n / of`, 1 where there is nothing to count.
pub(crate) fn share(n: usize, of: usize) -> f64 {
    if of == 0 { 1.0 } else { n as f64 / of as f64 }
}

impl fmt::Display for StageReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let l = &self.levels;
        writeln!(
            f,
            "control stage:    {} patches ({} culled), {} with levels unequal in any bit ({} culled on one path only)",
            l.patches, l.culled, l.mismatched, l.culling_mismatched
        )?;
        if let Some((p, cpu, gpu)) = &l.first {
            writeln!(
                f,
                "  first: patch {p} (glyph {}, part {}): oracle {cpu:?}, GPU {gpu:?}",
                p / PATCHES_PER_GLYPH as usize,
                p % PATCHES_PER_GLYPH as usize
            )?;
        }
        let v = &self.vertices;
        writeln!(
            f,
            "evaluation stage: {} vertices, {:.4}% bit-exact in every output{}",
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
            ("colour, cert.", v.color),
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
