//! The model comparison of `terrain::models`: greedy TIN insertion reaches its threshold
//! and improves with every doubling of its vertices, a binned DEM of a plane is the plane,
//! the comparison's rows are a function of the input (all but the time), and its CSV
//! reads back what was written, with errors naming the line and cell for anything else.

use dunetess::csv_rows::CsvError;
use dunetess::terrain::models::{
    self, ErrorStats, Model, ModelRow, ModelsOptions, Survey, Tin, bin, to_csv,
};
use dunetess::terrain::synth::SynthSpec;
use proptest::prelude::*;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A smooth seabed-like height field: two crossing dune trains on a slope.
fn surface(x: f64, y: f64) -> f64 {
    0.01 * x + 2.0 * (x / 40.0).sin() * (y / 55.0).cos() + 0.5 * ((x + y) / 13.0).sin()
}

fn scattered(n: usize, seed: u64) -> Vec<[f64; 3]> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|_| {
            let x: f64 = rng.random_range(0.0..200.0);
            let y: f64 = rng.random_range(0.0..150.0);
            [x, y, surface(x, y)]
        })
        .collect()
}

/// The comparison's CSV read as the file `terrain-models.csv`.
fn parse_csv(text: &str) -> Result<Vec<ModelRow>, CsvError> {
    models::parse_csv(std::path::Path::new("terrain-models.csv"), text)
}

fn rms(tin: &Tin, pts: &[[f64; 3]]) -> f64 {
    let s: f64 = pts
        .iter()
        .map(|p| {
            let h = tin.height(p[0], p[1]).expect("inside the hull");
            (h - p[2]).powi(2)
        })
        .sum();
    (s / pts.len() as f64).sqrt()
}

#[test]
fn greedy_tin_reaches_its_threshold_and_improves_with_vertices() {
    let pts = scattered(6000, 3);
    let mut tin = Tin::new(&pts).unwrap();
    let start = tin.max_error();
    assert!(start > 1.0, "the hull alone should be far off: {start}");
    let mut last = f64::INFINITY;
    for budget in [32, 64, 128, 256, 512, 1024, 2048] {
        tin.refine_to(0.0, budget).unwrap();
        assert_eq!(tin.vertices(), budget);
        let e = rms(&tin, &pts);
        assert!(e < last, "{budget} vertices: rms {e} not below {last}");
        last = e;
    }
    let threshold = 0.01;
    assert!(tin.refine_to(threshold, usize::MAX).unwrap());
    assert!(tin.max_error() <= threshold);
    // The largest error over the points is the one the TIN reports.
    let worst = pts
        .iter()
        .map(|p| (tin.height(p[0], p[1]).unwrap() - p[2]).abs())
        .fold(0.0, f64::max);
    assert!(worst <= threshold, "worst {worst}");
    assert!(
        tin.vertices() < pts.len() / 2,
        "{} vertices",
        tin.vertices()
    );
}

#[test]
fn greedy_tin_is_a_function_of_its_points() {
    let pts = scattered(3000, 5);
    let run = || {
        let mut tin = Tin::new(&pts).unwrap();
        tin.refine_to(0.05, usize::MAX).unwrap();
        let probe: Vec<u64> = (0..200)
            .map(|i| {
                let (x, y) = (1.0 + f64::from(i) * 0.97, 2.0 + f64::from(i % 70) * 2.0);
                tin.height(x, y).map_or(0, f64::to_bits)
            })
            .collect();
        (tin.vertices(), probe)
    };
    assert_eq!(run(), run());
}

#[test]
fn a_binned_plane_is_the_plane_at_cell_centres() {
    let plane = |x: f64, y: f64| 3.0 + 0.25 * x - 0.125 * y;
    let res = 2.0;
    // Four points per cell, symmetric about its centre, so their mean position is the
    // centre and, on a plane, their mean height the plane's height there.
    let mut pts = Vec::new();
    for j in 0..20 {
        for i in 0..30 {
            let (cx, cy) = ((f64::from(i) + 0.5) * res, (f64::from(j) + 0.5) * res);
            for (dx, dy) in [(-0.6, -0.3), (0.6, 0.3), (-0.2, 0.7), (0.2, -0.7)] {
                let (x, y) = (cx + dx, cy + dy);
                pts.push([x, y, plane(x, y)]);
            }
        }
    }
    let dem = bin(&pts, res).unwrap();
    assert_eq!((dem.width(), dem.height()), (30, 20));
    for row in 0..20 {
        for col in 0..30 {
            let [x, y] = dem.local_cell_centre(col, row);
            let v = f64::from(dem.value(col, row).unwrap());
            assert!((v - plane(x, y)).abs() <= 1e-5, "cell {col},{row}: {v}");
        }
    }
    // Between the centres, bilinear interpolation of a plane is the plane.
    for k in 0..500 {
        let (x, y) = (
            1.0 + f64::from(k) * 0.113 % 58.0,
            1.0 + f64::from(k) * 0.071 % 38.0,
        );
        let v = dem.sample_local(x, y);
        assert!((v - plane(x, y)).abs() <= 1e-5, "({x}, {y}): {v}");
    }
}

fn small_survey() -> Survey {
    let spec = SynthSpec {
        extent: [300.0, 200.0],
        points: 6000,
        epochs: 1,
        ..SynthSpec::default()
    };
    Survey::synthetic("small", &spec).unwrap()
}

fn small_options() -> ModelsOptions {
    ModelsOptions {
        dem_scales: vec![1.0, 4.0],
        tolerances: vec![1.0, 0.3],
        ..ModelsOptions::default()
    }
}

fn without_time(rows: &[ModelRow]) -> Vec<ModelRow> {
    rows.iter()
        .map(|r| ModelRow {
            time_s: 0.0,
            ..r.clone()
        })
        .collect()
}

#[test]
fn comparison_rows_are_deterministic_but_for_the_time() {
    let survey = small_survey();
    let opts = small_options();
    let a = models::compare(&survey, &opts, |_| {}).unwrap();
    let b = models::compare(&survey, &opts, |_| {}).unwrap();
    assert_eq!(without_time(&a), without_time(&b));
    let models: Vec<Model> = a.iter().map(|r| r.model).collect();
    assert_eq!(
        models,
        [
            Model::Dem,
            Model::Dem,
            Model::Tin,
            Model::Tin,
            Model::Lr,
            Model::Lr
        ]
    );
    for r in &a {
        assert!(
            r.held_out > 400 && r.fit_points > 9 * r.held_out - 100,
            "{r:?}"
        );
        let e = r.error.expect("an error");
        let t = r.truth_error.expect("a truth error");
        assert!(e.rms <= e.p95.max(e.rms) && e.p95 <= e.max, "{r:?}");
        assert!(t.rms < 2.0, "{r:?}");
        if r.model != Model::Dem {
            assert_eq!(r.uncovered, 0.0, "{r:?}");
        }
    }
    // A tighter TIN threshold takes more vertices, and a coarser DEM fewer cells.
    assert!(a[3].dof > a[2].dof && a[1].dof < a[0].dof);
}

#[test]
fn comparison_runs_the_same_on_one_thread() {
    let survey = small_survey();
    let opts = small_options();
    let a = models::compare(&survey, &opts, |_| {}).unwrap();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let b = pool
        .install(|| models::compare(&survey, &opts, |_| {}))
        .unwrap();
    assert_eq!(without_time(&a), without_time(&b));
}

fn row(model: Model, truth: bool) -> ModelRow {
    let e = ErrorStats {
        rms: 0.123456,
        p95: 0.25,
        max: 1.5,
    };
    ModelRow {
        survey: "a survey".into(),
        model,
        setting: 0.25,
        dof: 1234,
        fit_points: 90000,
        held_out: 9999,
        uncovered: 0.125,
        error: Some(e),
        truth_error: truth.then_some(e),
        time_s: 1.5,
        stop: "tolerance".into(),
    }
}

#[test]
fn the_csv_reads_back() {
    let rows = vec![
        row(Model::Dem, true),
        row(Model::Tin, false),
        ModelRow {
            error: None,
            ..row(Model::Lr, false)
        },
    ];
    let text = to_csv(&rows);
    let back = parse_csv(&text).unwrap();
    assert_eq!(back, rows);
    assert_eq!(to_csv(&back), text);
}

#[test]
fn csv_errors_name_the_line_and_cell() {
    let good = to_csv(&[row(Model::Lr, true)]);
    let e = parse_csv("survey,model\n").unwrap_err().to_string();
    assert!(e.starts_with("terrain-models.csv:1: header"), "{e}");
    let bad = good.replace(",lr,", ",spline,");
    let e = parse_csv(&bad).unwrap_err().to_string();
    assert_eq!(
        e,
        r#"terrain-models.csv:2: column model: "spline" is not dem, tin or lr"#
    );
    let bad = good.replace(",1234,", ",-3,");
    let e = parse_csv(&bad).unwrap_err().to_string();
    assert!(e.starts_with("terrain-models.csv:2: column dof:"), "{e}");
    // One error statistic left empty beside the other two.
    let bad = good.replace(",0.123456,", ",,");
    let e = parse_csv(&bad).unwrap_err().to_string();
    assert!(
        e.starts_with("terrain-models.csv:2: column rms: \"\""),
        "{e}"
    );
    let bad = format!("{good}x,y\n");
    let e = parse_csv(&bad).unwrap_err().to_string();
    assert_eq!(e, "terrain-models.csv:3: 2 columns, expected 15");
    assert!(parse_csv("").is_err());
}

proptest! {
    #[test]
    fn the_csv_parser_never_panics(text in "(survey,model,setting,dof,fit_points,held_out,uncovered,rms,p95,max,truth_rms,truth_p95,truth_max,time_s,stop\n)?[-a-z0-9.,\n ]{0,300}") {
        let _ = parse_csv(&text);
    }

    #[test]
    fn rows_survive_the_csv(dof in 0usize..10_000_000, rms in 0.0f64..100.0, share in 0.0f64..1.0) {
        let r = ModelRow {
            dof,
            uncovered: (share * 1e6).round() / 1e6,
            error: Some(ErrorStats { rms: (rms * 1e6).round() / 1e6, p95: 1.0, max: 2.0 }),
            ..row(Model::Tin, false)
        };
        let back = parse_csv(&to_csv(std::slice::from_ref(&r))).unwrap();
        prop_assert_eq!(back, vec![r]);
    }
}
