//! Fragment stage, the twin of `src/gpu/shaders/glyph.frag` (section 3.3.2, step 6 and
//! "Fragment Shader"): Phong shading with a head light (the light sits at the eye), the
//! diffuse colour from the colour map at the glyph's normalised value.
//!
//! With the light at the eye, the view vector equals the light vector, so the reflection
//! term is `R·V = 2 (N·L)² - 1` and the specular power is taken by repeated squaring:
//! no `pow`, hence no transcendental on either path.

use super::program::GlyphUniforms;
use crate::pipeline::{Fragment, FragmentOut, Varyings};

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
/// length), `base` the diffuse colour. Returns RGB clamped to [0, 1].
#[must_use]
pub fn phong(eye: [f32; 3], normal: [f32; 3], base: [f32; 3]) -> [f32; 3] {
    let [ex, ey, ez] = eye;
    let [nx, ny, nz] = normal;
    let nn = libm::sqrtf((nx * nx + ny * ny) + nz * nz);
    let ll = libm::sqrtf((ex * ex + ey * ey) + ez * ez);
    let nl = if nn > 0.0 && ll > 0.0 {
        let (nx, ny, nz) = (nx / nn, ny / nn, nz / nn);
        let (lx, ly, lz) = (-ex / ll, -ey / ll, -ez / ll);
        ((nx * lx + ny * ly) + nz * lz).max(0.0)
    } else {
        0.0
    };
    let rv = ((2.0 * nl) * nl - 1.0).max(0.0);
    let s2 = rv * rv;
    let s4 = s2 * s2;
    let s8 = s4 * s4;
    let s16 = s8 * s8;
    let light = AMBIENT + DIFFUSE * nl;
    let spec = SPECULAR * s16;
    base.map(|b| (b * light + spec).clamp(0.0, 1.0))
}

/// `glyph.frag`'s `main`.
#[must_use]
pub fn fragment(v: &Varyings, _frag: &Fragment, u: &GlyphUniforms) -> FragmentOut {
    let [ex, ey, ez, nx, ny, nz, t, id, ..] = v.0;
    let c = phong([ex, ey, ez], [nx, ny, nz], u.color_map.sample(t));
    FragmentOut {
        color: [c[0], c[1], c[2], 1.0],
        // The id is constant over the glyph; interpolation may leave it an ulp off.
        id: (id + 0.5).floor() as u32,
    }
}
