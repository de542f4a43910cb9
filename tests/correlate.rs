//! The correlation's accuracy and its failure cases, on synthetic dune DEMs whose
//! second epoch is the first moved by a known field (evaluated analytically, so the
//! truth has no interpolation error), and on the real lidar DEM of `tests/data` warped
//! by a known smooth field:
//! - sub-pixel shifts spread over [0, 1): RMS error, bias, share of nodes more than a
//!   pixel off, and no pixel locking (the error does not depend on the fractional part);
//! - each failure case flagged with its reason rather than silently wrong: a flat
//!   seabed, a displacement beyond the search range, dunes shifted by half a wavelength,
//!   nodata holes and the grid's edges, and (with the spread test) straight crests
//!   along which a shift changes nothing;
//! - epochs on different grids (origin, extent, resolution), and bit-identical output
//!   for 1 and 2 threads.

use std::f64::consts::PI;
use std::path::PathBuf;

use dunetess::correlate::{CorrelateOptions, Displacement, Reason, correlate};
use dunetess::field::{Dem, GeoTransform};

/// A DEM of `w x h` cells of `cell` metres whose cell `(col, row)` holds
/// `f(col, row)` (continuous pixel coordinates, cell centres at integers).
fn dem(w: usize, h: usize, cell: f64, left: f64, top: f64, f: impl Fn(f64, f64) -> f64) -> Dem {
    let mut v = Vec::with_capacity(w * h);
    for r in 0..h {
        for c in 0..w {
            v.push(f(c as f64, r as f64) as f32);
        }
    }
    let geo = GeoTransform {
        left,
        top,
        cell_width: cell,
        cell_height: cell,
    };
    Dem::new(w, h, v, geo, Some("EPSG:32631".into())).unwrap()
}

/// Dunes with sinuous crests across x, ripples at two other headings and a regional
/// slope, in pixel coordinates: texture in both axes, as a real dune field has.
fn dunes(x: f64, y: f64) -> f64 {
    let theta = 2.0 * PI * x / 24.0 + 0.8 * (2.0 * PI * y / 61.0).sin();
    let dune = theta.sin() + 0.25 * (2.0 * theta).sin();
    let ripples = 0.15 * (2.0 * PI * (0.6 * x + 0.8 * y) / 9.0).sin()
        + 0.1 * (2.0 * PI * (-0.5 * x + 0.87 * y) / 13.0).sin();
    40.0 + 0.01 * x - 0.005 * y + dune + ripples
}

/// Regular periodic dunes (one wavelength `lambda`, straight crests along y with a
/// little texture along them that repeats with x's period too).
fn periodic(lambda: f64) -> impl Fn(f64, f64) -> f64 {
    move |x, y| {
        let theta = 2.0 * PI * x / lambda;
        40.0 + theta.sin()
            + 0.25 * (2.0 * theta).sin()
            + 0.2 * (2.0 * PI * y / 17.0).sin() * theta.cos()
    }
}

/// Epoch 2 of `f` moved by `d(x, y) = d0 + g * (x, y)` per axis (a linear field, so
/// the inverse map is exact): a feature at `p` in epoch 1 is at `p + d(p)` in epoch 2.
fn moved(f: impl Fn(f64, f64) -> f64, d0: [f64; 2], g: [f64; 2]) -> impl Fn(f64, f64) -> f64 {
    move |x, y| f((x - d0[0]) / (1.0 + g[0]), (y - d0[1]) / (1.0 + g[1]))
}

/// Node `(k, l)`'s position in epoch 1's pixels.
fn node_px(d: &Displacement, k: usize, l: usize) -> [f64; 2] {
    let step = d.node_step_m[0] / d.pixel_m[0];
    let half = (step as usize / 2) as f64;
    [k as f64 * step + half, l as f64 * step + half]
}

/// Errors of the valid nodes against `truth(px)` (epoch 1 pixel -> (dx, dy)).
struct Errors {
    /// `(error x, error y, true dx)` per valid node.
    e: Vec<(f64, f64, f64)>,
    valid: usize,
    nodes: usize,
}

impl Errors {
    fn of(d: &Displacement, truth: impl Fn([f64; 2]) -> [f64; 2]) -> Errors {
        let mut e = Vec::new();
        for l in 0..d.height {
            for k in 0..d.width {
                if d.reason(k, l) != Reason::Valid {
                    continue;
                }
                let t = truth(node_px(d, k, l));
                let i = l * d.width + k;
                e.push((f64::from(d.dx[i]) - t[0], f64::from(d.dy[i]) - t[1], t[0]));
            }
        }
        Errors {
            valid: e.len(),
            e,
            nodes: d.width * d.height,
        }
    }

    /// RMS of the vector error.
    fn rms(&self) -> f64 {
        let s: f64 = self.e.iter().map(|(x, y, _)| x * x + y * y).sum();
        (s / self.e.len().max(1) as f64).sqrt()
    }

    fn bias(&self) -> [f64; 2] {
        let n = self.e.len().max(1) as f64;
        [
            self.e.iter().map(|e| e.0).sum::<f64>() / n,
            self.e.iter().map(|e| e.1).sum::<f64>() / n,
        ]
    }

    /// Share of valid nodes more than one pixel off.
    fn far(&self) -> f64 {
        let n = self
            .e
            .iter()
            .filter(|(x, y, _)| (x * x + y * y).sqrt() > 1.0)
            .count();
        n as f64 / self.e.len().max(1) as f64
    }

    fn valid_fraction(&self) -> f64 {
        self.valid as f64 / self.nodes as f64
    }
}

fn count(d: &Displacement, r: Reason) -> usize {
    d.valid.iter().filter(|&&c| c == r.code()).count()
}

const W: usize = 150;

/// The sub-pixel case: `d(p) = d0 + G p` with dx rising from 2 to 3 px along a
/// diagonal (so that no two columns of nodes share a value) and dy from -1 to 0 down
/// the grid; the fractional parts cover [0, 1) evenly.
fn subpixel_case() -> (Displacement, impl Fn([f64; 2]) -> [f64; 2]) {
    let d0 = [2.0, -1.0];
    let s = 1.0 / (1.618 * W as f64);
    let g = [[s, 0.618 * s], [0.0, 1.0 / W as f64]];
    // p' = (I + G) p + d0, inverted.
    let (m00, m01, m10, m11) = (1.0 + g[0][0], g[0][1], g[1][0], 1.0 + g[1][1]);
    let det = m00 * m11 - m01 * m10;
    let moved = move |x: f64, y: f64| {
        let (u, v) = (x - d0[0], y - d0[1]);
        dunes((m11 * u - m01 * v) / det, (m00 * v - m10 * u) / det)
    };
    let a = dem(W, W, 8.0, 500_000.0, 6_000_000.0, dunes);
    let b = dem(W, W, 8.0, 500_000.0, 6_000_000.0, moved);
    let d = correlate(&a, &b, &CorrelateOptions::default(), |_| {}).unwrap();
    (d, move |p: [f64; 2]| {
        [
            d0[0] + g[0][0] * p[0] + g[0][1] * p[1],
            d0[1] + g[1][0] * p[0] + g[1][1] * p[1],
        ]
    })
}

#[test]
fn subpixel_shifts_are_measured_with_fewer_than_one_percent_of_valid_nodes_a_pixel_off() {
    let (d, truth) = subpixel_case();
    let e = Errors::of(&d, truth);
    eprintln!(
        "valid {:.3} rms {:.4} bias {:?} far {:.4}",
        e.valid_fraction(),
        e.rms(),
        e.bias(),
        e.far()
    );
    assert!(e.valid_fraction() > 0.7, "{}", e.valid_fraction());
    assert!(e.far() < 0.01, "{}", e.far());
    assert!(
        e.bias()[0].abs() < 0.02 && e.bias()[1].abs() < 0.02,
        "{:?}",
        e.bias()
    );
}

#[test]
fn subpixel_shifts_have_an_rms_error_of_at_most_0_05_px() {
    let (d, truth) = subpixel_case();
    let e = Errors::of(&d, truth);
    assert!(e.rms() <= 0.05, "rms {}", e.rms());
}

#[test]
fn the_error_does_not_depend_on_the_fractional_part_no_pixel_locking() {
    // Uniform shifts of 2 + f px for f in tenths: pixel locking would pull estimates
    // toward whole pixels, a positive mean error below f = 0.5 and a negative one above.
    let a = dem(100, 100, 8.0, 0.0, 2000.0, dunes);
    let mut means = Vec::new();
    for t in 0..10 {
        let f = f64::from(t) / 10.0;
        let b = dem(
            100,
            100,
            8.0,
            0.0,
            2000.0,
            moved(dunes, [2.0 + f, -0.5], [0.0, 0.0]),
        );
        let d = correlate(&a, &b, &CorrelateOptions::default(), |_| {}).unwrap();
        let e = Errors::of(&d, |_| [2.0 + f, -0.5]);
        assert!(e.valid_fraction() > 0.5, "f {f}: {}", e.valid_fraction());
        means.push(e.bias()[0]);
    }
    eprintln!("mean x error per tenth {means:.4?}");
    assert!(means.iter().all(|m| m.abs() < 0.01), "{means:?}");
}

#[test]
fn measured_fractional_parts_spread_as_the_true_ones_do() {
    // The nodes whose true fractional part lies in [0.1, 0.9), of the field where they
    // spread evenly over [0, 1): by tenths, the measured fractional parts follow the
    // true ones, and pixel locking would fill the two outer tenths, empty in truth.
    let (d, truth) = subpixel_case();
    let e = Errors::of(&d, truth);
    let (mut measured, mut actual) = ([0usize; 10], [0usize; 10]);
    let frac = |v: f64| v - v.floor();
    let tenth = |v: f64| ((frac(v) * 10.0) as usize).min(9);
    let mut total = 0;
    for &(ex, _, t) in &e.e {
        if !(1..9).contains(&tenth(t)) {
            continue;
        }
        total += 1;
        measured[tenth(t + ex)] += 1;
        actual[tenth(t)] += 1;
    }
    eprintln!("fractional parts: measured {measured:?} true {actual:?}");
    assert!(total > 2000, "{total}");
    for k in 1..9 {
        let (m, t) = (measured[k] as f64, actual[k] as f64);
        assert!(
            (m - t).abs() <= 0.1 * t,
            "measured {measured:?} true {actual:?}"
        );
    }
    assert!(
        measured[0] + measured[9] <= total / 100,
        "measured {measured:?}"
    );
}

#[test]
fn a_flat_seabed_is_flagged_low_texture_everywhere() {
    let a = dem(80, 80, 2.0, 0.0, 1000.0, |x, y| 30.0 + 0.01 * x + 0.02 * y);
    let b = dem(80, 80, 2.0, 0.0, 1000.0, |x, y| {
        30.0 + 0.01 * x + 0.02 * y + 0.1
    });
    let d = correlate(&a, &b, &CorrelateOptions::default(), |_| {}).unwrap();
    let low = count(&d, Reason::LowTexture);
    let nodata = count(&d, Reason::Nodata);
    assert_eq!(count(&d, Reason::Valid), 0);
    assert_eq!(low + nodata, d.valid.len());
    assert!(low > d.valid.len() / 2, "{low} of {}", d.valid.len());
}

#[test]
fn a_displacement_beyond_the_search_range_is_flagged_search_border() {
    let a = dem(W, W, 8.0, 0.0, 2000.0, dunes);
    let b = dem(
        W,
        W,
        8.0,
        0.0,
        2000.0,
        moved(dunes, [11.0, 0.5], [0.0, 0.0]),
    );
    let opts = CorrelateOptions {
        search: 6,
        ..CorrelateOptions::default()
    };
    let d = correlate(&a, &b, &opts, |_| {}).unwrap();
    let e = Errors::of(&d, |_| [11.0, 0.5]);
    let border = count(&d, Reason::SearchBorder);
    let with_data = d.valid.len() - count(&d, Reason::Nodata);
    eprintln!(
        "border {border} of {with_data}, valid {} far {}",
        e.valid,
        e.far()
    );
    assert!(
        border as f64 > 0.9 * with_data as f64,
        "{border} of {with_data}"
    );
    assert!(
        (e.valid as f64) < 0.01 * with_data as f64,
        "{} valid",
        e.valid
    );
}

#[test]
fn dunes_shifted_by_half_a_wavelength_are_flagged_ambiguous_not_wrong() {
    let f = periodic(20.0);
    let a = dem(W, W, 8.0, 0.0, 2000.0, &f);
    let b = dem(W, W, 8.0, 0.0, 2000.0, moved(&f, [10.0, 0.0], [0.0, 0.0]));
    let opts = CorrelateOptions {
        search: 14,
        ..CorrelateOptions::default()
    };
    let d = correlate(&a, &b, &opts, |_| {}).unwrap();
    // The truth is +10, and -10 looks the same: either is a right answer for the
    // pattern, but neither may be given as valid.
    let e = Errors::of(&d, |_| [10.0, 0.0]);
    let amb = count(&d, Reason::Ambiguous);
    let with_data = d.valid.len() - count(&d, Reason::Nodata);
    eprintln!(
        "ambiguous {amb} of {with_data}, valid {} far {}",
        e.valid,
        e.far()
    );
    assert!(amb as f64 > 0.5 * with_data as f64, "{amb} of {with_data}");
    assert!(
        e.far() * e.valid as f64 <= 0.01 * with_data as f64,
        "{} valid far {}",
        e.valid,
        e.far()
    );
}

/// Noise of standard deviation about `sigma` at cell `(x, y)` of epoch `e`, the same on
/// every run: a hash of the cell, not a random stream.
fn noise(sigma: f64, e: u64, x: f64, y: f64) -> f64 {
    let mut h = (x as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ (y as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F)
        ^ (e + 1).wrapping_mul(0x1656_67B1_9E37_79F9);
    let mut sum = 0.0;
    for _ in 0..4 {
        h ^= h >> 33;
        h = h.wrapping_mul(0xFF51_AFD7_ED55_8CCD);
        h ^= h >> 29;
        sum += (h >> 11) as f64 / (1u64 << 53) as f64;
    }
    // The sum of 4 uniforms has variance 1/3.
    sigma * (sum - 2.0) * 3f64.sqrt()
}

#[test]
fn straight_crests_give_the_component_across_them_and_no_vector() {
    // Crests run straight along y on the left (x < 60); from x = 60 to 90 ripples across
    // them fade in. The dunes move 1.3 px across the crests and 2.6 px along them, and
    // each epoch has its own noise. On the left a shift along the crests changes
    // nothing, so the noise places the match along them: those nodes must give no
    // vector, only the component across the crests (east, 1.3 px), and every node kept
    // valid must be right in both axes.
    let crest = |x: f64| (2.0 * PI * x / 24.0).sin() + 0.25 * (4.0 * PI * x / 24.0).sin();
    let ripples = |x: f64, y: f64| {
        let t = ((x - 60.0) / 30.0).clamp(0.0, 1.0);
        t * t
            * (3.0 - 2.0 * t)
            * (0.15 * (2.0 * PI * (0.6 * x + 0.8 * y) / 9.0).sin()
                + 0.1 * (2.0 * PI * (-0.5 * x + 0.87 * y) / 13.0).sin())
    };
    let seabed = move |x: f64, y: f64| 40.0 + crest(x) + ripples(x, y);
    let truth = [1.3, 2.6];
    let a = dem(W, W, 8.0, 0.0, 2000.0, |x, y| {
        seabed(x, y) + noise(0.02, 1, x, y)
    });
    let b = dem(W, W, 8.0, 0.0, 2000.0, |x, y| {
        seabed(x - truth[0], y - truth[1]) + noise(0.02, 2, x, y)
    });
    let opts = CorrelateOptions {
        max_spread: Some(0.25),
        ..CorrelateOptions::default()
    };
    let d = correlate(&a, &b, &opts, |_| {}).unwrap();
    let (mut straight, mut straight_valid, mut straight_spread) = (0, 0, 0);
    let (mut across_err, mut angles): (Vec<f64>, Vec<f64>) = (Vec::new(), Vec::new());
    let (mut textured, mut textured_valid) = (0, 0);
    let mut worst_along: f64 = 0.0;
    for l in 0..d.height {
        for k in 0..d.width {
            let [x, _] = node_px(&d, k, l);
            let r = d.reason(k, l);
            if r == Reason::Nodata {
                continue;
            }
            if x < 50.0 {
                straight += 1;
                straight_valid += usize::from(r == Reason::Valid);
                straight_spread += usize::from(r == Reason::AlongCrest);
                if r == Reason::AlongCrest {
                    // The component is measured along the node's own normal (east up
                    // to the noise): the truth seen along it, in pixels of 8 m (rows
                    // run south, so the normal's row component is minus its north one).
                    let i = l * d.width + k;
                    let a = f64::from(d.normal_angle[i]).to_radians();
                    angles.push(a.to_degrees().abs());
                    let seen = truth[0] * a.cos() - truth[1] * a.sin();
                    across_err.push(f64::from(d.normal[i]) / 8.0 - seen);
                }
            } else if x > 100.0 {
                textured += 1;
                textured_valid += usize::from(r == Reason::Valid);
            }
            if r == Reason::Valid {
                let i = l * d.width + k;
                worst_along = worst_along.max((f64::from(d.dy[i]) - truth[1]).abs());
            }
        }
    }
    let e = Errors::of(&d, |_| truth);
    eprintln!(
        "straight: {straight_valid} of {straight} valid, {straight_spread} across only; \
         textured: {textured_valid} of {textured} valid; worst along {worst_along:.3}, \
         rms {:.4} far {}",
        e.rms(),
        e.far()
    );
    assert!(
        worst_along <= 1.0,
        "a valid node {worst_along} px off along the crests"
    );
    assert_eq!(e.far(), 0.0, "valid nodes a pixel off: {}", e.far());
    assert_eq!(straight_valid, 0, "valid nodes on the straight crests");
    // Most of the others are still refused (ambiguous: the ridge's maxima along the
    // crests steer the coarser levels' checks; search border: the whole-pixel match
    // runs along the ridge to the candidates' edge), so only a share gives the
    // component yet.
    assert!(
        straight_spread > 50,
        "{straight_spread} of {straight} give the component across the crests"
    );
    let rms = (across_err.iter().map(|e| e * e).sum::<f64>() / across_err.len() as f64).sqrt();
    let worst = across_err.iter().map(|e| e.abs()).fold(0.0, f64::max);
    let mut abs: Vec<f64> = across_err.iter().map(|e| e.abs()).collect();
    let median_err = dunetess::numeric::median(&mut abs).unwrap();
    let median_angle = dunetess::numeric::median(&mut angles).unwrap();
    eprintln!(
        "across the straight crests: median error {median_err:.4} px, rms {rms:.4} px, \
         worst {worst:.3} px, normal {median_angle:.2} degrees from east (median)"
    );
    // The component is taken along the node's own estimate of the normal, which the
    // noise tilts by a few degrees: the match's free position along the crests (up to
    // the search range) then leaks into it, so the tail is wider than the sigmas say
    // (docs/correlation.md).
    assert!(
        median_err < 0.05 && rms < 0.2,
        "across: median {median_err}, rms {rms}, worst {worst}"
    );
    assert!(
        median_angle < 2.0,
        "normals {median_angle} degrees from east"
    );
    assert!(
        textured_valid as f64 > 0.5 * textured as f64,
        "{textured_valid} of {textured}"
    );
}

#[test]
fn straight_crests_with_the_default_options_keep_the_component_across_them() {
    // Crests straight along y everywhere, moved 1.3 px across and 2.6 px along them,
    // 2 cm of noise per epoch, the defaults (no strict split): the nodes whose NCC is
    // a ridge along the crests, which the ambiguity test would refuse for the maxima
    // along it, keep the component across the crests. What the defaults still get
    // wrong here (valid nodes a pixel off along the crests, which `max_spread` removes:
    // `straight_crests_give_the_component_across_them_and_no_vector`) is printed and
    // in docs/correlation.md.
    let crest = |x: f64| 40.0 + (2.0 * PI * x / 24.0).sin() + 0.25 * (4.0 * PI * x / 24.0).sin();
    let truth = [1.3, 2.6];
    let a = dem(W, W, 8.0, 0.0, 2000.0, |x, y| {
        crest(x) + noise(0.02, 1, x, y)
    });
    let b = dem(W, W, 8.0, 0.0, 2000.0, |x, y| {
        crest(x - truth[0]) + noise(0.02, 2, x, y)
    });
    let d = correlate(&a, &b, &CorrelateOptions::default(), |_| {}).unwrap();
    let e = Errors::of(&d, |_| truth);
    let along = count(&d, Reason::AlongCrest);
    eprintln!(
        "straight crests, defaults: {} valid ({} a pixel off), {along} across only, {} ambiguous",
        e.valid,
        e.far() * e.valid as f64,
        count(&d, Reason::Ambiguous)
    );
    assert!(along > 0, "no node keeps the component across the crests");
}

/// A hole of radius 12 px in epoch 1 at (60, 70), one of 8 px in epoch 2 at (100, 40),
/// the dunes moved by (1.4, -0.3) px between them.
fn holey_pair() -> (Dem, Dem, impl Fn(f64, f64) -> bool) {
    let hole = |x: f64, y: f64| (x - 60.0).hypot(y - 70.0) < 12.0;
    let a = dem(W, W, 8.0, 0.0, 2000.0, |x, y| {
        if hole(x, y) { f64::NAN } else { dunes(x, y) }
    });
    let shifted = moved(dunes, [1.4, -0.3], [0.0, 0.0]);
    let b = dem(W, W, 8.0, 0.0, 2000.0, |x, y| {
        if (x - 100.0).hypot(y - 40.0) < 8.0 {
            f64::NAN
        } else {
            shifted(x, y)
        }
    });
    (a, b, hole)
}

#[test]
fn unmasked_holes_and_edges_are_flagged_nodata_and_the_rest_stays_right() {
    let (a, b, hole) = holey_pair();
    // A minimum valid share of 1: any window touching nodata is refused.
    let opts = CorrelateOptions {
        min_valid: 1.0,
        ..CorrelateOptions::default()
    };
    let d = correlate(&a, &b, &opts, |_| {}).unwrap();
    let hw = (opts.window / 2) as f64;
    for l in 0..d.height {
        for k in 0..d.width {
            let [x, y] = node_px(&d, k, l);
            // Windows that reach a hole of epoch 1 or the grid's edge cannot be matched.
            let (xi, yi, r) = (x as isize, y as isize, hw as isize);
            let near_hole =
                (yi - r..=yi + r).any(|j| (xi - r..=xi + r).any(|i| hole(i as f64, j as f64)));
            let at_edge = x < hw || y < hw || x > W as f64 - 1.0 - hw || y > W as f64 - 1.0 - hw;
            if near_hole || at_edge {
                assert_eq!(d.reason(k, l), Reason::Nodata, "node {k},{l} at {x},{y}");
            }
        }
    }
    let e = Errors::of(&d, |_| [1.4, -0.3]);
    eprintln!(
        "valid {:.3} rms {:.4} far {}",
        e.valid_fraction(),
        e.rms(),
        e.far()
    );
    assert_eq!(e.far(), 0.0, "valid nodes a pixel off: {}", e.far());
    assert!(e.valid_fraction() > 0.6, "{}", e.valid_fraction());
}

#[test]
fn masked_windows_measure_the_nodes_by_the_holes_and_edges_and_stay_right() {
    let (a, b, hole) = holey_pair();
    let opts = CorrelateOptions::default();
    let d = correlate(&a, &b, &opts, |_| {}).unwrap();
    let unmasked = correlate(
        &a,
        &b,
        &CorrelateOptions {
            min_valid: 1.0,
            ..opts.clone()
        },
        |_| {},
    )
    .unwrap();
    let hw = (opts.window / 2) as isize;
    let n = (opts.window * opts.window) as f64;
    // Per node: the share of its epoch 1 window that is data (in the grid, not in the
    // hole), and whether it is only partly so.
    let share = |x: f64, y: f64| {
        let (xi, yi) = (x as isize, y as isize);
        let valid = (yi - hw..=yi + hw)
            .flat_map(|j| (xi - hw..=xi + hw).map(move |i| (i, j)))
            .filter(|&(i, j)| {
                i >= 0 && j >= 0 && i < W as isize && j < W as isize && !hole(i as f64, j as f64)
            })
            .count();
        valid as f64 / n
    };
    let (mut partial, mut partial_valid, mut refused) = (0, 0, 0);
    let mut partial_err = Vec::new();
    for l in 0..d.height {
        for k in 0..d.width {
            let [x, y] = node_px(&d, k, l);
            let f = share(x, y);
            if f < opts.min_valid {
                // Too little of epoch 1's window to match on.
                assert_eq!(d.reason(k, l), Reason::Nodata, "node {k},{l} at {x},{y}");
                refused += 1;
            } else if f < 1.0 && f > opts.min_valid + 0.1 {
                partial += 1;
                if d.reason(k, l) == Reason::Valid {
                    partial_valid += 1;
                    let i = l * d.width + k;
                    partial_err.push((f64::from(d.dx[i]) - 1.4).hypot(f64::from(d.dy[i]) + 0.3));
                }
            }
        }
    }
    let rms = (partial_err.iter().map(|e| e * e).sum::<f64>() / partial_err.len() as f64).sqrt();
    let worst = partial_err.iter().copied().fold(0.0, f64::max);
    let (e, u) = (
        Errors::of(&d, |_| [1.4, -0.3]),
        Errors::of(&unmasked, |_| [1.4, -0.3]),
    );
    eprintln!(
        "masked: valid {:.3} (unmasked {:.3}); windows partly data {partial_valid} of {partial} valid, rms {rms:.4} px, worst {worst:.3} px; {refused} refused",
        e.valid_fraction(),
        u.valid_fraction()
    );
    assert!(
        refused > 0 && partial > 200,
        "{refused} refused, {partial} partial"
    );
    assert!(
        partial_valid as f64 > 0.9 * partial as f64,
        "{partial_valid} of {partial} partly-data windows valid"
    );
    assert!(
        rms < 0.05 && worst < 0.5,
        "partly-data windows: rms {rms}, worst {worst}"
    );
    assert_eq!(e.far(), 0.0, "valid nodes a pixel off: {}", e.far());
    assert!(
        e.valid_fraction() > u.valid_fraction() + 0.15,
        "masked {} against unmasked {}",
        e.valid_fraction(),
        u.valid_fraction()
    );
}

/// Dunes whose crests are nearly straight across a window (wavelength 60 px, along y,
/// bending by 3 px over 200 px) carrying ripples of 10 px oblique to them: the coarse
/// levels see only the crests, so they cannot pin the shift along them, and the ripples
/// repeat every 10 px along their normal.
fn rippled_crests(x: f64, y: f64) -> f64 {
    let theta = 2.0 * PI * (x + 3.0 * (2.0 * PI * y / 200.0).sin()) / 60.0;
    let crest = theta.sin() + 0.25 * (2.0 * theta).sin();
    let (c, s) = (0.6, 0.8);
    let ripple = 0.12 * (2.0 * PI * (c * x + s * y) / 10.0).sin();
    40.0 + crest + ripple
}

#[test]
#[ignore = "the goal of issue 23 section 3, not met yet: at zero shift 28 valid nodes are \
            1.25 px off along the ripples' crests and the median error is 0.15 px"]
fn rippled_straight_crests_fool_no_level_at_any_shift_of_the_search_range() {
    const R: usize = 256;
    let opts = CorrelateOptions::default();
    for (t, truth) in [
        [0.0, 0.0],
        [0.4, -0.3],
        [2.6, 1.3],
        [-4.2, 3.1],
        [5.5, -6.4],
        [-7.0, -7.0],
    ]
    .into_iter()
    .enumerate()
    {
        let e = t as u64 * 2;
        let a = dem(R, R, 1.0, 0.0, 256.0, |x, y| {
            rippled_crests(x, y) + noise(0.01, e, x, y)
        });
        let b = dem(R, R, 1.0, 0.0, 256.0, |x, y| {
            rippled_crests(x - truth[0], y - truth[1]) + noise(0.01, e + 1, x, y)
        });
        let d = correlate(&a, &b, &opts, |_| {}).unwrap();
        let err = Errors::of(&d, |_| truth);
        let mut ex: Vec<f64> = err.e.iter().map(|e| e.0).collect();
        let mut ey: Vec<f64> = err.e.iter().map(|e| e.1).collect();
        let (mx, my) = (
            dunetess::numeric::median(&mut ex).unwrap_or(f64::NAN),
            dunetess::numeric::median(&mut ey).unwrap_or(f64::NAN),
        );
        let far = err.far() * err.valid as f64;
        eprintln!(
            "shift {truth:?}: {} valid of {}, {far} more than 1 px off, median error \
             ({mx:.3}, {my:.3}) px, ambiguous {}",
            err.valid,
            err.nodes,
            count(&d, Reason::Ambiguous)
        );
        assert_eq!(far, 0.0, "shift {truth:?}: valid nodes a pixel off");
        assert!(
            err.valid > err.nodes / 10,
            "shift {truth:?}: only {} of {} valid",
            err.valid,
            err.nodes
        );
        assert!(
            mx.abs() <= 0.05 && my.abs() <= 0.05,
            "shift {truth:?}: median error ({mx}, {my})"
        );
    }
}

#[test]
fn epoch_two_on_another_grid_is_resampled_by_its_georeferencing() {
    // Epoch 2: cells of 4 m instead of 8, an origin 20 m west and 12 m north, a smaller
    // extent; a feature moves by (1.5, 0.75) of epoch 1's pixels.
    let (left, top) = (10_000.0, 20_000.0);
    let a = dem(W, W, 8.0, left, top, dunes);
    let (bl, bt) = (left - 20.0, top + 12.0);
    let b = dem(260, 250, 4.0, bl, bt, |c, r| {
        // Epoch 2's cell centre in epoch 1's pixel coordinates.
        let x = (bl + (c + 0.5) * 4.0 - left) / 8.0 - 0.5;
        let y = (top - (bt - (r + 0.5) * 4.0)) / 8.0 - 0.5;
        dunes(x - 1.5, y - 0.75)
    });
    let d = correlate(&a, &b, &CorrelateOptions::default(), |_| {}).unwrap();
    let e = Errors::of(&d, |_| [1.5, 0.75]);
    eprintln!(
        "valid {:.3} rms {:.4} bias {:?}",
        e.valid_fraction(),
        e.rms(),
        e.bias()
    );
    // Epoch 2 covers 130 of epoch 1's 150 columns: the rest is nodata.
    assert!(e.valid_fraction() > 0.4, "{}", e.valid_fraction());
    assert!(e.rms() < 0.05, "{}", e.rms());
    assert!(e.far() < 0.01);
    // East and north follow from the pixels: dx 1.5 px of 8 m east, dy 0.75 px south.
    let i = d.valid.iter().position(|&c| c == 0).unwrap();
    assert!((f64::from(d.east[i]) - 8.0 * f64::from(d.dx[i])).abs() < 1e-3);
    assert!((f64::from(d.north[i]) + 8.0 * f64::from(d.dy[i])).abs() < 1e-3);
}

fn bits(d: &Displacement) -> Vec<u32> {
    [
        &d.dx,
        &d.dy,
        &d.east,
        &d.north,
        &d.correlation,
        &d.cov_xx,
        &d.cov_xy,
        &d.cov_yy,
        &d.normal,
        &d.normal_angle,
    ]
    .iter()
    .flat_map(|c| c.iter().map(|v| v.to_bits()))
    .chain(d.valid.iter().map(|&v| u32::from(v)))
    .collect()
}

#[test]
fn one_and_two_threads_give_bit_identical_fields() {
    let a = dem(90, 90, 8.0, 0.0, 2000.0, dunes);
    let b = dem(
        90,
        90,
        8.0,
        0.0,
        2000.0,
        moved(dunes, [1.3, 0.4], [0.004, -0.003]),
    );
    let run = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| correlate(&a, &b, &CorrelateOptions::default(), |_| {}).unwrap())
    };
    let (one, two) = (run(1), run(2));
    assert_eq!(bits(&one), bits(&two));
    assert!(count(&one, Reason::Valid) > 0);
}

#[test]
fn with_the_precision_split_one_and_two_threads_give_bit_identical_fields() {
    // The covariances are computed per node, so they must not depend on the threads
    // either; noise makes some nodes fail the split, so its verdicts are exercised.
    let a = dem(90, 90, 8.0, 0.0, 2000.0, |x, y| {
        dunes(x, y) + noise(0.05, 1, x, y)
    });
    let b = dem(90, 90, 8.0, 0.0, 2000.0, |x, y| {
        moved(dunes, [1.3, 0.4], [0.004, -0.003])(x, y) + noise(0.05, 2, x, y)
    });
    let opts = CorrelateOptions {
        max_spread: Some(0.25),
        ..CorrelateOptions::default()
    };
    let run = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| correlate(&a, &b, &opts, |_| {}).unwrap())
    };
    let (one, two) = (run(1), run(2));
    assert_eq!(bits(&one), bits(&two));
    let (valid, split) = (
        count(&one, Reason::Valid),
        count(&one, Reason::AlongCrest) + count(&one, Reason::LowTexture),
    );
    eprintln!("valid {valid}, split off {split}");
    assert!(valid > 0 && split > 0, "valid {valid}, split off {split}");
}

#[test]
fn each_level_is_reported_coarsest_first_and_the_last_is_the_result() {
    let a = dem(120, 120, 8.0, 0.0, 2000.0, dunes);
    let b = dem(
        120,
        120,
        8.0,
        0.0,
        2000.0,
        moved(dunes, [2.0, 1.0], [0.0, 0.0]),
    );
    let mut seen = Vec::new();
    let d = correlate(&a, &b, &CorrelateOptions::default(), |done| {
        seen.push((
            done.level,
            done.levels,
            done.displacement.width,
            done.displacement.clone(),
        ));
    })
    .unwrap();
    let levels: Vec<usize> = seen.iter().map(|s| s.0).collect();
    assert_eq!(levels, vec![2, 1, 0]);
    assert!(seen.iter().all(|s| s.1 == 3));
    // Each level's nodes are about twice as many across as the coarser one's.
    assert!(seen[0].2 * 2 <= seen[1].2 && seen[1].2 * 2 <= seen[2].2);
    assert_eq!(bits(&seen[2].3), bits(&d));
    assert_eq!(d.report.levels.len(), 3);
    let m = d.report.median_dx_px.unwrap();
    assert!((m - 2.0).abs() < 0.05, "{m}");
}

fn lidar() -> Dem {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/lidar-dem-minnesota-1m.tif");
    Dem::read(p).unwrap()
}

/// Lanczos-4 sample of `dem` at continuous pixel `(x, y)`: a different interpolator
/// from the matcher's, so the warp's own error does not cancel with the matcher's.
fn lanczos(dem: &Dem, x: f64, y: f64) -> f64 {
    let a = 4isize;
    let k = |t: f64| {
        if t.abs() < 1e-12 {
            1.0
        } else if t.abs() >= a as f64 {
            0.0
        } else {
            let p = PI * t;
            a as f64 * p.sin() * (p / a as f64).sin() / (p * p)
        }
    };
    let (fx, fy) = (x.floor() as isize, y.floor() as isize);
    let (mut s, mut ws) = (0.0, 0.0);
    for j in fy - a + 1..=fy + a {
        for i in fx - a + 1..=fx + a {
            let (ci, cj) = (
                i.clamp(0, dem.width() as isize - 1),
                j.clamp(0, dem.height() as isize - 1),
            );
            let w = k(x - i as f64) * k(y - j as f64);
            s += w * f64::from(dem.value(ci as usize, cj as usize).unwrap());
            ws += w;
        }
    }
    s / ws
}

#[test]
fn the_real_lidar_dem_warped_by_a_smooth_field_is_measured() {
    let a = lidar();
    let (w, h) = (a.width() as f64, a.height() as f64);
    // dx depends on y and dy on x (smooth, up to 1.6 px): epoch 2 at p' shows epoch 1
    // at p' - d(p').
    let field = move |x: f64, y: f64| {
        [
            1.1 + 0.5 * (2.0 * PI * y / h).sin(),
            -0.6 + 0.4 * (2.0 * PI * x / w).cos(),
        ]
    };
    let mut v = Vec::with_capacity(a.width() * a.height());
    for r in 0..a.height() {
        for c in 0..a.width() {
            let [dx, dy] = field(c as f64, r as f64);
            v.push(lanczos(&a, c as f64 - dx, r as f64 - dy) as f32);
        }
    }
    let b = Dem::new(a.width(), a.height(), v, a.geo(), a.crs().map(String::from)).unwrap();
    let opts = CorrelateOptions {
        step: 4,
        ..CorrelateOptions::default()
    };
    let d = correlate(&a, &b, &opts, |_| {}).unwrap();
    // The truth at epoch 1's p is d(p') with p' = p + d(p'), solved by fixed point.
    let e = Errors::of(&d, |p| {
        let mut q = p;
        for _ in 0..30 {
            let f = field(q[0], q[1]);
            q = [p[0] + f[0], p[1] + f[1]];
        }
        field(q[0], q[1])
    });
    eprintln!(
        "lidar valid {:.3} rms {:.4} bias {:?} far {:.4}",
        e.valid_fraction(),
        e.rms(),
        e.bias(),
        e.far()
    );
    assert!(e.valid_fraction() > 0.5, "{}", e.valid_fraction());
    assert!(e.far() < 0.01, "{}", e.far());
    assert!(e.rms() < 0.1, "{}", e.rms());
}

#[test]
fn the_sigmas_are_honest_error_over_sigma_has_a_deviation_near_one() {
    // Dunes moved by a sub-pixel shift, each epoch with its own noise: per component,
    // the error of the valid nodes over their own standard deviation must spread as a
    // unit normal does (a deviation between 0.7 and 1.5), at two noise levels.
    let truth = [1.37, -0.62];
    for sigma in [0.005, 0.02] {
        let a = dem(W, W, 8.0, 0.0, 2000.0, |x, y| {
            dunes(x, y) + noise(sigma, 0, x, y)
        });
        let b = dem(W, W, 8.0, 0.0, 2000.0, |x, y| {
            moved(dunes, truth, [0.0, 0.0])(x, y) + noise(sigma, 1, x, y)
        });
        let d = correlate(&a, &b, &CorrelateOptions::default(), |_| {}).unwrap();
        let (mut zx, mut zy) = (Vec::new(), Vec::new());
        for i in 0..d.dx.len() {
            if d.valid[i] != Reason::Valid.code() {
                continue;
            }
            let (ex, ey) = (f64::from(d.dx[i]) - truth[0], f64::from(d.dy[i]) - truth[1]);
            assert!(
                d.cov_xx[i].is_finite() && d.cov_yy[i].is_finite(),
                "valid node {i} has no covariance"
            );
            zx.push(ex / f64::from(d.cov_xx[i]).sqrt());
            zy.push(ey / f64::from(d.cov_yy[i]).sqrt());
        }
        let sd = |v: &[f64]| {
            let m = v.iter().sum::<f64>() / v.len() as f64;
            (v.iter().map(|z| (z - m) * (z - m)).sum::<f64>() / v.len() as f64).sqrt()
        };
        let (sx, sy) = (sd(&zx), sd(&zy));
        eprintln!(
            "noise {sigma}: {} valid nodes, error over sigma has deviation {sx:.2} in x, \
             {sy:.2} in y",
            zx.len()
        );
        assert!(zx.len() > 3000, "{} valid", zx.len());
        for s in [sx, sy] {
            assert!(
                (0.7..=1.5).contains(&s),
                "noise {sigma}: deviation {sx}, {sy}"
            );
        }
    }
}
