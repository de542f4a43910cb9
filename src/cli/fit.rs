//! `dunetess fit`: a survey's points to an LR B-spline surface within a tolerance (the
//! workflow's first step), with the per-iteration report and the points' errors.

use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};

use super::{CliError, write_atomically};
use crate::terrain::fit::{FitError, FitOptions, Fitted, SpikeTest, fit};
use crate::terrain::georef::write_lr;
use crate::terrain::{CloudError, read_points};

pub const EXAMPLES: &str = "Examples:
  dunetess fit out/survey/epoch-1.laz --tolerance 0.05 -o out/epoch-1.lr --report out/fit-1.json
  dunetess fit tests/data/norway-32-1-472-150-76.laz --class 2,9 --tolerance 0.5 -o out/norway.lr --errors out/norway-errors.xyz";

#[derive(Debug, Args)]
pub struct FitArgs {
    /// The survey: XYZ (.xyz, .txt, .csv), LAS or LAZ.
    pub input: PathBuf,
    /// Largest allowed |surface - point|, in the survey's height unit.
    #[arg(long, default_value_t = 0.05)]
    pub tolerance: f64,
    /// The `.lr` file to write (with the origin and CRS as comment lines).
    #[arg(short = 'o', long)]
    pub output: PathBuf,
    /// Write the per-iteration report as JSON.
    #[arg(long)]
    pub report: Option<PathBuf>,
    /// Write every fitted point with its error (surface minus point) as `x y z error`.
    #[arg(long)]
    pub errors: Option<PathBuf>,
    /// Only points of these ASPRS classes (LAS/LAZ), e.g. `2,9` for ground and water.
    #[arg(long, value_delimiter = ',')]
    pub class: Option<Vec<u8>>,
    /// The CRS when the file has none (or to override it), e.g. `EPSG:25832`.
    #[arg(long)]
    pub crs: Option<String>,
    /// Order (degree + 1) in both directions, or `U,V`.
    #[arg(long, default_value = "3")]
    pub order: String,
    /// Elements of the initial tensor mesh along the longer side.
    #[arg(long, default_value_t = FitOptions::default().initial_elements)]
    pub initial_elements: usize,
    /// Most refinement iterations.
    #[arg(long, default_value_t = FitOptions::default().max_iterations)]
    pub max_iterations: usize,
    /// Thin-plate smoothing weight (dimensionless, relative to the point spacing).
    #[arg(long, default_value_t = FitOptions::default().smoothing)]
    pub smoothing: f64,
    /// A spike is more than this many robust standard deviations off its neighbours...
    #[arg(long, default_value_t = 6.0)]
    pub spike_sigmas: f64,
    /// ...and more than this far from them (height units).
    #[arg(long, default_value_t = 0.5)]
    pub spike_floor: f64,
    /// Fit every point: no spike test.
    #[arg(long)]
    pub no_spike_test: bool,
    /// Fit only `XMIN,XMAX,YMIN,YMAX` (the CRS's coordinates); the surface spans it.
    #[arg(
        long,
        value_delimiter = ',',
        num_args = 4,
        allow_negative_numbers = true
    )]
    pub extent: Option<Vec<f64>>,
}

/// Why `fit` failed.
#[derive(Debug, thiserror::Error)]
pub enum FitCliError {
    /// The survey could not be read.
    #[error(transparent)]
    Read(#[from] CloudError),
    /// The survey could not be fitted.
    #[error("{}: {source}", path.display())]
    Fit {
        /// The survey.
        path: PathBuf,
        /// Why.
        source: FitError,
    },
    /// `--order` is not one or two whole numbers.
    #[error("--order {0:?}: expected N or U,V (orders from 2 to 6)")]
    Order(String),
    /// `--crs` is not `EPSG:N` or WKT.
    #[error("--crs {0:?}: expected EPSG:N")]
    Crs(String),
}

fn parse_order(s: &str) -> Result<[usize; 2], FitCliError> {
    let bad = || FitCliError::Order(s.to_string());
    let parts: Vec<usize> = s
        .split(',')
        .map(|p| p.trim().parse().map_err(|_| bad()))
        .collect::<Result<_, _>>()?;
    match parts[..] {
        [o] => Ok([o, o]),
        [u, v] => Ok([u, v]),
        _ => Err(bad()),
    }
}

pub fn run(args: FitArgs) -> Result<ExitCode, CliError> {
    let order = parse_order(&args.order)?;
    if let Some(c) = &args.crs
        && c.strip_prefix("EPSG:")
            .is_none_or(|n| n.parse::<u32>().is_err())
    {
        return Err(FitCliError::Crs(c.clone()).into());
    }
    let cloud = read_points(&args.input, args.class.as_deref()).map_err(FitCliError::Read)?;
    let o = cloud.origin();
    let opts = FitOptions {
        tolerance: args.tolerance,
        order,
        initial_elements: args.initial_elements,
        max_iterations: args.max_iterations,
        smoothing: args.smoothing,
        spikes: (!args.no_spike_test).then_some(SpikeTest {
            sigmas: args.spike_sigmas,
            floor: args.spike_floor,
        }),
        extent: args
            .extent
            .as_ref()
            .map(|e| [e[0] - o[0], e[1] - o[0], e[2] - o[1], e[3] - o[1]]),
    };
    let bar = progress_bar(opts.max_iterations);
    let result = fit(&cloud, &opts, |it| {
        bar.set_position(it.iteration as u64 + 1);
        bar.set_message(format!(
            "{} functions, max error {:.3}, {:.1}% within",
            it.functions,
            it.max_error,
            100.0 * it.within_tolerance
        ));
    });
    bar.finish_and_clear();
    let mut fitted = result.map_err(|source| FitCliError::Fit {
        path: args.input.clone(),
        source,
    })?;
    if let Some(c) = &args.crs {
        fitted.georef.crs = Some(c.clone());
        fitted.report.crs = Some(c.clone());
    }
    write_outputs(&args, &cloud, &fitted)?;
    let last = fitted.report.iterations.last().expect("one solve at least");
    println!(
        "{}: {} points ({} spikes left out), {} iterations, {} functions, {} elements; \
         max error {:.4}, RMS {:.4}, {:.2}% within {} ({})",
        args.output.display(),
        fitted.report.points,
        fitted.report.spikes,
        last.iteration + 1,
        last.functions,
        last.elements,
        last.max_error,
        last.rms_error,
        100.0 * last.within_tolerance,
        args.tolerance,
        fitted.report.stopped_by
    );
    Ok(ExitCode::SUCCESS)
}

fn progress_bar(max_iterations: usize) -> ProgressBar {
    if !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(max_iterations as u64 + 1);
    bar.set_style(
        ProgressStyle::with_template("fit [{bar:30}] {pos}/{len} {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    bar
}

/// Writes every output only once all are made, each through a temporary file.
fn write_outputs(
    args: &FitArgs,
    cloud: &crate::terrain::PointCloud,
    fitted: &Fitted,
) -> Result<(), CliError> {
    let lr = write_lr(&fitted.surface, &fitted.georef);
    let report = args.report.as_ref().map(|_| {
        serde_json::to_string_pretty(&fitted.report).expect("the report is plain data") + "\n"
    });
    let errors = args.errors.as_ref().map(|_| fitted.errors_xyz(cloud, 0.0));
    write_atomically(&args.output, lr.as_bytes())?;
    if let (Some(p), Some(t)) = (&args.report, &report) {
        write_atomically(p, t.as_bytes())?;
    }
    if let (Some(p), Some(t)) = (&args.errors, &errors) {
        write_atomically(p, t.as_bytes())?;
    }
    Ok(())
}
