//! Tessellation evaluation stage, the twin of `src/gpu/shaders/surface.tese`: the
//! parameter of a generated vertex, the element holding it, the surface's position and
//! normal there through the element's Bezier coefficients, projected.
//!
//! - The parameter is `(1 - t) a + t b` per direction between the patch's corner
//!   parameters: exact at both ends, so a vertex on a patch's side takes the shared grid
//!   line's value bit for bit, and along the side both patches combine the same ends with
//!   the same generator coordinate (the edge's canonical direction is increasing
//!   parameter, which GL's quad coordinates follow on every side).
//! - The element is found by [`super::buffers::locate`] in each direction; the
//!   element-local coordinate is clamped to [0, 1] against rounding.
//! - The Bernstein basis is built by the triangular scheme (degree k from degree k - 1:
//!   `b_j = (1 - s) b_j + s b_(j-1)`), its derivative from the degree below.

use glam::{Vec3, Vec4};

use super::buffers::{MAX_ORDER, locate};
use super::program::{SurfaceBuffersRef, SurfaceUniforms, SurfaceVertex};
use crate::pipeline::Varyings;
use crate::stage_math::transform::{mat_vec, mat3_vec};

/// The Bernstein basis of degree `order - 1` at `s` and its derivative.
#[must_use]
#[inline]
pub fn bernstein(order: usize, s: f32) -> ([f32; MAX_ORDER], [f32; MAX_ORDER]) {
    let t = 1.0 - s;
    let mut b = [1.0f32, 0.0, 0.0, 0.0];
    let mut prev = b;
    for k in 1..order {
        prev = b;
        let mut j = k;
        while j >= 1 {
            b[j] = t * b[j] + s * b[j - 1];
            j -= 1;
        }
        b[0] *= t;
    }
    let d = (order - 1) as f32;
    let mut db = [0.0f32; MAX_ORDER];
    for j in 0..order {
        let lo = if j >= 1 { prev[j - 1] } else { 0.0 };
        let hi = if j + 1 < order { prev[j] } else { 0.0 };
        db[j] = d * (lo - hi);
    }
    (b, db)
}

/// The surface at `(u, v)`: world position and the (unnormalised) world normal, and
/// the height gradient `(h_u, h_v)` (zero for a space surface), in f32.
#[must_use]
pub fn surface_point(buf: &SurfaceBuffersRef<'_>, u: f32, v: f32) -> (Vec3, Vec3, [f32; 2], u32) {
    let i = locate(buf.knots_u, u);
    let j = locate(buf.knots_v, v);
    let e = buf.cells[i + (buf.knots_u.len() - 1) * j];
    let [u0, v0, iu, iv] = buf.frames[e as usize];
    let s = ((u - u0) * iu).clamp(0.0, 1.0);
    let r = ((v - v0) * iv).clamp(0.0, 1.0);
    let (p, q) = (buf.order[0] as usize, buf.order[1] as usize);
    let dim = buf.dim as usize;
    let (bu, dbu) = bernstein(p, s);
    let (bv, dbv) = bernstein(q, r);
    let base = e as usize * p * q * dim;
    let c = &buf.coefs[base..base + p * q * dim];
    // Value, d/ds, d/dr per component.
    let mut val = [0.0f32; 3];
    let mut ds = [0.0f32; 3];
    let mut dr = [0.0f32; 3];
    for d in 0..dim {
        for jj in 0..q {
            let mut row = 0.0f32;
            let mut drow = 0.0f32;
            for ii in 0..p {
                let x = c[(ii + p * jj) * dim + d];
                row += bu[ii] * x;
                drow += dbu[ii] * x;
            }
            val[d] += bv[jj] * row;
            ds[d] += bv[jj] * drow;
            dr[d] += dbv[jj] * row;
        }
    }
    if dim == 1 {
        let hu = ds[0] * iu;
        let hv = dr[0] * iv;
        (
            Vec3::new(u, v, val[0]),
            Vec3::new(-hu, -hv, 1.0),
            [hu, hv],
            e,
        )
    } else {
        let su = Vec3::new(ds[0] * iu, ds[1] * iu, ds[2] * iu);
        let sv = Vec3::new(dr[0] * iv, dr[1] * iv, dr[2] * iv);
        let n = Vec3::new(
            su.y * sv.z - su.z * sv.y,
            su.z * sv.x - su.x * sv.z,
            su.x * sv.y - su.y * sv.x,
        );
        (Vec3::new(val[0], val[1], val[2]), n, [0.0, 0.0], e)
    }
}

/// The parameter of generator coordinate `(x, y)` in the patch with corners `c`.
#[must_use]
#[inline]
pub fn parameter(c: &[SurfaceVertex], x: f32, y: f32) -> (f32, f32) {
    let u = (1.0 - x) * c[0].uv[0] + x * c[1].uv[0];
    let v = (1.0 - y) * c[0].uv[1] + y * c[3].uv[1];
    (u, v)
}

/// `surface.tese`'s `main`: clip position and varyings `[eye xyz, normal xyz (eye
/// space), colour value, u, v]`.
#[must_use]
pub fn evaluate(
    c: &[SurfaceVertex],
    tess_coord: [f32; 3],
    buf: &SurfaceBuffersRef<'_>,
    un: &SurfaceUniforms,
) -> (Vec4, Varyings) {
    let (u, v) = parameter(c, tess_coord[0], tess_coord[1]);
    let (world, n, grad, _) = surface_point(buf, u, v);
    let eye = mat_vec(&un.view, world.extend(1.0));
    let clip = mat_vec(&un.proj, eye);
    let ne = mat3_vec(&un.view, n);
    let value = if un.color_by_slope {
        libm::sqrtf(grad[0] * grad[0] + grad[1] * grad[1])
    } else {
        world.z
    };
    let t = un.range.normalize(value);
    let mut out = [0.0f32; crate::pipeline::MAX_VARYINGS];
    out[..9].copy_from_slice(&[eye.x, eye.y, eye.z, ne.x, ne.y, ne.z, t, u, v]);
    (clip, Varyings(out))
}
