//! `dunetess check`: renders a scene on both paths, compares them, writes the images a
//! reviewer needs, and fails beyond the scene's tolerances.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;

use super::CliError;
use crate::check;
use crate::compare::DiffStyle;
use crate::scene::Scene;

#[derive(Debug, Args)]
pub struct CheckArgs {
    /// The scene file (TOML).
    pub scene: PathBuf,
    /// Where the oracle's image, the GPU image and the difference images go.
    #[arg(long, default_value = "out/check")]
    pub out: PathBuf,
    /// Skip the FLIP metric (the slowest one).
    #[arg(long)]
    pub no_flip: bool,
}

pub fn run(args: CheckArgs) -> Result<ExitCode, CliError> {
    let scene = Scene::load(&args.scene)?;
    let ctx = crate::gpu::GlContext::new()?;
    let outcome = check::run(&ctx, &scene, !args.no_flip)?;
    std::fs::create_dir_all(&args.out).map_err(|source| CliError::Io {
        path: args.out.clone(),
        source,
    })?;
    let stem = args
        .scene
        .file_stem()
        .map_or("scene".into(), |s| s.to_string_lossy().into_owned());
    let cpu_path = args.out.join(format!("{stem}.cpu.png"));
    let gpu_path = args.out.join(format!("{stem}.gpu.png"));
    crate::compare::write_png(&cpu_path, &outcome.cpu)?;
    let written = outcome.comparison.write_images(
        &gpu_path,
        &outcome.cpu,
        &outcome.gpu,
        DiffStyle::default(),
    )?;
    println!(
        "{}: oracle against {}",
        args.scene.display(),
        ctx.renderer()
    );
    if let Some(stages) = &outcome.surface_stages {
        print!("{stages}");
    }
    if let Some(stages) = &outcome.stages {
        print!("{stages}");
    }
    println!("{}", outcome.ids);
    println!("{}", outcome.comparison.report);
    println!("wrote {}", cpu_path.display());
    for p in written {
        println!("wrote {}", p.display());
    }
    if outcome.failures.is_empty() {
        println!("within the scene's tolerances");
        Ok(ExitCode::SUCCESS)
    } else {
        for f in &outcome.failures {
            println!("BEYOND TOLERANCE: {f}");
        }
        Ok(ExitCode::FAILURE)
    }
}
