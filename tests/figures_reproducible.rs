//! `dunetess figures` reproduces `docs/figures/` byte for byte.
//!
//! The committed figures are the documentation's pictures of what the code does; this
//! test redraws every one of them and fails, naming the files, when a committed figure
//! differs from what the code draws, is no longer drawn, or is drawn but not committed.
//! It runs the figures on a rayon pool of its own size, so that it also catches bytes
//! that depend on the thread count (the committed ones were drawn by the binary on the
//! global pool, as many threads as cores). The charts of timings are drawn from the
//! committed CSV files in `docs/`, so nothing here depends on how fast the machine is.

use std::collections::BTreeSet;
use std::fs;
use std::path::{Path, PathBuf};

/// A thread count the committed figures are unlikely to have been drawn with (the
/// project's machines have two cores), so that bytes depending on it show as a
/// difference.
const THREADS: usize = 3;

fn names(dir: &Path) -> BTreeSet<String> {
    fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect()
}

#[test]
fn figures_are_the_committed_bytes() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let docs = root.join("docs");
    let committed_dir = docs.join("figures");
    let out = std::env::temp_dir().join(format!("dunetess-figures-{}", std::process::id()));
    let _ = fs::remove_dir_all(&out);

    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(THREADS)
        .build()
        .unwrap();
    let written = pool
        .install(|| dunetess::figures::write_all(&out, &docs))
        .unwrap();

    let drawn = names(&out);
    // Every written path is in the folder, and nothing else is (no temporary files).
    let reported: BTreeSet<String> = written
        .iter()
        .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    assert_eq!(
        drawn,
        reported,
        "files in {} besides the figures",
        out.display()
    );

    let committed: BTreeSet<String> = names(&committed_dir)
        .into_iter()
        .filter(|n| n.ends_with(".png"))
        .collect();
    let missing: Vec<&String> = committed.difference(&drawn).collect();
    let uncommitted: Vec<&String> = drawn.difference(&committed).collect();
    let differing: Vec<&String> = committed
        .intersection(&drawn)
        .filter(|n| fs::read(committed_dir.join(n)).unwrap() != fs::read(out.join(n)).unwrap())
        .collect();
    let ok = missing.is_empty() && uncommitted.is_empty() && differing.is_empty();
    if ok {
        let _ = fs::remove_dir_all(&out);
    }
    assert!(
        ok,
        "docs/figures does not match the code (drawn into {}):\n  \
         differ: {differing:?}\n  committed but not drawn: {missing:?}\n  \
         drawn but not committed: {uncommitted:?}\n\
         Redraw with `cargo run --release -- figures`, delete the figures no longer drawn \
         and commit them with the change that moved them (a chart is not drawn when its \
         CSV in docs/ is missing).",
        out.display()
    );
}
