//! `terrain::fit`: LR B-spline approximation of surveys to a tolerance, on generated dune
//! surveys (with noise, spikes, a hole and uneven density) and on the real files.

use std::path::Path;

use dunetess::lr::io;
use dunetess::terrain::fit::{FitError, FitOptions, fit};
use dunetess::terrain::georef::{read_lr, write_lr};
use dunetess::terrain::{PointCloud, read_points};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// An asymmetric dune train over a gentle slope: stoss side 80% of the wavelength, lee
/// side 20%, smoothed corners, crests bending with y.
fn dune(x: f64, y: f64) -> f64 {
    let phase = (x / 90.0 + 0.15 * (y / 60.0).sin()).rem_euclid(1.0);
    let tri = if phase < 0.8 {
        phase / 0.8
    } else {
        (1.0 - phase) / 0.2
    };
    // A smooth step of the triangle wave keeps the profile C1, as sand is.
    let smooth = tri * tri * (3.0 - 2.0 * tri);
    -35.0 + 0.004 * x + 4.0 * smooth
}

struct Survey {
    cloud: PointCloud,
    truth: Vec<f64>,
    spike: Vec<bool>,
}

/// `n` points over 300 m x 200 m (denser in the left half, as overlapping swaths are),
/// Gaussian-ish noise `sigma`, every `spike_every`-th point a spike of 1.5 to 5 m, no
/// points within `hole` metres of (150, 100).
fn survey(n: usize, sigma: f64, spike_every: usize, hole: f64, seed: u64) -> Survey {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (mut pts, mut truth, mut spike) = (Vec::new(), Vec::new(), Vec::new());
    let origin = [472_000.0, 6_150_000.0, 0.0];
    let mut i = 0;
    while pts.len() < n {
        let x: f64 = if rng.random_bool(0.35) {
            rng.random_range(0.0..150.0)
        } else {
            rng.random_range(0.0..300.0)
        };
        let y: f64 = rng.random_range(0.0..200.0);
        if ((x - 150.0).powi(2) + (y - 100.0).powi(2)).sqrt() < hole {
            continue;
        }
        let t = dune(x, y);
        // The sum of three uniforms: bounded, nearly Gaussian, standard deviation sigma.
        let noise: f64 = (0..3).map(|_| rng.random_range(-1.0..1.0)).sum::<f64>() * sigma;
        let is_spike = spike_every > 0 && i % spike_every == spike_every / 2;
        let z = if is_spike {
            t + if rng.random_bool(0.5) { 1.0 } else { -1.0 } * rng.random_range(1.5..5.0)
        } else {
            t + noise
        };
        pts.push([origin[0] + x, origin[1] + y, z]);
        truth.push(t);
        spike.push(is_spike);
        i += 1;
    }
    let cloud = PointCloud::from_absolute(&pts, None, Some("EPSG:25832".into())).expect("cloud");
    Survey {
        cloud,
        truth,
        spike,
    }
}

fn opts(tolerance: f64) -> FitOptions {
    FitOptions {
        tolerance,
        ..FitOptions::default()
    }
}

/// The surface's height at absolute `(x, y)`.
fn height(f: &dunetess::terrain::fit::Fitted, x: f64, y: f64) -> f64 {
    let o = f.georef.origin;
    f.surface
        .point(x - o[0], y - o[1])
        .expect("inside the domain")[0]
        + o[2]
}

#[test]
fn a_noisy_dune_survey_is_fitted_to_the_tolerance_and_holds_on_unseen_points() {
    let s = survey(40_000, 0.01, 0, 0.0, 1);
    let f = fit(&s.cloud, &opts(0.05), |_| {}).expect("fits");
    let last = f.report.iterations.last().expect("iterations");
    assert!(
        last.within_tolerance >= 0.999,
        "within tolerance {} ({})",
        last.within_tolerance,
        f.report.stopped_by
    );
    // The errors list is the surface minus the point, for every point.
    for (p, (e, pt)) in f
        .errors
        .iter()
        .zip(s.cloud.absolute_points())
        .enumerate()
        .step_by(97)
    {
        let direct = height(&f, pt[0], pt[1]) - pt[2];
        assert!((direct - e).abs() < 1e-9, "point {p}: {direct} vs {e}");
    }
    // Unseen points of the same seabed: the truth at positions the fit never saw.
    let mut rng = ChaCha8Rng::seed_from_u64(99);
    let mut worse = 0;
    for _ in 0..2000 {
        let x: f64 = rng.random_range(1.0..299.0);
        let y: f64 = rng.random_range(1.0..199.0);
        let e = height(&f, 472_000.0 + x, 6_150_000.0 + y) - dune(x, y);
        if e.abs() > 0.05 {
            worse += 1;
        }
    }
    assert!(
        worse <= 20,
        "{worse} of 2000 unseen points beyond the tolerance"
    );
    // Refinement is local: the functions went where the lee sides are, not everywhere.
    assert!(
        last.functions < 40_000 / 4,
        "{} functions for 40,000 points",
        last.functions
    );
}

#[test]
fn the_same_survey_gives_the_same_bytes_for_any_thread_count() {
    let s = survey(8_000, 0.02, 400, 10.0, 2);
    let run = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("a pool")
            .install(|| {
                let f = fit(&s.cloud, &opts(0.05), |_| {}).expect("fits");
                write_lr(&f.surface, &f.georef)
            })
    };
    let one = run(1);
    assert_eq!(one, run(2));
    assert_eq!(one, run(3));
}

#[test]
fn spikes_are_left_out_and_do_not_pull_the_surface() {
    let s = survey(30_000, 0.01, 250, 0.0, 3);
    let f = fit(&s.cloud, &opts(0.05), |_| {}).expect("fits");
    let planted = s.spike.iter().filter(|&&x| x).count();
    let caught = f
        .spike
        .iter()
        .zip(&s.spike)
        .filter(|(a, b)| **a && **b)
        .count();
    assert!(caught * 100 >= planted * 97, "caught {caught} of {planted}");
    assert!(
        f.report.spikes <= planted + 30,
        "{} flagged",
        f.report.spikes
    );
    // Where a spike was, the surface is the seabed, not the spike.
    let pts: Vec<_> = s.cloud.absolute_points().collect();
    for (i, _) in s.spike.iter().enumerate().filter(|(_, x)| **x) {
        let e = height(&f, pts[i][0], pts[i][1]) - s.truth[i];
        assert!(
            e.abs() < 0.15,
            "spike {i}: the surface is {e} m off the seabed"
        );
    }
}

#[test]
fn a_hole_in_the_data_gets_no_wild_values() {
    let s = survey(30_000, 0.01, 0, 25.0, 4);
    let f = fit(&s.cloud, &opts(0.05), |_| {}).expect("fits");
    // Inside the hole the surface stays between the heights around it, with a margin of
    // a tenth of their range.
    let pts: Vec<_> = s.cloud.absolute_points().collect();
    let ring: Vec<f64> = pts
        .iter()
        .filter(|p| {
            let d = ((p[0] - 472_150.0).powi(2) + (p[1] - 6_150_100.0).powi(2)).sqrt();
            d < 35.0
        })
        .map(|p| p[2])
        .collect();
    let lo = ring.iter().copied().fold(f64::MAX, f64::min);
    let hi = ring.iter().copied().fold(f64::MIN, f64::max);
    let margin = 0.1 * (hi - lo);
    for i in -20..=20 {
        for j in -20..=20 {
            let (x, y) = (472_150.0 + i as f64, 6_150_100.0 + j as f64);
            if ((i * i + j * j) as f64).sqrt() > 24.0 {
                continue;
            }
            let z = height(&f, x, y);
            assert!(
                lo - margin <= z && z <= hi + margin,
                "({i}, {j}) in the hole: {z} outside [{lo}, {hi}] +- {margin}"
            );
        }
    }
}

#[test]
fn a_biquadratic_polynomial_is_reproduced_to_a_micrometre_without_smoothing() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let pts: Vec<[f64; 3]> = (0..2000)
        .map(|_| {
            let x: f64 = rng.random_range(0.0..100.0);
            let y: f64 = rng.random_range(0.0..50.0);
            [
                x,
                y,
                3.0 + 0.1 * x - 0.2 * y + 0.001 * x * y - 0.002 * y * y,
            ]
        })
        .collect();
    let cloud = PointCloud::from_absolute(&pts, None, None).expect("cloud");
    let o = FitOptions {
        smoothing: 0.0,
        spikes: None,
        tolerance: 1e-6,
        ..FitOptions::default()
    };
    let f = fit(&cloud, &o, |_| {}).expect("fits");
    assert_eq!(f.report.iterations.len(), 1, "no refinement needed");
    // Exact in exact arithmetic; the conjugate-gradient solve stops at a relative
    // residual of 1e-10.
    assert!(
        f.report.iterations[0].max_error < 1e-6,
        "{:?}",
        f.report.iterations[0]
    );
    assert_eq!(f.report.stopped_by, "tolerance");
}

#[test]
fn the_report_follows_the_iterations() {
    let s = survey(10_000, 0.01, 0, 0.0, 6);
    let mut seen = Vec::new();
    let f = fit(&s.cloud, &opts(0.05), |it| seen.push(it.clone())).expect("fits");
    assert_eq!(seen, f.report.iterations);
    for w in seen.windows(2) {
        assert_eq!(w[1].iteration, w[0].iteration + 1);
        assert!(w[1].functions > w[0].functions, "refinement adds functions");
        assert!(w[1].time_s >= w[0].time_s);
    }
    for it in &seen {
        assert!(it.rms_error >= it.mean_error && it.max_error >= it.rms_error);
        assert!((0.0..=1.0).contains(&it.within_tolerance));
        assert_eq!(it.free_functions + it.fixed_functions, it.functions);
    }
    assert_eq!(f.report.origin, s.cloud.origin());
    assert_eq!(f.report.crs.as_deref(), Some("EPSG:25832"));
}

#[test]
fn collinear_too_few_and_bad_settings_are_errors() {
    let line: Vec<[f64; 3]> = (0..100)
        .map(|i| [i as f64, 0.5 * i as f64, (i as f64).sin()])
        .collect();
    let cloud = PointCloud::from_absolute(&line, None, None).expect("cloud");
    assert!(matches!(
        fit(&cloud, &opts(0.05), |_| {}),
        Err(FitError::Collinear { .. })
    ));
    let few = PointCloud::from_absolute(
        &[[0.0, 0.0, 0.0], [1.0, 2.0, 0.0], [3.0, 1.0, 1.0]],
        None,
        None,
    )
    .expect("cloud");
    assert!(matches!(
        fit(&few, &opts(0.05), |_| {}),
        Err(FitError::TooFewPoints {
            points: 3,
            needed: 9,
            ..
        })
    ));
    let s = survey(1000, 0.01, 0, 0.0, 7);
    for (o, field) in [
        (opts(0.0), "--tolerance"),
        (opts(f64::NAN), "--tolerance"),
        (
            FitOptions {
                order: [1, 3],
                ..opts(0.05)
            },
            "--order",
        ),
        (
            FitOptions {
                smoothing: -1.0,
                ..opts(0.05)
            },
            "--smoothing",
        ),
        (
            FitOptions {
                extent: Some([10.0, 5.0, 0.0, 1.0]),
                ..opts(0.05)
            },
            "--extent",
        ),
    ] {
        match fit(&s.cloud, &o, |_| {}) {
            Err(FitError::Setting { field: f, .. }) => assert_eq!(f, field),
            other => panic!("{field}: expected a setting error, got {other:?}"),
        }
    }
}

#[test]
fn an_extent_fits_a_tile_alone() {
    let s = survey(20_000, 0.01, 0, 0.0, 8);
    let o = s.cloud.origin();
    // The left half of the survey, in the cloud's local frame.
    let tile = [
        472_000.0 - o[0],
        472_150.0 - o[0],
        6_150_000.0 - o[1],
        6_150_200.0 - o[1],
    ];
    let f = fit(
        &s.cloud,
        &FitOptions {
            extent: Some(tile),
            ..opts(0.05)
        },
        |_| {},
    )
    .expect("fits");
    assert_eq!(f.surface.domain(), tile);
    let inside = s
        .cloud
        .absolute_points()
        .filter(|p| p[0] <= 472_150.0)
        .count();
    assert_eq!(f.report.outside_extent, s.cloud.len() - inside);
    assert!(f.errors.iter().filter(|e| e.is_finite()).count() <= inside);
}

#[test]
fn the_real_norway_lidar_ground_is_fitted_and_written_with_its_crs() {
    let path = Path::new("tests/data/norway-32-1-472-150-76.laz");
    let cloud = read_points(path, Some(&[2, 9])).expect("reads");
    let f = fit(&cloud, &opts(0.25), |_| {}).expect("fits");
    let last = f.report.iterations.last().expect("iterations");
    // Sparse airborne lidar over rough ground: the fit reaches the data's resolution
    // with most points within a quarter metre.
    assert!(last.within_tolerance > 0.9, "{last:?}");
    assert!(last.rms_error < 0.2, "{last:?}");
    let text = write_lr(&f.surface, &f.georef);
    let (back, g) = read_lr(&text).expect("reads back");
    assert_eq!(g.crs.as_deref(), Some("EPSG:25832"));
    assert_eq!(g.origin, cloud.origin());
    assert_eq!(io::write(&back), io::write(&f.surface));
}

#[test]
fn noise_above_the_tolerance_stops_the_refinement_before_it_fits_the_noise() {
    // Noise with a standard deviation of the tolerance itself: a third of the points are
    // beyond it whatever the surface, so refining on would only follow the noise.
    let s = survey(20_000, 0.05, 0, 0.0, 9);
    let f = fit(&s.cloud, &opts(0.05), |_| {}).expect("fits");
    let last = f.report.iterations.last().expect("iterations");
    assert_eq!(f.report.stopped_by, "resolution", "{last:?}");
    // Fewer functions than half the points, and what is left is near the noise's
    // standard deviation rather than fitted into it.
    assert!(last.functions * 2 < s.cloud.len(), "{last:?}");
    assert!((0.035..0.07).contains(&last.rms_error), "{last:?}");
}
