//! `dunetess check`: renders a scene (or every scene of a folder) on both paths, compares
//! them, writes the images a reviewer needs, and fails beyond the scenes' tolerances.
//!
//! `--report FILE` writes what was measured as JSON: the GL device (renderer, vendor,
//! version), then per scene every stage figure (edge, level and vertex agreement with
//! their ULPs), the id agreement, every image metric, and each exceeded bound. On the
//! first run on a new device, `dunetess check --all golden/scenes --report gpu.json`
//! turns "checked on that device" into a file of measurements.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::Args;
use serde_json::{Value, json};

use super::CliError;
use crate::check::{self, Outcome};
use crate::compare::DiffStyle;
use crate::gpu::GlContext;
use crate::scene::Scene;

#[derive(Debug, Args)]
pub struct CheckArgs {
    /// The scene file (TOML); with `--all`, a folder whose `*.toml` scenes are checked
    /// in name order.
    pub scene: PathBuf,
    /// Check every scene of the folder SCENE.
    #[arg(long)]
    pub all: bool,
    /// Where the oracle's image, the GPU image and the difference images go.
    #[arg(
        short = 'o',
        long = "output",
        visible_alias = "out",
        default_value = "out/check"
    )]
    pub out: PathBuf,
    /// Also write the measurements as JSON (see the module docs).
    #[arg(long, value_name = "FILE")]
    pub report: Option<PathBuf>,
    /// Skip the FLIP metric (the slowest one).
    #[arg(long)]
    pub no_flip: bool,
}

pub fn run(args: CheckArgs) -> Result<ExitCode, CliError> {
    let scenes = if args.all {
        scene_files(&args.scene)?
    } else {
        vec![args.scene.clone()]
    };
    let ctx = GlContext::new()?;
    std::fs::create_dir_all(&args.out).map_err(|source| CliError::Io {
        path: args.out.clone(),
        source,
    })?;
    let mut entries = Vec::new();
    let mut failed = 0usize;
    for path in &scenes {
        match check_one(&ctx, path, &args) {
            Ok((outcome, entry)) => {
                failed += usize::from(!outcome.failures.is_empty());
                entries.push(entry);
            }
            // One scene: its error is the command's. Several: each is reported and the
            // rest still run, so one bad scene does not hide the others' figures.
            Err(e) if scenes.len() == 1 => return Err(e),
            Err(e) => {
                println!("{}: ERROR: {e}", path.display());
                failed += 1;
                entries.push(json!({"scene": path.display().to_string(), "error": e.to_string()}));
            }
        }
    }
    if let Some(report) = &args.report {
        let doc = json!({
            "device": {
                "renderer": ctx.renderer(),
                "vendor": ctx.vendor(),
                "version": ctx.version(),
            },
            "scenes": entries,
            "summary": {
                "scenes": scenes.len(),
                "within_tolerance": scenes.len() - failed,
                "beyond_tolerance_or_failed": failed,
            },
        });
        let text = serde_json::to_string_pretty(&doc).expect("JSON values serialize") + "\n";
        super::write_atomically(report, text.as_bytes())?;
        println!("wrote {}", report.display());
    }
    if scenes.len() > 1 {
        println!(
            "{} of {} scenes within their tolerances on {}",
            scenes.len() - failed,
            scenes.len(),
            ctx.renderer()
        );
    }
    Ok(if failed == 0 {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    })
}

/// The `*.toml` files of `dir`, in name order.
fn scene_files(dir: &Path) -> Result<Vec<PathBuf>, CliError> {
    let io = |source| CliError::Io {
        path: dir.to_path_buf(),
        source,
    };
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(io)?
        .map(|e| e.map(|e| e.path()))
        .collect::<Result<Vec<_>, _>>()
        .map_err(io)?
        .into_iter()
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    if files.is_empty() {
        return Err(CliError::NoScenes(dir.to_path_buf()));
    }
    Ok(files)
}

/// Checks one scene, prints what was measured, writes its images; returns the outcome
/// and its entry of the JSON report.
fn check_one(ctx: &GlContext, path: &Path, args: &CheckArgs) -> Result<(Outcome, Value), CliError> {
    let scene = Scene::load(path)?;
    let outcome = check::run(ctx, &scene, !args.no_flip)?;
    let stem = path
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
    println!("{}: oracle against {}", path.display(), ctx.renderer());
    if let Some(stages) = &outcome.surface_stages {
        print!("{stages}");
    }
    if let Some(stages) = &outcome.stages {
        print!("{stages}");
    }
    println!("{}", outcome.ids);
    println!("{}", outcome.comparison.report);
    println!("wrote {}", cpu_path.display());
    for p in &written {
        println!("wrote {}", p.display());
    }
    if outcome.failures.is_empty() {
        println!("within the scene's tolerances");
    } else {
        for f in &outcome.failures {
            println!("BEYOND TOLERANCE: {f}");
        }
    }
    let entry = json!({
        "scene": path.display().to_string(),
        "glyph_stages": outcome.stages,
        "surface_stages": outcome.surface_stages,
        "ids": outcome.ids,
        "images": outcome.comparison.report,
        "beyond_tolerance": outcome.failures.iter().map(ToString::to_string).collect::<Vec<_>>(),
    });
    Ok((outcome, entry))
}
