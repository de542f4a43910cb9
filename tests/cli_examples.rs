//! Every subcommand's `--help` has an example, and every example runs: on the
//! repository's data (golden/, tests/data/, benches/scenes/, docs/), in a scratch folder
//! where the examples' outputs (`out/...`) feed the examples of later subcommands, as a
//! user following them in that order would.
//!
//! Examples that need OpenGL (`gpu`, `check`, `tess --gpu`, `tess check`) run where
//! there is one and skip loudly where there is not, unless `DUNETESS_REQUIRE_GL=1`
//! makes that a failure. The `lr` subcommand and its own subcommands (`lr dunes
//! --help`...) are read alike.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::Command;

mod view_support;

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn dunetess(dir: &Path, args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_dunetess"))
        .current_dir(dir)
        .args(args)
        .output()
        .expect("dunetess runs")
}

/// The names under `Commands:` of a `--help` text.
fn subcommands(help: &str) -> Vec<String> {
    help.lines()
        .skip_while(|l| !l.starts_with("Commands:"))
        .skip(1)
        .take_while(|l| l.starts_with("  "))
        .filter_map(|l| l.split_whitespace().next())
        .filter(|n| *n != "help")
        .map(String::from)
        .collect()
}

/// The command lines of a `--help` text's `Example:` / `Examples:` section (the header
/// may carry the first example on its own line).
fn examples(help: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut inside = false;
    for line in help.lines() {
        let t = line.trim();
        if let Some(rest) = t
            .strip_prefix("Examples:")
            .or_else(|| t.strip_prefix("Example:"))
        {
            inside = true;
            if rest.trim().starts_with("dunetess ") {
                out.push(rest.trim().to_string());
            }
        } else if inside && t.starts_with("dunetess ") {
            out.push(t.to_string());
        } else if inside && !t.is_empty() && !line.starts_with("  ") {
            inside = false;
        }
    }
    out
}

/// The order a user runs the subcommands in, so that each example finds what an
/// earlier one wrote (the survey before its fit, the fit before its grid, the
/// pipeline's DEMs before `correlate`, the oracle's image before `compare`).
const ORDER: &[&str] = &[
    "synth",
    "lr",
    "fit",
    "trim",
    "grid",
    "tiles",
    "pipeline",
    "correlate",
    "render",
    "gpu",
    "pick",
    "compare",
    "check",
    "tess",
    "bench",
    "figures",
    "demo",
    "view",
];

/// Runs a `view` example as a server: on a free port instead of the one it names, it
/// must print its address, serve its scene list and a frame of the first scene, and
/// stop cleanly on SIGINT.
fn serves(dir: &Path, words: &[&str], example: &str) {
    let mut args: Vec<&str> = Vec::new();
    let mut it = words.iter();
    while let Some(w) = it.next() {
        if *w == "--port" {
            it.next();
        } else {
            args.push(w);
        }
    }
    args.extend(["--port", "0"]);
    let viewer = view_support::Viewer::spawn(dir, &args);
    let scenes = viewer.get("api/scenes").json();
    let first = scenes["scenes"][0]["name"].as_str().expect("a scene");
    let frame = viewer.get(&format!("frame?scene={first}"));
    assert_eq!(
        frame.content_type,
        "image/png",
        "`{example}`: {}",
        frame.text()
    );
    let (status, rest) = viewer.stop();
    assert!(
        status.success() && rest.contains("stopped"),
        "`{example}`: {status} {rest}"
    );
}

/// Whether an example needs OpenGL to run at all.
fn needs_gl(example: &str) -> bool {
    let words: Vec<&str> = example.split_whitespace().collect();
    matches!(words.get(1), Some(&"gpu") | Some(&"check"))
        || words.contains(&"--gpu")
        || words.get(1..3) == Some(&["tess", "check"])
}

/// A scratch folder with the repository's data beside it: `golden`, `tests`, `benches`
/// linked, `docs` a folder of links to the documentation's data files (not its figures,
/// which `dunetess figures` would write into).
fn scratch() -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("cli_examples");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("docs")).expect("scratch folder");
    for name in ["golden", "tests", "benches"] {
        std::os::unix::fs::symlink(repo().join(name), dir.join(name)).expect("link");
    }
    for entry in std::fs::read_dir(repo().join("docs")).expect("docs/") {
        let path = entry.expect("entry").path();
        if path.is_file() {
            std::os::unix::fs::symlink(&path, dir.join("docs").join(path.file_name().unwrap()))
                .expect("link");
        }
    }
    dir
}

/// The `--help` of `path` (`["lr", "dunes"]`) and of every subcommand below it.
fn helps(dir: &Path, path: Vec<String>, out: &mut Vec<(Vec<String>, String)>) {
    let mut args: Vec<&str> = path.iter().map(String::as_str).collect();
    args.push("--help");
    let o = dunetess(dir, &args);
    assert!(o.status.success(), "dunetess {} failed", args.join(" "));
    let text = String::from_utf8(o.stdout).expect("UTF-8 help");
    for sub in subcommands(&text) {
        let mut p = path.clone();
        p.push(sub);
        helps(dir, p, out);
    }
    out.push((path, text));
}

#[test]
fn the_section_parser_reads_examples_and_stops_after_them() {
    let help = "Usage: x\n\nExamples:\n  dunetess a b\n  dunetess c\n\nExit status: 0\n  dunetess not-an-example\n";
    assert_eq!(examples(help), vec!["dunetess a b", "dunetess c"]);
    assert_eq!(
        examples("Example: dunetess lr eval x.lr"),
        vec!["dunetess lr eval x.lr"]
    );
    assert!(examples("Usage: x\n  dunetess y\n").is_empty());
    let commands = "Commands:\n  lr     LR things\n  help   Print this\n\nOptions:\n";
    assert_eq!(subcommands(commands), vec!["lr"]);
    assert!(needs_gl("dunetess tess check --cases 5"));
    assert!(needs_gl("dunetess tess --outer 2,2 --gpu"));
    assert!(!needs_gl("dunetess tess --outer 2,2"));
}

#[test]
fn every_subcommand_has_an_example_and_every_example_runs() {
    let dir = scratch();
    let mut all = Vec::new();
    helps(&dir, Vec::new(), &mut all);
    let top: Vec<String> = subcommands(&all.last().expect("the top-level help").1);
    assert!(top.len() >= 15, "only {} subcommands: {top:?}", top.len());
    // Every subcommand (the top-level help aside) names at least one example, and
    // every top-level subcommand has its place in the run order.
    let mut missing = Vec::new();
    for (path, text) in &all {
        if !path.is_empty() && examples(text).is_empty() {
            // A subcommand of `lr` whose example is in `lr --help` counts as covered.
            let parent = all.iter().find(|(p, _)| p.len() == 1 && p[0] == path[0]);
            let covered = path.len() > 1
                && parent.is_some_and(|(_, t)| {
                    examples(t)
                        .iter()
                        .any(|e| e.starts_with(&format!("dunetess {}", path.join(" "))))
                });
            if !covered {
                missing.push(path.join(" "));
            }
        }
    }
    assert!(missing.is_empty(), "no example in --help of: {missing:?}");
    for t in &top {
        assert!(ORDER.contains(&t.as_str()), "`{t}` has no place in ORDER");
    }

    let gl = dunetess::gpu::context_or_skip("cli_examples (the OpenGL examples)").is_some();
    let mut ran = BTreeSet::new();
    let mut skipped = Vec::new();
    for sub in ORDER {
        for (path, text) in all
            .iter()
            .filter(|(p, _)| p.first().map(String::as_str) == Some(sub))
        {
            for example in examples(text) {
                if !ran.insert(example.clone()) {
                    continue;
                }
                if needs_gl(&example) && !gl {
                    skipped.push(example);
                    continue;
                }
                let words: Vec<&str> = example.split_whitespace().skip(1).collect();
                if words.first() == Some(&"view") {
                    serves(&dir, &words, &example);
                    continue;
                }
                let o = dunetess(&dir, &words);
                assert!(
                    o.status.success(),
                    "`{example}` (from `dunetess {} --help`) failed, status {}:\n{}\n{}",
                    path.join(" "),
                    o.status,
                    String::from_utf8_lossy(&o.stdout),
                    String::from_utf8_lossy(&o.stderr)
                );
            }
        }
    }
    if !skipped.is_empty() {
        dunetess::gpu::say_loudly(&format!(
            "NOT RUN (no OpenGL): {} examples:\n{}",
            skipped.len(),
            skipped.join("\n")
        ));
    }
    assert!(ran.len() >= 30, "only {} examples found", ran.len());
    if gl {
        // `check --all --report` measured every golden scene and named the device.
        let report: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(dir.join("out/check/gpu.json")).expect("the report"),
        )
        .expect("JSON");
        let scenes = std::fs::read_dir(repo().join("golden/scenes"))
            .expect("golden/scenes")
            .filter(|e| {
                e.as_ref()
                    .is_ok_and(|e| e.path().extension().is_some_and(|x| x == "toml"))
            })
            .count();
        assert_eq!(report["scenes"].as_array().map(Vec::len), Some(scenes));
        assert!(
            report["device"]["renderer"]
                .as_str()
                .is_some_and(|r| !r.is_empty())
        );
        for entry in report["scenes"].as_array().expect("scenes") {
            assert!(
                entry["images"]["exact"]["total"].as_u64() > Some(0),
                "{entry}"
            );
            assert!(
                entry["beyond_tolerance"]
                    .as_array()
                    .is_some_and(Vec::is_empty),
                "{entry}"
            );
        }
        assert_eq!(report["summary"]["beyond_tolerance_or_failed"], 0);
    }
    println!(
        "{} examples ran, {} skipped without OpenGL",
        ran.len() - skipped.len(),
        skipped.len()
    );
}

/// `dunetess lr refine` rewrites a fitted surface with its origin and CRS lines: the
/// later steps (grid, trim, the points layer) read the georeferencing from the file.
#[test]
fn lr_refine_keeps_a_fitted_surfaces_origin_and_crs() {
    use dunetess::terrain::georef::{Georef, read_lr, write_lr};
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("cli_lr_refine");
    std::fs::create_dir_all(&dir).expect("folder");
    let text = std::fs::read_to_string(repo().join("golden/surfaces/dunes.lr")).expect("dunes");
    let (surface, _) = read_lr(&text).expect("an .lr file");
    let georef = Georef {
        origin: [472_000.5, 6_150_000.25, -31.5],
        crs: Some("EPSG:25832".into()),
    };
    std::fs::write(dir.join("fitted.lr"), write_lr(&surface, &georef)).expect("written");
    let o = dunetess(
        &dir,
        &[
            "lr",
            "refine",
            "fitted.lr",
            "--elements",
            "0,5",
            "-o",
            "refined.lr",
        ],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (refined, kept) =
        read_lr(&std::fs::read_to_string(dir.join("refined.lr")).expect("refined")).expect("lr");
    assert!(refined.num_elements() > surface.num_elements());
    assert_eq!(kept, georef);
}

/// `--uv 0.5,abc,0.3` is an error, not the point (0.5, 0.3).
#[test]
fn lr_eval_refuses_a_point_with_a_bad_entry() {
    let o = dunetess(
        &repo(),
        &[
            "lr",
            "eval",
            "golden/surfaces/dunes.lr",
            "--uv",
            "100,abc,75",
        ],
    );
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("--uv 100,abc,75: expected U,V"), "{err}");
}
