//! The synthetic survey generator against its own truth: the files are reproducible and
//! read back, the seabed has the dunes it claims, the points scatter about the truth as
//! the noise model says, and the displacement truth is the shift a correlation finds.

use std::path::{Path, PathBuf};
use std::process::Command;

use dunetess::field::exr;
use dunetess::terrain::read_points;
use dunetess::terrain::synth::{
    self, Format, Survey, SynthSpec, TrainKind, Truth, displacement_field,
};

fn out_dir(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("synth-{name}"));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// The default seabed, sampled more thinly than the default so the tests stay quick.
fn small_spec() -> SynthSpec {
    SynthSpec {
        points: 60_000,
        ..SynthSpec::default()
    }
}

fn generate_on(threads: usize, spec: &SynthSpec) -> Survey {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(|| synth::generate(spec).unwrap())
}

fn files_of(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut names: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    names.sort();
    names
        .into_iter()
        .map(|n| {
            let bytes = std::fs::read(dir.join(&n)).unwrap();
            (n, bytes)
        })
        .collect()
}

#[test]
fn same_seed_same_bytes_for_any_thread_count_other_seed_other_bytes() {
    let spec = SynthSpec {
        points: 20_000,
        epochs: 3,
        ..SynthSpec::default()
    };
    let (a, b, c) = (out_dir("det-a"), out_dir("det-b"), out_dir("det-c"));
    synth::write_survey(&generate_on(1, &spec), &a, Format::Laz).unwrap();
    synth::write_survey(&generate_on(3, &spec), &b, Format::Laz).unwrap();
    let fa = files_of(&a);
    let names: Vec<&str> = fa.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(
        names,
        [
            "displacement-1-2.exr",
            "displacement-2-3.exr",
            "epoch-1.laz",
            "epoch-2.laz",
            "epoch-3.laz",
            "truth-1.tif",
            "truth-2.tif",
            "truth-3.tif",
            "truth.json"
        ]
    );
    for ((name, x), (_, y)) in fa.iter().zip(&files_of(&b)) {
        assert!(x == y, "{name} differs between 1 and 3 threads");
    }
    let other = SynthSpec { seed: 2, ..spec };
    synth::write_survey(&generate_on(2, &other), &c, Format::Laz).unwrap();
    let fc = files_of(&c);
    for ((name, x), (_, y)) in fa.iter().zip(&fc) {
        assert_ne!(x, y, "{name} is the same for seeds 1 and 2");
    }
}

#[test]
fn laz_and_xyz_read_back_with_crs_count_and_coordinates() {
    let spec = SynthSpec {
        points: 20_000,
        ..SynthSpec::default()
    };
    let survey = synth::generate(&spec).unwrap();
    let dir = out_dir("readback");
    synth::write_survey(&survey, &dir, Format::Laz).unwrap();
    let xyz = out_dir("readback-xyz");
    synth::write_survey(&survey, &xyz, Format::Xyz).unwrap();
    for (e, epoch) in survey.epochs.iter().enumerate() {
        let laz = read_points(&dir.join(format!("epoch-{}.laz", e + 1)), None).unwrap();
        assert_eq!(laz.len(), epoch.cloud.len());
        assert_eq!(laz.crs(), Some("EPSG:32630"));
        assert_eq!(
            laz.class_counts().unwrap().into_iter().collect::<Vec<_>>(),
            [(2, laz.len())]
        );
        let txt = read_points(&xyz.join(format!("epoch-{}.xyz", e + 1)), None).unwrap();
        assert_eq!(txt.len(), epoch.cloud.len());
        for i in (0..laz.len()).step_by(97) {
            let want = epoch.cloud.absolute(i).unwrap();
            for got in [laz.absolute(i).unwrap(), txt.absolute(i).unwrap()] {
                for k in 0..3 {
                    assert!(
                        (got[k] - want[k]).abs() <= 0.0005 + 1e-9,
                        "{got:?} {want:?}"
                    );
                }
            }
        }
        // Gaps and dropped beams take a few percent of the planned points.
        let n = epoch.cloud.len() as f64;
        assert!((0.7..1.3).contains(&(n / spec.points as f64)), "{n} points");
    }
    let truth: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("truth.json")).unwrap()).unwrap();
    assert_eq!(truth["crs"], "EPSG:32630");
    assert_eq!(truth["trains"].as_array().unwrap().len(), 5);
    for (e, epoch) in survey.epochs.iter().enumerate() {
        assert_eq!(truth["epochs"][e]["points"], epoch.cloud.len());
        assert_eq!(truth["epochs"][e]["spikes"], epoch.spikes());
    }
    // The spec in truth.json rebuilds the same seabed.
    let back: SynthSpec = serde_json::from_value(truth["spec"].clone()).unwrap();
    assert_eq!(Truth::new(&back), survey.truth);
}

/// Heights minus the floor along `p + s d`, s from -half to half by `step`.
fn relief(truth: &Truth, p: [f64; 2], d: [f64; 2], half: f64, step: f64) -> Vec<f64> {
    let n = (2.0 * half / step) as usize + 1;
    (0..n)
        .map(|i| {
            let s = -half + i as f64 * step;
            let (x, y) = (p[0] + s * d[0], p[1] + s * d[1]);
            truth.height(0, x, y) - truth.floor_height(x, y)
        })
        .collect()
}

/// The lag (in samples) of the first autocorrelation peak after the first zero.
fn dominant_period(v: &[f64]) -> Option<usize> {
    let mean = v.iter().sum::<f64>() / v.len() as f64;
    let d: Vec<f64> = v.iter().map(|x| x - mean).collect();
    let ac = |lag: usize| -> f64 {
        let n = d.len() - lag;
        d[..n]
            .iter()
            .zip(&d[lag..])
            .map(|(a, b)| a * b)
            .sum::<f64>()
            / n as f64
    };
    let lags: Vec<f64> = (0..d.len() * 3 / 4).map(ac).collect();
    let zero = lags.iter().position(|&a| a < 0.0)?;
    (zero + 1..lags.len() - 1)
        .filter(|&l| lags[l] >= lags[l - 1] && lags[l] >= lags[l + 1])
        .max_by(|&a, &b| lags[a].total_cmp(&lags[b]))
}

/// The strongest place where large train `t` is alone (over 99.9 % of the energy).
fn dominant_point(truth: &Truth, t: usize) -> ([f64; 2], f64) {
    let [w, h] = truth.extent;
    let mut best: Option<([f64; 2], f64)> = None;
    for j in 1..40 {
        for i in 1..60 {
            let (x, y) = (i as f64 * w / 60.0, j as f64 * h / 40.0);
            let a = truth.amplitudes(0.5, x, y);
            let all: f64 = a.iter().map(|v| v * v).sum();
            if a[t] * a[t] > 0.999 * all && best.is_none_or(|(_, b)| a[t] > b) {
                best = Some(([x, y], a[t]));
            }
        }
    }
    best.expect("every large train dominates somewhere")
}

#[test]
fn dune_heights_and_wavelengths_are_in_the_stated_ranges() {
    let truth = Truth::new(&SynthSpec::default());
    for t in &truth.trains {
        assert!((2.0..=30.0).contains(&t.height), "{t:?}");
        let range = match t.kind {
            TrainKind::Large => 250.0..=1000.0,
            TrainKind::Small => 100.0..=200.0,
        };
        assert!(range.contains(&t.wavelength), "{t:?}");
    }
    // Measured on seabeds of one train each, so that no other train blurs the transect.
    for seed in 1..=8 {
        let lone = Truth::new(&SynthSpec {
            seed,
            large_trains: 1,
            small_trains: 0,
            ..SynthSpec::default()
        });
        let t = &lone.trains[0];
        let a = t.direction.to_radians();
        let v = relief(&lone, t.field.centre, [a.cos(), a.sin()], t.wavelength, 1.0);
        let period = dominant_period(&v).expect("a periodic transect") as f64;
        assert!(
            (0.8 * t.wavelength..=1.25 * t.wavelength).contains(&period),
            "seed {seed}: measured {period} m, train {} m",
            t.wavelength
        );
        assert!((80.0..=1250.0).contains(&period), "{period}");
        // Trough to crest within half a wavelength of the field's centre.
        let c = v.len() / 2;
        let w = (t.wavelength / 2.0) as usize;
        let win = &v[c - w..=c + w];
        let h = win.iter().copied().fold(f64::MIN, f64::max)
            - win.iter().copied().fold(f64::MAX, f64::min);
        assert!(
            (2.0..=30.0).contains(&h),
            "seed {seed}: measured height {h} m"
        );
        assert!(
            h > 0.7 * t.height,
            "seed {seed}: {h} m of a {} m train",
            t.height
        );
    }
    // Depths: the seabed is below sea level within the documented band.
    let [w, h] = truth.extent;
    for j in 0..=20 {
        for i in 0..=30 {
            let z = truth.height(0, i as f64 * w / 30.0, j as f64 * h / 20.0);
            assert!((-72.0..=-18.0).contains(&z), "{z}");
        }
    }
}

#[test]
fn flat_patches_exist_between_the_dune_fields() {
    let truth = Truth::new(&SynthSpec::default());
    let [w, h] = truth.extent;
    let (mut flat, mut all) = (0, 0);
    for j in 0..50 {
        for i in 0..75 {
            let (x, y) = ((i as f64 + 0.5) * w / 75.0, (j as f64 + 0.5) * h / 50.0);
            all += 1;
            if truth.displacement(0, 1, x, y)[0].is_nan() {
                flat += 1;
            }
        }
    }
    let share = flat as f64 / all as f64;
    assert!((0.05..0.7).contains(&share), "flat share {share}");
}

#[test]
fn noise_of_non_spike_points_matches_the_model_and_spikes_are_counted() {
    let spec = small_spec();
    let survey = synth::generate(&spec).unwrap();
    let [ox, oy] = spec.origin;
    for (e, epoch) in survey.epochs.iter().enumerate() {
        let (mut sum2, mut norm2, mut sig2, mut n) = (0.0, 0.0, 0.0, 0usize);
        let mut near_nadir = Vec::new();
        for (i, p) in epoch.cloud.absolute_points().enumerate() {
            let r = p[2] - survey.truth.height(e, p[0] - ox, p[1] - oy);
            let sigma = f64::from(epoch.sigma[i]);
            if epoch.spike[i] {
                assert!(r.abs() > 0.5, "a spike of {r} m");
                continue;
            }
            assert!(r.abs() < 1.0, "a non-spike point {r} m off");
            sum2 += r * r;
            norm2 += (r / sigma) * (r / sigma);
            sig2 += sigma * sigma;
            n += 1;
            // Nadir beams in about 50 m of water carry the requested sigma.
            if sigma < spec.noise_sigma * 1.05 && (-52.0..-48.0).contains(&p[2]) {
                near_nadir.push(r);
            }
        }
        let rms = (sum2 / n as f64).sqrt();
        let expected = (sig2 / n as f64).sqrt();
        assert!(
            (rms / expected - 1.0).abs() < 0.2,
            "rms {rms} against {expected}"
        );
        let normalised = (norm2 / n as f64).sqrt();
        assert!((normalised - 1.0).abs() < 0.05, "{normalised}");
        assert!(near_nadir.len() > 200, "{}", near_nadir.len());
        let nadir_rms =
            (near_nadir.iter().map(|r| r * r).sum::<f64>() / near_nadir.len() as f64).sqrt();
        assert!(
            (nadir_rms / spec.noise_sigma - 1.0).abs() < 0.2,
            "nadir rms {nadir_rms}"
        );
        let spikes = epoch.spikes() as f64;
        let want = spec.spike_fraction * epoch.cloud.len() as f64;
        assert!(
            (spikes - want).abs() < 4.0 * want.sqrt() + 1.0,
            "{spikes} spikes, {want} expected"
        );
    }
}

/// The lag (metres) that best matches `b(s + lag)` to `a(s)` by normalised
/// cross-correlation, searched by 0.05 m.
fn best_lag(a: &dyn Fn(f64) -> f64, b: &dyn Fn(f64) -> f64, half: f64, reach: f64) -> f64 {
    let samples: Vec<f64> = (0..=(2.0 * half) as usize)
        .map(|i| -half + i as f64)
        .collect();
    let va: Vec<f64> = samples.iter().map(|&s| a(s)).collect();
    let ncc = |lag: f64| {
        let vb: Vec<f64> = samples.iter().map(|&s| b(s + lag)).collect();
        let (ma, mb) = (
            va.iter().sum::<f64>() / va.len() as f64,
            vb.iter().sum::<f64>() / vb.len() as f64,
        );
        let (mut ab, mut aa, mut bb) = (0.0, 0.0, 0.0);
        for (x, y) in va.iter().zip(&vb) {
            ab += (x - ma) * (y - mb);
            aa += (x - ma) * (x - ma);
            bb += (y - mb) * (y - mb);
        }
        ab / (aa * bb).sqrt()
    };
    let coarse = (0..=(2.0 * reach) as usize)
        .map(|i| -reach + i as f64)
        .max_by(|&x, &y| ncc(x).total_cmp(&ncc(y)))
        .unwrap();
    (0..=40)
        .map(|i| coarse - 1.0 + i as f64 * 0.05)
        .max_by(|&x, &y| ncc(x).total_cmp(&ncc(y)))
        .unwrap()
}

#[test]
fn displacement_truth_is_the_shift_a_transect_correlation_finds() {
    let truth = Truth::new(&SynthSpec::default());
    let large = truth
        .trains
        .iter()
        .filter(|t| t.kind == TrainKind::Large)
        .count();
    let mut checked = 0;
    for t in 0..large {
        // Trains that carry no small dunes: where one dominates, the seabed moves as one.
        if truth.trains.iter().any(|s| s.host == Some(t)) {
            continue;
        }
        let (p, amp) = dominant_point(&truth, t);
        assert!(amp > 2.0, "train {t} peaks at {amp} m");
        let d = truth.displacement(0, 1, p[0], p[1]);
        let m = truth.trains[t].migration;
        assert!(
            (d[0] - m[0]).abs() < 0.05 && (d[1] - m[1]).abs() < 0.05,
            "{d:?} {m:?}"
        );
        let len = d[0].hypot(d[1]);
        let k = truth.trains[t].direction.to_radians();
        for (dir, want) in [
            ([d[0] / len, d[1] / len], len),
            ([k.cos(), k.sin()], d[0] * k.cos() + d[1] * k.sin()),
        ] {
            let along = |e: usize| {
                let truth = &truth;
                move |s: f64| truth.height(e, p[0] + s * dir[0], p[1] + s * dir[1])
            };
            let lag = best_lag(&along(0), &along(1), 150.0, 30.0);
            assert!(
                (lag - want).abs() < 1.0,
                "train {t}: measured {lag} m along {dir:?}, truth {want} m"
            );
        }
        checked += 1;
    }
    assert!(checked > 0, "no train without small dunes");
}

#[test]
fn displacement_fields_are_written_with_the_truth() {
    let spec = SynthSpec {
        points: 5_000,
        ..SynthSpec::default()
    };
    let survey = synth::generate(&spec).unwrap();
    let dir = out_dir("fields");
    synth::write_survey(&survey, &dir, Format::Laz).unwrap();
    let back = exr::read(&dir.join("displacement-1-2.exr")).unwrap();
    assert_eq!((back.width, back.height), (150, 100));
    let field = displacement_field(&survey.truth, 0, 1, spec.truth_cell).unwrap();
    let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&back.channels[0].1), bits(field.dx()));
    assert_eq!(bits(&back.channels[1].1), bits(field.dy()));
    let (i, j) = (37, 61);
    let [x, y] = field.cell_centre(i, j);
    let d = survey.truth.displacement(0, 1, f64::from(x), f64::from(y));
    let at = j * 150 + i;
    if d[0].is_nan() {
        assert!(field.dx()[at].is_nan());
    } else {
        assert!((f64::from(field.dx()[at]) - d[0]).abs() < 1e-3);
        assert!((f64::from(field.dy()[at]) - d[1]).abs() < 1e-3);
    }
    assert!(field.dx().iter().any(|v| v.is_nan()), "no flat seabed");
    let moving: Vec<f32> = field
        .dx()
        .iter()
        .zip(field.dy())
        .filter(|(u, _)| !u.is_nan())
        .map(|(u, v)| u.hypot(*v))
        .collect();
    assert!(
        moving.iter().all(|&m| (3.0..=20.0).contains(&m)),
        "magnitudes out of 3..20 m"
    );
}

#[test]
fn swaths_leave_gaps_and_density_is_uneven() {
    let survey = synth::generate(&small_spec()).unwrap();
    let spec = &survey.spec;
    let epoch = &survey.epochs[0];
    let cell = 10.0;
    let (nx, ny) = (150, 100);
    let mut counts = vec![0u32; nx * ny];
    for p in epoch.cloud.absolute_points() {
        let i = (((p[0] - spec.origin[0]) / cell) as usize).min(nx - 1);
        let j = (((p[1] - spec.origin[1]) / cell) as usize).min(ny - 1);
        counts[j * nx + i] += 1;
    }
    // Empty cells away from the edges: the holes and the missing stretch of a line.
    let interior_empty = (5..ny - 5)
        .flat_map(|j| (5..nx - 5).map(move |i| (i, j)))
        .filter(|&(i, j)| counts[j * nx + i] == 0)
        .count();
    assert!(
        interior_empty >= 30,
        "{interior_empty} empty interior cells"
    );
    let mut full: Vec<u32> = counts.iter().copied().filter(|&c| c > 0).collect();
    full.sort_unstable();
    let (p10, p90) = (full[full.len() / 10], full[full.len() * 9 / 10]);
    assert!(
        p90 as f64 > 2.0 * p10 as f64,
        "density {p10} to {p90} per cell"
    );
}

fn dunetess(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_dunetess"))
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn bad_arguments_are_errors_not_panics_and_write_nothing() {
    let dir = out_dir("bad");
    let d = dir.to_str().unwrap();
    for (args, says) in [
        (vec!["--points", "5"], "points"),
        (vec!["--crs", "UTM30N"], "crs"),
        (vec!["--extent", "10x10"], "extent"),
        (vec!["--migration", "9,3"], "migration"),
        (vec!["--sigma=-1"], "noise_sigma"),
        (vec!["--extent", "wide"], "extent"),
        (vec!["--format", "tif"], "format"),
        (vec!["--epochs", "0"], "epochs"),
    ] {
        let mut all = vec!["synth", "-o", d];
        all.extend(&args);
        let out = dunetess(&all);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{args:?} succeeded");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert!(err.contains(says), "{args:?}: {err}");
        assert!(
            !dir.exists() || std::fs::read_dir(&dir).unwrap().next().is_none(),
            "{args:?} left files"
        );
    }
    let help = dunetess(&["synth", "--help"]);
    assert!(String::from_utf8_lossy(&help.stdout).contains("dunetess synth -o"));
}

#[test]
fn the_command_writes_a_survey() {
    let dir = out_dir("cli");
    let out = dunetess(&[
        "synth",
        "-o",
        dir.to_str().unwrap(),
        "--points",
        "10000",
        "--format",
        "xyz",
        "--seed",
        "5",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let cloud = read_points(&dir.join("epoch-2.xyz"), None).unwrap();
    assert!(cloud.len() > 5000);
    assert!(dir.join("truth.json").exists() && dir.join("displacement-1-2.exr").exists());
    // No temporary file is left behind.
    assert!(
        std::fs::read_dir(&dir).unwrap().all(|e| !e
            .unwrap()
            .file_name()
            .to_string_lossy()
            .starts_with('.'))
    );
}

#[test]
fn the_true_heights_are_written_as_a_georeferenced_dem_per_epoch() {
    let spec = small_spec();
    let survey = generate_on(2, &spec);
    let dir = out_dir("truth-dem");
    synth::write_survey(&survey, &dir, Format::Xyz).unwrap();
    for e in 0..spec.epochs {
        let dem = dunetess::field::Dem::read_geotiff(dir.join(format!("truth-{}.tif", e + 1)))
            .expect("the truth DEM reads");
        assert_eq!(dem.crs(), Some(spec.crs.as_str()));
        let g = dem.geo();
        assert_eq!(g.left, spec.origin[0]);
        assert_eq!(g.cell_width, spec.truth_cell);
        for (col, row) in [
            (0, 0),
            (dem.width() / 2, dem.height() / 3),
            (dem.width() - 1, dem.height() - 1),
        ] {
            let [x, y] = dem.cell_centre(col, row);
            let want = survey
                .truth
                .height(e, x - spec.origin[0], y - spec.origin[1]) as f32;
            assert_eq!(
                dem.value(col, row),
                Some(want),
                "epoch {e}, cell ({col}, {row})"
            );
        }
    }
}

/// A dated spec: each LAS header carries its epoch's date, the dunes move by their
/// migration per year times the years between the dates (so the true displacement over
/// an interval is the truth's rate times its length), and an undated survey's headers
/// carry no date.
#[test]
fn dated_epochs_carry_their_dates_and_move_by_the_years_between_them() {
    let spec = SynthSpec {
        points: 5_000,
        epochs: 3,
        dates: vec![
            "2014-03-01".into(),
            "2014-09-12".into(),
            "2016-03-01".into(),
        ],
        ..SynthSpec::default()
    };
    let survey = synth::generate(&spec).unwrap();
    let dir = out_dir("dated");
    synth::write_survey(&survey, &dir, Format::Laz).unwrap();
    for (e, date) in spec.dates.iter().enumerate() {
        let got = dunetess::terrain::las::survey_date(&dir.join(format!("epoch-{}.laz", e + 1)))
            .unwrap()
            .map(|d| d.to_string());
        assert_eq!(got.as_deref(), Some(date.as_str()));
    }
    let years = [195.0 / 365.25, (195.0 + 536.0) / 365.25];
    let (mut checked, truth) = (0, &survey.truth);
    for j in 0..20 {
        for i in 0..30 {
            let (x, y) = (50.0 * i as f64 + 25.0, 50.0 * j as f64 + 25.0);
            let d = truth.displacement(1, 2, x, y);
            let mid = 0.5 * (years[0] + years[1]);
            let r = truth.rate(mid, x, y);
            if d[0].is_nan() {
                assert!(r[0].is_nan());
                continue;
            }
            for k in 0..2 {
                let want = r[k] * (years[1] - years[0]);
                assert!((d[k] - want).abs() < 1e-9, "{d:?} vs {want}");
            }
            checked += 1;
        }
    }
    assert!(checked > 100, "{checked} nodes with dunes");
    let undated = synth::generate(&SynthSpec {
        dates: Vec::new(),
        ..spec.clone()
    })
    .unwrap();
    assert_eq!(undated.truth.time_of(2), 2.0);
    let plain = out_dir("undated");
    synth::write_survey(&undated, &plain, Format::Laz).unwrap();
    assert_eq!(
        dunetess::terrain::las::survey_date(&plain.join("epoch-1.laz")).unwrap(),
        None
    );
}
