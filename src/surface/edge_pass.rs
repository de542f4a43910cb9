//! The edge pass, the twin of the compute shader `src/gpu/shaders/surface_edges.comp`:
//! one level per edge of the patch grid, from that edge's bounds and the camera only,
//! written to the edge buffer before the draw. The two patches that share an edge both
//! read its one entry, so they agree on its level by construction: no crack can come
//! from the levels.
//!
//! Edges are not culled here: an edge outside the view may border a patch inside it,
//! and only the patch knows whether it is drawn.

use glam::Vec3;
use rayon::prelude::*;

use super::bound::{edge_chords, level};
use super::grid::EdgeData;
use super::program::SurfaceUniforms;

/// The level of one edge (`surface_edges.comp`'s `main` for one invocation).
#[must_use]
#[inline]
pub fn edge_level(e: &EdgeData, u: &SurfaceUniforms) -> f32 {
    level(edge_chords(
        e.m_len[0],
        e.m_len[1],
        Vec3::from(e.lo),
        Vec3::from(e.hi),
        u,
    ))
}

/// Every edge's level, in the grid's edge numbering.
#[must_use]
pub fn run(edges: &[EdgeData], u: &SurfaceUniforms) -> Vec<f32> {
    edges.par_iter().map(|e| edge_level(e, u)).collect()
}
