//! The robust test that flags outlier spikes before fitting.
//!
//! Multibeam surveys hold spikes: single soundings metres off the seabed (fish, bubbles,
//! multipath). Least squares follows them, and local refinement, which chases the
//! largest residuals, would spend its functions on them. So they are found first, from
//! the points alone, and left out of the fit (and reported).
//!
//! The test is local and robust. The plane is cut into square cells of about 16 points;
//! for each cell, a quadratic `z = a + b x + c y + d x^2 + e xy + f y^2` is fitted to the
//! points of the 3 x 3 cells around it by iteratively reweighted least squares with
//! Tukey's biweight, so that the spikes among them carry no weight. The scale is the
//! median absolute residual times 1.4826 (a standard deviation for Gaussian noise). A
//! point of the centre cell is a spike when its residual exceeds both `sigmas` scales
//! and `floor`. A quadratic follows a dune's crest over a few point spacings, where a
//! plane would leave the crest's curvature in the residuals; `floor` keeps the test from
//! flagging real relief where the noise is so small that the scale underestimates what
//! a quadratic cannot follow.

use rayon::prelude::*;

/// Points per cell aimed at.
const POINTS_PER_CELL: f64 = 16.0;
/// Fewer points than this around a cell, and no point of it is judged.
const MIN_NEIGHBOURS: usize = 12;
/// Reweighting passes.
const PASSES: usize = 4;
/// Tukey's biweight constant, in scales (95% efficiency under Gaussian noise).
const BIWEIGHT: f64 = 4.685;

/// The test's two thresholds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpikeTest {
    /// A spike is more than this many robust standard deviations off the local surface...
    pub sigmas: f64,
    /// ...and more than this far (in height units).
    pub floor: f64,
}

/// Which points (`[x, y, z]`, local coordinates) are spikes, for points `spacing` apart on
/// average.
#[must_use]
pub fn spikes(pts: &[[f64; 3]], spacing: f64, test: SpikeTest) -> Vec<bool> {
    let mut flags = vec![false; pts.len()];
    if pts.is_empty() {
        return flags;
    }
    let (mut x0, mut y0, mut x1, mut y1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
    for p in pts {
        x0 = x0.min(p[0]);
        y0 = y0.min(p[1]);
        x1 = x1.max(p[0]);
        y1 = y1.max(p[1]);
    }
    let cell = (spacing * POINTS_PER_CELL.sqrt()).max(f64::MIN_POSITIVE);
    // At most about 4 cells per point, whatever the spacing claims.
    let nx = (((x1 - x0) / cell).floor() as usize + 1).min(2 * pts.len() + 1);
    let ny = (((y1 - y0) / cell).floor() as usize + 1).min(2 * pts.len() + 1);
    let cx = |x: f64| (((x - x0) / cell) as usize).min(nx - 1);
    let cy = |y: f64| (((y - y0) / cell) as usize).min(ny - 1);
    let mut start = vec![0usize; nx * ny + 1];
    let cell_of: Vec<usize> = pts.iter().map(|p| cy(p[1]) * nx + cx(p[0])).collect();
    for &c in &cell_of {
        start[c + 1] += 1;
    }
    for i in 0..nx * ny {
        start[i + 1] += start[i];
    }
    let mut next = start.clone();
    let mut order = vec![0u32; pts.len()];
    for (p, &c) in cell_of.iter().enumerate() {
        order[next[c]] = p as u32;
        next[c] += 1;
    }
    let flagged: Vec<Vec<u32>> = (0..nx * ny)
        .into_par_iter()
        .map(|c| {
            if start[c] == start[c + 1] {
                return Vec::new();
            }
            let (i, j) = (c % nx, c / nx);
            let centre = [x0 + (i as f64 + 0.5) * cell, y0 + (j as f64 + 0.5) * cell];
            let mut around = Vec::new();
            for jj in j.saturating_sub(1)..=(j + 1).min(ny - 1) {
                for ii in i.saturating_sub(1)..=(i + 1).min(nx - 1) {
                    let k = jj * nx + ii;
                    around.extend_from_slice(&order[start[k]..start[k + 1]]);
                }
            }
            if around.len() < MIN_NEIGHBOURS {
                return Vec::new();
            }
            let Some((coef, scale)) = robust_quadratic(pts, &around, centre, cell) else {
                return Vec::new();
            };
            let limit = (test.sigmas * scale).max(test.floor);
            order[start[c]..start[c + 1]]
                .iter()
                .copied()
                .filter(|&p| residual(&coef, pts[p as usize], centre, cell).abs() > limit)
                .collect()
        })
        .collect();
    for list in flagged {
        for p in list {
            flags[p as usize] = true;
        }
    }
    flags
}

fn monomials(p: [f64; 3], centre: [f64; 2], cell: f64) -> [f64; 6] {
    let x = (p[0] - centre[0]) / cell;
    let y = (p[1] - centre[1]) / cell;
    [1.0, x, y, x * x, x * y, y * y]
}

fn residual(coef: &[f64; 6], p: [f64; 3], centre: [f64; 2], cell: f64) -> f64 {
    let m = monomials(p, centre, cell);
    p[2] - m.iter().zip(coef).map(|(a, b)| a * b).sum::<f64>()
}

/// The biweight quadratic through the points `idx` and its robust scale, or `None` where
/// the points do not determine a quadratic (all on a line or a conic's worth of points).
fn robust_quadratic(
    pts: &[[f64; 3]],
    idx: &[u32],
    centre: [f64; 2],
    cell: f64,
) -> Option<([f64; 6], f64)> {
    let mut w = vec![1.0; idx.len()];
    let mut coef = [0.0; 6];
    let mut scale = 0.0;
    let mut r = vec![0.0; idx.len()];
    for pass in 0..PASSES {
        let mut a = [[0.0; 6]; 6];
        let mut b = [0.0; 6];
        for (k, &p) in idx.iter().enumerate() {
            let q = pts[p as usize];
            let m = monomials(q, centre, cell);
            for i in 0..6 {
                b[i] += w[k] * m[i] * q[2];
                for j in 0..6 {
                    a[i][j] += w[k] * m[i] * m[j];
                }
            }
        }
        coef = crate::numeric::solve6(a, b)?;
        for (k, &p) in idx.iter().enumerate() {
            r[k] = residual(&coef, pts[p as usize], centre, cell);
        }
        let mut abs: Vec<f64> = r.iter().map(|x| x.abs()).collect();
        let mid = abs.len() / 2;
        abs.select_nth_unstable_by(mid, f64::total_cmp);
        scale = 1.4826 * abs[mid];
        if scale == 0.0 || pass + 1 == PASSES {
            break;
        }
        for (wk, rk) in w.iter_mut().zip(&r) {
            let t = rk / (BIWEIGHT * scale);
            *wk = if t.abs() < 1.0 {
                (1.0 - t * t).powi(2)
            } else {
                0.0
            };
        }
    }
    Some((coef, scale))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// A dune-like surface with steep and gentle flanks, noisy, with spikes planted.
    fn survey(n: usize, spikes_every: usize) -> (Vec<[f64; 3]>, Vec<bool>) {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let mut pts = Vec::with_capacity(n);
        let mut truth = Vec::with_capacity(n);
        for i in 0..n {
            let x: f64 = rng.random_range(0.0..400.0);
            let y: f64 = rng.random_range(0.0..300.0);
            let phase = (x / 120.0 + 0.1 * (y / 50.0).sin()).fract();
            let z = -40.0
                + 8.0
                    * if phase < 0.8 {
                        phase / 0.8
                    } else {
                        (1.0 - phase) / 0.2
                    }
                + 0.03 * rng.random_range(-1.7..1.7);
            let spike = i % spikes_every == 0;
            let z = if spike {
                z + if rng.random_bool(0.5) { 1.0 } else { -1.0 } * rng.random_range(1.0..6.0)
            } else {
                z
            };
            pts.push([x, y, z]);
            truth.push(spike);
        }
        (pts, truth)
    }

    #[test]
    fn planted_spikes_are_found_and_the_dunes_are_left_alone() {
        let (pts, truth) = survey(60_000, 500);
        let spacing = (400.0 * 300.0 / pts.len() as f64).sqrt();
        let f = spikes(
            &pts,
            spacing,
            SpikeTest {
                sigmas: 6.0,
                floor: 0.2,
            },
        );
        let found = f.iter().zip(&truth).filter(|(a, b)| **a && **b).count();
        let planted = truth.iter().filter(|&&t| t).count();
        let false_alarms = f.iter().zip(&truth).filter(|(a, b)| **a && !**b).count();
        assert!(
            found >= planted * 98 / 100,
            "found {found} of {planted} spikes"
        );
        // The crests and troughs are corners a quadratic cannot follow exactly; a few
        // points there may be flagged, never a visible share of the survey.
        assert!(
            false_alarms <= pts.len() / 1000,
            "{false_alarms} false alarms"
        );
    }

    #[test]
    fn the_flags_do_not_depend_on_the_thread_count() {
        let (pts, _) = survey(20_000, 300);
        let t = SpikeTest {
            sigmas: 6.0,
            floor: 0.2,
        };
        let one = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .expect("a pool")
            .install(|| spikes(&pts, 2.0, t));
        assert_eq!(one, spikes(&pts, 2.0, t));
    }

    #[test]
    fn collinear_and_tiny_inputs_flag_nothing_and_do_not_panic() {
        let line: Vec<[f64; 3]> = (0..100).map(|i| [i as f64, 2.0 * i as f64, 0.0]).collect();
        assert!(
            !spikes(
                &line,
                1.0,
                SpikeTest {
                    sigmas: 6.0,
                    floor: 0.1
                }
            )
            .contains(&true)
        );
        assert!(
            spikes(
                &[],
                1.0,
                SpikeTest {
                    sigmas: 6.0,
                    floor: 0.1
                }
            )
            .is_empty()
        );
        let one = [[1.0, 1.0, 5.0]];
        assert_eq!(
            spikes(
                &one,
                0.0,
                SpikeTest {
                    sigmas: 6.0,
                    floor: 0.1
                }
            ),
            vec![false]
        );
    }
}
