//! The level-of-detail criterion, the arithmetic the edge pass and the control stage
//! share (GLSL twin: `src/gpu/shaders/surface_bound.glsl`, spliced into both).
//!
//! The criterion is a bound, not an estimate. A tessellated triangle is the projection
//! of the clip-space linear interpolant `L` of the surface's clip-space position
//! `X = PV [S; 1]` (a projective map sends flat triangles to flat triangles). With
//! `E = X - L` at a parameter, the on-screen distance between the drawn point and the
//! surface's point there is
//!
//! ```text
//!   proj(L + E) - proj(L) = (E_xy - ndc(L) E_w) / X_w
//! ```
//!
//! On a visible pixel `|ndc(L)| <= 1`, and `X_w` is at least the least `w` over the box
//! of the control points (the convex hull property) and, for what can be seen, at least
//! the near plane's. `E = PV_lin E_world`, so each row of `PV` scales the world error by
//! at most its norm: the screen error in pixels is at most `k_px |E_world| / w_min` with
//! `k_px = |((W/2)(|r_x| + |r_w|), (H/2)(|r_y| + |r_w|))|` (the rows' linear parts),
//! computed once per view on the CPU and handed to both paths as a uniform. The world
//! error is then bounded from second derivatives (Taylor with remainder):
//!
//! - on an edge cut into `n` equal chords of parameter length `h`: `|E| <= M h² / 8`
//!   with `M` the largest `|S_tt|` along the edge;
//! - inside a patch whose triangles span at most `Δu × Δv`:
//!   `|E| <= (M_uu Δu² + 2 M_uv Δu Δv + M_vv Δv²) / 2`, each of the three terms held
//!   to a third of the allowance.
//!
//! Levels are returned unrounded; the caller rounds up and clamps to `[1, 64]`, and the
//! patch grid is subdivided for the view where a level would exceed 64
//! ([`super::grid`]). Every intermediate is f32, in the order the GLSL writes it.

use glam::{Vec3, Vec4};

use super::program::SurfaceUniforms;

/// GL's guaranteed `GL_MAX_TESS_GEN_LEVEL`.
pub const MAX_LEVEL: f32 = 64.0;

/// The least clip-space `w` over the box `lo`-`hi`, and never below the nearest `w` that
/// can be seen (`w_near`).
#[must_use]
#[inline]
pub fn w_min(lo: Vec3, hi: Vec3, u: &SurfaceUniforms) -> f32 {
    let r = u.w_row;
    let mut m = f32::INFINITY;
    for k in 0..8u32 {
        let x = if k & 1 == 0 { lo.x } else { hi.x };
        let y = if k & 2 == 0 { lo.y } else { hi.y };
        let z = if k & 4 == 0 { lo.z } else { hi.z };
        let w = ((r.x * x + r.y * y) + r.z * z) + r.w;
        m = m.min(w);
    }
    m.max(u.w_near)
}

/// The world-space error the box `lo`-`hi` may have for the tolerance on screen.
#[must_use]
#[inline]
pub fn allowance(lo: Vec3, hi: Vec3, u: &SurfaceUniforms) -> f32 {
    w_min(lo, hi, u) * u.tol_over_k
}

/// How many chords an edge of parameter length `len` whose `|S_tt|` is at most `m`
/// needs, unrounded: `len sqrt(m / (8 allowance))`.
#[must_use]
#[inline]
pub fn edge_chords(m: f32, len: f32, lo: Vec3, hi: Vec3, u: &SurfaceUniforms) -> f32 {
    let a = allowance(lo, hi, u);
    let q = m / (8.0 * a);
    len * libm::sqrtf(q)
}

/// How many rows of triangles a patch of parameter size `wu × wv` needs in u and in v,
/// unrounded, from its bounds `second = [M_uu, M_uv, M_vv]`.
#[must_use]
#[inline]
pub fn inner_rows(
    second: Vec3,
    wu: f32,
    wv: f32,
    lo: Vec3,
    hi: Vec3,
    u: &SurfaceUniforms,
) -> [f32; 2] {
    let a = allowance(lo, hi, u);
    let s = 1.5 / a;
    let mut nu = wu * libm::sqrtf(second.x * s);
    let mut nv = wv * libm::sqrtf(second.z * s);
    nu = nu.max(1.0);
    nv = nv.max(1.0);
    let c = ((3.0 * second.y) * (wu * wv)) / a;
    let uv = nu * nv;
    if uv < c {
        let f = libm::sqrtf(c / uv);
        nu *= f;
        nv *= f;
    }
    [nu, nv]
}

/// A level as the generator gets it: rounded up, at least 1, at most [`MAX_LEVEL`]. A
/// NaN (a degenerate bound) takes the maximum, as GLSL's `min(max(NaN, 1), 64)` may not
/// be relied on.
#[must_use]
#[inline]
#[allow(clippy::manual_clamp)]
pub fn level(n: f32) -> f32 {
    if n.is_nan() {
        return MAX_LEVEL;
    }
    libm::ceilf(n).max(1.0).min(MAX_LEVEL)
}

/// Whether the box `lo`-`hi` lies wholly outside one clip plane.
#[must_use]
#[inline]
pub fn box_culled(lo: Vec3, hi: Vec3, u: &SurfaceUniforms) -> bool {
    let mut all = 63u32;
    for k in 0..8u32 {
        let x = if k & 1 == 0 { lo.x } else { hi.x };
        let y = if k & 2 == 0 { lo.y } else { hi.y };
        let z = if k & 4 == 0 { lo.z } else { hi.z };
        let c = crate::stage_math::transform::mat_vec(&u.view_proj, Vec4::new(x, y, z, 1.0));
        all &= crate::stage_math::clip::outside_mask(c);
    }
    all != 0
}
