//! The GPU path of a whole scene: each prepared layer through its GLSL program, read
//! back into a [`Framebuffer`] so that both paths' pictures are written and compared the
//! same way.

use super::glyph::{GpuImage, render_glyphs};
use super::{GlContext, GpuError};
use crate::layers::Layers;
use crate::raster::Framebuffer;
use crate::scene::Scene;

/// A read-back (rows bottom-up, as GL and [`Framebuffer`] both store them) as a
/// framebuffer.
pub fn framebuffer(img: GpuImage) -> Framebuffer {
    Framebuffer::from_parts(img.width, img.height, img.color, img.depth, img.ids)
        .expect("a read-back holds width * height pixels")
}

/// Draws the scene's prepared layers on `ctx`.
pub fn render(ctx: &GlContext, scene: &Scene, layers: Layers<'_>) -> Result<Framebuffer, GpuError> {
    let (w, h) = (scene.image.width, scene.image.height);
    let img = match layers.glyphs {
        Some(layer) => render_glyphs(ctx, w, h, scene.image.background, layer)?,
        None => GpuImage {
            width: w,
            height: h,
            color: vec![scene.image.background; (w * h) as usize],
            depth: vec![1.0; (w * h) as usize],
            ids: vec![0; (w * h) as usize],
        },
    };
    Ok(framebuffer(img))
}
