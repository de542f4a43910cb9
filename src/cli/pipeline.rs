//! `dunetess pipeline`: N surveys to DEMs, displacement fields and the scenes that show
//! them, in one folder, stages with unchanged inputs kept (see [`crate::workflow`]).

use std::path::PathBuf;
use std::process::ExitCode;

use super::CliError;
use crate::workflow::{WorkflowOptions, run};

pub const EXAMPLES: &str = "Examples:
  dunetess pipeline out/survey/epoch-1.laz out/survey/epoch-2.laz --resolution 2 -o out/run
  dunetess pipeline out/series/epoch-1.laz out/series/epoch-2.laz out/series/epoch-3.laz --resolution 2 --against-first --dates 2014-03-01,2015-03-01,2016-03-01 -o out/series-run
  dunetess pipeline out/dated/epoch-1.laz out/dated/epoch-2.laz out/dated/epoch-3.laz out/dated/epoch-4.laz --resolution 2 -o out/dated-run
  dunetess pipeline out/survey/epoch-1.laz out/survey/epoch-2.laz --resolution 2 --tile-size 200 -o out/tiled-run

(out/survey, out/series and out/dated as `dunetess synth --help` makes them; out/dated's
surveys carry their dates in their LAS headers.)";

#[derive(Debug, clap::Args)]
pub struct PipelineArgs {
    /// The surveys, epoch 1 first: XYZ (.xyz/.txt/.csv) or LAS/LAZ, two or more.
    #[arg(required = true, num_args = 2..)]
    pub surveys: Vec<PathBuf>,
    /// The DEMs' cell size, metres.
    #[arg(long, allow_negative_numbers = true)]
    pub resolution: f64,
    /// The output folder (created if missing); a later run in it reruns only the stages
    /// whose inputs changed.
    #[arg(short = 'o', long)]
    pub output: PathBuf,
    /// Also correlate every epoch against the first.
    #[arg(long)]
    pub against_first: bool,
    /// The fit's tolerance, metres.
    #[arg(long, default_value_t = crate::terrain::fit::FitOptions::default().tolerance)]
    pub tolerance: f64,
    /// The correlation window, pixels (odd).
    #[arg(long, default_value_t = crate::workflow::stages::default_correlate().window)]
    pub window: usize,
    /// The correlation's search range, pixels.
    #[arg(long, default_value_t = crate::workflow::stages::default_correlate().search)]
    pub search: usize,
    /// Pixels between displacement nodes.
    #[arg(long, default_value_t = crate::workflow::stages::default_correlate().step)]
    pub step: usize,
    /// The least share of a correlation window's cells valid in both epochs for a
    /// match to be scored on them (1: any nodata cell refuses the window).
    #[arg(long, default_value_t = crate::workflow::stages::default_correlate().min_valid)]
    pub min_valid: f64,
    /// The survey dates, YYYY-MM-DD, comma-separated, epoch 1 first; without it the LAS
    /// headers' dates are used where every survey has one. With three or more dated
    /// epochs the run fits migration rates (rate.exr).
    #[arg(long, value_parser = parse_dates)]
    pub dates: Option<Dates>,
    /// Fit each survey as tiles of this side (metres), stitched C1 (see `dunetess tiles`).
    #[arg(long)]
    pub tile_size: Option<f64>,
    /// With --tile-size: the tiles as a Slurm array job (submitted and waited for).
    #[arg(long, requires = "tile_size")]
    pub slurm: bool,
}

/// The dates of `--dates`, one value on the command line.
#[derive(Clone, Debug)]
pub struct Dates(pub Vec<chrono::NaiveDate>);

fn parse_dates(text: &str) -> Result<Dates, String> {
    crate::terrain::dates::parse_list(text).map(Dates)
}

pub fn run_cli(args: PipelineArgs) -> Result<ExitCode, CliError> {
    let mut opts = WorkflowOptions::new(args.surveys, args.resolution, args.output);
    opts.tolerance = args.tolerance;
    opts.against_first = args.against_first;
    opts.correlate.window = args.window;
    opts.correlate.search = args.search;
    opts.correlate.step = args.step;
    opts.correlate.min_valid = args.min_valid;
    opts.dates = args.dates.map(|d| d.0);
    opts.tiles = args.tile_size.map(|tile_size| crate::workflow::TiledFit {
        tile_size,
        slurm: args.slurm,
    });
    let summary = run(&opts, &mut |line| eprintln!("{line}"))?;
    let ran = summary.ran().len();
    println!(
        "{}: {} stages, {ran} run, {} kept",
        summary.report.display(),
        summary.stages.len(),
        summary.stages.len() - ran
    );
    println!("explore it: {}", crate::view::command_for(&opts.out));
    Ok(ExitCode::SUCCESS)
}
