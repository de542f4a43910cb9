//! The triangles the surface program emits, patch by patch, outside the pipeline: the
//! vertex, control and evaluation twins around the D3D11-exact primitive generator, as
//! [`crate::pipeline::draw`] runs them, but keeping what it throws away after
//! rasterizing: each vertex's parameter and clip position. Tests read it to check that
//! shared edges carry the same vertices with the same bits, figures to draw the patch
//! and triangle outlines.

use glam::Vec4;
use rayon::prelude::*;

use super::evaluate::{evaluate, parameter};
use super::program::SurfaceBuffersRef;
use super::program::{SurfaceLayer, control, vertex};
use crate::tess::{self, Mode, TessParams};

/// One patch's tessellation.
#[derive(Clone, Debug, PartialEq)]
pub struct PatchMesh {
    /// The patch index (`gl_PrimitiveID`).
    pub patch: u32,
    /// The control stage's outer and inner levels.
    pub levels: ([f32; 4], [f32; 2]),
    /// The generator's coordinates.
    pub coords: Vec<[f32; 3]>,
    /// Each vertex's surface parameter.
    pub uv: Vec<[f32; 2]>,
    /// Each vertex's clip position.
    pub clip: Vec<Vec4>,
    /// Triangles as indices into the vertices, in emission order.
    pub triangles: Vec<[u32; 3]>,
}

/// Every drawn (not culled) patch of `layer` with the edge pass's `edge_levels`.
#[must_use]
pub fn tessellate(layer: &SurfaceLayer, edge_levels: &[f32]) -> Vec<PatchMesh> {
    let u = &layer.uniforms;
    let buf = SurfaceBuffersRef::new(&layer.buffers);
    (0..layer.num_patches() as u32)
        .into_par_iter()
        .filter_map(|k| {
            let corners: Vec<_> = (0..4)
                .map(|c| vertex(4 * k + c, &layer.grid, u.grid))
                .collect();
            let pc = control(&corners, k, &layer.grid, edge_levels, u);
            let params = TessParams {
                domain: super::program::LAYOUT.domain,
                spacing: super::program::LAYOUT.spacing,
                order: super::program::LAYOUT.order,
                point_mode: false,
                outer: pc.outer,
                inner: pc.inner,
            };
            let t = tess::tessellate(&params, Mode::D3d11);
            if t.coords.is_empty() {
                return None;
            }
            let mut uv = Vec::with_capacity(t.coords.len());
            let mut clip = Vec::with_capacity(t.coords.len());
            for c in &t.coords {
                let (pu, pv) = parameter(&corners, c[0], c[1]);
                uv.push([pu, pv]);
                clip.push(evaluate(&corners, *c, &buf, u).0);
            }
            let triangles = t
                .indices
                .chunks_exact(3)
                .map(|w| [w[0], w[1], w[2]])
                .collect();
            Some(PatchMesh {
                patch: k,
                levels: (pc.outer, pc.inner),
                coords: t.coords,
                uv,
                clip,
                triangles,
            })
        })
        .collect()
}
