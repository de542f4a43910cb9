//! Clipping in homogeneous clip space (GL 4.6 section 13.7).
//!
//! Triangles and lines are clipped against six planes: near `z >= -w` and far
//! `z <= w` as GL specifies, and, for x and y, a *guard band* `|x| <= gx * w`,
//! `|y| <= gy * w` several viewports wide instead of the view volume's `|x| <= w`. Inside
//! the band a primitive is rasterized unclipped (the rasterizer's scissor to the
//! framebuffer does the rest, and its attributes are interpolated from the original
//! vertices, as GPUs do); the band only exists so that no window coordinate leaves the
//! fixed-point range ([`crate::raster::MAX_WINDOW_COORD`]). Points are kept or dropped
//! whole against the true view volume (GL 4.6 section 13.7: "a point is passed
//! unchanged if it lies within the clip volume").
//!
//! A new vertex on an edge is always computed from the edge's inside end towards its
//! outside end, `P = I + t (O - I)` with `t = d_I / (d_I - d_O)`, so that two triangles
//! sharing a clipped edge produce the same bits for it and stay watertight.

use glam::Vec4;

use super::{MAX_VARYINGS, Varyings};

/// A vertex before the perspective divide.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClipVertex {
    /// Clip-space position, as the last geometry stage wrote `gl_Position`.
    pub pos: Vec4,
    /// The outputs interpolated across the primitive.
    pub varyings: Varyings,
}

/// The six clip planes, with the guard band's extent in x and y (in NDC units).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClipPlanes {
    /// Half-width of the guard band in NDC units: `|x| <= gx * w` is inside.
    pub gx: f32,
    /// Half-height of the guard band in NDC units: `|y| <= gy * w` is inside.
    pub gy: f32,
}

/// The most vertices a triangle clipped by six planes can have.
pub const MAX_CLIPPED: usize = 9;

impl ClipPlanes {
    /// Signed distances of `p` to each plane (inside when >= 0).
    #[inline]
    fn distances(&self, p: Vec4) -> [f32; 6] {
        [
            p.z + p.w,
            p.w - p.z,
            p.x + self.gx * p.w,
            self.gx * p.w - p.x,
            p.y + self.gy * p.w,
            self.gy * p.w - p.y,
        ]
    }

    /// Bit `i` set when the point is outside plane `i`; NaN counts as outside.
    #[inline]
    #[must_use]
    pub fn outcode(&self, p: Vec4) -> u8 {
        let mut code = 0;
        for (i, d) in self.distances(p).into_iter().enumerate() {
            if d.is_nan() || d < 0.0 {
                code |= 1 << i;
            }
        }
        code
    }

    #[inline]
    fn distance(&self, plane: usize, p: Vec4) -> f32 {
        self.distances(p)[plane]
    }

    /// Clips a triangle (Sutherland-Hodgman, plane by plane) into a convex polygon of
    /// up to [`MAX_CLIPPED`] vertices, in the triangle's winding; an empty result means
    /// the triangle is outside. `outcodes` are the vertices' [`ClipPlanes::outcode`]s.
    pub fn clip_triangle(
        &self,
        tri: [ClipVertex; 3],
        outcodes: [u8; 3],
        out: &mut Vec<ClipVertex>,
    ) {
        out.clear();
        out.extend_from_slice(&tri);
        let crossing = outcodes[0] | outcodes[1] | outcodes[2];
        let mut next = Vec::with_capacity(MAX_CLIPPED);
        for plane in 0..6 {
            if crossing & (1 << plane) == 0 {
                continue;
            }
            next.clear();
            let n = out.len();
            for k in 0..n {
                let cur = out[k];
                let nxt = out[(k + 1) % n];
                let dc = self.distance(plane, cur.pos);
                let dn = self.distance(plane, nxt.pos);
                let (cin, nin) = (dc >= 0.0, dn >= 0.0);
                if cin {
                    next.push(cur);
                }
                if cin != nin {
                    next.push(if cin {
                        lerp(&cur, dc, &nxt, dn)
                    } else {
                        lerp(&nxt, dn, &cur, dc)
                    });
                }
            }
            std::mem::swap(out, &mut next);
            if out.len() < 3 {
                out.clear();
                return;
            }
        }
    }

    /// Clips a segment; `None` when it is outside. Both new end points are computed from
    /// the original ones.
    #[must_use]
    pub fn clip_line(&self, a: ClipVertex, b: ClipVertex) -> Option<(ClipVertex, ClipVertex)> {
        let da = self.distances(a.pos);
        let db = self.distances(b.pos);
        let (mut t0, mut t1) = (0.0f32, 1.0f32);
        for i in 0..6 {
            let (p, q) = (da[i], db[i]);
            let (pin, qin) = (p >= 0.0, q >= 0.0);
            match (pin, qin) {
                (true, true) => {}
                (false, false) => return None,
                (true, false) => t1 = t1.min(p / (p - q)),
                (false, true) => t0 = t0.max(p / (p - q)),
            }
        }
        if t0.is_nan() || t1.is_nan() || t0 >= t1 {
            return None;
        }
        let na = if t0 > 0.0 { lerp_t(&a, &b, t0) } else { a };
        let nb = if t1 < 1.0 { lerp_t(&a, &b, t1) } else { b };
        Some((na, nb))
    }
}

/// Whether a point lies in the view volume `-w <= x, y, z <= w`.
#[inline]
#[must_use]
pub fn point_inside(p: Vec4) -> bool {
    -p.w <= p.x && p.x <= p.w && -p.w <= p.y && p.y <= p.w && -p.w <= p.z && p.z <= p.w
}

/// The point where the edge from inside `i` (distance `di >= 0`) to outside `o`
/// (`do_ < 0`) meets the plane.
#[inline]
fn lerp(i: &ClipVertex, di: f32, o: &ClipVertex, do_: f32) -> ClipVertex {
    lerp_t(i, o, di / (di - do_))
}

#[inline]
fn lerp_t(a: &ClipVertex, b: &ClipVertex, t: f32) -> ClipVertex {
    let mut v = [0.0f32; MAX_VARYINGS];
    for (k, x) in v.iter_mut().enumerate() {
        *x = a.varyings.0[k] + (b.varyings.0[k] - a.varyings.0[k]) * t;
    }
    ClipVertex {
        pos: a.pos + (b.pos - a.pos) * t,
        varyings: Varyings(v),
    }
}
