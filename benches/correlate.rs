//! Cost of the correlation of two DEMs: a 150x150 synthetic dune pair (window 15,
//! search 8, step 2, 3 levels, the defaults) and the 400x400 lidar DEM of `tests/data`
//! against itself moved by 1.3 px (step 4). The comparison with OpenPIV and
//! scikit-image at equal window and search is `benches/correlation_compare.py`.

use std::f64::consts::PI;

use criterion::{Criterion, criterion_group, criterion_main};
use dunetess::correlate::{CorrelateOptions, correlate};
use dunetess::field::{Dem, GeoTransform};

fn dunes(x: f64, y: f64) -> f64 {
    let theta = 2.0 * PI * x / 24.0 + 0.8 * (2.0 * PI * y / 61.0).sin();
    40.0 + theta.sin()
        + 0.25 * (2.0 * theta).sin()
        + 0.15 * (2.0 * PI * (0.6 * x + 0.8 * y) / 9.0).sin()
}

fn dem(w: usize, f: impl Fn(f64, f64) -> f64) -> Dem {
    let mut v = Vec::with_capacity(w * w);
    for r in 0..w {
        for c in 0..w {
            v.push(f(c as f64, r as f64) as f32);
        }
    }
    let geo = GeoTransform {
        left: 0.0,
        top: 1000.0,
        cell_width: 8.0,
        cell_height: 8.0,
    };
    Dem::new(w, w, v, geo, None).unwrap()
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("correlate");
    g.sample_size(10);
    let (a, b) = (dem(150, dunes), dem(150, |x, y| dunes(x - 1.3, y + 0.4)));
    let opts = CorrelateOptions::default();
    g.bench_function("dunes_150", |x| {
        x.iter(|| correlate(&a, &b, &opts, |_| {}).unwrap())
    });
    let lidar = Dem::read(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/lidar-dem-minnesota-1m.tif"
    ))
    .unwrap();
    let w = lidar.width();
    let moved: Vec<f32> = (0..lidar.height())
        .flat_map(|r| {
            let l = &lidar;
            (0..w).map(move |c| {
                // A whole-pixel move plus a bilinear 0.3 px: cheap to make, enough to time.
                let at = |c: usize| l.value(c.min(w - 1), r).unwrap();
                let c0 = c.saturating_sub(1);
                0.7 * at(c0) + 0.3 * at(c0.saturating_sub(1))
            })
        })
        .collect();
    let b = Dem::new(w, lidar.height(), moved, lidar.geo(), None).unwrap();
    let a = Dem::new(
        w,
        lidar.height(),
        lidar.values().to_vec(),
        lidar.geo(),
        None,
    )
    .unwrap();
    let opts = CorrelateOptions {
        step: 4,
        ..CorrelateOptions::default()
    };
    g.bench_function("lidar_400_step4", |x| {
        x.iter(|| correlate(&a, &b, &opts, |_| {}).unwrap())
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
