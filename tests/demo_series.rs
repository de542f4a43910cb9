//! `dunetess demo --series`: four dated epochs of the demo's dune field through the
//! whole pipeline, the migration rates and the tracked crests checked against the
//! synth's truth (docs/workflow.md, "The time series").
//!
//! The goals: rates within 10 % of the true speed at 90 % or more of the nodes that give
//! one (full rates and across-crest rates, each), across-crest rates at half the truth
//! nodes or more; crest ids kept for 90 % or more of the crest length the truth
//! associates from epoch to epoch, and an id holding one true crest per train for 90 %
//! or more of the crest length.

use std::path::PathBuf;

use dunetess::workflow::demo::{Variant, run_variant};

#[test]
fn the_series_demo_gives_rates_and_crest_ids_the_truth_confirms() {
    let out = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("demo-series");
    let _ = std::fs::remove_dir_all(&out);
    let outcome = run_variant(&out, Variant::Series, &mut |_| {}).unwrap();
    let rates = outcome.rates.expect("four dated epochs give rates");
    let crests = outcome.crests.expect("and tracked crests");
    // Every goal is checked before failing, so a report names all that are missed.
    let mut missed = Vec::new();
    let mut goal = |ok: bool, what: String| {
        if !ok {
            missed.push(what);
        }
    };
    goal(
        rates.full_share() >= 0.9,
        format!(
            "full rates within 10 %: {:.3} of {}",
            rates.full_share(),
            rates.full.0
        ),
    );
    goal(
        rates.full.0 >= 100,
        format!("only {} full rates", rates.full.0),
    );
    goal(
        rates.across_share() >= 0.9,
        format!(
            "across-crest rates within 10 %: {:.3} of {}",
            rates.across_share(),
            rates.across.0
        ),
    );
    goal(
        rates.across.0 as f64 >= 0.5 * rates.truth_nodes as f64,
        format!(
            "across-crest rates at {} of {} truth nodes",
            rates.across.0, rates.truth_nodes
        ),
    );
    goal(
        crests.kept_share() >= 0.9,
        format!(
            "crest ids kept for {:.3} of the associated length",
            crests.kept_share()
        ),
    );
    goal(
        crests.pure_share() >= 0.9,
        format!(
            "one true crest per id for {:.3} of the length",
            crests.pure_share()
        ),
    );
    goal(
        crests.associated_m >= 0.8 * crests.total_m,
        format!(
            "the truth associates {:.0} of {:.0} m of crest",
            crests.associated_m, crests.total_m
        ),
    );
    assert!(missed.is_empty(), "goals missed: {missed:#?}");
    // The files a user reads.
    for f in [
        "rate.exr",
        "rate.json",
        "crests.geojson",
        "crest-migration.png",
        "crests.png",
    ] {
        assert!(out.join("pipeline").join(f).is_file(), "no {f}");
    }
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(report.contains("## Migration rates against the truth"));
    assert!(report.contains("## Tracked crests against the truth"));
}
