//! `dunetess bench`: the oracle and the GPU path on the same scene in one run, with their
//! frame times and ratio. Frame times are medians of repeated renders, the two paths'
//! frames interleaved; the GPU frame includes the draw and the read-back (what a check
//! pays), after one warm-up frame that compiles the shaders. A scene with glyphs also gets
//! its placement timed alone (the field already loaded), the median of as many placements
//! as frames; `--placement-only` stops there.
//!
//! With `--tolerance-sweep FILE`, the scene's surface is timed at every tolerance of
//! [`TOLERANCES_PX`] instead, and each row also gets the triangles generated and the
//! screen error measured on the oracle's picture, untimed
//! ([`crate::figures::surface::accuracy`]); the rows go to `FILE` as the CSV the
//! charts of `docs/surface.md` are drawn from ([`crate::figures::surface::tradeoff`]).
//! Where no GL implementation can be opened the sweep still runs, with the GPU column
//! empty: the CPU numbers do not depend on it.
//!
//! With `--terrain-models FILE` (and no scene), regular DEMs, a TIN and LR B-spline
//! surfaces are fitted to the same surveys and measured instead
//! ([`super::terrain_models`]).

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::{Duration, Instant};

use clap::Args;

use super::CliError;
use crate::figures::surface::accuracy;
use crate::figures::surface::tradeoff::{
    SweepRow, TOLERANCES_PX, at_tolerance, table_markdown, to_csv,
};
use crate::glyph::GlyphSettings;
use crate::lanes;
use crate::layers::PrepareError;
use crate::lr::BezierError;
use crate::scene::Scene;
use crate::surface::SurfaceLayerError;
use crate::{gpu, render};

#[derive(Debug, Args)]
pub struct BenchArgs {
    /// The scene file (TOML); not with --terrain-models.
    #[arg(
        required_unless_present = "terrain_models",
        conflicts_with = "terrain_models"
    )]
    pub scene: Option<PathBuf>,
    /// Timed frames per path.
    #[arg(long, default_value_t = 5)]
    pub frames: usize,
    /// Time only the CPU oracle.
    #[arg(long)]
    pub cpu_only: bool,
    /// Time only the glyph placement, no frames.
    #[arg(long)]
    pub placement_only: bool,
    /// Also time the oracle at the other width (the eight-lane code if the oracle runs
    /// one lane, as by default, else one lane; see `DUNETESS_LANES`), its frames
    /// interleaved with the others, and print the two widths' ratio.
    #[arg(long)]
    pub other_width: bool,
    /// Time the scene's surface at every tolerance from 0.25 to 16 px, measure each
    /// picture's screen error, and write the rows to this CSV file.
    #[arg(long, value_name = "CSV")]
    pub tolerance_sweep: Option<PathBuf>,
    /// Fit regular DEMs, a TIN and LR B-spline surfaces to the same surveys, measure
    /// their error at held-out points, size and fitting time, and write the rows to this
    /// CSV file.
    #[arg(long, value_name = "CSV")]
    pub terrain_models: Option<PathBuf>,
    /// The folder holding the real surveys of --terrain-models.
    #[arg(long, value_name = "DIR", default_value = "tests/data")]
    pub terrain_data: PathBuf,
}

/// Why a tolerance sweep could not run.
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    /// Neither a scene nor --terrain-models.
    #[error("a scene file is needed (or --terrain-models FILE)")]
    NoScene,
    /// The scene has nothing the tolerance applies to.
    #[error("{}: --tolerance-sweep needs a [surface] table", .0.display())]
    NoSurface(PathBuf),
    /// The surface's f64 evaluator, which measures the error, could not be built.
    #[error("{}: the surface's evaluator: {source}", .path.display())]
    Evaluator {
        /// The scene file.
        path: PathBuf,
        /// Why.
        source: BezierError,
    },
}

/// The median time ([`crate::numeric::percentile`], nearest rank); at least one frame
/// is always timed.
fn median(mut v: Vec<Duration>) -> Duration {
    v.sort();
    crate::numeric::percentile(&v, 0.5).expect("at least one frame")
}

fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1e3
}

/// Prepares `scene`, with a note where its surface file is missing: a bench scene may
/// name a surface too big to commit, whose command its comments give.
fn prepare(scene: &Scene) -> Result<crate::layers::Prepared, CliError> {
    let prepared = crate::layers::prepare(scene).map_err(|e| {
        if let PrepareError::Surface(SurfaceLayerError::Io { source, .. }) = &e
            && source.kind() == std::io::ErrorKind::NotFound
        {
            eprintln!(
                "note: {} names a surface file that is not there; a bench scene whose \
                 surface is generated gives the command in its comments",
                scene.path.display()
            );
        }
        CliError::from(e)
    })?;
    super::render::warn_saturated(scene, &prepared);
    Ok(prepared)
}

pub fn run(args: BenchArgs) -> Result<ExitCode, CliError> {
    if let Some(out) = &args.terrain_models {
        super::terrain_models::run(out, &args.terrain_data)?;
        return Ok(ExitCode::SUCCESS);
    }
    let Some(scene_path) = args.scene.clone() else {
        return Err(SweepError::NoScene.into());
    };
    let frames = args.frames.max(1);
    let scene = Scene::load(&scene_path)?;
    if let Some(out) = &args.tolerance_sweep {
        return sweep(&args, &scene, out);
    }
    let prepared = prepare(&scene)?;
    let layer = prepared.glyphs.as_ref();
    let glyphs = layer.map_or(0, |g| g.instances.len());
    // The placement alone, with the field already loaded: what a new view costs.
    let placement = match GlyphSettings::from_scene(&scene)? {
        Some(settings) => {
            let mut times = Vec::with_capacity(frames);
            for _ in 0..frames {
                let t = Instant::now();
                std::hint::black_box(settings.place(&scene)?);
                times.push(t.elapsed());
            }
            Some(median(times))
        }
        None => None,
    };
    if let Some(p) = placement {
        println!(
            "{}: {} glyphs placed in {:.3} ms, median of {frames}",
            scene_path.display(),
            glyphs,
            ms(p)
        );
    }
    if args.placement_only {
        return Ok(ExitCode::SUCCESS);
    }
    let gl = if args.cpu_only {
        None
    } else {
        Some(crate::gpu::GlContext::new()?)
    };
    if let Some(ctx) = &gl {
        gpu::scene::render(ctx, &scene, prepared.layers())?; // warm-up: shader compilation
    }
    // Frames alternate between the paths, so that whatever else the machine is doing
    // weighs on both alike.
    let (mut cpu, mut gpu) = (Vec::with_capacity(frames), Vec::with_capacity(frames));
    let mut other = Vec::with_capacity(frames);
    let other_width = lanes::width().other();
    let mut stats = None;
    for _ in 0..frames {
        let t = Instant::now();
        let frame = render::render(&scene, prepared.layers());
        cpu.push(t.elapsed());
        stats = Some(frame.stats);
        if args.other_width {
            let t = Instant::now();
            lanes::with_width(other_width, || render::render(&scene, prepared.layers()));
            other.push(t.elapsed());
        }
        if let Some(ctx) = &gl {
            let t = Instant::now();
            gpu::scene::render(ctx, &scene, prepared.layers())?;
            gpu.push(t.elapsed());
        }
    }
    let stats = stats.expect("at least one frame");
    let cpu = median(cpu);
    println!(
        "{}: {}x{}, {} glyphs, {} triangles generated, {} rasterized, {} fragments",
        scene_path.display(),
        scene.image.width,
        scene.image.height,
        glyphs,
        stats.triangles_in,
        stats.triangles_rasterized,
        stats.fragments_shaded
    );
    if let Some(p) = placement {
        println!("placement            {:10.2} ms, median of {frames}", ms(p));
    }
    println!(
        "oracle (CPU)         {:10.2} ms per frame, median of {frames} ({} threads, {})",
        ms(cpu),
        rayon::current_num_threads(),
        lanes::width().describe()
    );
    if args.other_width {
        let o = median(other);
        println!(
            "oracle, other width  {:10.2} ms per frame, median of {frames} ({})",
            ms(o),
            other_width.describe()
        );
        println!(
            "other / this width   {:10.2}",
            o.as_secs_f64() / cpu.as_secs_f64()
        );
    }
    if let Some(ctx) = &gl {
        let gpu = median(gpu);
        println!(
            "GPU path             {:10.2} ms per frame, median of {frames} ({})",
            ms(gpu),
            ctx.renderer()
        );
        println!(
            "GPU / oracle         {:10.2}",
            gpu.as_secs_f64() / cpu.as_secs_f64()
        );
    }
    Ok(ExitCode::SUCCESS)
}

/// The tolerance sweep (see the module docs).
fn sweep(args: &BenchArgs, scene: &Scene, out: &Path) -> Result<ExitCode, CliError> {
    if scene.surface.is_none() {
        return Err(SweepError::NoSurface(scene.path.clone()).into());
    }
    let frames = args.frames.max(1);
    let gl = if args.cpu_only {
        None
    } else {
        match crate::gpu::GlContext::new() {
            Ok(ctx) => Some(ctx),
            Err(e) => {
                eprintln!("note: OpenGL is not available ({e}); the GPU column stays empty");
                None
            }
        }
    };
    let gpu_name = gl
        .as_ref()
        .map_or(String::new(), |c| c.renderer().to_string());
    let threads = rayon::current_num_threads();
    let mut rows = Vec::with_capacity(TOLERANCES_PX.len());
    for tol in TOLERANCES_PX {
        let s = at_tolerance(scene, tol);
        let prepared = prepare(&s)?;
        let (Some(settings), Some(layer)) = (&prepared.surface_settings, &prepared.surface) else {
            return Err(SweepError::NoSurface(scene.path.clone()).into());
        };
        if let Some(ctx) = &gl {
            gpu::scene::render(ctx, &s, prepared.layers())?; // warm-up
        }
        let (mut cpu, mut gpu) = (Vec::with_capacity(frames), Vec::with_capacity(frames));
        let mut last = None;
        for _ in 0..frames {
            let t = Instant::now();
            let frame = render::render(&s, prepared.layers());
            cpu.push(t.elapsed());
            last = Some(frame);
            if let Some(ctx) = &gl {
                let t = Instant::now();
                gpu::scene::render(ctx, &s, prepared.layers())?;
                gpu.push(t.elapsed());
            }
        }
        let frame = last.expect("at least one frame");
        let error =
            accuracy::measure(&settings.surface, &s, &frame.framebuffer).map_err(|source| {
                SweepError::Evaluator {
                    path: scene.path.clone(),
                    source,
                }
            })?;
        let row = SweepRow {
            tolerance_px: tol,
            patches: layer.num_patches() as u64,
            triangles: frame.stats.triangles_in,
            oracle_ms: ms(median(cpu)),
            gpu_ms: (!gpu.is_empty()).then(|| ms(median(gpu))),
            max_error_px: error.map(|e| e.max_px),
            p99_error_px: error.map(|e| e.p99_px),
            pixels: error.map_or(0, |e| e.pixels),
            frames,
            threads,
            width: s.image.width,
            height: s.image.height,
            elements: settings.buffers.num_elements(),
            gpu: gpu_name.clone(),
        };
        eprintln!(
            "tolerance {:>5} px: {} patches, {} triangles, oracle {:.1} ms, max error {}",
            tol,
            row.patches,
            row.triangles,
            row.oracle_ms,
            row.max_error_px
                .map_or("-".into(), |e| format!("{e:.3} px"))
        );
        rows.push(row);
    }
    super::write_atomically(out, to_csv(&rows).as_bytes())?;
    print!("{}", table_markdown(&rows));
    println!("wrote {}", out.display());
    Ok(ExitCode::SUCCESS)
}
