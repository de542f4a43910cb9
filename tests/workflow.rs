//! `dunetess pipeline` (`workflow::run`) on small synthetic surveys: every stage runs and
//! writes its outputs; a second run runs nothing and leaves every output byte-identical;
//! replacing one epoch reruns exactly the stages that depend on it; bad input is an
//! error naming it, with nothing written.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use dunetess::terrain::synth::{Format, SynthSpec, generate, write_survey};
use dunetess::workflow::{WorkflowError, WorkflowOptions, run};

fn out_dir(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join("workflow")
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// A small survey of migrating dunes: 300 x 200 m, two large trains of 250 m and more,
/// about 8,000 soundings an epoch, three epochs, no holes in the coverage (on a grid of
/// 75 x 50 cells, a hole and the windows around it would leave little to correlate).
fn spec(seed: u64) -> SynthSpec {
    serde_json::from_str(&format!(
        r#"{{"seed": {seed}, "extent": [300.0, 200.0], "points": 8000, "epochs": 3,
            "migration": [3.0, 8.0], "large_trains": 2, "small_trains": 0,
            "gaps": {{"missing_lines": 0, "partial_lines": 0, "holes": 0}}}}"#
    ))
    .unwrap()
}

/// The surveys of seed 9 (written once) and, for the replacement test, epoch 2 of
/// seed 10.
fn surveys() -> &'static (Vec<PathBuf>, PathBuf) {
    static WRITTEN: OnceLock<(Vec<PathBuf>, PathBuf)> = OnceLock::new();
    WRITTEN.get_or_init(|| {
        let base = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("workflow-surveys");
        let _ = std::fs::remove_dir_all(&base);
        let a = write_survey(&generate(&spec(9)).unwrap(), &base.join("a"), Format::Laz).unwrap();
        let b = write_survey(&generate(&spec(10)).unwrap(), &base.join("b"), Format::Laz).unwrap();
        let laz = |files: Vec<PathBuf>| -> Vec<PathBuf> {
            files
                .into_iter()
                .filter(|p| p.extension().is_some_and(|e| e == "laz"))
                .collect()
        };
        (laz(a), laz(b)[1].clone())
    })
}

fn options(surveys: Vec<PathBuf>, out: PathBuf) -> WorkflowOptions {
    let mut o = WorkflowOptions::new(surveys, 4.0, out);
    o.tolerance = 0.1;
    // A 4 m DEM of 300 x 200 m is 75 x 50 cells: windows of 11 cells (44 m) and a
    // search of 4 (16 m) leave room for two levels.
    o.correlate.window = 11;
    o.correlate.search = 4;
    o.correlate.step = 2;
    o.correlate.levels = 2;
    o
}

/// Every file of `dir` with its bytes.
fn files_of(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_file())
        .map(|p| {
            (
                p.file_name().unwrap().to_string_lossy().into_owned(),
                std::fs::read(&p).unwrap(),
            )
        })
        .collect()
}

fn quiet() -> impl FnMut(&str) {
    |_| {}
}

#[test]
fn a_second_run_runs_nothing_and_leaves_every_output_byte_identical() {
    let (s, _) = surveys();
    let out = out_dir("second-run");
    let opts = options(s[..2].to_vec(), out.clone());
    let first = run(&opts, &mut quiet()).unwrap();
    let expected = [
        "fit-1",
        "trim-1",
        "grid-1",
        "fit-2",
        "trim-2",
        "grid-2",
        "correlate-1-2",
        "surface-1",
        "surface-2",
        "glyphs-1-2",
        "crests",
    ];
    assert_eq!(first.ran(), expected);
    let before = files_of(&out);
    for name in [
        "fit-1.lr",
        "fit-1.json",
        "errors-1.xyz",
        "extent-1.geojson",
        "dem-1.tif",
        "dem-2.tif",
        "disp-1-2.exr",
        "disp-1-2.json",
        "surface-1.toml",
        "surface-1.png",
        "surface-2.png",
        "glyphs-1-2.toml",
        "glyphs-1-2.exr",
        "glyphs-1-2.png",
        "crests.png",
        "crests.json",
        "stages.json",
        "report.md",
    ] {
        assert!(
            before.contains_key(name),
            "{name} missing: {:?}",
            before.keys()
        );
    }
    assert!(
        !before.keys().any(|n| n.starts_with('.')),
        "temporary files left: {:?}",
        before.keys()
    );
    let second = run(&opts, &mut quiet()).unwrap();
    assert!(second.ran().is_empty(), "ran again: {:?}", second.ran());
    assert_eq!(second.stages.len(), expected.len());
    let after = files_of(&out);
    assert_eq!(
        before.keys().collect::<Vec<_>>(),
        after.keys().collect::<Vec<_>>()
    );
    for (name, bytes) in &before {
        assert!(
            after[name] == *bytes,
            "{name} changed on a run that ran nothing"
        );
    }
    // The report holds each stage's figures: the fit's RMS and the correlation's valid
    // share appear as the records say.
    let report = String::from_utf8(after["report.md"].clone()).unwrap();
    let fit = second.record("fit-1").unwrap();
    let rms = fit.figures["rms_m"].as_f64().unwrap();
    assert!(report.contains(&format!("{rms:.4}")), "{report}");
    assert!(rms > 0.0 && rms < 0.5, "fit RMS {rms}");
    // The glyph scene drew glyphs of the measured field.
    let glyphs = second.record("glyphs-1-2").unwrap().figures["glyphs"]
        .as_u64()
        .unwrap();
    assert!(glyphs > 0, "no glyph drawn");
    glyphs_stand_on_the_seabed(&out);
}

/// Every glyph of `glyphs-1-2` stands at epoch 1's seabed under its centre, raised by
/// the lift, and its lowest point (a head's radius below the centre) clears the seabed.
fn glyphs_stand_on_the_seabed(out: &Path) {
    use dunetess::field::Dem;
    let scene = dunetess::scene::Scene::load(&out.join("glyphs-1-2.toml")).unwrap();
    let layer = dunetess::glyph::prepare(&scene).unwrap().unwrap();
    let dem = Dem::read(out.join("dem-1.tif")).unwrap();
    let text = std::fs::read_to_string(out.join("fit-1.lr")).unwrap();
    let (_, georef) = dunetess::terrain::georef::read_lr(&text).unwrap();
    let lift = dunetess::workflow::scenes::glyph_lift(&dem);
    let [ox, oy, oz] = georef.origin;
    let [ex0, ey0, _, _] = dem.extent();
    assert!(layer.instances.len() > 10);
    for g in &layer.instances {
        let (x, y) = (f64::from(g.center.x) + ox, f64::from(g.center.y) + oy);
        let seabed = dem.sample_local(x - ex0, y - ey0) - oz;
        let z = f64::from(g.center.z);
        // The field's z is bilinear between its nodes, the DEM's between its cells.
        assert!(
            (z - (seabed + lift)).abs() < 0.05 * lift,
            "glyph at {x}, {y}: z {z}, seabed {seabed}, lift {lift}"
        );
        assert!(
            z - f64::from(g.size) > seabed,
            "glyph at {x}, {y} sinks into the seabed"
        );
    }
}

#[test]
fn replacing_epoch_2_reruns_exactly_the_stages_that_depend_on_it() {
    let (s, other) = surveys();
    let out = out_dir("replace");
    let opts = options(s.clone(), out.clone());
    let first = run(&opts, &mut quiet()).unwrap();
    assert_eq!(first.stages.len(), first.ran().len());
    let before = files_of(&out);
    let mut replaced = s.clone();
    replaced[1] = other.clone();
    let second = run(&options(replaced, out.clone()), &mut quiet()).unwrap();
    assert_eq!(
        second.ran(),
        [
            "fit-2",
            "trim-2",
            "grid-2",
            "correlate-1-2",
            "correlate-2-3",
            "surface-2",
            "glyphs-1-2",
            "glyphs-2-3",
            "crests"
        ]
    );
    let after = files_of(&out);
    // What epoch 2 does not reach is untouched; what it reaches is new.
    for name in [
        "fit-1.lr",
        "dem-1.tif",
        "dem-3.tif",
        "surface-1.png",
        "surface-3.png",
    ] {
        assert!(after[name] == before[name], "{name} changed");
    }
    for name in [
        "fit-2.lr",
        "dem-2.tif",
        "disp-1-2.exr",
        "disp-2-3.exr",
        "surface-2.png",
    ] {
        assert!(after[name] != before[name], "{name} did not change");
    }
}

#[test]
fn against_first_adds_the_intervals_from_epoch_1() {
    let (s, _) = surveys();
    let out = out_dir("against-first");
    let mut opts = options(s.clone(), out.clone());
    opts.against_first = true;
    assert_eq!(opts.intervals(), [(1, 2), (2, 3), (1, 3)]);
    let summary = run(&opts, &mut quiet()).unwrap();
    for name in ["correlate-1-3", "glyphs-1-3"] {
        assert!(summary.ran().contains(&name), "{:?}", summary.ran());
    }
    // One crest record per epoch; a displacement field per interval.
    let crests = summary.record("crests").unwrap();
    assert_eq!(crests.figures["epochs"].as_array().unwrap().len(), 3);
    for f in ["disp-1-2.exr", "disp-2-3.exr", "disp-1-3.exr"] {
        assert!(out.join(f).is_file(), "{f}");
    }
}

#[test]
fn bad_input_is_an_error_naming_it_with_nothing_written() {
    let (s, _) = surveys();
    let missing = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("no-such-survey.laz");
    let tif = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("a-survey.tif");
    std::fs::write(&tif, b"not points").unwrap();
    let cases: Vec<(WorkflowOptions, &str)> = vec![
        (
            options(vec![s[0].clone(), missing.clone()], out_dir("bad-missing")),
            "no-such-survey.laz",
        ),
        (
            {
                let mut o = options(s[..2].to_vec(), out_dir("bad-resolution"));
                o.resolution = -2.0;
                o
            },
            "--resolution -2",
        ),
        (
            {
                let mut o = options(s[..2].to_vec(), out_dir("bad-zero"));
                o.resolution = 0.0;
                o
            },
            "--resolution 0",
        ),
        (
            options(vec![s[0].clone()], out_dir("bad-one")),
            "1 survey(s)",
        ),
        (
            options(vec![s[0].clone(), tif.clone()], out_dir("bad-ext")),
            "unknown point-cloud extension",
        ),
    ];
    for (opts, expected) in cases {
        let err: WorkflowError = run(&opts, &mut quiet()).unwrap_err();
        let text = err.to_string();
        assert!(text.contains(expected), "{text:?} should name {expected:?}");
        assert!(
            !opts.out.exists(),
            "{} was created for {text}",
            opts.out.display()
        );
    }
}

#[test]
fn a_failing_stage_leaves_nothing_of_itself_and_keeps_the_stages_before_it() {
    let (s, _) = surveys();
    let out = out_dir("failing-stage");
    let garbage = out.with_extension("garbage.laz");
    std::fs::create_dir_all(garbage.parent().unwrap()).unwrap();
    std::fs::write(&garbage, b"LASF but not really a LAS file").unwrap();
    let opts = options(vec![s[0].clone(), garbage.clone()], out.clone());
    let err = run(&opts, &mut quiet()).unwrap_err().to_string();
    assert!(err.contains("garbage.laz"), "{err}");
    let files = files_of(&out);
    assert!(files.contains_key("fit-1.lr") && files.contains_key("dem-1.tif"));
    assert!(
        !files
            .keys()
            .any(|n| n.starts_with('.') || n.contains("-2.")),
        "{:?}",
        files.keys()
    );
    // The next run with a good epoch 2 keeps epoch 1's stages.
    let summary = run(&options(s[..2].to_vec(), out), &mut quiet()).unwrap();
    assert!(!summary.ran().contains(&"fit-1"), "{:?}", summary.ran());
    assert!(summary.ran().contains(&"fit-2"));
}

/// The glyph scenes take the vector from the correlation's `east`/`north` channels
/// (metres, north up), not its `dx`/`dy` (pixels, rows running south).
#[test]
fn a_glyph_field_takes_its_vector_from_the_named_channels() {
    use dunetess::field::FieldChannels;
    use dunetess::field::exr::{read_field_vector, write};
    let dir = out_dir("vector");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("disp.exr");
    let field = FieldChannels {
        width: 2,
        height: 1,
        channels: vec![
            ("dx".into(), vec![1.0, 2.0]),
            ("dy".into(), vec![-3.0, -4.0]),
            ("east".into(), vec![2.0, 4.0]),
            ("north".into(), vec![6.0, 8.0]),
            ("correlation".into(), vec![0.9, 0.8]),
        ],
    };
    write(&path, &field).unwrap();
    let names = ["east".to_string(), "north".to_string()];
    let f = read_field_vector(&path, [0.0, 0.0, 2.0, 1.0], Some(&names)).unwrap();
    assert_eq!(f.dx(), [2.0, 4.0]);
    assert_eq!(f.dy(), [6.0, 8.0]);
    assert_eq!(f.channel("correlation").unwrap(), [0.9, 0.8]);
    assert!(f.channel("east").is_none() && f.channel("north").is_none());
    let plain = read_field_vector(&path, [0.0, 0.0, 2.0, 1.0], None).unwrap();
    assert_eq!(plain.dx(), [1.0, 2.0]);
    let bad = ["east".to_string(), "up".to_string()];
    let err = read_field_vector(&path, [0.0, 0.0, 2.0, 1.0], Some(&bad))
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("no channel 'up'") && err.contains("disp.exr"),
        "{err}"
    );
}

/// The stage counts `dunetess pipeline` prints: `(run, kept)`.
fn pipeline_with(exe: &Path, surveys: &[PathBuf], out: &Path) -> (usize, usize) {
    let o = std::process::Command::new(exe)
        .arg("pipeline")
        .args(surveys)
        .args(["--resolution", "4", "--tolerance", "0.1", "--window", "11"])
        .args(["--search", "4", "-o"])
        .arg(out)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    // "<dir>: N stages, R run, K kept"
    let count = |what: &str| -> usize {
        let before = stdout.split(what).next().unwrap();
        before.rsplit(" ").next().unwrap().parse().unwrap()
    };
    (count(" run,"), count(" kept"))
}

#[test]
fn a_changed_build_reruns_every_stage_and_the_same_build_keeps_them() {
    // Two builds of one version: the program, and the same bytes with one more byte at
    // the end (which the loader ignores), so that only the build's identity differs.
    let (s, _) = surveys();
    let dir = out_dir("build");
    std::fs::create_dir_all(&dir).unwrap();
    let exe = std::fs::read(env!("CARGO_BIN_EXE_dunetess")).unwrap();
    let (a, b) = (dir.join("dunetess-a"), dir.join("dunetess-b"));
    std::fs::write(&a, &exe).unwrap();
    std::fs::write(&b, [exe.as_slice(), &[0]].concat()).unwrap();
    for p in [&a, &b] {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(p, std::fs::Permissions::from_mode(0o755)).unwrap();
    }
    let out = dir.join("run");
    let (ran, kept) = pipeline_with(&a, &s[..2], &out);
    assert!(ran > 5 && kept == 0, "first run: {ran} run, {kept} kept");
    assert_eq!(pipeline_with(&a, &s[..2], &out), (0, ran), "same build");
    assert_eq!(pipeline_with(&b, &s[..2], &out), (ran, 0), "another build");
    assert_eq!(
        pipeline_with(&b, &s[..2], &out),
        (0, ran),
        "that build again"
    );
}

/// Three epochs: undated, there are no rates; with `--dates` (or dates in the LAS
/// headers) the `rates` stage fits them into `rate.exr`, every node's full rate a
/// weighted fit of the intervals, and the report has their table. Headers whose dates
/// are not in time order, and a wrong number of dates, are errors before anything runs.
#[test]
fn dated_epochs_give_migration_rates() {
    let (s, _) = surveys();
    let out = out_dir("rates");
    let mut opts = options(s.clone(), out.clone());
    let summary = run(&opts, &mut quiet()).unwrap();
    assert!(
        summary.record("rates").is_none(),
        "undated surveys gave rates"
    );
    opts.dates =
        Some(dunetess::terrain::dates::parse_list("2014-03-01,2014-09-12,2015-03-02").unwrap());
    let summary = run(&opts, &mut quiet()).unwrap();
    // The dates change only the rates, their map and the crests (whose migration is
    // per year).
    assert_eq!(summary.ran(), ["rates", "rate-map", "crests"]);
    let rec = summary.record("rates").unwrap();
    assert_eq!(rec.figures["dates"][1], "2014-09-12");
    let ch = dunetess::field::exr::read_all(&out.join("rate.exr")).unwrap();
    for name in [
        "rate_east",
        "rate_north",
        "sigma_rate_east",
        "rate_across",
        "chi2",
    ] {
        assert!(ch.channel(name).is_some(), "no {name}");
    }
    let across = ch.channel("rate_across").unwrap();
    assert!(
        across.iter().any(|v| v.is_finite()),
        "no across rate at all"
    );
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(report.contains("## Migration rates"), "{report}");
    // Deterministic: a second run keeps everything, and a fresh run in another folder
    // writes the same bytes of every rate and crest output.
    let again = run(&opts, &mut quiet()).unwrap();
    assert!(again.ran().is_empty(), "{:?}", again.ran());
    let fresh = out_dir("rates-fresh");
    let mut other = opts.clone();
    other.out = fresh.clone();
    run(&other, &mut quiet()).unwrap();
    for f in [
        "rate.exr",
        "rate.json",
        "rates.exr",
        "rates.png",
        "crests.geojson",
        "crest-migration.png",
        "crests.png",
    ] {
        assert!(
            std::fs::read(out.join(f)).unwrap() == std::fs::read(fresh.join(f)).unwrap(),
            "{f} differs between two runs"
        );
    }

    // The LAS headers' dates, read when no --dates is given: here out of order.
    let dated = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("workflow-dated");
    let _ = std::fs::remove_dir_all(&dated);
    let mut spec = spec(9);
    spec.dates = vec![
        "2014-03-01".into(),
        "2014-09-12".into(),
        "2015-03-02".into(),
    ];
    let files = write_survey(&generate(&spec).unwrap(), &dated, Format::Laz).unwrap();
    let mut reversed: Vec<PathBuf> = files[..3].to_vec();
    reversed.reverse();
    let bad = options(reversed, out_dir("rates-reversed"));
    let err = run(&bad, &mut quiet()).unwrap_err().to_string();
    assert!(
        err.contains("LAS header dates: date 2 (2014-09-12) is not after date 1 (2015-03-02)"),
        "{err}"
    );
    assert!(!bad.out.exists());
    let mut bad = options(s[..2].to_vec(), out_dir("rates-count"));
    bad.dates = opts.dates.clone();
    let err = run(&bad, &mut quiet()).unwrap_err().to_string();
    assert!(err.contains("--dates: 3 date(s) for 2 surveys"), "{err}");
    assert!(!bad.out.exists());
    // In order, the headers' dates give rates without --dates.
    let summary = run(
        &options(files[..3].to_vec(), out_dir("rates-headers")),
        &mut quiet(),
    )
    .unwrap();
    assert!(summary.record("rates").is_some());
}

/// The DEM of a run, as its cells.
fn dem_cells(path: &Path) -> (usize, usize, Vec<f32>) {
    let d = dunetess::field::Dem::read(path).unwrap();
    (d.width(), d.height(), d.values().to_vec())
}

#[test]
fn a_tiled_run_gives_the_one_piece_run_s_dems_within_half_the_tolerance() {
    let (s, _) = surveys();
    let (one, tiled) = (out_dir("one-piece"), out_dir("tiled"));
    run(&options(s[..2].to_vec(), one.clone()), &mut quiet()).unwrap();
    let mut opts = options(s[..2].to_vec(), tiled.clone());
    // 300 x 200 m from a grid corner: 3 x 2 tiles of 100 m.
    opts.tiles = Some(dunetess::workflow::TiledFit {
        tile_size: 100.0,
        slurm: false,
    });
    let first = run(&opts, &mut quiet()).unwrap();
    assert!(first.ran().contains(&"fit-1"));
    let plan = dunetess::tiles::Plan::read(&tiled.join("tiles-1")).unwrap();
    assert_eq!(plan.tiles.len(), 6);
    for k in 1..=2 {
        let (w, h, a) = dem_cells(&tiled.join(format!("dem-{k}.tif")));
        let (w1, h1, b) = dem_cells(&one.join(format!("dem-{k}.tif")));
        assert_eq!((w, h), (w1, h1), "epoch {k}: the same grid");
        let d: Vec<f64> = a
            .iter()
            .zip(&b)
            .filter(|(x, y)| x.is_finite() && y.is_finite())
            .map(|(x, y)| f64::from(x - y))
            .collect();
        assert!(d.len() > w * h / 2, "epoch {k}: {} cells in both", d.len());
        let rms = (d.iter().map(|x| x * x).sum::<f64>() / d.len() as f64).sqrt();
        assert!(
            rms <= 0.05,
            "epoch {k}: RMS {rms} m against the one-piece DEM"
        );
    }
    assert!(tiled.join("disp-1-2.exr").is_file());
    // A second run keeps every stage, the tiled fits included.
    let again = run(&opts, &mut quiet()).unwrap();
    assert!(again.ran().is_empty(), "{:?}", again.ran());
}
