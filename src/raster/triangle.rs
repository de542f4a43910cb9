//! Triangle set-up and rasterization with integer edge functions.
//!
//! A triangle's vertices are snapped to the sub-pixel grid ([`super::fixed`]); each edge
//! becomes an i64 edge function `E(p) = (b - a) x (p - a)`, exact at every pixel centre,
//! positive on the interior side once the triangle is put in counter-clockwise order.
//! A pixel is covered when its centre is inside all three edges (GL 4.6 section 14.6.1,
//! "point sampling"); the barycentric weight of a vertex is the edge function of the
//! opposite edge divided by twice the signed area (GL 4.6 equation 14.9).
//!
//! # The fill rule
//!
//! A centre exactly on an edge (`E = 0`) belongs to the triangle only if that edge is a
//! *top* or a *left* edge, so that of two triangles sharing the edge exactly one draws
//! it (GL 4.6 section 14.6.1 requires "exactly one"; D3D11 functional specification,
//! "Triangle Rasterization Rules", names the rule top-left). With [`FillRule::TopLeft`]
//! the classification is made in this module's y-up frame (row 0 at the bottom):
//!
//! ```text
//!            top edge: horizontal, interior below it (the edge with the largest y)
//!          +-----------+
//!   left    \  inside /     left edges: non-horizontal, interior to their right
//!   edge     \       /      (in counter-clockwise order they run downwards, dy < 0)
//!             \     /
//!              +---+  <- a bottom edge: never owns its centres
//! ```
//!
//! [`FillRule::BottomLeft`] swaps top for bottom: it is the top-left rule of a y-down
//! frame seen in this y-up one, which is what an implementation rasterizing y-down
//! memory (llvmpipe drawing into a bottom-up framebuffer object) produces.

use super::fixed::{ONE, Rect, centre, snap};
use crate::lanes::{F32s, LANES, Mask};

/// Which edges own the pixel centres that lie exactly on them.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Hash)]
pub enum FillRule {
    /// Top and left edges, y up (the module doc has the picture).
    #[default]
    TopLeft,
    /// Bottom and left edges, y up: the top-left rule of y-down memory.
    BottomLeft,
}

/// A set-up triangle: snapped vertices, edge functions and bounds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Triangle {
    /// Snapped vertices in counter-clockwise order.
    v: [[i64; 2]; 3],
    /// Twice the (positive) area on the sub-pixel grid.
    area2: i64,
    /// 1 for edges that do not own their centres, 0 for those that do; edge `i` is the
    /// one opposite vertex `i`.
    bias: [i64; 3],
    /// `swapped`: vertices 1 and 2 were exchanged to make the order counter-clockwise.
    swapped: bool,
    bounds: Rect,
}

/// [`Triangle::walk`]'s start of a walk over the pixels.
struct Walk {
    r: Rect,
    step_x: [i64; 3],
    step_y: [i64; 3],
    row: [i64; 3],
}

impl Triangle {
    /// Sets up a triangle from window coordinates. `None` for a zero-area triangle
    /// after snapping (it covers no centre: GL 4.6 section 14.6.1), or for coordinates
    /// that are not finite or beyond [`super::MAX_WINDOW_COORD`].
    #[must_use]
    pub fn setup(p: [[f32; 2]; 3], rule: FillRule) -> Option<Triangle> {
        Triangle::setup_culled(p, rule, false)
    }

    /// [`Triangle::setup`], and `None` as well for a clockwise (back-facing) triangle
    /// when `cull_back`: the facing is known from the snapped area, before the edges and
    /// bounds are set up.
    #[must_use]
    pub fn setup_culled(p: [[f32; 2]; 3], rule: FillRule, cull_back: bool) -> Option<Triangle> {
        let mut v = [[0i64; 2]; 3];
        for (s, q) in v.iter_mut().zip(p) {
            *s = [snap(q[0])?, snap(q[1])?];
        }
        // GL 4.6 equation 14.8, doubled: positive for counter-clockwise in y-up.
        let mut area2 =
            (v[1][0] - v[0][0]) * (v[2][1] - v[0][1]) - (v[1][1] - v[0][1]) * (v[2][0] - v[0][0]);
        if area2 == 0 || (cull_back && area2 < 0) {
            return None;
        }
        let swapped = area2 < 0;
        if swapped {
            v.swap(1, 2);
            area2 = -area2;
        }
        let mut bias = [0i64; 3];
        for (i, b) in bias.iter_mut().enumerate() {
            let a = v[(i + 1) % 3];
            let c = v[(i + 2) % 3];
            let (dx, dy) = (c[0] - a[0], c[1] - a[1]);
            // Counter-clockwise with y up: the interior is to the left of a -> c.
            let owns = match rule {
                FillRule::TopLeft => dy < 0 || (dy == 0 && dx < 0),
                FillRule::BottomLeft => dy < 0 || (dy == 0 && dx > 0),
            };
            *b = i64::from(!owns);
        }
        let lo = [v.iter().map(|q| q[0]).min()?, v.iter().map(|q| q[1]).min()?];
        let hi = [v.iter().map(|q| q[0]).max()?, v.iter().map(|q| q[1]).max()?];
        let bounds = Rect::of_centres_in(lo, hi);
        Some(Triangle {
            v,
            area2,
            bias,
            swapped,
            bounds,
        })
    }

    /// Whether the vertices as given wind counter-clockwise (GL's default front face).
    #[inline]
    #[must_use]
    pub fn counter_clockwise(&self) -> bool {
        !self.swapped
    }

    /// The pixels whose centres lie in the triangle's bounding box (a superset of its
    /// coverage).
    #[inline]
    #[must_use]
    pub fn bounds(&self) -> Rect {
        self.bounds
    }

    /// Twice the triangle's area in pixels.
    #[inline]
    #[must_use]
    pub fn area2_pixels(&self) -> f64 {
        self.area2 as f64 / (ONE * ONE) as f64
    }

    /// Edge function of edge `i` (opposite vertex `i`) at a sub-pixel point.
    #[inline]
    fn edge(&self, i: usize, p: [i64; 2]) -> i64 {
        let a = self.v[(i + 1) % 3];
        let c = self.v[(i + 2) % 3];
        (c[0] - a[0]) * (p[1] - a[1]) - (c[1] - a[1]) * (p[0] - a[0])
    }

    /// Where a walk over the clipped bounds starts: the rectangle, the steps of each edge
    /// function per pixel in x and in y, and the edge values at its first centre,
    /// biased so that "covered" is a sign test on all three at once. `None` where
    /// nothing of the bounds is inside `clip`.
    #[inline(always)]
    fn walk(&self, clip: Rect) -> Option<Walk> {
        let r = self.bounds.intersect(&clip);
        if r.is_empty() {
            return None;
        }
        let mut step_x = [0i64; 3];
        let mut step_y = [0i64; 3];
        for i in 0..3 {
            let a = self.v[(i + 1) % 3];
            let c = self.v[(i + 2) % 3];
            step_x[i] = -(c[1] - a[1]) * ONE;
            step_y[i] = (c[0] - a[0]) * ONE;
        }
        let p0 = [centre(r.x0 as i64), centre(r.y0 as i64)];
        let mut row = [0i64; 3];
        for (i, e) in row.iter_mut().enumerate() {
            *e = self.edge(i, p0) - self.bias[i];
        }
        Some(Walk {
            r,
            step_x,
            step_y,
            row,
        })
    }

    /// Calls `f(x, y, weights)` for every covered pixel inside `clip`, bottom row first,
    /// left to right. `weights` are the screen-space (linear) barycentric weights of
    /// the vertices in the order given to [`Triangle::setup`]; they sum to 1 up to f32
    /// rounding. The weights of a pixel depend only on the triangle and the pixel, not
    /// on `clip`.
    pub fn rasterize(&self, clip: Rect, mut f: impl FnMut(u32, u32, [f32; 3])) {
        let Some(Walk {
            r,
            step_x,
            step_y,
            mut row,
        }) = self.walk(clip)
        else {
            return;
        };
        let inv_area = 1.0 / self.area2 as f32;
        for y in r.y0..r.y1 {
            let mut e = row;
            for x in r.x0..r.x1 {
                if (e[0] | e[1] | e[2]) >= 0 {
                    let w = [
                        (e[0] + self.bias[0]) as f32 * inv_area,
                        (e[1] + self.bias[1]) as f32 * inv_area,
                        (e[2] + self.bias[2]) as f32 * inv_area,
                    ];
                    let w = if self.swapped { [w[0], w[2], w[1]] } else { w };
                    f(x, y, w);
                }
                for i in 0..3 {
                    e[i] += step_x[i];
                }
            }
            for i in 0..3 {
                row[i] += step_y[i];
            }
        }
    }

    /// [`Triangle::rasterize`] [`LANES`] pixels of a row at a time: calls
    /// `f(x0, y, covered, weights)` for every run of `LANES` pixels of the clipped bounds
    /// (starting at the clipped bounds' first column, then every `LANES` columns) in which
    /// some pixel is covered. Lane `k` is pixel `x0 + k`; lanes past the clipped bounds are
    /// not covered. A covered lane's weights are the bits [`Triangle::rasterize`] gives
    /// its pixel (the edge values are the same integers, the conversion and the product
    /// the same operations); an uncovered lane's are meaningless.
    #[inline(always)]
    pub fn rasterize_lanes(&self, clip: Rect, mut f: impl FnMut(u32, u32, Mask, [F32s; 3])) {
        let Some(Walk {
            r,
            step_x,
            step_y,
            mut row,
        }) = self.walk(clip)
        else {
            return;
        };
        let inv_area = 1.0 / self.area2 as f32;
        let narrow = self.area2 <= i64::from(i32::MAX);
        for y in r.y0..r.y1 {
            let mut e = row;
            let mut x0 = r.x0;
            while x0 < r.x1 {
                let n = ((r.x1 - x0) as usize).min(LANES);
                let mut covered = [false; LANES];
                let mut unbiased = [[0i64; LANES]; 3];
                for k in 0..LANES {
                    let ek = [
                        e[0] + k as i64 * step_x[0],
                        e[1] + k as i64 * step_x[1],
                        e[2] + k as i64 * step_x[2],
                    ];
                    // `&`, not `&&`: no branch per lane.
                    covered[k] = (k < n) & ((ek[0] | ek[1] | ek[2]) >= 0);
                    for i in 0..3 {
                        unbiased[i][k] = ek[i] + self.bias[i];
                    }
                }
                if covered.iter().any(|&c| c) {
                    // A covered lane's unbiased edge values are at least 0 and add up to
                    // the doubled area, so with the area within i32 each converts
                    // through i32 to the same f32 (and eight i32 convert at once, which
                    // eight i64 do not without AVX-512); other lanes are never read.
                    let mut w = [F32s::splat(0.0); 3];
                    for (w, u) in w.iter_mut().zip(&unbiased) {
                        for (l, &v) in w.0.iter_mut().zip(u) {
                            *l = if narrow { v as i32 as f32 } else { v as f32 };
                        }
                        *w = *w * inv_area;
                    }
                    let w = if self.swapped { [w[0], w[2], w[1]] } else { w };
                    f(x0, y, Mask(covered), w);
                }
                for i in 0..3 {
                    e[i] += step_x[i] * LANES as i64;
                }
                x0 += LANES as u32;
            }
            for i in 0..3 {
                row[i] += step_y[i];
            }
        }
    }
}
