//! `dunetess correlate`: the displacement between two DEMs (see [`crate::correlate`]),
//! written as the EXR field the glyph layer reads, each coarser pyramid level written
//! beside it as soon as it is done, and an optional JSON report.
//!
//! A failed run leaves nothing behind: the level files already written are removed, and
//! the field and the report are each written through a temporary file.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use indicatif::{ProgressBar, ProgressStyle};

use super::{CliError, write_atomically};
use crate::correlate::{CorrelateError, CorrelateOptions, correlate};
use crate::field::DemError;
use crate::field::exr::ExrFieldError;

/// Examples shown by `--help`.
pub const EXAMPLES: &str = "Examples:
  dunetess correlate out/run/dem-1.tif out/run/dem-2.tif -o out/disp.exr --report out/disp.json
  dunetess correlate out/epoch-1.exr out/run/dem-2.tif -o out/disp-fine.exr --window 21 --search 12 --step 4 --levels 4
  dunetess correlate out/run/dem-1.tif out/run/dem-2.tif -o out/disp-split.exr --min-valid 0.8 --max-spread 0.25";

/// `dunetess correlate ...`
#[derive(Debug, clap::Args)]
pub struct CorrelateArgs {
    /// Epoch 1's DEM (.tif/.tiff or .exr): the grid the displacement is measured on.
    pub epoch1: PathBuf,
    /// Epoch 2's DEM, resampled onto epoch 1's grid by its georeferencing.
    pub epoch2: PathBuf,
    /// The displacement field to write (.exr); level L is also written as
    /// `<stem>.levelL.exr` for L >= 1.
    #[arg(short = 'o', long)]
    pub output: PathBuf,
    /// A JSON summary: medians and percentiles, valid share, reasons, time per level.
    #[arg(long)]
    pub report: Option<PathBuf>,
    /// Side of the matching window in pixels (odd).
    #[arg(long, default_value_t = CorrelateOptions::default().window)]
    pub window: usize,
    /// Largest displacement searched, in epoch 1's pixels.
    #[arg(long, default_value_t = CorrelateOptions::default().search)]
    pub search: usize,
    /// Pixels between output nodes.
    #[arg(long, default_value_t = CorrelateOptions::default().step)]
    pub step: usize,
    /// Pyramid levels (1: epoch 1's grid only).
    #[arg(long, default_value_t = CorrelateOptions::default().levels)]
    pub levels: usize,
    /// Below this NCC a node is flagged low correlation.
    #[arg(long, default_value_t = CorrelateOptions::default().min_correlation)]
    pub min_correlation: f64,
    /// Split the nodes by their precision: a match whose error ellipse's major axis
    /// exceeds this standard deviation (pixels) keeps only its component across the
    /// crests (reason 6), one whose minor axis does too is low texture; off unless
    /// given.
    #[arg(long)]
    pub max_spread: Option<f64>,
    /// The least share of a window's cells valid in both epochs for a match to be
    /// scored on them (1: any nodata cell refuses the window).
    #[arg(long, default_value_t = CorrelateOptions::default().min_valid)]
    pub min_valid: f64,
}

/// Why `correlate` failed.
#[derive(Debug, thiserror::Error)]
pub enum CorrelateCliError {
    /// A DEM could not be read.
    #[error(transparent)]
    Dem(#[from] DemError),
    /// The DEMs could not be correlated with these options.
    #[error("{}, {}: {source}", a.display(), b.display())]
    Correlate {
        /// Epoch 1.
        a: PathBuf,
        /// Epoch 2.
        b: PathBuf,
        /// Why.
        source: CorrelateError,
    },
    /// The output is not an EXR file name.
    #[error("{}: the output must be an .exr file", path.display())]
    Output {
        /// The name given.
        path: PathBuf,
    },
    /// A field could not be written.
    #[error(transparent)]
    Exr(#[from] ExrFieldError),
}

/// `disp.exr` -> `disp.level2.exr`.
#[must_use]
pub fn level_path(output: &Path, level: usize) -> PathBuf {
    let stem = output
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    output.with_file_name(format!("{stem}.level{level}.exr"))
}

pub fn run(args: CorrelateArgs) -> Result<ExitCode, CliError> {
    let is_exr = args
        .output
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("exr"));
    if !is_exr {
        return Err(CorrelateCliError::Output { path: args.output }.into());
    }
    let a = crate::field::Dem::read(&args.epoch1).map_err(CorrelateCliError::from)?;
    let b = crate::field::Dem::read(&args.epoch2).map_err(CorrelateCliError::from)?;
    let opts = CorrelateOptions {
        window: args.window,
        search: args.search,
        step: args.step,
        levels: args.levels,
        min_correlation: args.min_correlation,
        max_spread: args.max_spread,
        min_valid: args.min_valid,
        ..CorrelateOptions::default()
    };
    let bar = progress_bar(opts.levels);
    let mut written: Vec<PathBuf> = Vec::new();
    let mut failed: Option<ExrFieldError> = None;
    let result = correlate(&a, &b, &opts, |done| {
        bar.set_length(done.levels as u64);
        bar.inc(1);
        bar.set_message(format!(
            "level {} done in {:.1} s, {:.0}% valid",
            done.level,
            done.seconds,
            100.0 * done.displacement.report.valid_fraction
        ));
        if done.level == 0 || failed.is_some() {
            return;
        }
        let path = level_path(&args.output, done.level);
        match done.displacement.write_exr(&path) {
            Ok(()) => written.push(path),
            Err(e) => failed = Some(e),
        }
    });
    bar.finish_and_clear();
    let clean = |extra: &[&Path]| {
        // Best effort: the error that matters is the one reported.
        for p in written
            .iter()
            .map(PathBuf::as_path)
            .chain(extra.iter().copied())
        {
            let _ = std::fs::remove_file(p);
        }
    };
    let disp = match (result, failed) {
        (Ok(d), None) => d,
        (Err(source), _) => {
            clean(&[]);
            return Err(CorrelateCliError::Correlate {
                a: args.epoch1,
                b: args.epoch2,
                source,
            }
            .into());
        }
        (Ok(_), Some(e)) => {
            clean(&[]);
            return Err(CorrelateCliError::from(e).into());
        }
    };
    if let Err(e) = disp.write_exr(&args.output) {
        clean(&[]);
        return Err(CorrelateCliError::from(e).into());
    }
    if let Some(path) = &args.report {
        let json = serde_json::to_string_pretty(&disp.report).expect("the report serialises");
        if let Err(e) = write_atomically(path, json.as_bytes()) {
            clean(&[&args.output]);
            return Err(e);
        }
    }
    let r = &disp.report;
    let fmt = |v: Option<f64>| v.map_or("-".into(), |v| format!("{v:.3}"));
    println!(
        "{}: {}x{} nodes, {:.1}% valid, median dx {} px, dy {} px",
        args.output.display(),
        disp.width,
        disp.height,
        100.0 * r.valid_fraction,
        fmt(r.median_dx_px),
        fmt(r.median_dy_px)
    );
    Ok(ExitCode::SUCCESS)
}

fn progress_bar(levels: usize) -> ProgressBar {
    if !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(levels as u64);
    bar.set_style(
        ProgressStyle::with_template("correlate [{bar:30}] {pos}/{len} levels {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    bar
}
