//! Small numerics that several layers need and that must mean one thing everywhere: the
//! solution of a small dense linear system, and the percentile every report quotes.
//!
//! # Percentiles
//!
//! Every "p95", "p99" or median a report, a chart or a check prints is the
//! **nearest-rank** percentile: the smallest sample with at least `q * n` samples at or
//! below it (rank `ceil(q n)`, at least 1). It is always one of the samples, and "p99 is
//! 0.3 px" says exactly that 99 % of them are at most 0.3 px. [`percentile`] is the only
//! definition in the crate; an algorithm that needs the arithmetic median (the mean of the
//! two middle samples of an even count) calls [`median`], which is named for what it is.
//!
//! # Taps
//!
//! Bilinear sampling of a grid of cell centres (a DEM, a displacement field, a coarse
//! correlation level) takes, along each axis, the lower of two neighbouring centres and
//! the weight of the upper one. [`tap`] (f64) and [`tap_f32`] (the same rule in f32, for
//! the fields the glyph program samples) are its one definition: the continuous index is
//! clamped onto the hull of the centres, so a position between the outermost centre and
//! the grid's edge takes that centre's value, and the lower tap stops one short of the
//! last centre so that the upper one exists (one centre: both taps are it, weight 0).
//!
//! This module sits below every layer and knows nothing of what it computes for.

/// The nearest-rank `q` percentile of `sorted` (ascending, `0 <= q <= 1`), as the module
/// docs define it; `None` when empty.
#[must_use]
pub fn percentile<T: Copy>(sorted: &[T], q: f64) -> Option<T> {
    let n = sorted.len();
    if n == 0 {
        return None;
    }
    let rank = libm::ceil(q * n as f64) as usize;
    Some(sorted[rank.clamp(1, n) - 1])
}

/// [`percentile`] of `v`, sorted in place first (NaN sorts last, by `total_cmp`).
pub fn percentile_of(v: &mut [f64], q: f64) -> Option<f64> {
    v.sort_by(f64::total_cmp);
    percentile(v, q)
}

/// The arithmetic median of `v` (sorted in place): the middle sample, or the mean of the
/// two middle ones for an even count; `None` when empty.
pub fn median(v: &mut [f64]) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    Some(if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    })
}

/// The lower tap and the weight of the upper one for the continuous centre index `c` on
/// an axis of `n >= 1` centres (the module docs' rule).
#[must_use]
#[inline]
pub fn tap(c: f64, n: usize) -> (usize, f64) {
    let c = c.clamp(0.0, (n - 1) as f64);
    let i = (libm::floor(c) as usize).min(n.saturating_sub(2));
    (i, c - i as f64)
}

/// [`tap`] in f32.
#[must_use]
#[inline]
pub fn tap_f32(c: f32, n: usize) -> (usize, f32) {
    let c = c.clamp(0.0, (n - 1) as f32);
    let i = (libm::floorf(c) as usize).min(n.saturating_sub(2));
    (i, c - i as f32)
}

/// The solution of `a x = b` for a 6 x 6 system by Gaussian elimination with partial
/// pivoting; `None` when a pivot falls below `1e-12` of the largest diagonal entry (a
/// numerically singular system: a window without texture in some direction, points that
/// do not span a quadric) or is NaN.
// The indices are the matrix's: the loops read as the textbook does, and a NaN pivot
// must fail the comparison.
#[allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord)]
#[must_use]
pub fn solve6(mut a: [[f64; 6]; 6], mut b: [f64; 6]) -> Option<[f64; 6]> {
    let scale = (0..6).map(|i| a[i][i].abs()).fold(0.0, f64::max);
    if !(scale > 0.0) {
        return None;
    }
    for col in 0..6 {
        let piv = (col..6)
            .max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))
            .expect("rows remain");
        if !(a[piv][col].abs() > 1e-12 * scale) {
            return None;
        }
        a.swap(col, piv);
        b.swap(col, piv);
        for r in col + 1..6 {
            let f = a[r][col] / a[col][col];
            for c in col..6 {
                a[r][c] -= f * a[col][c];
            }
            b[r] -= f * b[col];
        }
    }
    let mut x = [0.0; 6];
    for r in (0..6).rev() {
        let mut s = b[r];
        for c in r + 1..6 {
            s -= a[r][c] * x[c];
        }
        x[r] = s / a[r][r];
    }
    Some(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_nearest_rank_percentile_is_a_sample_with_q_of_them_at_or_below() {
        let v: Vec<f64> = (1..=100).map(f64::from).collect();
        assert_eq!(percentile(&v, 0.95), Some(95.0));
        assert_eq!(percentile(&v, 0.99), Some(99.0));
        assert_eq!(percentile(&v, 0.0), Some(1.0));
        assert_eq!(percentile(&v, 1.0), Some(100.0));
        let five = [1.0, 2.0, 3.0, 4.0, 5.0];
        assert_eq!(percentile(&five, 0.5), Some(3.0));
        // 0.9 * 5 = 4.5: rank 5, the largest.
        assert_eq!(percentile(&five, 0.9), Some(5.0));
        assert_eq!(percentile::<f64>(&[], 0.5), None);
        let mut shuffled = vec![3.0, f64::NAN, 1.0, 2.0];
        assert_eq!(percentile_of(&mut shuffled, 0.75), Some(3.0));
    }

    #[test]
    fn taps_clamp_onto_the_centres_and_keep_an_upper_tap() {
        assert_eq!(tap(-0.3, 4), (0, 0.0));
        assert_eq!(tap(1.25, 4), (1, 0.25));
        // The last centre and beyond: the lower tap is the one before it, weight 1.
        assert_eq!(tap(3.0, 4), (2, 1.0));
        assert_eq!(tap(7.5, 4), (2, 1.0));
        assert_eq!(tap(0.7, 1), (0, 0.0));
        assert_eq!(tap_f32(1.25, 4), (1, 0.25));
        assert_eq!(tap_f32(9.0, 4), (2, 1.0));
    }

    #[test]
    fn the_median_of_an_even_count_is_the_mean_of_the_middle_two() {
        assert_eq!(median(&mut [4.0, 1.0, 3.0, 2.0]), Some(2.5));
        assert_eq!(median(&mut [5.0, 1.0, 3.0]), Some(3.0));
        assert_eq!(median(&mut []), None);
    }

    #[test]
    fn solve6_solves_a_well_posed_system_and_refuses_a_singular_one() {
        let mut a = [[0.0; 6]; 6];
        for (i, row) in a.iter_mut().enumerate() {
            for (j, x) in row.iter_mut().enumerate() {
                *x = 1.0 / (1.0 + (i as f64 - j as f64).abs()) + if i == j { 3.0 } else { 0.0 };
            }
        }
        let truth = [1.0, -2.0, 0.5, 3.0, -1.5, 2.0];
        let b: [f64; 6] = std::array::from_fn(|i| (0..6).map(|j| a[i][j] * truth[j]).sum());
        let x = solve6(a, b).unwrap();
        for (x, t) in x.iter().zip(truth) {
            assert!((x - t).abs() < 1e-12, "{x} vs {t}");
        }
        // Two equal rows: singular.
        a[5] = a[4];
        assert_eq!(solve6(a, b), None);
        a[0][0] = f64::NAN;
        assert_eq!(solve6(a, b), None);
    }
}
