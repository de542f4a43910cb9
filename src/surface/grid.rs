//! The render patches: a regular grid over the parameter domain, independent of the
//! elements (paper Fig. 2: a patch spans parts of several elements and the evaluation
//! stage finds the element of each vertex), and the per-edge and per-patch bounds the
//! edge pass and the control stage read.
//!
//! Edges are numbered once for the whole grid, so that two patches sharing an edge read
//! the same level:
//! - edges along u (`nu * (nv + 1)`): edge `i + nu * j` runs from `(gu[i], gv[j])` to
//!   `(gu[i + 1], gv[j])`;
//! - then edges along v (`(nu + 1) * nv`): edge `nu * (nv + 1) + i + (nu + 1) * j` runs
//!   from `(gu[i], gv[j])` to `(gu[i], gv[j + 1])`.
//!
//! Patch `i + nu * j` has corners `(gu[i], gv[j])`, `(gu[i+1], gv[j])`,
//! `(gu[i+1], gv[j+1])`, `(gu[i], gv[j+1])` (GL's quad corner order) and reads, as GL's
//! quad outer levels, the edges u=0 (left), v=0 (bottom), u=1 (right), v=1 (top).
//!
//! Creases: every interior knot value across which the surface is only C0
//! ([`SurfaceBuffers::creases`]) is a grid line as well, merged into the regular lines
//! (sorted, an exact duplicate kept once), so that no patch, edge or triangle spans a
//! kink: the bounds of [`super::bound`] assume a surface with bounded second derivatives
//! inside each patch. The grid is still a tensor grid (every edge shared whole by at most
//! two patches), and a vertex on a crease has the knot's own f32 bits on both sides.
//! `n` of a grid counts the patches with the crease lines; the regular part is what the
//! subdivision rule below divides.
//!
//! The subdivision rule: where a visible edge or patch would need a level above 64
//! for the view, the whole grid is divided again in that direction (every column, or
//! every row, split into the same number of parts). The grid stays regular, so every edge
//! is shared whole by at most two patches and no T-junction (which is a crack) can arise;
//! the price is more patches where the view did not need them, which then take low levels.

use glam::Vec3;
use rayon::prelude::*;

use super::bound::{MAX_LEVEL, box_culled, edge_chords, inner_rows};
use super::buffers::{ElementBound, SurfaceBuffers};
use super::program::SurfaceUniforms;

/// The most patches along one direction.
pub const MAX_PATCHES_PER_SIDE: u32 = 4096;
/// The most patches in all: beyond it the grid stops dividing and levels clamp at 64
/// (the tolerance is then not met there; [`PatchGrid::saturated`] says so).
pub const MAX_PATCHES: u64 = 1 << 21;

/// One edge's bounds: `[M, parameter length]`, then the box of the surface near it.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EdgeData {
    /// The largest `|S_tt|` along the edge (t its direction) and the edge's length.
    pub m_len: [f32; 2],
    /// Box corner, low.
    pub lo: [f32; 3],
    /// Box corner, high.
    pub hi: [f32; 3],
}

/// One patch's bounds: `[M_uu, M_uv, M_vv]`, then its box.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PatchData {
    /// The largest second derivatives over the patch.
    pub second: [f32; 3],
    /// Box corner, low.
    pub lo: [f32; 3],
    /// Box corner, high.
    pub hi: [f32; 3],
}

/// The patch grid of one view with its bounds.
#[derive(Clone, Debug, PartialEq)]
pub struct PatchGrid {
    /// Patches along u and along v.
    pub n: [u32; 2],
    /// Grid lines in u (`n[0] + 1` values).
    pub gu: Vec<f32>,
    /// Grid lines in v (`n[1] + 1` values).
    pub gv: Vec<f32>,
    /// Per edge, in the numbering of the module docs.
    pub edges: Vec<EdgeData>,
    /// Per patch, `i + n[0] * j`.
    pub patches: Vec<PatchData>,
    /// Whether the grid stopped dividing at [`MAX_PATCHES`] with a level still above 64.
    pub saturated: bool,
}

fn f32s(a: [f64; 3]) -> [f32; 3] {
    a.map(|x| x as f32)
}

/// The range of knot cells whose closed interval meets `[a, b]`.
fn cells_meeting(knots: &[f32], a: f32, b: f32) -> (usize, usize) {
    let n = knots.len() - 1;
    // First cell whose upper end is >= a; last cell whose lower end is <= b.
    let lo = knots[1..].partition_point(|&k| k < a).min(n - 1);
    let hi = knots[..n].partition_point(|&k| k <= b).max(1) - 1;
    (lo, hi.max(lo))
}

/// `regular` and `creases` (both ascending) merged, each value once.
fn with_creases(regular: Vec<f32>, creases: &[f32]) -> Vec<f32> {
    if creases.is_empty() {
        return regular;
    }
    let mut all = regular;
    all.extend_from_slice(creases);
    all.sort_by(f32::total_cmp);
    all.dedup();
    all
}

impl PatchGrid {
    /// The regular grid `n[0] x n[1]` over the surface's domain with the surface's
    /// crease lines added (the module docs), with its bounds.
    #[must_use]
    pub fn new(b: &SurfaceBuffers, n: [u32; 2]) -> PatchGrid {
        let lines = |lo: f64, hi: f64, k: u32| -> Vec<f32> {
            (0..=k)
                .map(|i| {
                    if i == k {
                        hi as f32
                    } else {
                        (lo + (hi - lo) * (i as f64 / k as f64)) as f32
                    }
                })
                .collect()
        };
        let d = b.domain;
        let gu = with_creases(lines(d[0], d[1], n[0]), &b.creases[0]);
        let gv = with_creases(lines(d[2], d[3], n[1]), &b.creases[1]);
        let n = [gu.len() as u32 - 1, gv.len() as u32 - 1];
        let nku = b.knots_u.len() - 1;
        let union_over = |u0: f32, u1: f32, v0: f32, v1: f32| -> ElementBound {
            let (i0, i1) = cells_meeting(&b.knots_u, u0, u1);
            let (j0, j1) = cells_meeting(&b.knots_v, v0, v1);
            let mut acc = ElementBound::empty();
            let mut last = u32::MAX;
            for j in j0..=j1 {
                for i in i0..=i1 {
                    let e = b.cells[i + nku * j];
                    if e != last {
                        acc = acc.union(&b.bounds[e as usize]);
                        last = e;
                    }
                }
            }
            acc
        };
        let (nu, nv) = (n[0] as usize, n[1] as usize);
        let n_along_u = nu * (nv + 1);
        let edges: Vec<EdgeData> = (0..n_along_u + (nu + 1) * nv)
            .into_par_iter()
            .map(|k| {
                let (acc, m, len) = if k < n_along_u {
                    let (i, j) = (k % nu, k / nu);
                    let acc = union_over(gu[i], gu[i + 1], gv[j], gv[j]);
                    (acc, acc.second[0], gu[i + 1] - gu[i])
                } else {
                    let k = k - n_along_u;
                    let (i, j) = (k % (nu + 1), k / (nu + 1));
                    let acc = union_over(gu[i], gu[i], gv[j], gv[j + 1]);
                    (acc, acc.second[2], gv[j + 1] - gv[j])
                };
                EdgeData {
                    m_len: [m as f32, len],
                    lo: f32s(acc.lo),
                    hi: f32s(acc.hi),
                }
            })
            .collect();
        let patches: Vec<PatchData> = (0..nu * nv)
            .into_par_iter()
            .map(|k| {
                let (i, j) = (k % nu, k / nu);
                let acc = union_over(gu[i], gu[i + 1], gv[j], gv[j + 1]);
                PatchData {
                    second: f32s(acc.second),
                    lo: f32s(acc.lo),
                    hi: f32s(acc.hi),
                }
            })
            .collect();
        PatchGrid {
            n,
            gu,
            gv,
            edges,
            patches,
            saturated: false,
        }
    }

    /// The grid for a view: the regular grid `base` divided again where the view needs
    /// it (the subdivision rule of the module docs), with the crease lines.
    #[must_use]
    pub fn for_view(b: &SurfaceBuffers, base: [u32; 2], u: &SurfaceUniforms) -> PatchGrid {
        let mut n = base.map(|x| x.clamp(1, MAX_PATCHES_PER_SIDE));
        loop {
            let mut g = PatchGrid::new(b, n);
            let need = g.largest_levels(u);
            let mut next = n;
            for d in 0..2 {
                if need[d] > MAX_LEVEL {
                    let f = (need[d] / MAX_LEVEL)
                        .ceil()
                        .min(MAX_PATCHES_PER_SIDE as f32) as u32;
                    next[d] = (n[d] * f.max(2)).min(MAX_PATCHES_PER_SIDE);
                }
            }
            if next == n {
                return g;
            }
            if next[0] as u64 * next[1] as u64 > MAX_PATCHES {
                g.saturated = true;
                return g;
            }
            n = next;
        }
    }

    /// The largest unrounded level any visible edge or patch asks for, along u and
    /// along v.
    #[must_use]
    pub fn largest_levels(&self, u: &SurfaceUniforms) -> [f32; 2] {
        let (nu, nv) = (self.n[0] as usize, self.n[1] as usize);
        let n_along_u = nu * (nv + 1);
        let v3 = |a: [f32; 3]| Vec3::from(a);
        let edge = self
            .edges
            .par_iter()
            .enumerate()
            .map(|(k, e)| {
                let (lo, hi) = (v3(e.lo), v3(e.hi));
                if box_culled(lo, hi, u) {
                    return [0.0, 0.0];
                }
                let l = edge_chords(e.m_len[0], e.m_len[1], lo, hi, u);
                let l = if l.is_nan() { 0.0 } else { l };
                if k < n_along_u { [l, 0.0] } else { [0.0, l] }
            })
            .reduce(|| [0.0, 0.0], |a, b| [a[0].max(b[0]), a[1].max(b[1])]);
        let patch = self
            .patches
            .par_iter()
            .enumerate()
            .map(|(k, p)| {
                let (i, j) = (k % nu, k / nu);
                let (lo, hi) = (v3(p.lo), v3(p.hi));
                if box_culled(lo, hi, u) {
                    return [0.0, 0.0];
                }
                let wu = self.gu[i + 1] - self.gu[i];
                let wv = self.gv[j + 1] - self.gv[j];
                let r = inner_rows(v3(p.second), wu, wv, lo, hi, u);
                r.map(|x| if x.is_nan() { 0.0 } else { x })
            })
            .reduce(|| [0.0, 0.0], |a, b| [a[0].max(b[0]), a[1].max(b[1])]);
        [edge[0].max(patch[0]), edge[1].max(patch[1])]
    }

    /// Edges in all.
    #[must_use]
    pub fn num_edges(&self) -> usize {
        self.edges.len()
    }

    /// The four edges patch `(i, j)` reads, in GL's outer-level order: u=0, v=0, u=1,
    /// v=1.
    #[must_use]
    #[inline]
    pub fn patch_edges(n: [u32; 2], i: u32, j: u32) -> [u32; 4] {
        let along_u = n[0] * (n[1] + 1);
        [
            along_u + i + (n[0] + 1) * j,
            i + n[0] * j,
            along_u + (i + 1) + (n[0] + 1) * j,
            i + n[0] * (j + 1),
        ]
    }
}
