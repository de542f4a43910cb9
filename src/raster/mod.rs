//! Fixed-point rasterization of triangles, lines and points into a [`Framebuffer`]
//! (RGBA8 colour, f32 window depth, u32 object ids), and the per-fragment arithmetic
//! that follows it (depth test, blending, conversion to 8 bits).
//!
//! This is the fixed-function back end that [`crate::pipeline`] drives; it knows nothing
//! about shaders. Each primitive is *set up* once from window coordinates (snapping to
//! the sub-pixel grid, edge functions, bounds) and can then be rasterized into any
//! rectangle of the framebuffer, so that screen tiles can be rasterized independently
//! and in any order with the same result for every pixel.
//!
//! Conventions, stated once:
//!
//! ```text
//!  y (rows, row 0 at the bottom: GL's lower-left origin)
//!  ^
//!  |  +-----+-----+
//!  |  | 0,1 | 1,1 |      pixel (x, y) covers [x, x+1) x [y, y+1);
//!  |  +-----+-----+      it is sampled at its centre (x + 0.5, y + 0.5)
//!  |  | 0,0 | 1,0 |
//!  |  +-----+-----+
//!  +------------------> x
//! ```
//!
//! - Window coordinates are snapped to n.8 fixed point (8 sub-pixel bits, round to
//!   nearest, ties to even), as the D3D11 functional specification requires ("Fixed Point
//!   Rasterization": 16.8 fixed point vertex coordinates) and as llvmpipe does.
//! - Triangles are counter-clockwise (front-facing) when their signed area, GL 4.6
//!   section 14.6.1 equation 14.8, is positive in this y-up frame.
//! - The fill rule decides pixel centres exactly on an edge ([`FillRule`]): the default
//!   is top-left *in the y-up frame*, see [`triangle`].
//! - Colour arithmetic is f32 in [0, 1]; conversion to 8 bits is `floor(c * 255 + 0.5)`
//!   after clamping to [0, 1] (GL 4.6 section 2.3.5.2), see [`blend`].
//!
//! Coordinates handed to the set-up functions must lie within
//! [`MAX_WINDOW_COORD`] pixels of the origin; the pipeline's guard-band clipping
//! guarantees it, so the edge functions never overflow their i64 arithmetic.

pub mod blend;
pub mod fixed;
mod framebuffer;
pub mod line;
pub mod point;
pub mod triangle;

pub use blend::{blend_src_over, from_unorm8, to_unorm8};
pub use fixed::{MAX_WINDOW_COORD, Rect, SUBPIXEL_BITS};
pub use framebuffer::{
    Framebuffer, FramebufferError, FramebufferSizeError, MAX_IMAGE_SIDE, encode_png,
};
pub use line::{Line, LineTies};
pub use point::Point;
pub use triangle::{FillRule, Triangle};

/// Draws a 1-pixel line of one colour between two window positions, straight into the
/// framebuffer (no depth test, no id): wireframes and figure annotations.
/// `blend` selects src-over blending; otherwise the colour replaces the pixel.
pub fn draw_line_flat(
    fb: &mut Framebuffer,
    p0: [f32; 2],
    p1: [f32; 2],
    rgba: [f32; 4],
    blend: bool,
) {
    if let Some(line) = Line::setup(p0, p1) {
        let rect = fb.rect();
        line.rasterize(rect, |x, y, _| fb.put_color(x, y, rgba, blend));
    }
}

/// Draws a square point of one colour and `size` pixels centred on a window position,
/// straight into the framebuffer (no depth test, no id), as [`draw_line_flat`].
pub fn draw_point_flat(
    fb: &mut Framebuffer,
    centre: [f32; 2],
    size: f32,
    rgba: [f32; 4],
    blend: bool,
) {
    if let Some(point) = Point::setup(centre, size) {
        let rect = fb.rect();
        point.rasterize(rect, |x, y| fb.put_color(x, y, rgba, blend));
    }
}

/// Draws a triangle of one colour given in window coordinates, straight into the
/// framebuffer (no depth test, no id, both facings), as [`draw_line_flat`].
pub fn draw_triangle_flat(fb: &mut Framebuffer, p: [[f32; 2]; 3], rgba: [f32; 4], blend: bool) {
    if let Some(tri) = Triangle::setup(p, FillRule::default()) {
        let rect = fb.rect();
        tri.rasterize(rect, |x, y, _| fb.put_color(x, y, rgba, blend));
    }
}
