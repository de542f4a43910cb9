//! Both paths side by side on one scene: the oracle ([`crate::render`]) and the GPU path
//! ([`crate::gpu`]) draw the same prepared layers ([`crate::layers::prepare`]). The
//! comparison goes stage by stage first, per program ([`stages`] for the glyphs,
//! [`surface_stages`] for the surface: levels bit for bit, the evaluation stage's
//! outputs in ULPs), then the id buffers pixel by pixel, then the pictures through
//! [`crate::compare`]; the verdict holds each to the scene's `[check.tolerance]`, so the
//! image bounds are left to bound only rasterization and shading.

pub mod stages;
pub mod surface_stages;

use std::fmt;

use crate::compare::{self, CompareOptions, Comparison, Rgba8Image, ToleranceFailure};
use crate::gpu::glyph_stages::{StageCaptureError, capture_glyph_stages};
use crate::gpu::surface_stages::{SurfaceCaptureError, capture_surface_stages};
use crate::gpu::{self, GlContext, GpuError};
use crate::layers::{self, PrepareError};
use crate::raster::Framebuffer;
use crate::render;
use crate::scene::{Scene, StageTolerance};
use stages::UlpStats;

pub use stages::{StageReport, compare_stages};
pub use surface_stages::{SurfaceStageReport, compare_surface_stages};

/// Both pictures of a scene, the stage and image comparisons, and what exceeded the
/// scene's bounds.
pub struct Outcome {
    /// The oracle's picture, top-down.
    pub cpu: Rgba8Image,
    /// The GPU path's picture, top-down.
    pub gpu: Rgba8Image,
    /// The glyph layer's stages, where the scene has one.
    pub stages: Option<StageReport>,
    /// The surface layer's stages, where the scene has one.
    pub surface_stages: Option<SurfaceStageReport>,
    /// The id buffers.
    pub ids: IdAgreement,
    /// Every image metric.
    pub comparison: Comparison,
    /// Each exceeded bound, with the measured and the allowed value.
    pub failures: Vec<Exceeded>,
}

/// The two paths' id buffers compared exactly.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct IdAgreement {
    /// Pixels compared.
    pub pixels: usize,
    /// Pixels whose ids differ.
    pub mismatched: usize,
    /// Pixels that show something (a surface, a glyph) on either path.
    pub covered: usize,
    /// Pixels that show something on one path only (a subset of `mismatched`): coverage
    /// differs there, where elsewhere only which glyph is in front does.
    pub coverage_mismatched: usize,
}

impl IdAgreement {
    /// Compares two id buffers of the same size, pixel by pixel.
    #[must_use]
    pub fn of(cpu: &[u32], gpu: &[u32]) -> IdAgreement {
        let mut a = IdAgreement {
            pixels: cpu.len().max(gpu.len()),
            ..IdAgreement::default()
        };
        for (&c, &g) in cpu.iter().zip(gpu) {
            a.mismatched += usize::from(c != g);
            a.covered += usize::from(c != 0 || g != 0);
            a.coverage_mismatched += usize::from((c == 0) != (g == 0));
        }
        a.mismatched += cpu.len().abs_diff(gpu.len());
        a
    }
}

/// One bound of `[check.tolerance]` that a check exceeded.
#[derive(Clone, Debug, PartialEq)]
pub enum Exceeded {
    /// Patches whose control-stage levels differ.
    Levels {
        /// Measured.
        mismatched: usize,
        /// Allowed (`level_mismatch_max`).
        max: usize,
    },
    /// An evaluation-stage output's largest ULP difference.
    Ulps {
        /// Which output (`position`, `normal`, `color`).
        output: &'static str,
        /// Measured.
        ulps: u32,
        /// Allowed.
        max: u32,
    },
    /// Captured vertices that name no patch of the layer (never allowed).
    StrayVertices {
        /// How many.
        count: usize,
    },
    /// Surface grid edges whose edge-pass levels differ.
    SurfaceEdgeLevels {
        /// Measured.
        mismatched: usize,
        /// Allowed (`level_mismatch_max`).
        max: usize,
    },
    /// Surface patches whose control-stage levels differ.
    SurfaceLevels {
        /// Measured.
        mismatched: usize,
        /// Allowed (`level_mismatch_max`).
        max: usize,
    },
    /// A surface evaluation-stage output's largest ULP difference.
    SurfaceUlps {
        /// Which output (`position`, `normal`, `color`).
        output: &'static str,
        /// Measured.
        ulps: u32,
        /// Allowed.
        max: u32,
    },
    /// Captured surface vertices that name no patch of the layer (never allowed).
    SurfaceStrayVertices {
        /// How many.
        count: usize,
    },
    /// Pixels whose ids differ.
    Ids {
        /// Measured.
        mismatched: usize,
        /// Allowed (`id_mismatch_max`).
        max: usize,
    },
    /// An image bound.
    Image(ToleranceFailure),
}

impl fmt::Display for Exceeded {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Exceeded::Levels { mismatched, max } => write!(
                f,
                "{mismatched} patches with unequal levels exceed the allowed {max} (level_mismatch_max)"
            ),
            Exceeded::Ulps { output, ulps, max } => write!(
                f,
                "evaluation-stage {output} differs by {ulps} ULP, above the allowed {max} ({output}_ulp_max)"
            ),
            Exceeded::StrayVertices { count } => {
                write!(f, "{count} captured vertices name no patch of the layer")
            }
            Exceeded::SurfaceEdgeLevels { mismatched, max } => write!(
                f,
                "{mismatched} surface grid edges with unequal levels exceed the allowed {max} (level_mismatch_max)"
            ),
            Exceeded::SurfaceLevels { mismatched, max } => write!(
                f,
                "{mismatched} surface patches with unequal levels exceed the allowed {max} (level_mismatch_max)"
            ),
            Exceeded::SurfaceUlps { output, ulps, max } => write!(
                f,
                "surface evaluation-stage {output} differs by {ulps} ULP, above the allowed {max} ({output}_ulp_max)"
            ),
            Exceeded::SurfaceStrayVertices { count } => {
                write!(
                    f,
                    "{count} captured surface vertices name no patch of the layer"
                )
            }
            Exceeded::Ids { mismatched, max } => write!(
                f,
                "{mismatched} pixels with unequal ids exceed the allowed {max} (id_mismatch_max)"
            ),
            Exceeded::Image(why) => write!(f, "{why}"),
        }
    }
}

/// Why a check could not be run (a check that ran and failed is an [`Outcome`]).
#[derive(Debug, thiserror::Error)]
pub enum CheckError {
    /// The scene's layers could not be prepared.
    #[error(transparent)]
    Prepare(#[from] PrepareError),
    /// The GPU path failed.
    #[error("GPU path: {0}")]
    Gpu(#[from] GpuError),
    /// The GPU path's glyph stages could not be captured.
    #[error("GPU stage capture: {0}")]
    Capture(#[from] StageCaptureError),
    /// The GPU path's surface stages could not be captured.
    #[error("GPU surface stage capture: {0}")]
    SurfaceCapture(#[from] SurfaceCaptureError),
    /// The pictures could not be compared.
    #[error(transparent)]
    Compare(#[from] compare::CompareError),
}

/// Top-down RGBA8 rows, as image files hold them.
pub fn image(fb: &Framebuffer) -> Rgba8Image {
    Rgba8Image::new(fb.width(), fb.height(), fb.to_rgba8_top_down())
        .expect("a framebuffer has width * height pixels")
}

/// The ULP bounds of `tolerance` that the position, normal and colour outputs exceed,
/// as `(output, measured, bound)`: one rule for every program's evaluation stage.
fn over_ulp_bounds(
    tolerance: &StageTolerance,
    [position, normal, color]: [UlpStats; 3],
) -> Vec<(&'static str, u32, u32)> {
    [
        ("position", position.max, tolerance.position_ulp_max),
        ("normal", normal.max, tolerance.normal_ulp_max),
        ("color", color.max, tolerance.color_ulp_max),
    ]
    .into_iter()
    .filter_map(|(output, ulps, bound)| {
        bound
            .filter(|&max| ulps > max)
            .map(|max| (output, ulps, max))
    })
    .collect()
}

/// The stage and id bounds of `tolerance` that `stages` and `ids` exceed.
#[must_use]
pub fn exceeded(
    tolerance: &StageTolerance,
    stages: Option<&StageReport>,
    ids: &IdAgreement,
) -> Vec<Exceeded> {
    let mut out = Vec::new();
    if let Some(s) = stages {
        if let Some(max) = tolerance.level_mismatch_max
            && s.levels.mismatched > max
        {
            out.push(Exceeded::Levels {
                mismatched: s.levels.mismatched,
                max,
            });
        }
        let v = &s.vertices;
        for (output, ulps, max) in over_ulp_bounds(tolerance, [v.position, v.normal, v.color]) {
            out.push(Exceeded::Ulps { output, ulps, max });
        }
        if v.stray > 0 {
            out.push(Exceeded::StrayVertices { count: v.stray });
        }
    }
    if let Some(max) = tolerance.id_mismatch_max
        && ids.mismatched > max
    {
        out.push(Exceeded::Ids {
            mismatched: ids.mismatched,
            max,
        });
    }
    out
}

/// The bounds of `tolerance` that a surface's stages exceed: the same keys as the
/// glyphs' (a scene's stage bounds hold for every program it draws).
#[must_use]
pub fn surface_exceeded(tolerance: &StageTolerance, s: &SurfaceStageReport) -> Vec<Exceeded> {
    let mut out = Vec::new();
    if let Some(max) = tolerance.level_mismatch_max {
        if s.edges.mismatched > max {
            out.push(Exceeded::SurfaceEdgeLevels {
                mismatched: s.edges.mismatched,
                max,
            });
        }
        if s.levels.mismatched > max {
            out.push(Exceeded::SurfaceLevels {
                mismatched: s.levels.mismatched,
                max,
            });
        }
    }
    let v = &s.vertices;
    for (output, ulps, max) in over_ulp_bounds(tolerance, [v.position, v.normal, v.color]) {
        out.push(Exceeded::SurfaceUlps { output, ulps, max });
    }
    if v.stray > 0 {
        out.push(Exceeded::SurfaceStrayVertices { count: v.stray });
    }
    out
}

/// Runs both paths on `scene` and compares them stage by stage, then by ids and images
/// (`flip`: with FLIP, the slowest metric).
pub fn run(ctx: &GlContext, scene: &Scene, flip: bool) -> Result<Outcome, CheckError> {
    let prepared = layers::prepare(scene)?;
    let stages = match &prepared.glyphs {
        Some(layer) => Some(compare_stages(layer, &capture_glyph_stages(ctx, layer)?)),
        None => None,
    };
    let surface_stages = match &prepared.surface {
        Some(layer) => Some(compare_surface_stages(
            layer,
            &capture_surface_stages(ctx, layer)?,
        )),
        None => None,
    };
    let cpu_frame = render::render(scene, prepared.layers());
    let gpu_fb = gpu::scene::render(ctx, scene, prepared.layers())?;
    let ids = IdAgreement::of(cpu_frame.framebuffer.ids(), gpu_fb.ids());
    let (cpu, gpu) = (image(&cpu_frame.framebuffer), image(&gpu_fb));
    let options = CompareOptions {
        threshold: scene.check.threshold,
        flip,
        ..CompareOptions::default()
    };
    let comparison = compare::compare(&cpu, &gpu, &options)?;
    let tolerance = &scene.check.tolerance;
    let mut failures = exceeded(&tolerance.stages, stages.as_ref(), &ids);
    if let Some(s) = &surface_stages {
        failures.extend(surface_exceeded(&tolerance.stages, s));
    }
    if let Err(images) = tolerance.images.check(&comparison.report) {
        failures.extend(images.into_iter().map(Exceeded::Image));
    }
    Ok(Outcome {
        cpu,
        gpu,
        stages,
        surface_stages,
        ids,
        comparison,
        failures,
    })
}

impl fmt::Display for IdAgreement {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "ids:              {} of {} pixels unequal, {} of them covered on one path only ({} covered on either path)",
            self.mismatched, self.pixels, self.coverage_mismatched, self.covered
        )
    }
}
