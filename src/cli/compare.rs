//! `dunetess compare a.png b.png`: the comparison metrics of two PNGs on the command
//! line, with the difference images and an exit status for scripts. Kept beside the
//! metrics it drives so that its options cannot drift from them; `src/cli/` only wires
//! it in as a subcommand.

use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Args, ValueEnum};

use crate::color::ColorMap;
use crate::compare::{
    CompareError, CompareOptions, DEFAULT_PIXELS_PER_DEGREE, DiffStyle, Tolerance, compare_files,
    diff_image, flip_image, write_png,
};

/// The subcommand's `--help` examples.
pub const EXAMPLES: &str = "Examples:
  dunetess compare golden/images/vortex.png out/vortex.png
  dunetess compare golden/images/vortex.png out/vortex.png --diff out/vortex.diff.png --threshold 2
  dunetess compare golden/images/vortex.png out/vortex.png --flip --flip-map out/vortex.flip.png --flip-max 0.01
  dunetess compare golden/images/vortex.png out/vortex.png --exact-min 0.999 --max-diff 3 --tolerant-max 0

Exit status: 0 when every given tolerance holds; non-zero when one is exceeded (each is
printed as a FAIL line) or when an image cannot be read or compared.";

/// Arguments of `dunetess compare`.
#[derive(Debug, Args)]
pub struct CompareArgs {
    /// The reference image (PNG), usually the oracle's.
    pub a: PathBuf,
    /// The image checked against it (PNG), usually the GPU path's.
    pub b: PathBuf,
    /// Write a difference image here.
    #[arg(long, value_name = "PNG")]
    pub diff: Option<PathBuf>,
    /// How the difference image shows differences.
    #[arg(long, value_enum, default_value_t = DiffKind::Highlight)]
    pub diff_style: DiffKind,
    /// Gain of the amplified difference image.
    #[arg(long, default_value_t = 32)]
    pub gain: u8,
    /// Per-channel threshold (0-255) of the threshold and position-tolerant metrics.
    #[arg(long, default_value_t = 1)]
    pub threshold: u8,
    /// Also compute FLIP (LDR); implied by --flip-map and --flip-max.
    #[arg(long)]
    pub flip: bool,
    /// Write the FLIP error map here, in magma.
    #[arg(long, value_name = "PNG")]
    pub flip_map: Option<PathBuf>,
    /// FLIP's pixels per degree of visual angle.
    #[arg(long, default_value_t = DEFAULT_PIXELS_PER_DEGREE)]
    pub ppd: f32,
    /// Fail if the share of exactly equal pixels is below this (0 to 1).
    #[arg(long)]
    pub exact_min: Option<f64>,
    /// Fail if any channel of any pixel differs by more than this.
    #[arg(long)]
    pub max_diff: Option<u8>,
    /// Fail if more pixels than this are unmatched within 1 px, in either direction.
    #[arg(long)]
    pub tolerant_max: Option<usize>,
    /// Fail if the FLIP mean exceeds this.
    #[arg(long)]
    pub flip_max: Option<f32>,
}

/// The difference image styles of the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum DiffKind {
    /// Classify pixels: equal (dim grey), within threshold (blue), shifted (yellow),
    /// unmatched (red).
    Highlight,
    /// Absolute difference per channel times --gain.
    Amplified,
}

/// What can stop `dunetess compare` before it has an answer.
#[derive(Debug, thiserror::Error)]
pub enum CompareCliError {
    /// Reading, comparing or writing failed.
    #[error(transparent)]
    Compare(#[from] CompareError),
    /// `--exact-min` outside [0, 1].
    #[error("--exact-min {0}: expected a share between 0 and 1")]
    ExactMin(f64),
    /// `--ppd` not a positive finite number.
    #[error("--ppd {0}: expected a positive number of pixels per degree")]
    PixelsPerDegree(f32),
    /// The report could not be printed.
    #[error("standard output: {0}")]
    Stdout(std::io::Error),
}

/// Runs `dunetess compare`: prints the report and each exceeded tolerance; exit status 0
/// when all given tolerances hold and 1 otherwise.
pub fn run(args: CompareArgs) -> Result<ExitCode, CompareCliError> {
    if let Some(v) = args.exact_min
        && !(0.0..=1.0).contains(&v)
    {
        return Err(CompareCliError::ExactMin(v));
    }
    if !(args.ppd.is_finite() && args.ppd > 0.0) {
        return Err(CompareCliError::PixelsPerDegree(args.ppd));
    }
    let options = CompareOptions {
        threshold: args.threshold,
        flip: args.flip || args.flip_map.is_some() || args.flip_max.is_some(),
        pixels_per_degree: args.ppd,
    };
    let (comparison, a, b) = compare_files(&args.a, &args.b, &options)?;
    if let Some(path) = &args.diff {
        let style = match args.diff_style {
            DiffKind::Highlight => DiffStyle::Highlight {
                threshold: args.threshold,
            },
            DiffKind::Amplified => DiffStyle::Amplified { gain: args.gain },
        };
        write_png(path, &diff_image(&a, &b, style)?)?;
    }
    if let (Some(path), Some(f)) = (&args.flip_map, &comparison.flip) {
        write_png(path, &flip_image(f, ColorMap::Magma)?)?;
    }
    let tolerance = Tolerance {
        exact_share_min: args.exact_min,
        max_channel_diff: args.max_diff,
        tolerant_mismatch_max: args.tolerant_max,
        flip_mean_max: args.flip_max,
    };
    let verdict = tolerance.check(&comparison.report);
    let mut text = format!(
        "a: {}\nb: {}\n{}\n",
        args.a.display(),
        args.b.display(),
        comparison.report
    );
    match &verdict {
        Ok(()) => text.push_str("result: within the given tolerances\n"),
        Err(failures) => {
            for f in failures {
                text.push_str(&format!("FAIL: {f}\n"));
            }
        }
    }
    match std::io::stdout().lock().write_all(text.as_bytes()) {
        Ok(()) => {}
        // A closed pipe (`dunetess compare ... | head`) is the reader's choice.
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => {}
        Err(e) => return Err(CompareCliError::Stdout(e)),
    }
    Ok(if verdict.is_ok() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}
