//! `dunetess demo`: the whole workflow on the embedded synthetic survey, checked against
//! its known migration and, where OpenGL opens, on both render paths
//! ([`crate::workflow::demo`]).

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;

use super::CliError;

#[derive(Debug, Args)]
pub struct DemoArgs {
    /// Folder to write into (created if missing).
    #[arg(
        short = 'o',
        long = "output",
        visible_alias = "out",
        default_value = "out"
    )]
    out: PathBuf,
    /// Run the time-series variant: four dated epochs, migration rates and tracked
    /// crests checked against the truth.
    #[arg(long)]
    series: bool,
}

pub fn run(args: DemoArgs) -> Result<ExitCode, CliError> {
    println!("dunetess demo");
    let variant = if args.series {
        crate::workflow::demo::Variant::Series
    } else {
        crate::workflow::demo::Variant::Pair
    };
    let outcome =
        crate::workflow::demo::run_variant(&args.out, variant, &mut |line| println!("  {line}"))?;
    for t in &outcome.truth {
        println!(
            "  displacement {} to {} against the truth: RMS {:.3} m, {:.2}% of valid nodes more than 1 px off, {} of {} nodes valid",
            t.interval.0,
            t.interval.1,
            t.rms_m,
            100.0 * t.beyond_1px,
            t.valid,
            t.truth_nodes
        );
    }
    if let Some(r) = &outcome.rates {
        println!(
            "  rates against the truth: {:.1}% of {} full rates and {:.1}% of {} across-crest rates within {:.0}% of the true speed",
            100.0 * r.full_share(),
            r.full.0,
            100.0 * r.across_share(),
            r.across.0,
            100.0 * crate::workflow::demo::RATE_TOLERANCE
        );
    }
    if let Some(c) = &outcome.crests {
        println!(
            "  tracked crests against the truth: ids kept for {:.1}% of the crest length the truth associates, one true crest per id for {:.1}%",
            100.0 * c.kept_share(),
            100.0 * c.pure_share()
        );
    }
    println!("wrote {}", outcome.report.display());
    println!("explore it: {}", crate::view::command_for(&args.out));
    Ok(ExitCode::SUCCESS)
}
