//! Tessellation evaluation stage, the twin of `src/gpu/shaders/glyph.tese` (section
//! 3.3.2, "Tessellation Evaluation Shader", steps 4 and 5).
//!
//! In local coordinates: bilinear interpolation of the patch corners at (u, v); the
//! projection onto the unit circle in x-z; on caps the blend
//! `x = (1 - α) x_interpolated + α x_projected` with `α = max(|2u - 1|, |2v - 1|)` (rim
//! on the circle, centre untouched, no degenerate triangles); on the head's sides the
//! taper, x-z scaled by `1 - y`. Then the instance transform and the camera.
//!
//! Normals:
//! - caps: the face normal (0, -1, 0);
//! - tail sides: radial, the projected (x, 0, z);
//! - head sides: the exact normal of the cone built here. The taper makes a cone of
//!   radius 1 at y = 0 and apex at y = 1, the surface `sqrt(x² + z²) = 1 - y`, whose
//!   gradient is `(x/r, 1, z/r)`: with (x/r, z/r) the projected unit direction, the unit
//!   normal is `(x/r, 1, z/r) / sqrt(2)`. The paper's (y = 0.5/sqrt(1.25), x-z scaled by
//!   1.25/sqrt(1.25)) has length sqrt(1.45) and belongs to a cone twice as tall as wide;
//!   it is not used.
//!
//! The normals are rotated into the world with the glyph ([`super::transform::rotate`],
//! tilt included): the tail's scale is (1/2, L, 1/2), which leaves radial and axial
//! normals unchanged, and the head is scaled uniformly.
//!
//! A glyph the control stage made a point ([`super::control`]) is a diamond facing the
//! camera instead: its corners at the glyph's midpoint in clip space plus `(u - v, u +
//! v - 1)` times the half-diagonal (normalised device units) times `w`, so that the
//! divide leaves it in pixels; its normal is the glyph's local +z (the middle of the
//! tail's upper side, which is what a flat glyph seen from above shows most), so that
//! it is lit as the arrow's largest face would be. The map from `(u, v)` is a rotation
//! by 45° (and a scale), so the primitive generator's counter-clockwise triangles stay
//! front-facing.
//!
//! Varyings: eye-space position (3), eye-space normal (3), colour value, id, certainty.

use glam::{Vec3, Vec4};

use super::control::ends;
use super::geometry::{PATCHES_PER_GLYPH, is_cap, is_head};
use super::program::{GlyphPatch, GlyphUniforms, GlyphVertex};
use super::transform::{rotate, to_world};
use crate::pipeline::{MAX_VARYINGS, Varyings};
use crate::stage_math::transform::{mat_vec, mat3_vec};

/// 1/sqrt(2) rounded to f32: the cone normal's y and the scale of its x-z part. The
/// GLSL twin writes the same literal.
pub const CONE_NORMAL: f32 = 0.707_106_77;

/// Position and normal in local coordinates for the bilinearly interpolated cube point
/// `p` at `(u, v)` of a cap or side of the head or tail.
#[must_use]
pub fn surface(p: Vec3, u: f32, v: f32, cap: bool, head: bool) -> (Vec3, Vec3) {
    let r = libm::sqrtf(p.x * p.x + p.z * p.z);
    // Only a cap's centre has r = 0, and there α = 0 takes the interpolated point.
    let proj = if r > 0.0 {
        Vec3::new(p.x / r, p.y, p.z / r)
    } else {
        p
    };
    if cap {
        let alpha = (2.0 * u - 1.0).abs().max((2.0 * v - 1.0).abs());
        let beta = 1.0 - alpha;
        let local = Vec3::new(
            p.x * beta + proj.x * alpha,
            p.y,
            p.z * beta + proj.z * alpha,
        );
        (local, Vec3::new(0.0, -1.0, 0.0))
    } else if head {
        let taper = 1.0 - p.y;
        let local = Vec3::new(proj.x * taper, p.y, proj.z * taper);
        let n = Vec3::new(proj.x * CONE_NORMAL, CONE_NORMAL, proj.z * CONE_NORMAL);
        (local, n)
    } else {
        (proj, Vec3::new(proj.x, 0.0, proj.z))
    }
}

/// Bilinear interpolation of the four corners in the order of [`super::geometry`].
#[must_use]
#[inline]
pub fn bilinear(c: [Vec3; 4], u: f32, v: f32) -> Vec3 {
    let a = c[0] + (c[1] - c[0]) * u;
    let b = c[3] + (c[2] - c[3]) * u;
    a + (b - a) * v
}

/// `glyph.tese`'s `main` for one tessellation coordinate.
#[must_use]
pub fn evaluate(
    v: &[GlyphVertex],
    patch: &GlyphPatch,
    tess_coord: [f32; 3],
    un: &GlyphUniforms,
) -> (Vec4, Varyings) {
    let part = patch.primitive_id % PATCHES_PER_GLYPH;
    let (head, cap) = (is_head(part), is_cap(part));
    let [u, w, _] = tess_coord;
    let g = &v[0];
    let (eye, ne, position) = if patch.point[0] > 0.0 {
        let (tail, tip) = ends(g);
        let mid = (tail + tip) * 0.5;
        let eye = mat_vec(&un.view, mid.extend(1.0));
        let c = mat_vec(&un.proj, eye);
        let x = c.x + ((u - w) * patch.point[0]) * c.w;
        let y = c.y + (((u + w) - 1.0) * patch.point[1]) * c.w;
        let top = rotate(Vec3::new(0.0, 0.0, 1.0), g.dir, g.tilt);
        (eye, mat3_vec(&un.view, top), Vec4::new(x, y, c.z, c.w))
    } else {
        let p = bilinear([v[0].local, v[1].local, v[2].local, v[3].local], u, w);
        let (local, n) = surface(p, u, w, cap, head);
        let world = to_world(local, head, g.length, g.size, g.dir, g.tilt, g.center);
        let nw = rotate(n, g.dir, g.tilt);
        let eye = mat_vec(&un.view, world.extend(1.0));
        (eye, mat3_vec(&un.view, nw), mat_vec(&un.proj, eye))
    };
    let mut out = [0.0; MAX_VARYINGS];
    out[..9].copy_from_slice(&[
        eye.x,
        eye.y,
        eye.z,
        ne.x,
        ne.y,
        ne.z,
        g.color_t,
        g.id,
        g.certainty,
    ]);
    (position, Varyings(out))
}
