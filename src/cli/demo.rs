//! `dunetess demo`: the main job on the embedded default data. So far: the tessellation
//! oracle's figures, and displacement glyphs over two embedded fields rendered by the
//! oracle, checked against the GPU path stage by stage and then by image where OpenGL
//! is present.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::Args;

use super::CliError;
use crate::layers::Layers;
use crate::scene::Scene;
use crate::{check, glyph, render};

#[derive(Debug, Args)]
pub struct DemoArgs {
    /// Folder to write into (created if missing).
    #[arg(long, default_value = "out")]
    out: PathBuf,
}

/// Dune migration over an embedded analytic field, coloured by the correlation channel.
const DUNES: &str = r#"
[image]
width = 960
height = 540

[camera]
eye = [0.0, -15.0, 13.0]
target = [0.0, 1.0, 0.0]

[glyphs]
field = { analytic = "dunes", size = [96, 96], rect = [-10.0, -10.0, 10.0, 10.0] }
spacing_mode = "power_of_two"
goal_spacing = 24.0
length_scale = 1.5
color_source = { channel = "correlation" }
color_map = "magma"
range = [0.2, 1.0]
"#;

const VORTEX: &str = include_str!("../../golden/scenes/vortex.toml");

pub fn run(args: DemoArgs) -> Result<ExitCode, CliError> {
    let io = |source| CliError::Io {
        path: args.out.clone(),
        source,
    };
    std::fs::create_dir_all(&args.out).map_err(io)?;
    println!("dunetess demo");
    println!("tessellation figures of the D3D11-exact oracle:");
    for path in crate::figures::write_tessellation_figures(&args.out)? {
        println!("  wrote {}", path.display());
    }
    let gl = crate::gpu::GlContext::new();
    if let Err(e) = &gl {
        println!("no OpenGL here ({e}): the GPU comparison is skipped");
    }
    println!("displacement glyphs, rendered by the oracle:");
    for (name, text) in [("glyphs-dunes", DUNES), ("glyphs-vortex", VORTEX)] {
        let scene = Scene::parse(text, Path::new(&format!("<embedded>/{name}.toml")))?;
        let glyphs = glyph::prepare(&scene)?;
        let frame = render::render(&scene, Layers::glyphs(glyphs.as_ref()));
        let path = args.out.join(format!("{name}.png"));
        frame.framebuffer.write_png(&path)?;
        let glyphs = glyphs.as_ref().map_or(0, |g| g.instances.len());
        println!(
            "  wrote {} ({glyphs} glyphs, {} triangles)",
            path.display(),
            frame.stats.triangles_in
        );
        if let Ok(ctx) = &gl {
            let outcome = check::run(ctx, &scene, false)?;
            let r = &outcome.comparison.report;
            if let Some(s) = &outcome.stages {
                println!(
                    "    against {}: {} of {} patches' levels and {} of {} vertices bit-exact, {} of {} ids unequal",
                    ctx.renderer(),
                    s.levels.patches - s.levels.mismatched,
                    s.levels.patches,
                    s.vertices.exact,
                    s.vertices.vertices,
                    outcome.ids.mismatched,
                    outcome.ids.pixels
                );
            }
            println!(
                "    images: {:.2}% of pixels identical, max channel difference {}",
                100.0 * r.exact.share(),
                r.threshold.max_diff
            );
        }
    }
    Ok(ExitCode::SUCCESS)
}
