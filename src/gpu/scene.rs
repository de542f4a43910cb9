//! The GPU path of a whole scene: each prepared layer through its GLSL program, in the
//! CPU path's order, into one offscreen framebuffer ([`Target`]), so that the layers
//! compose through one depth buffer as they do in [`crate::render::render`]; read back
//! into a [`Framebuffer`] so that both paths' pictures are written and compared the same
//! way.

use super::glyph::draw_glyphs;
use super::points::draw_points;
use super::surface::draw_surface;
use super::target::{GpuImage, Target};
use super::{GlContext, GpuError};
use crate::layers::Layers;
use crate::raster::Framebuffer;
use crate::scene::Scene;

/// A read-back (rows bottom-up, as GL and [`Framebuffer`] both store them) as a
/// framebuffer.
///
/// # Panics
/// If `img` does not hold `width * height` pixels, which no read-back does.
#[must_use]
pub fn framebuffer(img: GpuImage) -> Framebuffer {
    Framebuffer::from_parts(img.width, img.height, img.color, img.depth, img.ids)
        .expect("a read-back holds width * height pixels")
}

/// Draws the scene's prepared layers on `ctx`: the surface, the points, then the glyphs.
///
/// # Errors
/// A shader that does not build, a GL that lacks what a program needs, or a GL failure.
pub fn render(ctx: &GlContext, scene: &Scene, layers: Layers<'_>) -> Result<Framebuffer, GpuError> {
    let (w, h) = (scene.image.width, scene.image.height);
    let target = Target::new(ctx, w, h, scene.image.background)?;
    if let Some(layer) = layers.surface {
        draw_surface(ctx, layer)?;
    }
    if let Some(layer) = layers.points {
        draw_points(ctx, layer)?;
        // The points draw leaves its own state; the glyphs expect the target's.
        target.bind()?;
    }
    if let Some(layer) = layers.glyphs {
        draw_glyphs(ctx, layer)?;
    }
    Ok(framebuffer(target.read_back()?))
}
