//! Fragment stage, the twin of `src/gpu/shaders/surface.frag`: the glyphs' head-light
//! Phong ([`crate::stage_math::phong::phong`]) on the colour-mapped height or slope. The
//! id written is [`super::program::SURFACE_IDS`] plus the patch, which `gl_PrimitiveID`
//! gives exactly on both paths (an element id would have to come from an interpolated
//! parameter, whose last bits the paths may not share).

use super::program::{SURFACE_IDS, SurfaceUniforms};
use crate::pipeline::{Fragment, FragmentOut, Varyings};
use crate::stage_math::phong::phong;

/// `surface.frag`'s `main`.
#[must_use]
pub fn fragment(v: &Varyings, frag: &Fragment, u: &SurfaceUniforms) -> FragmentOut {
    let [ex, ey, ez, nx, ny, nz, t, ..] = v.0;
    let c = phong([ex, ey, ez], [nx, ny, nz], u.color_map.sample(t));
    FragmentOut {
        color: [c[0], c[1], c[2], 1.0],
        id: SURFACE_IDS + frag.primitive_id,
    }
}
