//! Surfaces sampled to DEMs and DEM files: a bilinear surface (reproduced exactly by a
//! linear spline, refined or not) is sampled to its analytic values at every cell
//! centre; cells are aligned to multiples of the resolution; nodata outside the domain
//! and the trim; the same bits for any thread count; GeoTIFF and EXR round trips bit
//! for bit, the real DEMs read, and bad input fails naming what is wrong, leaving no
//! output file.

use std::path::{Path, PathBuf};
use std::process::Command;

use dunetess::field::{Dem, DemError, GeoTransform};
use dunetess::lr::{LrSurface, RefineOptions};
use dunetess::terrain::georef::{Georef, write_lr};
use dunetess::terrain::grid::{SampleError, sample};
use dunetess::terrain::trim::{Extent, Polygon};

const ORIGIN: [f64; 3] = [472_000.0, 6_150_000.0, -20.0];

/// The bilinear height (local coordinates, before the origin's z).
fn f(u: f64, v: f64) -> f64 {
    3.0 + 0.25 * u - 0.5 * v + 0.01 * u * v
}

/// A linear (order 2) spline over [0, 37.3] x [0, 21.6] with uneven knots, equal to
/// `f` everywhere (its coefficients are f at the nodes); refined locally so it is an LR
/// surface and not a tensor one, which keeps it exact.
fn bilinear() -> LrSurface {
    let ku = [0.0, 0.0, 5.5, 12.0, 20.25, 30.0, 37.3, 37.3];
    let kv = [0.0, 0.0, 7.0, 13.5, 21.6, 21.6];
    let (nu, nv) = (ku.len() - 2, kv.len() - 2);
    let mut coefs = Vec::new();
    for j in 0..nv {
        for i in 0..nu {
            coefs.push(f(ku[i + 1], kv[j + 1]));
        }
    }
    let mut s = LrSurface::from_tensor([2, 2], &ku, &kv, &coefs, 1).expect("tensor");
    s.refine_elements(&[0, 3, 7], &RefineOptions::default())
        .expect("refines");
    assert!(s.num_elements() > 15);
    s
}

fn georef() -> Georef {
    Georef {
        origin: ORIGIN,
        crs: Some("EPSG:25832".into()),
    }
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("dunetess-grid-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

fn bits(v: &[f32]) -> Vec<u32> {
    v.iter().map(|x| x.to_bits()).collect()
}

#[test]
fn a_bilinear_surface_is_sampled_to_its_values_at_every_cell_centre() {
    let s = bilinear();
    for res in [1.0, 0.5, 2.5, 0.3] {
        let dem = sample(&s, &georef(), res, None).expect("samples");
        let g = dem.geo();
        // Alignment: the edges are whole multiples of the resolution.
        assert_eq!(g.cell_width, res);
        assert_eq!(g.cell_height, res);
        let (kl, kt) = (g.left / res, g.top / res);
        assert!(
            (kl - kl.round()).abs() < 1e-9 && (kt - kt.round()).abs() < 1e-9,
            "{g:?}"
        );
        // The smallest such grid around the domain.
        let [x0, y0, x1, y1] = dem.extent();
        assert!(x0 <= ORIGIN[0] && ORIGIN[0] < x0 + res, "{x0}");
        assert!(
            x1 >= ORIGIN[0] + 37.3 && ORIGIN[0] + 37.3 > x1 - res,
            "{x1}"
        );
        assert!(y0 <= ORIGIN[1] && ORIGIN[1] < y0 + res, "{y0}");
        assert!(
            y1 >= ORIGIN[1] + 21.6 && ORIGIN[1] + 21.6 > y1 - res,
            "{y1}"
        );
        assert_eq!(dem.crs(), Some("EPSG:25832"));
        let mut finite = 0;
        for row in 0..dem.height() {
            for col in 0..dem.width() {
                let [x, y] = dem.cell_centre(col, row);
                let (u, v) = (x - ORIGIN[0], y - ORIGIN[1]);
                let got = dem.value(col, row).unwrap();
                let inside = (0.0..=37.3).contains(&u) && (0.0..=21.6).contains(&v);
                if !inside {
                    assert!(
                        got.is_nan(),
                        "cell ({col}, {row}) at ({u}, {v}) outside: {got}"
                    );
                    continue;
                }
                finite += 1;
                let want = f(u, v) + ORIGIN[2];
                // One rounding to f32 (half an ulp) plus the spline's f64 arithmetic.
                let bound = 0.5 * f64::from(f32::EPSILON) * want.abs() + 1e-9;
                assert!(
                    (f64::from(got) - want).abs() <= bound,
                    "res {res}, cell ({col}, {row}): {got} vs {want}"
                );
            }
        }
        assert!(
            finite as f64 >= 0.8 * 37.3 * 21.6 / (res * res),
            "{finite} cells"
        );
    }
}

#[test]
fn cells_outside_the_trim_are_nodata_and_the_rest_are_not() {
    let s = bilinear();
    let (ox, oy) = (ORIGIN[0], ORIGIN[1]);
    // A triangle with a square hole, in absolute coordinates.
    let extent = Extent::new(
        vec![Polygon {
            outer: vec![
                [ox + 2.0, oy + 1.0],
                [ox + 35.0, oy + 3.0],
                [ox + 10.0, oy + 20.0],
            ],
            holes: vec![vec![
                [ox + 10.0, oy + 5.0],
                [ox + 10.0, oy + 9.0],
                [ox + 14.0, oy + 9.0],
                [ox + 14.0, oy + 5.0],
            ]],
        }],
        Some("EPSG:25832".into()),
        None,
    )
    .expect("extent");
    let full = sample(&s, &georef(), 1.0, None).unwrap();
    let dem = sample(&s, &georef(), 1.0, Some(&extent)).unwrap();
    let (mut kept, mut cut) = (0, 0);
    for row in 0..dem.height() {
        for col in 0..dem.width() {
            let [x, y] = dem.cell_centre(col, row);
            let got = dem.value(col, row).unwrap();
            if extent.contains(x, y) {
                assert_eq!(got.to_bits(), full.value(col, row).unwrap().to_bits());
                kept += 1;
            } else {
                assert!(got.is_nan(), "({col}, {row}) outside the trim: {got}");
                cut += 1;
            }
        }
    }
    // The hole's centre is cut, the triangle's interior is kept.
    assert!(kept > 250 && cut > 400, "kept {kept}, cut {cut}");
    let hole = [ox + 12.5, oy + 7.5];
    let col = ((hole[0] - dem.geo().left) / 1.0) as usize;
    let row = ((dem.geo().top - hole[1]) / 1.0) as usize;
    assert!(dem.value(col, row).unwrap().is_nan());
}

#[test]
fn the_dem_is_the_same_for_any_thread_count() {
    let s = bilinear();
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let four = rayon::ThreadPoolBuilder::new()
        .num_threads(4)
        .build()
        .unwrap();
    let a = one.install(|| sample(&s, &georef(), 0.1, None).unwrap());
    let b = four.install(|| sample(&s, &georef(), 0.1, None).unwrap());
    assert_eq!(bits(a.values()), bits(b.values()));
    assert_eq!(a.geo(), b.geo());
}

#[test]
fn bad_resolutions_and_huge_grids_are_errors() {
    let s = bilinear();
    for r in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let e = sample(&s, &georef(), r, None).unwrap_err();
        assert!(matches!(e, SampleError::Resolution(_)), "{e}");
        assert!(e.to_string().contains("expected a finite cell size"), "{e}");
    }
    let e = sample(&s, &georef(), 1e-4, None).unwrap_err();
    assert!(matches!(e, SampleError::TooManyCells { .. }), "{e}");
}

fn assert_same(a: &Dem, b: &Dem) {
    assert_eq!((a.width(), a.height()), (b.width(), b.height()));
    assert_eq!(a.geo(), b.geo());
    assert_eq!(a.crs(), b.crs());
    assert_eq!(bits(a.values()), bits(b.values()));
}

#[test]
fn geotiff_and_exr_round_trip_bit_for_bit() {
    let dir = scratch("roundtrip");
    let s = bilinear();
    let dem = sample(&s, &georef(), 0.5, None).unwrap();
    assert!(dem.nodata_count() > 0, "the edge cells are nodata");
    let crss = [
        Some("EPSG:25832".to_string()),
        Some("EPSG:4326".to_string()),
        Some("PROJCS[\"NAD83 / UTM zone 15N\",GEOGCS[\"NAD83\"]]".to_string()),
        None,
    ];
    for (i, crs) in crss.into_iter().enumerate() {
        let d = Dem::new(
            dem.width(),
            dem.height(),
            dem.values().to_vec(),
            dem.geo(),
            crs,
        )
        .unwrap();
        for ext in ["tif", "exr"] {
            let path = dir.join(format!("dem{i}.{ext}"));
            d.write(&path).expect("writes");
            let back = Dem::read(&path).expect("reads");
            assert_same(&back, &d);
        }
    }
    // The writer leaves only the files asked for.
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names.len(), 8, "{names:?}");
    std::fs::remove_dir_all(&dir).ok();
}

fn data(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

#[test]
fn the_real_dems_read_and_survive_a_rewrite() {
    let dir = scratch("real");
    let mn = Dem::read(data("lidar-dem-minnesota-1m.tif")).expect("reads");
    assert_eq!(
        (mn.width(), mn.height(), mn.crs()),
        (400, 400, Some("EPSG:26915"))
    );
    let zh = Dem::read(data("zurich-dem-25m.tif")).expect("reads");
    assert_eq!((zh.width(), zh.height()), (399, 366));
    assert_eq!((zh.geo().cell_width, zh.geo().cell_height), (25.0, 25.0));
    // int16, GDAL_NODATA -9999 (which no cell holds), no GeoKeys: whole metres of
    // Zurich's terrain and no CRS.
    assert_eq!(zh.nodata_count(), 0);
    assert_eq!(zh.crs(), None);
    let (lo, hi) = zh
        .values()
        .iter()
        .fold((f32::MAX, f32::MIN), |(a, b), &v| (a.min(v), b.max(v)));
    assert_eq!((lo, hi), (393.0, 870.0));
    assert!(zh.values().iter().all(|v| v.fract() == 0.0));
    for (name, dem) in [("mn", &mn), ("zh", &zh)] {
        for ext in ["tif", "exr"] {
            let path = dir.join(format!("{name}.{ext}"));
            dem.write(&path).expect("writes");
            assert_same(&Dem::read(&path).expect("reads"), dem);
        }
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn dem_files_with_unknown_extensions_or_missing_are_named() {
    let dem = Dem::new(
        1,
        1,
        vec![1.0],
        GeoTransform {
            left: 0.0,
            top: 1.0,
            cell_width: 1.0,
            cell_height: 1.0,
        },
        None,
    )
    .unwrap();
    let dir = scratch("ext");
    let png = dir.join("dem.png");
    let e = dem.write(&png).unwrap_err();
    assert!(matches!(e, DemError::Extension { .. }));
    assert!(e.to_string().contains("unknown DEM extension `png`"), "{e}");
    assert!(!png.exists());
    for missing in ["nope.tif", "nope.exr"] {
        let e = Dem::read(dir.join(missing)).unwrap_err();
        assert!(e.to_string().contains(missing), "{e}");
    }
    // An EXR without the georeferencing attributes names the one missing.
    let plain = dir.join("plain.exr");
    dunetess::field::exr::write(
        &plain,
        &dunetess::field::FieldChannels {
            width: 2,
            height: 1,
            channels: vec![("Z".into(), vec![1.0, 2.0])],
        },
    )
    .unwrap();
    let e = Dem::read(&plain).unwrap_err().to_string();
    assert!(
        e.contains("plain.exr") && e.contains("dunetess.left"),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

fn dunetess() -> Command {
    Command::new(env!("CARGO_BIN_EXE_dunetess"))
}

fn write_surface(dir: &Path) -> PathBuf {
    let path = dir.join("surface.lr");
    std::fs::write(&path, write_lr(&bilinear(), &georef())).unwrap();
    path
}

#[test]
fn the_grid_command_writes_both_formats_with_the_trim() {
    let dir = scratch("cli");
    let lr = write_surface(&dir);
    let (ox, oy) = (ORIGIN[0], ORIGIN[1]);
    let extent = Extent::new(
        vec![Polygon {
            outer: vec![
                [ox, oy],
                [ox + 20.0, oy],
                [ox + 20.0, oy + 10.0],
                [ox, oy + 10.0],
            ],
            holes: vec![],
        }],
        Some("EPSG:25832".into()),
        None,
    )
    .unwrap();
    let trim = dir.join("extent.geojson");
    extent.write_geojson(&trim).unwrap();
    let want = sample(&bilinear(), &georef(), 1.0, Some(&extent)).unwrap();
    for name in ["dem.tif", "dem.exr"] {
        let out = dir.join(name);
        let run = dunetess()
            .arg("grid")
            .arg(&lr)
            .args(["--resolution", "1.0", "--trim"])
            .arg(&trim)
            .arg("-o")
            .arg(&out)
            .output()
            .unwrap();
        assert!(
            run.status.success(),
            "{}",
            String::from_utf8_lossy(&run.stderr)
        );
        assert_same(&Dem::read(&out).unwrap(), &want);
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn the_grid_command_refuses_bad_input_and_writes_nothing() {
    let dir = scratch("cli-bad");
    let lr = write_surface(&dir);
    let bad_json = dir.join("bad.geojson");
    std::fs::write(
        &bad_json,
        r#"{"type":"Polygon","coordinates":[[[0,0],[1,0],[1,1]]]}"#,
    )
    .unwrap();
    let other_crs = dir.join("other.geojson");
    std::fs::write(
        &other_crs,
        r#"{"type":"Feature","properties":{"crs":"EPSG:4326"},"geometry":{"type":"Polygon","coordinates":[[[0,0],[1,0],[1,1],[0,0]]]}}"#,
    )
    .unwrap();
    let out = dir.join("dem.tif");
    let lr_s = lr.to_string_lossy().into_owned();
    let cases: Vec<(Vec<String>, &str)> = vec![
        (
            vec![lr_s.clone(), "--resolution".into(), "0".into()],
            "resolution 0",
        ),
        (
            vec![lr_s.clone(), "--resolution=-2".into()],
            "resolution -2",
        ),
        (
            vec![lr_s.clone(), "--resolution".into(), "NaN".into()],
            "resolution NaN",
        ),
        (
            vec!["missing.lr".into(), "--resolution".into(), "1".into()],
            "missing.lr",
        ),
        (
            vec![
                lr_s.clone(),
                "--resolution".into(),
                "1".into(),
                "--trim".into(),
                bad_json.to_string_lossy().into_owned(),
            ],
            "bad.geojson: $.coordinates[0]: expected a ring of at least 4 positions",
        ),
        (
            vec![
                lr_s.clone(),
                "--resolution".into(),
                "1".into(),
                "--trim".into(),
                other_crs.to_string_lossy().into_owned(),
            ],
            "EPSG:4326 is not the surface's EPSG:25832",
        ),
    ];
    for (args, want) in cases {
        let run = dunetess()
            .arg("grid")
            .args(&args)
            .arg("-o")
            .arg(&out)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&run.stderr);
        assert!(!run.status.success(), "{args:?}");
        assert!(err.contains(want), "{args:?}: {err}");
        assert!(!out.exists(), "{args:?} left an output");
    }
    let png = dir.join("dem.png");
    let run = dunetess()
        .arg("grid")
        .arg(&lr)
        .args(["--resolution", "1", "-o"])
        .arg(&png)
        .output()
        .unwrap();
    assert!(!run.status.success());
    assert!(String::from_utf8_lossy(&run.stderr).contains("unknown DEM extension `png`"));
    assert!(!png.exists());
    let mut left: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    left.sort();
    assert_eq!(left, ["bad.geojson", "other.geojson", "surface.lr"]);
    std::fs::remove_dir_all(&dir).ok();
}
