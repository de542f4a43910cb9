//! The head-light Phong term every program shades with. With the light at the eye, the
//! view vector equals the light vector, so the reflection term is `R·V = 2 (N·L)² - 1`
//! and the specular power is taken by repeated squaring: no `pow`, hence no
//! transcendental on either path. The GLSL twin is `src/gpu/shaders/phong.glsl`, spliced
//! into every fragment stage that shades.

use crate::lanes::Real;

/// Light reaching every surface.
pub const AMBIENT: f32 = 0.3;
/// Weight of the Lambert term.
pub const DIFFUSE: f32 = 0.7;
/// Weight of the white highlight.
pub const SPECULAR: f32 = 0.25;
/// The Phong exponent, 16 = four squarings.
pub const SHININESS: u32 = 16;

/// The head-light Phong term shared by every program (`phong.glsl`'s `phong`): `eye` is
/// the fragment's eye-space position, `normal` its interpolated eye-space normal (any
/// length), `base` the diffuse colour. Returns RGB clamped to [0, 1]. Written once for
/// one fragment (`f32`) and for [`crate::lanes::LANES`] of them ([`F32s`](crate::lanes::F32s)):
/// the unlit case (a zero normal or the eye at the fragment) is a select rather than a
/// branch, so a lane computes the quotients it then discards.
#[must_use]
#[inline(always)]
pub fn phong<T: Real>(eye: [T; 3], normal: [T; 3], base: [T; 3]) -> [T; 3] {
    let [ex, ey, ez] = eye;
    let [nx, ny, nz] = normal;
    let zero = T::splat(0.0);
    let nn = ((nx * nx + ny * ny) + nz * nz).sqrt();
    let ll = ((ex * ex + ey * ey) + ez * ez).sqrt();
    let lit = nn.gt(zero) & ll.gt(zero);
    let (nx, ny, nz) = (nx / nn, ny / nn, nz / nn);
    let (lx, ly, lz) = (-ex / ll, -ey / ll, -ez / ll);
    let nl = T::select(lit, ((nx * lx + ny * ly) + nz * lz).max(zero), zero);
    let rv = ((T::splat(2.0) * nl) * nl - 1.0).max(zero);
    let s2 = rv * rv;
    let s4 = s2 * s2;
    let s8 = s4 * s4;
    let s16 = s8 * s8;
    let light = T::splat(AMBIENT) + T::splat(DIFFUSE) * nl;
    let spec = T::splat(SPECULAR) * s16;
    // Written out rather than `array::map`, which is not always inlined.
    let shade = |b: T| (b * light + spec).clamp(0.0, 1.0);
    [shade(base[0]), shade(base[1]), shade(base[2])]
}
