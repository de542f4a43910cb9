//! `dunetess render` (the CPU oracle) and `dunetess gpu` (the GLSL twins through EGL):
//! one scene file in, a PNG (and optionally depth and ids) out.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::Args;

use super::CliError;
use crate::layers::{Layers, Prepared};
use crate::raster::Framebuffer;
use crate::render;
use crate::scene::Scene;

#[derive(Debug, Args)]
pub struct RenderArgs {
    /// The scene file (TOML).
    pub scene: PathBuf,
    /// Colour output (PNG).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Window depth as a one-channel EXR ("Z").
    #[arg(long)]
    pub depth: Option<PathBuf>,
    /// Object ids as a PNG: id = r + 256 g + 65536 b (alpha 255); 0 is the background.
    #[arg(long)]
    pub ids: Option<PathBuf>,
    /// Worker threads (the output is the same for any count).
    #[arg(long)]
    pub threads: Option<usize>,
}

#[derive(Debug, Args)]
pub struct GpuArgs {
    /// The scene file (TOML).
    pub scene: PathBuf,
    /// Colour output (PNG).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Window depth as a one-channel EXR ("Z").
    #[arg(long)]
    pub depth: Option<PathBuf>,
    /// Object ids as a PNG, encoded as `render --ids` writes them.
    #[arg(long)]
    pub ids: Option<PathBuf>,
}

/// A scene file and its layers placed for its view.
pub fn load(path: &Path) -> Result<(Scene, Prepared), CliError> {
    let scene = Scene::load(path)?;
    let prepared = crate::layers::prepare(&scene)?;
    warn_saturated(&scene, &prepared);
    Ok((scene, prepared))
}

/// Says so on stderr where the view needed more patches than the grid may have: levels
/// are clamped at 64 there, and the tolerance is not met everywhere.
pub fn warn_saturated(scene: &Scene, prepared: &Prepared) {
    if let Some(layer) = &prepared.surface
        && layer.grid.saturated
    {
        eprintln!(
            "warning: {}: surface: the view needs more than {} render patches; levels are \
             clamped at 64 and tolerance_px is not met everywhere (raise tolerance_px)",
            scene.path.display(),
            crate::surface::grid::MAX_PATCHES
        );
    }
}

pub fn cpu_frame(
    scene: &Scene,
    layers: Layers<'_>,
    threads: Option<usize>,
) -> Result<render::CpuFrame, CliError> {
    match threads {
        None => Ok(render::render(scene, layers)),
        Some(n) => {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(n.max(1))
                .build()
                .map_err(|source| CliError::Threads { threads: n, source })?;
            Ok(pool.install(|| render::render(scene, layers)))
        }
    }
}

/// The id buffer as a PNG (top row first): the low three bytes in r, g and b, the top
/// byte as 255 minus alpha.
fn write_ids(fb: &Framebuffer, path: &Path) -> Result<(), CliError> {
    let mut ids = Framebuffer::new(fb.width(), fb.height(), [0, 0, 0, 255])
        .expect("the same size as an existing framebuffer");
    for (dst, &id) in ids.color_mut().iter_mut().zip(fb.ids()) {
        // The top byte is stored as 255 - it in alpha, so that glyph ids (top byte 0)
        // stay opaque in a viewer while point and surface ids remain distinct.
        let [r, g, b, top] = id.to_le_bytes();
        *dst = [r, g, b, 255 - top];
    }
    ids.write_png(path)?;
    Ok(())
}

pub fn run_render(args: RenderArgs) -> Result<ExitCode, CliError> {
    let (scene, prepared) = load(&args.scene)?;
    let frame = cpu_frame(&scene, prepared.layers(), args.threads)?;
    frame.framebuffer.write_png(&args.output)?;
    println!("wrote {}", args.output.display());
    if let Some(d) = &args.depth {
        frame.framebuffer.write_depth_exr(d)?;
        println!("wrote {}", d.display());
    }
    if let Some(i) = &args.ids {
        write_ids(&frame.framebuffer, i)?;
        println!("wrote {}", i.display());
    }
    let s = frame.stats;
    println!(
        "{} glyphs, {} patches, {} triangles generated, {} rasterized, {} fragments",
        prepared.glyphs.as_ref().map_or(0, |g| g.instances.len()),
        s.patches,
        s.triangles_in,
        s.triangles_rasterized,
        s.fragments_shaded
    );
    Ok(ExitCode::SUCCESS)
}

pub fn run_gpu(args: GpuArgs) -> Result<ExitCode, CliError> {
    let (scene, prepared) = load(&args.scene)?;
    let ctx = crate::gpu::GlContext::new()?;
    let fb = crate::gpu::scene::render(&ctx, &scene, prepared.layers())?;
    fb.write_png(&args.output)?;
    println!("wrote {} ({})", args.output.display(), ctx.renderer());
    if let Some(d) = &args.depth {
        fb.write_depth_exr(d)?;
        println!("wrote {}", d.display());
    }
    if let Some(i) = &args.ids {
        write_ids(&fb, i)?;
        println!("wrote {}", i.display());
    }
    Ok(ExitCode::SUCCESS)
}
