//! Vertex stage, the twin of `src/gpu/shaders/glyph.vert` (section 3.3.2, "Vertex
//! Shader"): from the instance's `dir_and_scale` it derives the rotation (as a unit
//! direction) and the tail length, and it normalises the colour value.
//!
//! Degenerate vectors, decided here for both paths:
//! - Zero (or, defensively, NaN) `dir_and_scale`: direction +y, length 0. The control
//!   stage then culls the tail, so the glyph is its head alone: a zero displacement still
//!   shows that a measurement exists there.
//! - Huge: the vector is divided by its largest component before squaring, so its length
//!   never overflows on the way to the direction; the length itself is clamped to
//!   `max_length` (an overflow to +inf clamps too).

use glam::{Vec2, Vec3};

use super::program::{GlyphInstance, GlyphUniforms, GlyphVertex};

/// `glyph.vert`'s `main` for one cube vertex of one instance.
#[must_use]
pub fn vertex(local: Vec3, inst: &GlyphInstance, u: &GlyphUniforms, instance: u32) -> GlyphVertex {
    let d = inst.dir_and_scale;
    let m = d.x.abs().max(d.y.abs());
    // The sum is NaN when a component is, whatever max did with it (GLSL leaves max of
    // NaN undefined), and only 0 for the zero vector.
    let any = d.x.abs() + d.y.abs();
    let (dir, length) = if any > 0.0 && m > 0.0 {
        let ex = d.x / m;
        let ey = d.y / m;
        let n = libm::sqrtf(ex * ex + ey * ey);
        (Vec2::new(ex / n, ey / n), (m * n).min(u.max_length))
    } else {
        (Vec2::Y, 0.0)
    };
    // Range::normalize's arithmetic (the paper normalises in the vertex shader).
    let color_t = u.range.normalize(inst.color_value);
    GlyphVertex {
        local,
        center: inst.center,
        dir,
        length,
        color_t,
        size: inst.size,
        id: (instance + 1) as f32,
    }
}
