//! `dunetess synth`: a synthetic multibeam survey of a migrating dune field, with its
//! truth, for tests, benchmarks and the demo ([`crate::terrain::synth`]).

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Args, ValueEnum};

use super::CliError;
use crate::terrain::synth::{self, Format, SynthSpec};

pub const EXAMPLES: &str = "Examples:\n  dunetess synth -o out/survey --points 40000 --extent 600x400\n  dunetess synth -o out/series --points 40000 --extent 600x400 --epochs 3 --seed 7\n  dunetess synth -o out/dated --points 40000 --extent 600x400 --epochs 4 --dates 2014-03-01,2014-09-12,2015-03-02,2016-02-20\n  dunetess synth -o out/xyz --format xyz --points 20000 --extent 800x600 --sigma 0.1 --spikes 0.001";

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum FormatArg {
    Laz,
    Xyz,
}

#[derive(Debug, Args)]
pub struct SynthArgs {
    /// Folder to write into (created if missing): epoch-K.laz, displacement-K-L.exr,
    /// truth.json.
    #[arg(short, long)]
    output: PathBuf,
    /// Epochs (surveys of the same seabed).
    #[arg(long, default_value_t = 2)]
    epochs: usize,
    /// Points per epoch the survey plan aims at.
    #[arg(long, default_value_t = 200_000)]
    points: usize,
    /// Seed of every random choice.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Point-file format.
    #[arg(long, value_enum, default_value_t = FormatArg::Laz)]
    format: FormatArg,
    /// Surveyed rectangle, metres: WIDTHxHEIGHT.
    #[arg(long, default_value = "1500x1000", value_parser = pair('x'))]
    extent: [f64; 2],
    /// Migration per year (between epochs, without --dates), metres: MIN,MAX.
    #[arg(long, default_value = "3,20", value_parser = pair(','))]
    migration: [f64; 2],
    /// Wavelengths the large dunes draw from, metres: MIN,MAX.
    #[arg(long, default_value = "250,1000", value_parser = pair(','))]
    wavelength: [f64; 2],
    /// The most a train's migration turns away from its crest normal, degrees.
    #[arg(long, default_value_t = 35.0)]
    obliquity: f64,
    /// Depth noise at nadir in 50 m of water, metres (standard deviation).
    #[arg(long, default_value_t = 0.05)]
    sigma: f64,
    /// Fraction of points that are spikes.
    #[arg(long, default_value_t = 5e-4)]
    spikes: f64,
    /// Survey lines left out entirely.
    #[arg(long, default_value_t = 0)]
    missing_lines: usize,
    /// Survey lines with a stretch left out.
    #[arg(long, default_value_t = 1)]
    partial_lines: usize,
    /// Circular holes in the coverage.
    #[arg(long, default_value_t = 2)]
    holes: usize,
    /// Coordinate reference system (a projected CRS as EPSG:N).
    #[arg(long, default_value = "EPSG:32630")]
    crs: String,
    /// Absolute coordinates of the extent's lower-left corner: EASTING,NORTHING.
    #[arg(long, default_value = "360000,5362000", value_parser = pair(','))]
    origin: [f64; 2],
    /// Cell size of the true displacement fields, metres.
    #[arg(long, default_value_t = 10.0)]
    truth_cell: f64,
    /// Survey dates, YYYY-MM-DD, comma-separated, one per epoch: written into the LAS
    /// headers; the dunes move by their migration per year between them.
    #[arg(long, value_delimiter = ',')]
    dates: Vec<String>,
}

/// A parser of two numbers separated by `sep`.
fn pair(sep: char) -> impl Fn(&str) -> Result<[f64; 2], String> + Clone {
    move |s: &str| {
        let bad = || format!("expected two numbers separated by `{sep}`, found `{s}`");
        let (a, b) = s.split_once(sep).ok_or_else(bad)?;
        let a = a.trim().parse::<f64>().map_err(|_| bad())?;
        let b = b.trim().parse::<f64>().map_err(|_| bad())?;
        Ok([a, b])
    }
}

pub fn run(args: SynthArgs) -> Result<ExitCode, CliError> {
    let defaults = SynthSpec::default();
    let spec = SynthSpec {
        seed: args.seed,
        extent: args.extent,
        points: args.points,
        epochs: args.epochs,
        migration: args.migration,
        large_wavelength: args.wavelength,
        obliquity: args.obliquity,
        noise_sigma: args.sigma,
        spike_fraction: args.spikes,
        gaps: synth::GapSpec {
            missing_lines: args.missing_lines,
            partial_lines: args.partial_lines,
            holes: args.holes,
            ..defaults.gaps.clone()
        },
        crs: args.crs,
        origin: args.origin,
        truth_cell: args.truth_cell,
        dates: args.dates,
        ..defaults
    };
    let format = match args.format {
        FormatArg::Laz => Format::Laz,
        FormatArg::Xyz => Format::Xyz,
    };
    let survey = synth::generate(&spec)?;
    let files = synth::write_survey(&survey, &args.output, format)?;
    for (e, epoch) in survey.epochs.iter().enumerate() {
        println!(
            "wrote {} ({} points, {} spikes, {} lines)",
            files[e].display(),
            epoch.cloud.len(),
            epoch.spikes(),
            epoch.plan.lines.len()
        );
    }
    for f in &files[survey.epochs.len()..] {
        println!("wrote {}", f.display());
    }
    Ok(ExitCode::SUCCESS)
}
