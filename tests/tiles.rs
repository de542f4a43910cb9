//! Tiled surveys end to end: a 3 x 3 tiled synthetic survey planned, fitted in a local
//! loop, stitched, gridded; the continuity, accuracy and no-seam checks; the same bytes
//! for any thread count and under Slurm; reruns, damage and bad input.
//!
//! The Slurm test needs `sbatch` and a running cluster (`.ci/run` starts one and sets
//! `DUNETESS_REQUIRE_SLURM=1`, which turns a missing one into a failure); elsewhere it
//! skips, loudly.

use std::collections::BTreeMap;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

use dunetess::lr::{Evaluator, LrSurface};
use dunetess::terrain::fit::{FitOptions, fit};
use dunetess::terrain::georef::read_lr;
use dunetess::terrain::read_points;
use dunetess::terrain::synth::{Format, SynthSpec, generate, write_survey};
use dunetess::tiles::fit::{Outcome, TileState, fit_all, fit_tile, status};
use dunetess::tiles::grid::{Source, tiled_dem};
use dunetess::tiles::stitch::{Continuity, StitchReport, stitch, stitch_surfaces};
use dunetess::tiles::{FitSettings, Plan, PlanOptions, TileId, TilesError, plan};

const TILE: f64 = 200.0;
const TOLERANCE: f64 = 0.15;

/// 600 x 600 m from a grid corner: exactly 3 x 3 tiles of 200 m; noise 0.05 m, so the
/// tolerance is three sigmas.
fn spec() -> SynthSpec {
    serde_json::from_str(
        r#"{"seed": 4, "extent": [600.0, 600.0], "points": 60000, "epochs": 1,
            "large_trains": 2, "small_trains": 1,
            "gaps": {"missing_lines": 0, "partial_lines": 0, "holes": 0}}"#,
    )
    .unwrap()
}

fn options() -> PlanOptions {
    PlanOptions {
        tile_size: TILE,
        overlap: None,
        classes: None,
        fit: FitSettings {
            tolerance: TOLERANCE,
            ..FitSettings::default()
        },
    }
}

fn base() -> PathBuf {
    PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("tiles")
}

/// The survey, and its tiles planned, fitted in a local loop and stitched C1, once.
fn fitted() -> &'static (PathBuf, PathBuf, Plan, StitchReport) {
    static DONE: OnceLock<(PathBuf, PathBuf, Plan, StitchReport)> = OnceLock::new();
    DONE.get_or_init(|| {
        let _ = std::fs::remove_dir_all(base());
        let files = write_survey(
            &generate(&spec()).unwrap(),
            &base().join("survey"),
            Format::Laz,
        )
        .unwrap();
        let survey = files
            .into_iter()
            .find(|p| p.extension().is_some_and(|e| e == "laz"))
            .unwrap();
        let dir = base().join("loop");
        let p = plan(std::slice::from_ref(&survey), &options(), &dir).unwrap();
        fit_all(&dir, &p, |_, _, _| {}).unwrap();
        let r = stitch(&dir, &p, Continuity::C1).unwrap();
        (survey, dir, p, r)
    })
}

fn surfaces(dir: &Path, sub: &str) -> BTreeMap<String, LrSurface> {
    let mut out = BTreeMap::new();
    for e in std::fs::read_dir(dir.join(sub)).unwrap() {
        let path = e.unwrap().path();
        if path.extension().is_some_and(|x| x == "lr") {
            let (s, _) = read_lr(&std::fs::read_to_string(&path).unwrap()).unwrap();
            out.insert(path.file_stem().unwrap().to_string_lossy().into_owned(), s);
        }
    }
    out
}

/// The largest jumps in height and gradient at 1,000 points along every shared border,
/// measured here from the files (not taken from the report).
fn jumps(dir: &Path, sub: &str, p: &Plan) -> Vec<(String, f64, f64)> {
    jumps_of(&surfaces(dir, sub), p)
}

fn jumps_of(s: &BTreeMap<String, LrSurface>, p: &Plan) -> Vec<(String, f64, f64)> {
    let mut out = Vec::new();
    for t in &p.tiles {
        for (d, n) in [(0, (1, 0)), (1, (0, 1))] {
            let other = format!("{}_{}", t.id.i + n.0, t.id.j + n.1);
            let (Some(a), Some(b)) = (s.get(&t.id.name()), s.get(&other)) else {
                continue;
            };
            let (ea, eb) = (Evaluator::new(a).unwrap(), Evaluator::new(b).unwrap());
            let sq = p.grid.local_square(t.id);
            let at = if d == 0 { sq[1] } else { sq[3] };
            let (o0, o1) = if d == 0 {
                (sq[2], sq[3])
            } else {
                (sq[0], sq[1])
            };
            let (mut h, mut g) = (0.0f64, 0.0f64);
            let (mut va, mut vb) = ([0.0; 3], [0.0; 3]);
            for k in 0..1000 {
                let tt = o0 + (k as f64 + 0.5) / 1000.0 * (o1 - o0);
                let (u, v) = if d == 0 { (at, tt) } else { (tt, at) };
                assert!(ea.evaluate_into(u, v, 1, &mut va) && eb.evaluate_into(u, v, 1, &mut vb));
                h = h.max((va[0] - vb[0]).abs());
                g = g.max((va[1] - vb[1]).abs()).max((va[2] - vb[2]).abs());
            }
            out.push((format!("{} | {other}", t.id.name()), h, g));
        }
    }
    out
}

#[test]
fn stitched_tiles_agree_along_every_border_in_height_and_gradient() {
    let (_, dir, p, r) = fitted();
    assert_eq!(p.tiles.len(), 9, "a 3 x 3 tile set");
    let range = r.height_range[1] - r.height_range[0];
    assert!(range > 5.0, "dunes make a height range: {range}");
    let before = jumps(dir, "fit", p);
    let after = jumps(dir, "stitched", p);
    assert_eq!(after.len(), 12, "twelve shared borders in 3 x 3 tiles");
    // Unstitched, the tiles disagree well beyond rounding: the check can see a seam.
    assert!(before.iter().any(|(_, h, _)| *h > 1e-3), "{before:?}");
    for (b, h, g) in &after {
        assert!(*h <= 1e-9 * range, "{b}: height jump {h:e} (range {range})");
        assert!(*g <= 1e-9, "{b}: gradient jump {g:e}");
    }
    for t in &r.tiles {
        let drop = t.within_before - t.within_after;
        assert!(
            drop <= 0.01,
            "{}: the share within tolerance drops {drop}",
            t.tile
        );
        assert!(
            t.within_before > 0.9,
            "{}: the fit itself: {}",
            t.tile,
            t.within_before
        );
    }
}

#[test]
fn a_corner_of_three_tiles_is_joined_too() {
    // Without the north-east tile, the grid point it would share with three others is
    // a corner of three: the borders alone leave it inconsistent.
    let (_, dir, p, _) = fitted();
    let mut tiles: BTreeMap<TileId, LrSurface> = surfaces(dir, "fit")
        .into_iter()
        .map(|(name, s)| {
            let (i, j) = name.split_once('_').unwrap();
            (
                TileId {
                    i: i.parse().unwrap(),
                    j: j.parse().unwrap(),
                },
                s,
            )
        })
        .collect();
    let last = *tiles.keys().max_by_key(|t| (t.i + t.j, t.i)).unwrap();
    tiles.remove(&last);
    let corners = stitch_surfaces(&p.grid, &mut tiles, Continuity::C1).unwrap();
    assert!(corners > 0);
    let named = tiles.into_iter().map(|(t, s)| (t.name(), s)).collect();
    let after = jumps_of(&named, p);
    assert_eq!(
        after.len(),
        10,
        "twelve borders less the missing tile's two"
    );
    for (b, h, g) in &after {
        assert!(*h <= 1e-9 * 10.0, "{b}: height jump {h:e}");
        assert!(*g <= 1e-9, "{b}: gradient jump {g:e}");
    }
}

#[test]
fn c0_joins_the_heights_and_leaves_the_gradients() {
    let (_, dir, p, _) = fitted();
    let c0 = base().join("c0");
    copy_dir(dir, &c0);
    stitch(&c0, p, Continuity::C0).unwrap();
    let after = jumps(&c0, "stitched", p);
    let range = 10.0;
    assert!(
        after.iter().all(|(_, h, _)| *h <= 1e-9 * range),
        "{after:?}"
    );
    assert!(after.iter().any(|(_, _, g)| *g > 1e-4), "{after:?}");
}

fn copy_dir(from: &Path, to: &Path) {
    let _ = std::fs::remove_dir_all(to);
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        let target = to.join(e.file_name());
        if e.file_type().unwrap().is_dir() {
            copy_dir(&e.path(), &target);
        } else {
            std::fs::copy(e.path(), target).unwrap();
        }
    }
}

/// Every file under `dir/sub`, by name.
fn bytes_of(dir: &Path, sub: &str) -> BTreeMap<String, Vec<u8>> {
    let mut out = BTreeMap::new();
    for e in std::fs::read_dir(dir.join(sub)).unwrap() {
        let path = e.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        if name.ends_with(".lr") || name.ends_with(".json") {
            out.insert(name, std::fs::read(&path).unwrap());
        }
    }
    out
}

#[test]
fn one_thread_and_many_give_the_same_bytes() {
    let (survey, dir, _, _) = fitted();
    let one = base().join("one-thread");
    let _ = std::fs::remove_dir_all(&one);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    pool.install(|| {
        let p = plan(std::slice::from_ref(survey), &options(), &one).unwrap();
        fit_all(&one, &p, |_, _, _| {}).unwrap();
        stitch(&one, &p, Continuity::C1).unwrap();
    });
    assert_eq!(
        std::fs::read(one.join("plan.json")).unwrap(),
        std::fs::read(dir.join("plan.json")).unwrap()
    );
    for sub in ["points", "fit", "stitched"] {
        let (a, b) = (bytes_of(&one, sub), bytes_of(dir, sub));
        assert_eq!(
            a.keys().collect::<Vec<_>>(),
            b.keys().collect::<Vec<_>>(),
            "{sub}"
        );
        for (name, bytes) in &a {
            assert!(
                bytes == &b[name],
                "{sub}/{name} differs between 1 and many threads"
            );
        }
    }
}

#[test]
fn a_rerun_does_nothing_and_a_damaged_surface_is_named_and_refitted() {
    let (_, dir, p, _) = fitted();
    let d = base().join("damage");
    copy_dir(dir, &d);
    assert_eq!(fit_tile(&d, p, 4).unwrap(), Outcome::Unchanged);
    let victim = p.tiles[4].id.name();
    let lr = d.join("fit").join(format!("{victim}.lr"));
    let mut text = std::fs::read_to_string(&lr).unwrap();
    text = text.replacen('1', "2", 1);
    std::fs::write(&lr, text).unwrap();
    let states = status(&d, p);
    match &states[4].2 {
        TileState::Failed(why) => assert!(why.contains("damaged"), "{why}"),
        s => panic!("a damaged surface reads as {s:?}"),
    }
    assert!(states.iter().filter(|s| s.2 == TileState::Done).count() == 8);
    match stitch(&d, p, Continuity::C1) {
        Err(TilesError::Unfinished(t)) => assert_eq!(t[0].0, p.tiles[4].id),
        r => panic!("stitching a damaged set: {r:?}"),
    }
    assert_eq!(fit_tile(&d, p, 4).unwrap(), Outcome::Fitted);
    stitch(&d, p, Continuity::C1).unwrap();
    assert_eq!(bytes_of(&d, "stitched"), bytes_of(dir, "stitched"));
}

#[test]
fn bad_input_gets_a_clear_error_and_leaves_nothing() {
    let (survey, dir, p, _) = fitted();
    // A tile size that makes a million tiles.
    let tiny = base().join("tiny");
    let _ = std::fs::remove_dir_all(&tiny);
    let o = PlanOptions {
        tile_size: 0.5,
        ..options()
    };
    let e = plan(std::slice::from_ref(survey), &o, &tiny).unwrap_err();
    assert!(matches!(e, TilesError::TooManyTiles { .. }), "{e}");
    assert!(e.to_string().contains("--tile-size 0.5"), "{e}");
    assert!(!tiny.exists(), "nothing is written for a refused plan");
    // A tile file from another survey (here: the neighbour's) is refused by its digest.
    let other = base().join("other");
    copy_dir(dir, &other);
    std::fs::remove_dir_all(other.join("fit")).unwrap();
    std::fs::copy(other.join(&p.tiles[1].file), other.join(&p.tiles[0].file)).unwrap();
    let e = fit_tile(&other, p, 0).unwrap_err();
    assert!(matches!(e, TilesError::Mismatch { .. }), "{e}");
    assert!(e.to_string().contains(&p.tiles[0].file), "{e}");
    assert!(
        !other
            .join("fit")
            .join(format!("{}.lr", p.tiles[0].id.name()))
            .exists()
    );
    assert!(matches!(&status(&other, p)[0].2, TileState::Failed(w) if w.contains("digest")));
    // A missing tile file names itself.
    std::fs::remove_file(other.join(&p.tiles[2].file)).unwrap();
    let e = fit_tile(&other, p, 2).unwrap_err();
    assert!(e.to_string().contains(&p.tiles[2].file), "{e}");
    // No such tile.
    let e = fit_tile(&other, p, 99).unwrap_err();
    assert!(e.to_string().contains("--index 99"), "{e}");
    // A folder without a plan.
    let e = Plan::read(&base().join("nowhere")).unwrap_err();
    assert!(e.to_string().contains("plan.json"), "{e}");
}

fn heights(dem: &dunetess::field::Dem) -> (usize, usize, Vec<f32>) {
    (dem.width(), dem.height(), dem.values().to_vec())
}

#[test]
fn the_tiled_dem_matches_one_piece_and_has_no_seam() {
    let (survey, dir, p, _) = fitted();
    let res = 2.0;
    let tiled = tiled_dem(dir, p, res, None, Source::Stitched).unwrap();
    // The same survey in one fit over the same square.
    let cloud = read_points(survey, None).unwrap().reframed(p.grid.origin);
    let whole = [0.0, 3.0 * TILE, 0.0, 3.0 * TILE];
    let one = fit(
        &cloud,
        &FitOptions {
            tolerance: TOLERANCE,
            extent: Some(whole),
            initial_elements: 24,
            ..FitOptions::default()
        },
        |_| {},
    )
    .unwrap();
    let georef = dunetess::terrain::Georef {
        origin: p.grid.origin,
        crs: p.crs.clone(),
    };
    let single = dunetess::terrain::grid::sample(&one.surface, &georef, res, None).unwrap();
    assert_eq!(tiled.geo(), single.geo());
    let (w, h, a) = heights(&tiled);
    let (_, _, b) = heights(&single);
    let d: Vec<f64> = a
        .iter()
        .zip(&b)
        .filter(|(x, y)| x.is_finite() && y.is_finite())
        .map(|(x, y)| f64::from(x - y))
        .collect();
    assert!(d.len() > w * h * 9 / 10);
    let rms = (d.iter().map(|x| x * x).sum::<f64>() / d.len() as f64).sqrt();
    assert!(rms <= TOLERANCE / 2.0, "RMS {rms} against one piece");
    // Second differences across the borders against those inside, both directions.
    let per_tile = (TILE / res) as usize;
    let (mut across, mut inside) = (Vec::new(), Vec::new());
    for r in 1..h - 1 {
        for c in 1..w - 1 {
            let z = |cc: usize, rr: usize| f64::from(a[rr * w + cc]);
            let dx = z(c - 1, r) - 2.0 * z(c, r) + z(c + 1, r);
            let dy = z(c, r - 1) - 2.0 * z(c, r) + z(c, r + 1);
            for (v, k) in [(dx, c), (dy, r)] {
                if !v.is_finite() {
                    continue;
                }
                // The cell on either side of a border centres a difference that spans it.
                if k % per_tile == 0 || k % per_tile == per_tile - 1 {
                    across.push(v.abs());
                } else {
                    inside.push(v.abs());
                }
            }
        }
    }
    let p999 = |v: &mut Vec<f64>| dunetess::numeric::percentile_of(v, 0.999).unwrap();
    let (pa, pi) = (p999(&mut across), p999(&mut inside));
    assert!(
        pa <= pi,
        "second differences across borders {pa} > inside {pi}"
    );
}

#[test]
fn the_real_survey_in_several_tiles() {
    let laz = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/norway-32-1-472-150-76.laz");
    let dir = base().join("norway");
    let _ = std::fs::remove_dir_all(&dir);
    // Two patches of lidar 700 m apart: tiles of 30 m make a few, some sharing borders.
    let o = PlanOptions {
        tile_size: 30.0,
        fit: FitSettings {
            tolerance: 0.5,
            ..FitSettings::default()
        },
        ..options()
    };
    let p = plan(&[laz], &o, &dir).unwrap();
    assert!(p.tiles.len() >= 3, "{} tiles", p.tiles.len());
    assert_eq!(p.crs.as_deref(), Some("EPSG:25832"));
    fit_all(&dir, &p, |_, _, _| {}).unwrap();
    let r = stitch(&dir, &p, Continuity::C1).unwrap();
    let range = r.height_range[1] - r.height_range[0];
    assert!(!r.borders.is_empty());
    for (b, h, g) in jumps(&dir, "stitched", &p) {
        assert!(h <= 1e-9 * range.max(1.0), "{b}: {h:e}");
        assert!(g <= 1e-9, "{b}: {g:e}");
    }
    for t in &r.tiles {
        assert!(t.within_before - t.within_after <= 0.01, "{t:?}");
    }
}

const REQUIRE_SLURM_ENV: &str = "DUNETESS_REQUIRE_SLURM";

/// Whether a Slurm cluster answers; if not, fails under `DUNETESS_REQUIRE_SLURM=1`, else
/// says loudly that the test checked nothing.
fn slurm_or_skip(test: &str) -> bool {
    let up = Command::new("sinfo")
        .args(["-h", "-o", "%T"])
        .output()
        .is_ok_and(|o| o.status.success() && !o.stdout.is_empty());
    if up {
        return true;
    }
    if std::env::var(REQUIRE_SLURM_ENV).is_ok_and(|v| v.trim() == "1") {
        panic!("{test}: Slurm is required ({REQUIRE_SLURM_ENV}=1) but `sinfo` finds no cluster");
    }
    let _ = writeln!(
        std::io::stderr(),
        "\n************************************************************\n\
         SKIPPED: no Slurm cluster (sinfo) for test '{test}'\n\
         This test checked nothing. Start one (.ci/slurm-up), or set\n\
         {REQUIRE_SLURM_ENV}=1 to make a missing Slurm fail instead of skip.\n\
         ************************************************************\n"
    );
    false
}

fn dunetess(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_dunetess"))
        .args(args)
        .output()
        .unwrap()
}

/// `dunetess tiles slurm DIR --submit --wait`, waiting at most ten minutes.
fn submit_and_wait(dir: &str) -> std::process::Output {
    dunetess(&[
        "tiles",
        "slurm",
        dir,
        "--submit",
        "--wait",
        "--wait-limit",
        "600",
    ])
}

#[test]
fn slurm_runs_the_tiles_to_the_local_loop_bytes_and_recovers_from_a_failed_task() {
    if !slurm_or_skip("slurm_runs_the_tiles_to_the_local_loop_bytes") {
        return;
    }
    let (survey, dir, p, _) = fitted();
    let s = base().join("slurm");
    let _ = std::fs::remove_dir_all(&s);
    let survey = survey.to_str().unwrap();
    let s_str = s.to_str().unwrap();
    let o = dunetess(&[
        "tiles",
        "plan",
        survey,
        "--tile-size",
        "200",
        "--tolerance",
        "0.15",
        "-o",
        s_str,
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // A damaged tile: its task fails, so the stitch never runs.
    let victim = s.join(&p.tiles[5].file);
    let good = std::fs::read(&victim).unwrap();
    std::fs::write(&victim, &good[..good.len() / 2]).unwrap();
    let o = submit_and_wait(s_str);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        !o.status.success(),
        "a failed task must fail the run: {out}"
    );
    let line = out
        .lines()
        .find(|l| l.contains(&p.tiles[5].id.name()))
        .unwrap_or_default()
        .to_string();
    assert!(
        line.contains("failed"),
        "status names the failed tile: {out}"
    );
    assert!(!s.join("stitched").exists(), "no stitch of a partial set");
    // Mended, that tile alone and then the stitch complete the run.
    std::fs::write(&victim, &good).unwrap();
    let o = dunetess(&["tiles", "fit", s_str, "--index", "5"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = dunetess(&["tiles", "stitch", s_str]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for sub in ["fit", "stitched"] {
        assert_eq!(
            bytes_of(&s, sub),
            bytes_of(dir, sub),
            "{sub}: Slurm against the loop"
        );
    }
    // A clean run through Slurm from the start, stitch included.
    std::fs::remove_dir_all(s.join("fit")).unwrap();
    std::fs::remove_dir_all(s.join("stitched")).unwrap();
    let o = submit_and_wait(s_str);
    assert!(
        o.status.success(),
        "{}\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    for sub in ["fit", "stitched"] {
        assert_eq!(
            bytes_of(&s, sub),
            bytes_of(dir, sub),
            "{sub}: Slurm against the loop"
        );
    }
}
