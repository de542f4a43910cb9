//! The GeoTIFF DEMs that `grid` writes, read back by GDAL, the reader the field uses:
//! size, geotransform and CRS as GDAL reports them, every cell's value at its centre
//! through `gdallocationinfo`, and the whole chain synth -> fit -> trim -> grid checked
//! by `gdalinfo -stats`.
//!
//! Runs where GDAL's command-line tools are installed (`apt-get install gdal-bin`); CI
//! sets `DUNETESS_REQUIRE_GDAL=1`, which turns their absence into a failure. Elsewhere the
//! tests skip, loudly.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use dunetess::field::Dem;
use dunetess::lr::{LrSurface, RefineOptions};
use dunetess::terrain::georef::Georef;
use dunetess::terrain::grid::sample;
use dunetess::terrain::trim::{Extent, Polygon};

const REQUIRE_GDAL_ENV: &str = "DUNETESS_REQUIRE_GDAL";
const ORIGIN: [f64; 3] = [472_000.0, 6_150_000.0, -20.0];

/// Whether GDAL's tools run; if not, fails under `DUNETESS_REQUIRE_GDAL=1`, else says
/// loudly that the test checked nothing.
fn gdal_or_skip(test: &str) -> bool {
    let found = Command::new("gdalinfo")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    if found {
        return true;
    }
    if std::env::var(REQUIRE_GDAL_ENV).is_ok_and(|v| v.trim() == "1") {
        panic!("{test}: GDAL is required ({REQUIRE_GDAL_ENV}=1) but `gdalinfo` does not run");
    }
    // The stderr handle, not eprintln!, which the harness hides for passing tests.
    let _ = writeln!(
        std::io::stderr(),
        "\n************************************************************\n\
         SKIPPED: no GDAL (gdalinfo) for test '{test}'\n\
         This test checked nothing. Install gdal-bin, or set\n\
         {REQUIRE_GDAL_ENV}=1 to make a missing GDAL fail instead of skip.\n\
         ************************************************************\n"
    );
    false
}

/// A fresh folder under the system's temporary one, removed when the test ends.
struct Scratch(PathBuf);

impl std::ops::Deref for Scratch {
    type Target = Path;
    fn deref(&self) -> &Path {
        &self.0
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn scratch(name: &str) -> Scratch {
    let dir = std::env::temp_dir().join(format!("dunetess-gdal-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    Scratch(dir)
}

fn run(cmd: &mut Command) -> String {
    let out = cmd.output().expect("runs");
    assert!(
        out.status.success(),
        "{cmd:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).expect("utf-8")
}

fn gdalinfo_json(path: &Path, stats: bool) -> serde_json::Value {
    let mut cmd = Command::new("gdalinfo");
    cmd.arg("-json");
    if stats {
        cmd.arg("-stats");
    }
    serde_json::from_str(&run(cmd.arg(path))).expect("gdalinfo writes JSON")
}

/// A smooth height over [0, 37.3] x [0, 21.6] (a cubic spline, locally refined so that it
/// is an LR surface and not a tensor one).
fn surface() -> LrSurface {
    let ku = [0.0, 0.0, 0.0, 5.5, 12.0, 20.25, 30.0, 37.3, 37.3, 37.3];
    let kv = [0.0, 0.0, 0.0, 7.0, 13.5, 21.6, 21.6, 21.6];
    let (nu, nv) = (ku.len() - 3, kv.len() - 3);
    let mut coefs = Vec::new();
    for j in 0..nv {
        for i in 0..nu {
            coefs.push(3.0 + 0.3 * i as f64 - 0.7 * j as f64 + 0.05 * ((i * j) % 5) as f64);
        }
    }
    let mut s = LrSurface::from_tensor([3, 3], &ku, &kv, &coefs, 1).expect("tensor");
    s.refine_elements(&[0, 4], &RefineOptions::default())
        .expect("refines");
    s
}

/// The DEM of [`surface`] at 1.5 m, trimmed to a square with a square hole, so the file
/// has nodata cells inside and out.
fn dem() -> Dem {
    let georef = Georef {
        origin: ORIGIN,
        crs: Some("EPSG:25832".into()),
    };
    let (x, y) = (ORIGIN[0], ORIGIN[1]);
    let square = |x0: f64, y0: f64, x1: f64, y1: f64| vec![[x0, y0], [x1, y0], [x1, y1], [x0, y1]];
    let mut hole = square(x + 15.0, y + 8.0, x + 20.0, y + 12.0);
    hole.reverse();
    let trim = Extent::new(
        vec![Polygon {
            outer: square(x + 1.0, y + 1.0, x + 35.0, y + 20.0),
            holes: vec![hole],
        }],
        Some("EPSG:25832".into()),
        None,
    )
    .expect("extent");
    let dem = sample(&surface(), &georef, 1.5, Some(&trim)).expect("samples");
    assert!(dem.nodata_count() > 0 && dem.nodata_count() < dem.values().len());
    dem
}

#[test]
fn gdal_reads_the_size_geotransform_crs_type_and_nodata_as_written() {
    if !gdal_or_skip("gdal_reads_the_size_geotransform_crs_type_and_nodata_as_written") {
        return;
    }
    let dir = scratch("header");
    let path = dir.join("dem.tif");
    let dem = dem();
    dem.write(&path).expect("writes");
    let info = gdalinfo_json(&path, false);
    assert_eq!(info["driverShortName"], "GTiff");
    assert_eq!(info["size"][0].as_u64(), Some(dem.width() as u64));
    assert_eq!(info["size"][1].as_u64(), Some(dem.height() as u64));
    let g = dem.geo();
    let expected = [g.left, g.cell_width, 0.0, g.top, 0.0, -g.cell_height];
    let got: Vec<f64> = info["geoTransform"]
        .as_array()
        .expect("a geotransform")
        .iter()
        .map(|v| v.as_f64().expect("a number"))
        .collect();
    assert_eq!(
        got.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
        expected.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
        "GDAL's geotransform {got:?}, written {expected:?}"
    );
    let wkt = info["coordinateSystem"]["wkt"].as_str().expect("a CRS");
    assert!(
        wkt.trim_end().ends_with(r#"ID["EPSG",25832]]"#),
        "GDAL's CRS: {wkt}"
    );
    let band = &info["bands"][0];
    assert_eq!(band["type"], "Float32");
    assert_eq!(
        band["noDataValue"], "NaN",
        "GDAL's nodata: {}",
        band["noDataValue"]
    );
}

#[test]
fn gdal_finds_every_cell_value_at_its_centre_to_the_bit() {
    if !gdal_or_skip("gdal_finds_every_cell_value_at_its_centre_to_the_bit") {
        return;
    }
    let dir = scratch("cells");
    let path = dir.join("dem.tif");
    let dem = dem();
    dem.write(&path).expect("writes");
    // One query per line on stdin, georeferenced coordinates of each cell's centre.
    let mut queries = String::new();
    for row in 0..dem.height() {
        for col in 0..dem.width() {
            let [x, y] = dem.cell_centre(col, row);
            queries.push_str(&format!("{x:.17} {y:.17}\n"));
        }
    }
    let mut child = Command::new("gdallocationinfo")
        .args(["-valonly", "-geoloc"])
        .arg(&path)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .expect("gdallocationinfo runs");
    child
        .stdin
        .take()
        .expect("stdin")
        .write_all(queries.as_bytes())
        .expect("queries sent");
    let out = child.wait_with_output().expect("answers");
    assert!(out.status.success());
    let answers: Vec<&str> = std::str::from_utf8(&out.stdout)
        .expect("utf-8")
        .lines()
        .collect();
    assert_eq!(answers.len(), dem.width() * dem.height());
    let mut k = 0;
    for row in 0..dem.height() {
        for col in 0..dem.width() {
            let written = dem.values()[row * dem.width() + col];
            let read: f64 = answers[k]
                .trim()
                .parse()
                .unwrap_or_else(|_| panic!("cell ({col}, {row}): GDAL answered {:?}", answers[k]));
            // GDAL prints the f32 widened to f64 with at least the 9 digits an f32
            // needs, so rounding back to f32 gives its bits.
            let read = read as f32;
            assert!(
                read.to_bits() == written.to_bits() || (read.is_nan() && written.is_nan()),
                "cell ({col}, {row}): written {written}, GDAL read {read}"
            );
            k += 1;
        }
    }
}

#[test]
fn a_synthetic_survey_fitted_trimmed_and_gridded_has_the_statistics_gdal_computes() {
    if !gdal_or_skip(
        "a_synthetic_survey_fitted_trimmed_and_gridded_has_the_statistics_gdal_computes",
    ) {
        return;
    }
    let dir = scratch("chain");
    let exe = env!("CARGO_BIN_EXE_dunetess");
    let s = dir.join("survey");
    run(Command::new(exe)
        .args(["synth", "--points", "8000", "--epochs", "1"])
        .args(["--extent", "300x200", "-o"])
        .arg(&s));
    let laz = s.join("epoch-1.laz");
    let lr = dir.join("surface.lr");
    let extent = dir.join("extent.geojson");
    let tif = dir.join("dem.tif");
    run(Command::new(exe)
        .arg("fit")
        .arg(&laz)
        .args(["--tolerance", "0.2", "-o"])
        .arg(&lr));
    run(Command::new(exe)
        .arg("trim")
        .arg(&laz)
        .arg("-o")
        .arg(&extent));
    run(Command::new(exe)
        .arg("grid")
        .arg(&lr)
        .args(["--resolution", "5", "--trim"])
        .arg(&extent)
        .arg("-o")
        .arg(&tif));
    let dem = Dem::read(&tif).expect("reads");
    let valid: Vec<f32> = dem
        .values()
        .iter()
        .copied()
        .filter(|v| !v.is_nan())
        .collect();
    assert!(!valid.is_empty() && valid.len() < dem.values().len());
    let min = valid.iter().copied().fold(f32::INFINITY, f32::min);
    let max = valid.iter().copied().fold(f32::NEG_INFINITY, f32::max);
    let mean = valid.iter().map(|&v| f64::from(v)).sum::<f64>() / valid.len() as f64;

    let info = gdalinfo_json(&tif, true);
    // The metadata items carry the statistics with the digits an f32 needs; the band's
    // `minimum`/`maximum` keys are rounded to three decimals.
    let stats = &info["bands"][0]["metadata"][""];
    let num = |key: &str| -> f64 {
        stats[key]
            .as_str()
            .and_then(|v| v.parse().ok())
            .unwrap_or_else(|| panic!("gdalinfo -stats has no {key}: {stats}"))
    };
    // Extremes are cell values, exact in f32; the mean is GDAL's f64 sum in its order.
    assert_eq!(num("STATISTICS_MINIMUM") as f32, min);
    assert_eq!(num("STATISTICS_MAXIMUM") as f32, max);
    let gdal_mean = num("STATISTICS_MEAN");
    assert!(
        (gdal_mean - mean).abs() <= 1e-9 * mean.abs(),
        "GDAL mean {gdal_mean}, ours {mean}"
    );
    let share = 100.0 * valid.len() as f64 / dem.values().len() as f64;
    let gdal_share = num("STATISTICS_VALID_PERCENT");
    // GDAL prints the share with two decimals.
    assert!(
        (gdal_share - share).abs() <= 0.005 + 1e-9,
        "GDAL {gdal_share}%, ours {share}%"
    );
    assert_eq!(
        info["coordinateSystem"]["wkt"]
            .as_str()
            .map(|w| w.contains(r#"ID["EPSG",32630]]"#)),
        Some(true)
    );
}
