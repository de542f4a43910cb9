//! Both paths side by side on one scene: the oracle ([`crate::render`]) and the GPU path
//! ([`crate::gpu`]) draw the same prepared layers, and their pictures go through
//! [`crate::compare`]; the verdict holds them to the scene's `[check]` tolerances.

use crate::compare::{self, CompareOptions, Comparison, Rgba8Image};
use crate::glyph::{self, GlyphLayerError};
use crate::gpu::{self, GlContext, GpuError};
use crate::raster::Framebuffer;
use crate::render;
use crate::scene::Scene;

/// Both pictures of a scene, their comparison, and what exceeded the scene's bounds.
pub struct Outcome {
    /// The oracle's picture, top-down.
    pub cpu: Rgba8Image,
    /// The GPU path's picture, top-down.
    pub gpu: Rgba8Image,
    /// Every image metric.
    pub comparison: Comparison,
    /// Each exceeded bound, with the measured and the allowed value.
    pub failures: Vec<String>,
}

/// Why a check could not be run (a check that ran and failed is an [`Outcome`]).
#[derive(Debug, thiserror::Error)]
pub enum CheckError {
    /// The scene's layers could not be prepared.
    #[error(transparent)]
    Layer(#[from] GlyphLayerError),
    /// The GPU path failed.
    #[error("GPU path: {0}")]
    Gpu(#[from] GpuError),
    /// The pictures could not be compared.
    #[error(transparent)]
    Compare(#[from] compare::CompareError),
}

/// Top-down RGBA8 rows, as image files hold them.
pub fn image(fb: &Framebuffer) -> Rgba8Image {
    Rgba8Image::new(fb.width(), fb.height(), fb.to_rgba8_top_down())
        .expect("a framebuffer has width * height pixels")
}

/// Runs both paths on `scene` and compares them (`flip`: with FLIP, the slowest metric).
pub fn run(ctx: &GlContext, scene: &Scene, flip: bool) -> Result<Outcome, CheckError> {
    let glyphs = glyph::prepare(scene)?;
    let cpu_frame = render::render(scene, glyphs.as_ref());
    let gpu_fb = gpu::scene::render(ctx, scene, glyphs.as_ref())?;
    let (cpu, gpu) = (image(&cpu_frame.framebuffer), image(&gpu_fb));
    let options = CompareOptions {
        threshold: scene.check.threshold,
        flip,
        ..CompareOptions::default()
    };
    let comparison = compare::compare(&cpu, &gpu, &options)?;
    let failures = scene
        .check
        .tolerance
        .check(&comparison.report)
        .err()
        .unwrap_or_default();
    Ok(Outcome {
        cpu,
        gpu,
        comparison,
        failures: failures.iter().map(ToString::to_string).collect(),
    })
}
