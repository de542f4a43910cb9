//! `dunetess tiles`: a survey of any size as a grid of tiles (see [`crate::tiles`]):
//! plan and bin, fit one tile per task (or all in a loop), status, stitch, grid, and the
//! Slurm jobs that run the fits and the stitch on a cluster.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

use clap::{Args, Subcommand};

use crate::terrain::Extent;
use crate::tiles::fit::{Outcome, TileState, fit_all, fit_tile, status, task_index};
use crate::tiles::grid::{Source, tiled_dem};
use crate::tiles::slurm::{SlurmOptions, submit, wait, write_jobs};
use crate::tiles::stitch::{Continuity, stitch};
use crate::tiles::{FitSettings, Plan, PlanOptions, TilesError, plan};

pub const EXAMPLES: &str = "Examples:
  dunetess tiles plan out/survey/epoch-1.laz --tile-size 200 --tolerance 0.05 -o out/tiles
  dunetess tiles fit out/tiles --all
  dunetess tiles status out/tiles
  dunetess tiles stitch out/tiles --continuity c1
  dunetess tiles grid out/tiles --resolution 1 -o out/tiles-dem.tif --figure out/tiles-dem.png
  dunetess tiles slurm out/tiles --partition debug
  dunetess tiles plan tests/data/norway-32-1-472-150-76.laz --tile-size 30 --tolerance 0.5 -o out/norway-tiles";

#[derive(Debug, Args)]
pub struct TilesArgs {
    #[command(subcommand)]
    command: TilesCommand,
}

#[derive(Debug, Subcommand)]
enum TilesCommand {
    /// Lay a fixed grid over the surveys and bin their points, one LAZ file per tile.
    Plan(PlanArgs),
    /// Fit one tile (`--index K`, else `SLURM_ARRAY_TASK_ID`) or all of them.
    Fit(FitArgs),
    /// Which tiles are done, running, failed or missing.
    Status(DirArgs),
    /// Join the fitted tiles to C0 or C1 along every shared border.
    Stitch(StitchArgs),
    /// One DEM from the stitched tiles.
    Grid(GridArgs),
    /// Write (and submit) the Slurm array job of the fits and the stitch after it.
    Slurm(SlurmArgs),
}

#[derive(Debug, Args)]
struct PlanArgs {
    /// The survey's LAS or LAZ files.
    #[arg(required = true)]
    surveys: Vec<PathBuf>,
    /// The tile side, in the CRS's unit.
    #[arg(long)]
    tile_size: f64,
    /// How far each tile's points reach past its square (default: one initial element).
    #[arg(long)]
    overlap: Option<f64>,
    /// Only points of these ASPRS classes, e.g. `2,9`.
    #[arg(long, value_delimiter = ',')]
    class: Option<Vec<u8>>,
    /// The fit's tolerance.
    #[arg(long, default_value_t = FitSettings::default().tolerance)]
    tolerance: f64,
    /// Elements of each tile's initial mesh along its side.
    #[arg(long, default_value_t = FitSettings::default().initial_elements)]
    initial_elements: usize,
    /// Most refinement iterations.
    #[arg(long, default_value_t = FitSettings::default().max_iterations)]
    max_iterations: usize,
    /// Fit every point: no spike test.
    #[arg(long)]
    no_spike_test: bool,
    /// The tiles folder.
    #[arg(short = 'o', long)]
    output: PathBuf,
}

#[derive(Debug, Args)]
struct FitArgs {
    /// The tiles folder.
    dir: PathBuf,
    /// The tile's index in plan.json (0-based).
    #[arg(long, conflicts_with = "all")]
    index: Option<usize>,
    /// Every tile, one after the other.
    #[arg(long)]
    all: bool,
}

#[derive(Debug, Args)]
struct DirArgs {
    /// The tiles folder.
    dir: PathBuf,
}

#[derive(Debug, Args)]
struct StitchArgs {
    /// The tiles folder.
    dir: PathBuf,
    /// How smooth the joins are.
    #[arg(long, value_enum, default_value = "c1")]
    continuity: Continuity,
}

#[derive(Debug, Args)]
struct GridArgs {
    /// The tiles folder.
    dir: PathBuf,
    /// The cell size.
    #[arg(long)]
    resolution: f64,
    /// Nodata outside this extent (GeoJSON, as `dunetess trim` writes).
    #[arg(long)]
    trim: Option<PathBuf>,
    /// Sample the fits as they are, not the stitched tiles (to compare).
    #[arg(long)]
    unstitched: bool,
    /// Also draw the DEM hill-shaded with the tile borders, and a close-up across a
    /// four-tile corner before and after stitching (PNG).
    #[arg(long, conflicts_with = "unstitched")]
    figure: Option<PathBuf>,
    /// The DEM to write: .tif/.tiff (GeoTIFF) or .exr.
    #[arg(short = 'o', long)]
    output: PathBuf,
}

#[derive(Debug, Args)]
struct SlurmArgs {
    /// The tiles folder.
    dir: PathBuf,
    /// Submit the jobs with sbatch.
    #[arg(long)]
    submit: bool,
    /// Wait for them, then print every tile's status (with --submit).
    #[arg(long, requires = "submit")]
    wait: bool,
    /// Give up waiting after this many seconds.
    #[arg(long, default_value_t = 24 * 3600)]
    wait_limit: u64,
    /// The partition to run in.
    #[arg(long)]
    partition: Option<String>,
    /// The account to charge.
    #[arg(long)]
    account: Option<String>,
    /// Time limit per task, instead of the estimate from the tile's points.
    #[arg(long)]
    time: Option<String>,
    /// Memory per task (e.g. 4G), instead of the estimate from the tile's points.
    #[arg(long)]
    mem: Option<String>,
    /// Cores per task.
    #[arg(long, default_value_t = 1)]
    cpus: usize,
    /// The stitch's continuity.
    #[arg(long, value_enum, default_value = "c1")]
    continuity: Continuity,
}

/// Runs `dunetess tiles ...`.
pub fn run(args: TilesArgs) -> Result<ExitCode, TilesError> {
    match args.command {
        TilesCommand::Plan(a) => run_plan(a),
        TilesCommand::Fit(a) => run_fit(a),
        TilesCommand::Status(a) => run_status(&a.dir).map(|(_, code)| code),
        TilesCommand::Stitch(a) => run_stitch(a),
        TilesCommand::Grid(a) => run_grid(a),
        TilesCommand::Slurm(a) => run_slurm(a),
    }
}

fn run_plan(a: PlanArgs) -> Result<ExitCode, TilesError> {
    let fit = FitSettings {
        tolerance: a.tolerance,
        initial_elements: a.initial_elements,
        max_iterations: a.max_iterations,
        spikes: if a.no_spike_test {
            None
        } else {
            FitSettings::default().spikes
        },
        ..FitSettings::default()
    };
    let options = PlanOptions {
        tile_size: a.tile_size,
        overlap: a.overlap,
        classes: a.class,
        fit,
    };
    let p = plan(&a.surveys, &options, &a.output)?;
    eprintln!(
        "{}: {} points in {} tiles of {} (overlap {}), {} too sparse to fit (fewer than {} \
         points)",
        a.output.join(crate::tiles::PLAN_FILE).display(),
        p.points,
        p.tiles.len(),
        p.grid.size,
        p.grid.overlap,
        p.sparse.len(),
        p.min_points
    );
    for t in &p.sparse {
        eprintln!(
            "  sparse: {} ({} points in its square)",
            t.id.name(),
            t.inside
        );
    }
    Ok(ExitCode::SUCCESS)
}

fn run_fit(a: FitArgs) -> Result<ExitCode, TilesError> {
    let p = Plan::read(&a.dir)?;
    if a.all {
        fit_all(&a.dir, &p, |k, t, r| match r {
            Ok(Outcome::Fitted) => eprintln!("tile {k} ({}): fitted", t.id.name()),
            Ok(Outcome::Unchanged) => eprintln!("tile {k} ({}): unchanged", t.id.name()),
            Err(e) => eprintln!("tile {k} ({}): failed: {e}", t.id.name()),
        })?;
        return Ok(ExitCode::SUCCESS);
    }
    let k = task_index(a.index)?;
    let outcome = fit_tile(&a.dir, &p, k)?;
    let name = p.tiles[k].id.name();
    match outcome {
        Outcome::Fitted => eprintln!("tile {k} ({name}): fitted"),
        Outcome::Unchanged => eprintln!("tile {k} ({name}): unchanged since its last fit"),
    }
    Ok(ExitCode::SUCCESS)
}

/// Prints every tile's state; the code is failure where a tile is not done.
fn run_status(dir: &std::path::Path) -> Result<(usize, ExitCode), TilesError> {
    let p = Plan::read(dir)?;
    let states = status(dir, &p);
    let mut counts = std::collections::BTreeMap::new();
    let mut text = String::new();
    for (k, id, s) in &states {
        *counts.entry(s.word()).or_insert(0usize) += 1;
        let why = match s {
            TileState::Done => String::new(),
            TileState::Running(w) | TileState::Failed(w) | TileState::Missing(w) => {
                format!(": {w}")
            }
        };
        text.push_str(&format!("{k:>5} {:<12} {}{why}\n", id.name(), s.word()));
    }
    let summary: Vec<String> = counts.iter().map(|(w, n)| format!("{n} {w}")).collect();
    let stitched = match std::fs::read_to_string(dir.join("stitched/report.json")) {
        Ok(t) if t.contains(&p.id()) => "stitched",
        Ok(_) => "stitched from another plan",
        Err(_) => "not stitched",
    };
    text.push_str(&format!(
        "{} tiles: {}; {} sparse, not fitted; {stitched}\n",
        states.len(),
        summary.join(", "),
        p.sparse.len()
    ));
    print!("{text}");
    let not_done = states
        .iter()
        .filter(|(_, _, s)| *s != TileState::Done)
        .count();
    let code = if not_done == 0 {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    };
    Ok((not_done, code))
}

fn run_stitch(a: StitchArgs) -> Result<ExitCode, TilesError> {
    let p = Plan::read(&a.dir)?;
    let r = stitch(&a.dir, &p, a.continuity)?;
    let worst = |f: fn(&crate::tiles::stitch::BorderReport) -> f64| {
        r.borders.iter().map(f).fold(0.0f64, f64::max)
    };
    let drop = r
        .tiles
        .iter()
        .map(|t| t.within_before - t.within_after)
        .fold(0.0f64, f64::max);
    eprintln!(
        "{}: {} tiles, {} borders, {} corners; largest height jump {:.3e} -> {:.3e}, gradient \
         jump {:.3e} -> {:.3e}; largest drop of the share within tolerance {:.2} points",
        a.dir.join("stitched").display(),
        r.tiles.len(),
        r.borders.len(),
        r.corners,
        worst(|b| b.before.height),
        worst(|b| b.after.height),
        worst(|b| b.before.gradient),
        worst(|b| b.after.gradient),
        100.0 * drop
    );
    Ok(ExitCode::SUCCESS)
}

fn run_grid(a: GridArgs) -> Result<ExitCode, TilesError> {
    let p = Plan::read(&a.dir)?;
    crate::field::DemFormat::of(&a.output).map_err(|e| TilesError::Setting {
        field: "--output",
        why: e.to_string(),
    })?;
    let extent = match &a.trim {
        Some(path) => Some(Extent::read_geojson(path).map_err(|e| TilesError::Setting {
            field: "--trim",
            why: e.to_string(),
        })?),
        None => None,
    };
    let source = if a.unstitched {
        Source::Fitted
    } else {
        Source::Stitched
    };
    let dem = tiled_dem(&a.dir, &p, a.resolution, extent.as_ref(), source)?;
    dem.write(&a.output).map_err(|e| TilesError::Setting {
        field: "--output",
        why: e.to_string(),
    })?;
    if let Some(fig) = &a.figure {
        let fitted = tiled_dem(&a.dir, &p, a.resolution, extent.as_ref(), Source::Fitted)?;
        let corner = inner_corner(&p);
        crate::figures::tiles::write_tile_map(fig, &dem, &fitted, p.grid.size, corner).map_err(
            |e| TilesError::Setting {
                field: "--figure",
                why: e.to_string(),
            },
        )?;
        eprintln!(
            "{}: the tiled DEM, and the corner at {corner:?}",
            fig.display()
        );
    }
    eprintln!(
        "{}: {} x {} cells of {} from {} tiles, {} nodata",
        a.output.display(),
        dem.width(),
        dem.height(),
        a.resolution,
        p.tiles.len(),
        dem.nodata_count()
    );
    Ok(ExitCode::SUCCESS)
}

/// The grid point nearest the tile set's middle where four tiles meet (CRS), else the
/// north-east corner of the first tile.
fn inner_corner(p: &Plan) -> [f64; 2] {
    let ids: std::collections::BTreeSet<_> = p.tiles.iter().map(|t| (t.id.i, t.id.j)).collect();
    let n = ids.len() as f64;
    let mid = ids.iter().fold([0.0, 0.0], |m, &(i, j)| {
        [m[0] + i as f64 / n, m[1] + j as f64 / n]
    });
    let size = p.grid.size;
    ids.iter()
        .map(|&(i, j)| (i + 1, j + 1))
        .filter(|&(i, j)| {
            [(i - 1, j - 1), (i, j - 1), (i - 1, j), (i, j)]
                .iter()
                .all(|t| ids.contains(t))
        })
        .min_by(|a, b| {
            let d = |(i, j): (i64, i64)| {
                (i as f64 - mid[0] - 0.5).powi(2) + (j as f64 - mid[1] - 0.5).powi(2)
            };
            d(*a).total_cmp(&d(*b)).then(a.cmp(b))
        })
        .map_or_else(
            || [p.tiles[0].extent[1], p.tiles[0].extent[3]],
            |(i, j)| [i as f64 * size, j as f64 * size],
        )
}

fn run_slurm(a: SlurmArgs) -> Result<ExitCode, TilesError> {
    let p = Plan::read(&a.dir)?;
    let options = SlurmOptions {
        partition: a.partition,
        account: a.account,
        time: a.time,
        mem: a.mem,
        cpus: a.cpus,
        continuity: match a.continuity {
            Continuity::C0 => "c0".into(),
            Continuity::C1 => "c1".into(),
        },
        program: None,
    };
    let files = write_jobs(&a.dir, &p, &options)?;
    eprintln!(
        "{} ({} tasks) and {}",
        files.fit.display(),
        p.tiles.len(),
        files.stitch.display()
    );
    if !a.submit {
        return Ok(ExitCode::SUCCESS);
    }
    let jobs = submit(&files)?;
    eprintln!("submitted: fit array {}, stitch {}", jobs.fit, jobs.stitch);
    if !a.wait {
        return Ok(ExitCode::SUCCESS);
    }
    let waited = wait(&jobs, Duration::from_secs(a.wait_limit));
    let (not_done, _) = run_status(&a.dir)?;
    waited?;
    if not_done > 0 {
        return Err(TilesError::Slurm(format!(
            "{not_done} tile(s) not done; rerun each with `dunetess tiles fit {} --index K`, \
             then `dunetess tiles stitch`",
            a.dir.display()
        )));
    }
    match std::fs::read_to_string(a.dir.join("stitched/report.json")) {
        Ok(t) if t.contains(&p.id()) => Ok(ExitCode::SUCCESS),
        _ => Err(TilesError::Slurm(format!(
            "the stitch job {} did not write {}; its log is in {}",
            jobs.stitch,
            a.dir.join("stitched/report.json").display(),
            a.dir.join("logs").display()
        ))),
    }
}
