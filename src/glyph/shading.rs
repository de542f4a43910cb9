//! Fragment stage, the twin of `src/gpu/shaders/glyph.frag` (section 3.3.2, step 6 and
//! "Fragment Shader"): Phong shading with a head light (the light sits at the eye), the
//! diffuse colour from the colour map at the glyph's normalised value.
//!
//! With the light at the eye, the view vector equals the light vector, so the reflection
//! term is `R·V = 2 (N·L)² - 1` and the specular power is taken by repeated squaring:
//! no `pow`, hence no transcendental on either path.
//!
//! The certainty (the paper's section 5: uncertainty shown by opacity or saturation)
//! acts on the diffuse colour before the lighting, or on the alpha the second pass
//! blends with ([`super::GlyphLayer::states`]):
//! - saturation: `base' = base·c + l·(1 - c)` per channel, with `l` the base colour's
//!   luma (the Rec. 709 weights on the colour map's encoded values): grey of the same lightness at certainty 0, the
//!   colour map's colour at 1, so the lightness the colour map encodes survives;
//! - opacity: `alpha = OPACITY_FLOOR + OPACITY_SPAN·c`. The floor keeps the least
//!   certain glyphs faintly visible: they still show that a measurement exists there,
//!   as a zero vector still draws its head.

use super::params::UncertaintyMode;
use super::program::GlyphUniforms;
use crate::lanes::{F32s, LANES, Mask, Real};
use crate::pipeline::{Fragment, FragmentOut, FragmentOutLanes, VaryingLanes, Varyings};
use crate::stage_math::phong::phong;

/// The opacity of a glyph of certainty 0.
pub const OPACITY_FLOOR: f32 = 0.15;
/// `1 - OPACITY_FLOOR`, written as its own literal so that both paths use the same bits.
pub const OPACITY_SPAN: f32 = 0.85;
/// Rec. 709 luma weights (applied to the encoded values) of red, green and blue.
pub const LUMA: [f32; 3] = [0.2126, 0.7152, 0.0722];

/// `base` desaturated towards its own luma by certainty `c` in [0, 1]; for one fragment
/// or for [`LANES`] of them.
#[must_use]
#[inline(always)]
pub fn desaturate<T: Real>(base: [T; 3], c: T) -> [T; 3] {
    let l =
        (T::splat(LUMA[0]) * base[0] + T::splat(LUMA[1]) * base[1]) + T::splat(LUMA[2]) * base[2];
    // Weighted, not `l + (b - l)·c`, so that both ends are exact.
    let g = T::splat(1.0) - c;
    let mix = |b: T| b * c + l * g;
    [mix(base[0]), mix(base[1]), mix(base[2])]
}

/// `glyph.frag`'s `main`.
#[must_use]
#[inline(always)]
pub fn fragment(v: &Varyings, _frag: &Fragment, u: &GlyphUniforms) -> FragmentOut {
    let [ex, ey, ez, nx, ny, nz, t, id, certainty, ..] = v.0;
    let mut base = u.color_map.sample(t);
    let mut alpha = 1.0;
    match u.uncertainty.map(|c| c.mode) {
        Some(UncertaintyMode::Saturation) => base = desaturate(base, certainty),
        Some(UncertaintyMode::Opacity) => alpha = OPACITY_FLOOR + OPACITY_SPAN * certainty,
        None => {}
    }
    let c = phong([ex, ey, ez], [nx, ny, nz], base);
    FragmentOut {
        color: [c[0], c[1], c[2], alpha],
        // The id is constant over the glyph; interpolation may leave it an ulp off. The
        // GLSL twin's `uint(floor(id + 0.5))`: the saturating cast truncates, which is
        // the floor for every value it does not send to 0 (negative and NaN go to 0
        // either way), without a call to libm's `floorf`.
        id: (id + 0.5) as u32,
    }
}

/// [`fragment`] for the lanes of `active`: the colour map looked up lane by lane, the
/// certainty and the shading over [`F32s`].
#[must_use]
#[inline(always)]
pub fn fragment_lanes(v: &VaryingLanes, active: Mask, u: &GlyphUniforms) -> FragmentOutLanes {
    let [ex, ey, ez, nx, ny, nz, t, id, certainty, ..] = v.0;
    let mut base = [F32s::splat(0.0); 3];
    for k in 0..LANES {
        let b = u.color_map.sample(t.0[k]);
        for (c, b) in base.iter_mut().zip(b) {
            c.0[k] = b;
        }
    }
    let mut alpha = F32s::splat(1.0);
    match u.uncertainty.map(|c| c.mode) {
        Some(UncertaintyMode::Saturation) => base = desaturate(base, certainty),
        Some(UncertaintyMode::Opacity) => {
            alpha = F32s::splat(OPACITY_FLOOR) + F32s::splat(OPACITY_SPAN) * certainty;
        }
        None => {}
    }
    let [r, g, b] = phong([ex, ey, ez], [nx, ny, nz], base);
    FragmentOutLanes {
        color: [r, g, b, alpha],
        // As in `fragment`.
        id: {
            let id = id + 0.5;
            let mut out = [0; LANES];
            for (o, i) in out.iter_mut().zip(id.0) {
                *o = i as u32;
            }
            out
        },
        kept: active,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn desaturation_keeps_the_luma_and_ends_at_grey_and_at_the_colour() {
        let base = [0.9, 0.3, 0.1];
        assert_eq!(desaturate(base, 1.0), base);
        let g = desaturate(base, 0.0);
        assert!(g[0] == g[1] && g[1] == g[2]);
        let l = |c: [f32; 3]| (LUMA[0] * c[0] + LUMA[1] * c[1]) + LUMA[2] * c[2];
        assert!((l(desaturate(base, 0.4)) - l(base)).abs() < 1e-6);
        assert_eq!(OPACITY_FLOOR + OPACITY_SPAN, 1.0);
    }
}
