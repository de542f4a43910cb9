//! `dunetess figures`: regenerates the documentation's figures, so the docs never drift
//! from the code.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;

use super::CliError;

#[derive(Debug, Args)]
pub struct FiguresArgs {
    /// Folder to write into (created if missing).
    #[arg(long, default_value = "docs/figures")]
    out: PathBuf,
}

pub fn run(args: FiguresArgs) -> Result<ExitCode, CliError> {
    std::fs::create_dir_all(&args.out).map_err(|source| CliError::Io {
        path: args.out.clone(),
        source,
    })?;
    for path in crate::figures::write_all(&args.out)? {
        println!("wrote {}", path.display());
    }
    Ok(ExitCode::SUCCESS)
}
