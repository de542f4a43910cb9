//! `dunetess correlate` as a user runs it: the field, its levels and the report are
//! written and read back as the glyph layer reads them; bad input (missing, damaged or
//! mismatched DEMs, bad options, outputs that cannot be written) is a clear error with
//! a non-zero exit and no output left behind, and no damaged GeoTIFF makes it panic.

use std::f64::consts::PI;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use dunetess::field::{Dem, GeoTransform};
use proptest::prelude::*;

fn dir(test: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!(
        "dunetess-correlate-cli-{test}-{}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn dunes(x: f64, y: f64) -> f64 {
    let theta = 2.0 * PI * x / 20.0 + 0.6 * (2.0 * PI * y / 41.0).sin();
    30.0 + theta.sin()
        + 0.25 * (2.0 * theta).sin()
        + 0.15 * (2.0 * PI * (0.6 * x + 0.8 * y) / 9.0).sin()
}

/// A 64x64 DEM of 2 m cells whose content is `dunes` moved by `(sx, sy)` pixels.
fn dem(sx: f64, sy: f64, crs: &str) -> Dem {
    let mut v = Vec::new();
    for r in 0..64 {
        for c in 0..64 {
            v.push(dunes(c as f64 - sx, r as f64 - sy) as f32);
        }
    }
    let geo = GeoTransform {
        left: 300_000.0,
        top: 5_000_000.0,
        cell_width: 2.0,
        cell_height: 2.0,
    };
    Dem::new(64, 64, v, geo, Some(crs.into())).unwrap()
}

/// Writes the pair (epoch 2 moved by (1.5, -0.5) px) into `d`.
fn pair(d: &Path) -> (PathBuf, PathBuf) {
    let (a, b) = (d.join("a.tif"), d.join("b.tif"));
    dem(0.0, 0.0, "EPSG:32632").write_geotiff(&a).unwrap();
    dem(1.5, -0.5, "EPSG:32632").write_geotiff(&b).unwrap();
    (a, b)
}

fn run(args: &[&std::ffi::OsStr]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_dunetess"))
        .arg("correlate")
        .args(args)
        .output()
        .unwrap()
}

fn os(s: &Path) -> &std::ffi::OsStr {
    s.as_os_str()
}

/// The files in `d` other than the inputs.
fn outputs(d: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(d)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n != "a.tif" && n != "b.tif" && n != "bad.tif")
        .collect();
    v.sort();
    v
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn the_field_its_levels_and_the_report_are_written_and_read_as_the_glyph_layer_reads_them() {
    let d = dir("ok");
    let (a, b) = pair(&d);
    let out = d.join("disp.exr");
    let report = d.join("r.json");
    let o = run(&[
        os(&a),
        os(&b),
        "-o".as_ref(),
        os(&out),
        "--report".as_ref(),
        os(&report),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(outputs(&d), vec!["disp.exr", "disp.level1.exr", "r.json"]);
    let field = dunetess::field::exr::read_field(&out, [0.0, 0.0, 128.0, 128.0]).unwrap();
    // EXR stores channels sorted by name.
    let names: Vec<&str> = field.channels().iter().map(|(n, _)| n.as_str()).collect();
    // `reason`: the node's reason code, 0 for valid (named `valid` before, which said it
    // backwards; field::exr reads the old name as the new one).
    assert_eq!(
        names,
        [
            "correlation",
            "cov_xx",
            "cov_xy",
            "cov_yy",
            "east",
            "normal",
            "normal_angle",
            "north",
            "reason",
            "sigma_major",
            "sigma_minor"
        ]
    );
    // dx is 1.5 px and east 3 m wherever the node is valid (code 0).
    let valid = field.channel("reason").unwrap();
    let east = field.channel("east").unwrap();
    let mut n = 0;
    for (i, &v) in valid.iter().enumerate() {
        if v == 0.0 {
            n += 1;
            assert!((field.dx()[i] - 1.5).abs() < 0.05, "{}", field.dx()[i]);
            assert!((field.dy()[i] + 0.5).abs() < 0.05, "{}", field.dy()[i]);
            assert!((east[i] - 3.0).abs() < 0.1);
        } else {
            assert!(field.dx()[i].is_nan());
        }
    }
    assert!(n > 100, "{n} valid nodes");
    let r: serde_json::Value = serde_json::from_slice(&std::fs::read(&report).unwrap()).unwrap();
    for key in [
        "median_dx_px",
        "median_dy_px",
        "p5_dx_px",
        "p95_dx_px",
        "p5_dy_px",
        "p95_dy_px",
        "valid_fraction",
    ] {
        assert!(r[key].is_number(), "{key}: {r}");
    }
    assert!((r["median_dx_px"].as_f64().unwrap() - 1.5).abs() < 0.02);
    for reason in [
        "low_correlation",
        "search_border",
        "low_texture",
        "ambiguous",
        "nodata",
    ] {
        assert!(r["invalid"][reason].is_u64(), "{reason}");
    }
    let levels = r["levels"].as_array().unwrap();
    assert_eq!(levels.len(), 2);
    assert!(levels.iter().all(|l| l["seconds"].as_f64().unwrap() >= 0.0));
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn two_runs_write_byte_identical_fields() {
    let d = dir("repeat");
    let (a, b) = pair(&d);
    let (o1, o2) = (d.join("one.exr"), d.join("two.exr"));
    assert!(
        run(&[os(&a), os(&b), "-o".as_ref(), os(&o1)])
            .status
            .success()
    );
    assert!(
        run(&[os(&a), os(&b), "-o".as_ref(), os(&o2)])
            .status
            .success()
    );
    assert_eq!(std::fs::read(&o1).unwrap(), std::fs::read(&o2).unwrap());
    std::fs::remove_dir_all(&d).ok();
}

/// Runs with `args` after the pair, expects failure with `needle` in the message and no
/// output left.
fn fails(test: &str, extra: &[&str], needle: &str) {
    let d = dir(test);
    let (a, b) = pair(&d);
    let out = d.join("disp.exr");
    let mut args: Vec<&std::ffi::OsStr> = vec![os(&a), os(&b), "-o".as_ref(), os(&out)];
    args.extend(extra.iter().map(|s| std::ffi::OsStr::new(*s)));
    let o = run(&args);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains(needle), "{}", stderr(&o));
    assert!(!stderr(&o).contains("panicked"), "{}", stderr(&o));
    assert!(outputs(&d).is_empty(), "{:?}", outputs(&d));
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn an_even_window_is_refused_by_name() {
    fails(
        "window",
        &["--window", "14"],
        "`window` = 14: expected an odd number",
    );
}

#[test]
fn a_grid_too_small_for_the_window_and_search_is_refused() {
    fails(
        "small",
        &["--window", "51", "--search", "20"],
        "too small for a window of 51",
    );
}

#[test]
fn a_missing_dem_is_named() {
    let d = dir("missing");
    let out = d.join("disp.exr");
    let o = run(&[
        os(&d.join("nope.tif")),
        os(&d.join("nope2.tif")),
        "-o".as_ref(),
        os(&out),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("nope.tif"), "{}", stderr(&o));
    assert!(outputs(&d).is_empty());
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn dems_in_different_crss_are_refused() {
    let d = dir("crs");
    let (a, b) = (d.join("a.tif"), d.join("b.tif"));
    dem(0.0, 0.0, "EPSG:32632").write_geotiff(&a).unwrap();
    dem(0.0, 0.0, "EPSG:32633").write_geotiff(&b).unwrap();
    let out = d.join("disp.exr");
    let o = run(&[os(&a), os(&b), "-o".as_ref(), os(&out)]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("different CRSs (EPSG:32632 and EPSG:32633)"),
        "{}",
        stderr(&o)
    );
    assert!(outputs(&d).is_empty());
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn an_output_that_is_not_exr_is_refused_before_any_work() {
    let d = dir("ext");
    let (a, b) = pair(&d);
    let out = d.join("disp.tif");
    let o = run(&[os(&a), os(&b), "-o".as_ref(), os(&out)]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("must be an .exr file"),
        "{}",
        stderr(&o)
    );
    assert!(outputs(&d).is_empty());
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn a_field_that_cannot_be_written_leaves_no_level_files_behind() {
    let d = dir("unwritable");
    let (a, b) = pair(&d);
    // The output name is a directory: the levels beside it are written, the field not.
    let out = d.join("disp.exr");
    std::fs::create_dir(&out).unwrap();
    let o = run(&[os(&a), os(&b), "-o".as_ref(), os(&out)]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("disp.exr"), "{}", stderr(&o));
    assert_eq!(outputs(&d), vec!["disp.exr"]);
    assert!(out.is_dir());
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn a_report_that_cannot_be_written_leaves_neither_field_nor_levels() {
    let d = dir("report");
    let (a, b) = pair(&d);
    let out = d.join("disp.exr");
    let report = d.join("no/such/dir/r.json");
    let o = run(&[
        os(&a),
        os(&b),
        "-o".as_ref(),
        os(&out),
        "--report".as_ref(),
        os(&report),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("r.json"), "{}", stderr(&o));
    assert!(outputs(&d).is_empty(), "{:?}", outputs(&d));
    std::fs::remove_dir_all(&d).ok();
}

fn valid_tiff_bytes() -> &'static [u8] {
    static BYTES: std::sync::OnceLock<Vec<u8>> = std::sync::OnceLock::new();
    BYTES.get_or_init(|| {
        let d = dir("proptest-source");
        let p = d.join("a.tif");
        dem(0.0, 0.0, "EPSG:32632").write_geotiff(&p).unwrap();
        let bytes = std::fs::read(&p).unwrap();
        std::fs::remove_dir_all(&d).ok();
        bytes
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    /// A damaged epoch 2 (bytes overwritten, or the file cut short) is either read and
    /// correlated or refused with an error naming it; never a panic, never a partial
    /// output.
    #[test]
    fn a_damaged_geotiff_is_an_error_or_a_result_never_a_panic(
        hits in proptest::collection::vec((0usize..1_000_000, any::<u8>()), 1..8),
        cut in proptest::option::of(0usize..1_000_000),
    ) {
        let d = dir("proptest");
        let (a, b) = pair(&d);
        let mut bytes = valid_tiff_bytes().to_vec();
        for (at, v) in hits {
            let n = bytes.len();
            bytes[at % n] = v;
        }
        if let Some(c) = cut {
            let n = bytes.len();
            bytes.truncate(c % n);
        }
        let bad = d.join("bad.tif");
        std::fs::write(&bad, &bytes).unwrap();
        std::fs::remove_file(&b).unwrap();
        let out = d.join("disp.exr");
        let o = run(&[os(&a), os(&bad), "-o".as_ref(), os(&out)]);
        let err = stderr(&o);
        prop_assert!(!err.contains("panicked"), "{}", err);
        match o.status.code() {
            Some(0) => prop_assert!(out.exists()),
            Some(1) => {
                prop_assert!(err.contains("bad.tif"), "{}", err);
                prop_assert!(outputs(&d).is_empty(), "{:?}", outputs(&d));
            }
            other => prop_assert!(false, "exit {:?}: {}", other, err),
        }
        std::fs::remove_dir_all(&d).ok();
    }
}
