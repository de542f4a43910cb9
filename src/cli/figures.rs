//! `dunetess figures`: regenerates the documentation's figures, so the docs never drift
//! from the code.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;

use super::CliError;

#[derive(Debug, Args)]
pub struct FiguresArgs {
    /// Folder to write into (created if missing).
    #[arg(
        short = 'o',
        long = "output",
        visible_alias = "out",
        default_value = "docs/figures"
    )]
    out: PathBuf,
    /// Folder with the benchmarks' CSV files that the charts of timings are drawn from
    /// (glyph-lod-tradeoff.csv, lr-refine-sweep.csv, surface-tradeoff.csv,
    /// surface-tradeoff-lidar.csv, terrain-models.csv,
    /// correlation-compare.csv); a chart whose file is missing is left out.
    #[arg(long, default_value = "docs")]
    data: PathBuf,
}

pub fn run(args: FiguresArgs) -> Result<ExitCode, CliError> {
    std::fs::create_dir_all(&args.out).map_err(|source| CliError::Io {
        path: args.out.clone(),
        source,
    })?;
    for path in crate::figures::write_all(&args.out, &args.data)? {
        println!("wrote {}", path.display());
    }
    for source in crate::figures::CHART_SOURCES {
        let csv = args.data.join(source.csv);
        if !csv.exists() {
            eprintln!(
                "note: {} not drawn: no {} (written by `{}`)",
                source.chart,
                csv.display(),
                source.command
            );
        }
    }
    Ok(ExitCode::SUCCESS)
}
