//! The surface's speed-against-accuracy measurement: the screen error of a drawn picture
//! within the tolerance, the sweep's CSV read back as written and refused with the line
//! named, and the committed lidar CSV's columns that the code alone determines
//! (patches, triangles, errors, pixels) equal to what the code measures now, so that a
//! change to the program that leaves the committed timings describing other work fails
//! until the sweep is rerun.

use std::path::Path;

use dunetess::csv_rows::CsvError;
use dunetess::figures::surface::accuracy;
use dunetess::figures::surface::tradeoff::{
    CSV_HEADER, SweepRow, TOLERANCES_PX, at_tolerance, to_csv,
};
use dunetess::layers;
use dunetess::render;
use dunetess::scene::Scene;

/// The sweep read as the file `surface-tradeoff.csv`.
fn parse_csv(text: &str) -> Result<Vec<SweepRow>, CsvError> {
    dunetess::figures::surface::tradeoff::parse_csv(Path::new("surface-tradeoff.csv"), text)
}

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn lidar_scene() -> Scene {
    Scene::load(&root().join("benches/scenes/surface-lidar.toml")).expect("lidar bench scene")
}

/// The measurement of one tolerance, as the bench takes it but untimed.
fn measure(scene: &Scene, tol: f32) -> (u64, u64, Option<accuracy::ScreenError>) {
    let s = at_tolerance(scene, tol);
    let prepared = layers::prepare(&s).expect("prepare");
    let frame = render::render(&s, prepared.layers());
    let surface = &prepared.surface_settings.as_ref().expect("surface").surface;
    let error = accuracy::measure(surface, &s, &frame.framebuffer).expect("evaluator");
    (
        prepared.surface.as_ref().expect("layer").num_patches() as u64,
        frame.stats.triangles_in,
        error,
    )
}

#[test]
fn the_drawn_lidar_surface_is_within_the_tolerance() {
    let mut scene = lidar_scene();
    scene.image.width = 480;
    scene.image.height = 270;
    for tol in [0.5f32, 4.0] {
        let (_, _, e) = measure(&scene, tol);
        let e = e.expect("measured pixels");
        assert!(e.pixels > 20_000, "only {} pixels measured", e.pixels);
        // Vertices snap to 1/256 px and depth is f32: a few hundredths of a pixel.
        assert!(
            e.max_px <= f64::from(tol) + 0.05,
            "max screen error {} px at {tol} px",
            e.max_px
        );
        assert!(e.p99_px <= e.max_px);
    }
}

fn row(tol: f32) -> SweepRow {
    SweepRow {
        tolerance_px: tol,
        patches: 756,
        triangles: 1234,
        oracle_ms: 12.5,
        gpu_ms: None,
        max_error_px: Some(0.1875),
        p99_error_px: Some(0.0625),
        pixels: 1000,
        frames: 5,
        threads: 2,
        width: 1920,
        height: 1080,
        elements: 1650,
        gpu: String::new(),
    }
}

#[test]
fn the_sweep_csv_reads_back_as_written() {
    let rows: Vec<SweepRow> = TOLERANCES_PX.iter().map(|&t| row(t)).collect();
    let mut with_gpu = rows.clone();
    with_gpu[0].gpu_ms = Some(2.25);
    with_gpu[0].gpu = "llvmpipe (LLVM 15.0.6 256 bits)".into();
    for rs in [rows, with_gpu] {
        assert_eq!(parse_csv(&to_csv(&rs)).unwrap(), rs);
    }
}

#[test]
fn a_bad_sweep_csv_names_its_line() {
    assert!(matches!(parse_csv(""), Err(CsvError::Empty { .. })));
    assert!(matches!(
        parse_csv("tolerance,triangles\n"),
        Err(CsvError::Header { line: 1, .. })
    ));
    let good = to_csv(&[row(1.0)]);
    let extra = format!("{good}1,2,3\n");
    assert!(matches!(
        parse_csv(&extra),
        Err(CsvError::Columns {
            line: 3,
            found: 3,
            ..
        })
    ));
    let bad = good.replace(",1234,", ",many,");
    let e = parse_csv(&bad).unwrap_err();
    assert!(
        matches!(
            e,
            CsvError::Cell {
                line: 2,
                column: "triangles",
                ..
            }
        ),
        "{e:?}"
    );
    assert_eq!(
        e.to_string(),
        r#"surface-tradeoff.csv:2: column triangles: "many" is not a whole number"#
    );
    let zero = format!(
        "{CSV_HEADER}\n{}",
        to_csv(&[row(0.0)]).lines().nth(1).unwrap()
    );
    assert!(matches!(
        parse_csv(&zero),
        Err(CsvError::Cell {
            line: 2,
            column: "tolerance_px",
            ..
        })
    ));
}

#[test]
fn the_committed_lidar_sweep_is_what_the_code_measures() {
    let text = std::fs::read_to_string(root().join("docs/surface-tradeoff-lidar.csv"))
        .expect("docs/surface-tradeoff-lidar.csv");
    let committed = parse_csv(&text).expect("committed CSV parses");
    let scene = lidar_scene();
    assert_eq!(committed.len(), TOLERANCES_PX.len());
    for (r, &tol) in committed.iter().zip(&TOLERANCES_PX) {
        assert_eq!(r.tolerance_px, tol);
        let (patches, triangles, e) = measure(&scene, tol);
        let f = |v: Option<f64>| v.map(|x| format!("{x:.4}"));
        let what = format!(
            "at {tol} px; rerun `{}`",
            "dunetess bench benches/scenes/surface-lidar.toml --tolerance-sweep docs/surface-tradeoff-lidar.csv"
        );
        assert_eq!(r.patches, patches, "patches {what}");
        assert_eq!(r.triangles, triangles, "triangles {what}");
        assert_eq!(
            f(r.max_error_px),
            f(e.map(|e| e.max_px)),
            "max error {what}"
        );
        assert_eq!(
            f(r.p99_error_px),
            f(e.map(|e| e.p99_px)),
            "p99 error {what}"
        );
        assert_eq!(r.pixels, e.map_or(0, |e| e.pixels), "pixels {what}");
    }
}
