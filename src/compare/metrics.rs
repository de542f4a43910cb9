//! The pixel-wise metrics: exact, per-channel threshold, and position-tolerant. Rows are
//! independent, so they run in parallel; every result is an integer count, summed
//! exactly, hence the same for any thread count.

use rayon::prelude::*;

use super::{CompareError, Rgba8Image};

/// Pixels whose four bytes are equal in both images.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub struct ExactMatch {
    /// Pixels equal in all four channels.
    pub matching: u64,
    /// Pixels compared.
    pub total: u64,
}

impl ExactMatch {
    /// The share of equal pixels in [0, 1]; two empty images are equal, share 1.
    #[must_use]
    pub fn share(&self) -> f64 {
        if self.total == 0 {
            1.0
        } else {
            self.matching as f64 / self.total as f64
        }
    }
}

/// Per-channel differences: how many pixels are within the threshold, the largest
/// difference, and how the per-pixel largest differences are spread.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize)]
pub struct ThresholdStats {
    /// The threshold t: a pixel is within it when every channel, alpha included, differs
    /// by at most t.
    pub threshold: u8,
    /// Pixels within the threshold.
    pub within: u64,
    /// Pixels compared.
    pub total: u64,
    /// The largest difference of any channel of any pixel (0 for identical images).
    pub max_diff: u8,
    /// `histogram[d]`: pixels whose largest channel difference is d (left out of
    /// serialized reports: 256 counts, mostly zero, that `max_diff` and `within` sum up).
    #[serde(skip)]
    pub histogram: [u64; 256],
}

impl ThresholdStats {
    /// The share of pixels within the threshold; 1 for empty images.
    #[must_use]
    pub fn share(&self) -> f64 {
        if self.total == 0 {
            1.0
        } else {
            self.within as f64 / self.total as f64
        }
    }
}

/// Position-tolerant comparison: a pixel matches when a pixel of the other image within
/// 1 px (its 3x3 neighbourhood, clamped at the borders) is within the threshold.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub struct TolerantStats {
    /// The per-channel threshold used for a match.
    pub threshold: u8,
    /// Pixels of A with no match near them in B (something in A that B lacks).
    pub a_unmatched: u64,
    /// Pixels of B with no match near them in A (something in B that A lacks).
    pub b_unmatched: u64,
    /// Pixels in each image.
    pub total: u64,
}

impl TolerantStats {
    /// The larger of the two directions' counts.
    #[must_use]
    pub fn max_unmatched(&self) -> u64 {
        self.a_unmatched.max(self.b_unmatched)
    }
}

/// Counts the pixels whose four bytes are equal. Fails if the sizes differ.
pub fn exact(a: &Rgba8Image, b: &Rgba8Image) -> Result<ExactMatch, CompareError> {
    a.same_size(b)?;
    let matching = (0..a.height as usize)
        .into_par_iter()
        .map(|y| {
            a.row(y)
                .chunks_exact(4)
                .zip(b.row(y).chunks_exact(4))
                .filter(|(p, q)| p == q)
                .count() as u64
        })
        .sum();
    Ok(ExactMatch {
        matching,
        total: a.pixel_count(),
    })
}

/// The largest absolute difference over the four channels of two pixels.
#[inline]
pub(super) fn max_channel_diff(p: &[u8], q: &[u8]) -> u8 {
    p.iter()
        .zip(q)
        .map(|(&x, &y)| x.abs_diff(y))
        .max()
        .unwrap_or(0)
}

/// Per-channel threshold statistics with threshold `t`. Fails if the sizes differ.
pub fn threshold(a: &Rgba8Image, b: &Rgba8Image, t: u8) -> Result<ThresholdStats, CompareError> {
    a.same_size(b)?;
    let histogram = (0..a.height as usize)
        .into_par_iter()
        .fold(
            || [0u64; 256],
            |mut h, y| {
                for (p, q) in a.row(y).chunks_exact(4).zip(b.row(y).chunks_exact(4)) {
                    h[max_channel_diff(p, q) as usize] += 1;
                }
                h
            },
        )
        .reduce(
            || [0u64; 256],
            |mut h, g| {
                h.iter_mut().zip(g).for_each(|(x, y)| *x += y);
                h
            },
        );
    let within = histogram[..=t as usize].iter().sum();
    let max_diff = histogram.iter().rposition(|&n| n > 0).unwrap_or(0) as u8;
    Ok(ThresholdStats {
        threshold: t,
        within,
        total: a.pixel_count(),
        max_diff,
        histogram,
    })
}

/// Marks, for row y of `a`, the pixels that have no pixel within `t` in the clamped 3x3
/// neighbourhood of the same position in `b`. Returns how many were marked.
pub(super) fn unmatched_row(
    a: &Rgba8Image,
    b: &Rgba8Image,
    y: usize,
    t: u8,
    out: &mut [bool],
) -> u64 {
    let (w, h) = (a.width as usize, a.height as usize);
    let rows = [y.saturating_sub(1), y, (y + 1).min(h - 1)];
    let ra = a.row(y);
    let mut count = 0;
    for x in 0..w {
        let p = &ra[x * 4..x * 4 + 4];
        // The same position first: in images that nearly agree it almost always matches.
        let hit = max_channel_diff(p, &b.row(y)[x * 4..x * 4 + 4]) <= t || {
            let (x0, x1) = (x.saturating_sub(1), (x + 1).min(w - 1));
            rows.iter().any(|&yy| {
                let rb = b.row(yy);
                (x0..=x1).any(|xx| max_channel_diff(p, &rb[xx * 4..xx * 4 + 4]) <= t)
            })
        };
        out[x] = !hit;
        count += u64::from(!hit);
    }
    count
}

fn unmatched_count(a: &Rgba8Image, b: &Rgba8Image, t: u8) -> u64 {
    (0..a.height as usize)
        .into_par_iter()
        .map_init(
            || vec![false; a.width as usize],
            |mask, y| unmatched_row(a, b, y, t, mask),
        )
        .sum()
}

/// Position-tolerant comparison with per-channel threshold `t`, both directions. Fails if
/// the sizes differ.
pub fn tolerant(a: &Rgba8Image, b: &Rgba8Image, t: u8) -> Result<TolerantStats, CompareError> {
    a.same_size(b)?;
    Ok(TolerantStats {
        threshold: t,
        a_unmatched: unmatched_count(a, b, t),
        b_unmatched: unmatched_count(b, a, t),
        total: a.pixel_count(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn compare_tolerant_matches_one_pixel_shift_exact_does_not() {
        let a = Rgba8Image::from_fn(8, 4, |x, _| if x < 4 { [0, 0, 0, 255] } else { [255; 4] });
        let b = Rgba8Image::from_fn(8, 4, |x, _| if x < 5 { [0, 0, 0, 255] } else { [255; 4] });
        assert_eq!(exact(&a, &b).unwrap().matching, 28);
        let t = tolerant(&a, &b, 0).unwrap();
        assert_eq!((t.a_unmatched, t.b_unmatched), (0, 0));
    }

    #[test]
    fn compare_threshold_histogram_sums_to_total() {
        let a = Rgba8Image::from_fn(5, 3, |x, y| [x as u8, y as u8, 0, 255]);
        let b = Rgba8Image::filled(5, 3, [0, 0, 0, 255]);
        let s = threshold(&a, &b, 1).unwrap();
        assert_eq!(s.histogram.iter().sum::<u64>(), 15);
        assert_eq!(s.max_diff, 4);
        assert_eq!(s.within, 4);
    }
}
