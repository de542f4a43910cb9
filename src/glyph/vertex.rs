//! Vertex stage, the twin of `src/gpu/shaders/glyph.vert` (section 3.3.2, "Vertex
//! Shader"): from the instance's `dir_and_scale` it derives the rotation (as a unit
//! direction) and the tail length, and it normalises the colour value.
//!
//! The vector is (dx, dy, dz) times the length scale (dz is 0 without a `dz` channel).
//! Its horizontal part gives the direction `dir`, its elevation the tilt `(cos, sin)`,
//! both as quotients of the vector's own components: with `(ex, ey, ez)` the vector
//! over its largest component, `h = sqrt(ex² + ey²)` and `n = sqrt(h² + ez²)`,
//! `dir = (ex, ey) / h` and `tilt = (h, ez) / n`. A flat vector has `n = h` to the bit,
//! so its tilt is exactly (1, 0) and its direction the planar one.
//!
//! Degenerate vectors, decided here for both paths:
//! - Zero (or, defensively, NaN) `dir_and_scale`: direction +y, flat, length 0. The
//!   control stage then culls the tail, so the glyph is its head alone: a zero
//!   displacement still shows that a measurement exists there.
//! - Vertical (dx = dy = 0, dz not 0): direction +y, tilt (0, ±1): the glyph points
//!   straight up or down with its local x along world x.
//! - Huge: the vector is divided by its largest component before squaring, so its length
//!   never overflows on the way to the direction; the length itself is clamped to
//!   `max_length` (an overflow to +inf clamps too).
//!
//! The certainty is its range's normalisation clamped to [0, 1], and 1 without an
//! uncertainty mapping.

use glam::{Vec2, Vec3};

use super::program::{GlyphInstance, GlyphUniforms, GlyphVertex};

/// `glyph.vert`'s `main` for one cube vertex of one instance.
#[must_use]
// GLSL's min(max(t, 0), 1); f32::clamp would pass a NaN through.
#[allow(clippy::manual_clamp)]
pub fn vertex(local: Vec3, inst: &GlyphInstance, u: &GlyphUniforms, instance: u32) -> GlyphVertex {
    let d = inst.dir_and_scale;
    let m = d.x.abs().max(d.y.abs()).max(d.z.abs());
    // The sum is NaN when a component is, whatever max did with it (GLSL leaves max of
    // NaN undefined), and only 0 for the zero vector.
    let any = (d.x.abs() + d.y.abs()) + d.z.abs();
    let (dir, tilt, length) = if any > 0.0 && m > 0.0 {
        let ex = d.x / m;
        let ey = d.y / m;
        let ez = d.z / m;
        let h2 = ex * ex + ey * ey;
        let h = libm::sqrtf(h2);
        let n = libm::sqrtf(h2 + ez * ez);
        let dir = if h > 0.0 {
            Vec2::new(ex / h, ey / h)
        } else {
            Vec2::Y
        };
        (dir, Vec2::new(h / n, ez / n), (m * n).min(u.max_length))
    } else {
        (Vec2::Y, Vec2::X, 0.0)
    };
    // Range::normalize's arithmetic (the paper normalises in the vertex shader).
    let color_t = u.range.normalize(inst.color_value);
    let certainty = match u.uncertainty {
        Some(c) => c.range.normalize(inst.certainty_value).max(0.0).min(1.0),
        None => 1.0,
    };
    GlyphVertex {
        local,
        center: inst.center,
        dir,
        tilt,
        length,
        color_t,
        certainty,
        size: inst.size,
        id: (instance + 1) as f32,
    }
}
