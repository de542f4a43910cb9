//! Fragment stage, the twin of `src/gpu/shaders/surface.frag`: the glyphs' head-light
//! Phong ([`crate::stage_math::phong::phong`]) on the colour-mapped height or slope. The
//! id written is [`super::program::SURFACE_IDS`] plus the patch, which `gl_PrimitiveID`
//! gives exactly on both paths (an element id would have to come from an interpolated
//! parameter, whose last bits the paths may not share).

use super::program::{SURFACE_IDS, SurfaceUniforms};
use crate::lanes::{F32s, LANES, Mask};
use crate::pipeline::{
    Fragment, FragmentLanes, FragmentOut, FragmentOutLanes, VaryingLanes, Varyings,
};
use crate::stage_math::phong::phong;

/// `surface.frag`'s `main`.
#[must_use]
#[inline(always)]
pub fn fragment(v: &Varyings, frag: &Fragment, u: &SurfaceUniforms) -> FragmentOut {
    let [ex, ey, ez, nx, ny, nz, t, ..] = v.0;
    let c = phong([ex, ey, ez], [nx, ny, nz], u.color_map.sample(t));
    FragmentOut {
        color: [c[0], c[1], c[2], 1.0],
        id: SURFACE_IDS + frag.primitive_id,
    }
}

/// [`fragment`] for the lanes of `active`: the colour map looked up lane by lane, the
/// shading over [`F32s`].
#[must_use]
#[inline(always)]
pub fn fragment_lanes(
    v: &VaryingLanes,
    frag: &FragmentLanes,
    active: Mask,
    u: &SurfaceUniforms,
) -> FragmentOutLanes {
    let [ex, ey, ez, nx, ny, nz, t, ..] = v.0;
    let mut base = [F32s::splat(0.0); 3];
    for k in 0..LANES {
        let b = u.color_map.sample(t.0[k]);
        for (c, b) in base.iter_mut().zip(b) {
            c.0[k] = b;
        }
    }
    let [r, g, b] = phong([ex, ey, ez], [nx, ny, nz], base);
    FragmentOutLanes {
        color: [r, g, b, F32s::splat(1.0)],
        id: {
            let mut out = [0; LANES];
            for (o, p) in out.iter_mut().zip(frag.primitive_id) {
                *o = SURFACE_IDS + p;
            }
            out
        },
        kept: active,
    }
}
