//! FLIP (Andersson et al., "FLIP: A Difference Evaluator for Alternating Images", HPG
//! 2020), LDR variant, through NVIDIA's reference C++ code in the `nv-flip` crate.
//!
//! Counts say how many pixels differ; FLIP says how visible the differences are, which is
//! what decides whether a GPU image "looks like" the oracle's. The C++ code is built
//! without OpenMP, so its error map is a pure function of the inputs. The statistics are
//! computed here rather than with FLIP's histogram pool: the mean is a sum in f64 in row
//! order and the percentiles come from a full sort, so they are exact and deterministic
//! (the pool's weighted percentiles interpolate inside buckets).
//!
//! FLIP compares colour only: alpha is dropped (the exact and threshold metrics see it).

use crate::numeric::percentile;
use rayon::prelude::*;

use super::{CompareError, Rgba8Image};

/// Pixels per degree of visual angle of the FLIP paper's viewing setup: a 0.7 m wide
/// monitor of 3840 pixels seen from 0.7 m, 3840 * pi / 180 = 67.02.
pub const DEFAULT_PIXELS_PER_DEGREE: f32 = 67.0206;

/// Summary of a FLIP error map; every value is in [0, 1], 0 for identical images.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct FlipStats {
    /// Mean error, the single number the FLIP authors recommend.
    pub mean: f32,
    /// Nearest-rank 50th percentile.
    pub median: f32,
    /// Nearest-rank 95th percentile.
    pub p95: f32,
    /// Nearest-rank 99th percentile.
    pub p99: f32,
    /// Largest error.
    pub max: f32,
    /// The viewing condition the errors were computed for.
    pub pixels_per_degree: f32,
}

/// A FLIP error map and its statistics.
#[derive(Clone, Debug, PartialEq)]
pub struct FlipOutput {
    /// The statistics of `error_map`.
    pub stats: FlipStats,
    /// Width of the map (that of the images).
    pub width: u32,
    /// Height of the map.
    pub height: u32,
    /// Per-pixel error in [0, 1], rows top to bottom.
    pub error_map: Vec<f32>,
}

fn rgb8(img: &Rgba8Image) -> Vec<u8> {
    img.data()
        .chunks_exact(4)
        .flat_map(|p| [p[0], p[1], p[2]])
        .collect()
}

/// Rows of context a band of the image needs above and below it: FLIP's spatial filter
/// radius ceil(3 sqrt(0.04 / (2 pi^2)) ppd) plus its feature filter radius
/// ceil(3 * 0.5 * 0.082 ppd) (FLIP's `calculateSpatialFilterRadius` and
/// `setFeatureFilter`), plus slack for their f32 arithmetic. Each filter alone needs its
/// own radius; the sum is a safe bound.
fn band_margin(ppd: f32) -> usize {
    let ppd = f64::from(ppd);
    let spatial = (3.0 * (0.04 / (2.0 * std::f64::consts::PI.powi(2))).sqrt() * ppd).ceil();
    let feature = (1.5 * 0.082 * ppd).ceil();
    spatial as usize + feature as usize + 2
}

/// FLIP of rows [y0, y1) of the images, computed on those rows and `margin` rows of
/// context either side (clamped to the image), and cut back to [y0, y1).
///
/// LDR FLIP is a chain of per-pixel colour transforms and separable filters with
/// clamp-to-edge borders, and no image-wide quantity: every error depends only on the
/// input within the filter radii, read in the same order. A band with enough context
/// therefore gives bit-identical errors to the whole image, which the tests check.
fn flip_band(
    ref_rgb: &[u8],
    test_rgb: &[u8],
    w: usize,
    rows: std::ops::Range<usize>,
    margin: usize,
    ppd: f32,
) -> Vec<f32> {
    let h = ref_rgb.len() / (3 * w);
    let (s0, s1) = (
        rows.start.saturating_sub(margin),
        (rows.end + margin).min(h),
    );
    let context = |img: &[u8]| {
        nv_flip::FlipImageRgb8::with_data(w as u32, (s1 - s0) as u32, &img[s0 * w * 3..s1 * w * 3])
    };
    let map = nv_flip::flip(context(ref_rgb), context(test_rgb), ppd).to_vec();
    map[(rows.start - s0) * w..(rows.end - s0) * w].to_vec()
}

/// The whole error map, in horizontal bands of `band_rows` run in parallel.
fn flip_map(reference: &Rgba8Image, test: &Rgba8Image, ppd: f32, band_rows: usize) -> Vec<f32> {
    let (w, h) = (reference.width() as usize, reference.height() as usize);
    let (r, t) = (rgb8(reference), rgb8(test));
    let margin = band_margin(ppd);
    let bands: Vec<(usize, usize)> = (0..h)
        .step_by(band_rows.max(1))
        .map(|y0| (y0, (y0 + band_rows.max(1)).min(h)))
        .collect();
    let parts: Vec<Vec<f32>> = bands
        .into_par_iter()
        .map(|(y0, y1)| flip_band(&r, &t, w, y0..y1, margin, ppd))
        .collect();
    parts.concat()
}

/// Runs LDR FLIP of `test` against `reference` (both read as sRGB) at
/// `pixels_per_degree` ([`DEFAULT_PIXELS_PER_DEGREE`] unless the viewing setup is known).
///
/// The reference C++ code is single-threaded; the image is cut into bands with enough
/// context rows that the result is bit-identical to one call on the whole image (see
/// `flip_band`), and the bands run in parallel. Fails if the sizes differ or
/// `pixels_per_degree` is not in (0, 1000]; empty images give an empty map and zero
/// statistics.
pub fn flip(
    reference: &Rgba8Image,
    test: &Rgba8Image,
    pixels_per_degree: f32,
) -> Result<FlipOutput, CompareError> {
    reference.same_size(test)?;
    if !(pixels_per_degree > 0.0 && pixels_per_degree <= 1000.0) {
        return Err(CompareError::PixelsPerDegree(pixels_per_degree));
    }
    let (w, h) = (reference.width(), reference.height());
    let n = w as usize * h as usize;
    if n == 0 {
        return Ok(FlipOutput {
            stats: FlipStats {
                mean: 0.0,
                median: 0.0,
                p95: 0.0,
                p99: 0.0,
                max: 0.0,
                pixels_per_degree,
            },
            width: w,
            height: h,
            error_map: Vec::new(),
        });
    }
    // Bands a few times the context they carry, so that the overlap costs little, and
    // at least two per thread, so that the threads stay busy.
    let threads = rayon::current_num_threads().max(1);
    let band_rows = (4 * band_margin(pixels_per_degree)).max((h as usize).div_ceil(2 * threads));
    let error_map = flip_map(reference, test, pixels_per_degree, band_rows);

    // Per-row sums collected in row order, then added in that order: the mean does not
    // depend on how rayon split the rows.
    let row_sums: Vec<f64> = error_map
        .par_chunks(w as usize)
        .map(|row| row.iter().map(|&e| f64::from(e)).sum())
        .collect();
    let mean = (row_sums.iter().sum::<f64>() / n as f64) as f32;
    let mut sorted = error_map.clone();
    sorted.par_sort_unstable_by(f32::total_cmp);
    let stats = FlipStats {
        mean,
        // Nearest rank (crate::numeric), like every percentile the crate reports.
        median: percentile(&sorted, 0.5).expect("n > 0"),
        p95: percentile(&sorted, 0.95).expect("n > 0"),
        p99: percentile(&sorted, 0.99).expect("n > 0"),
        max: sorted[n - 1],
        pixels_per_degree,
    };
    Ok(FlipOutput {
        stats,
        width: w,
        height: h,
        error_map,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pattern(w: u32, h: u32, k: u32) -> Rgba8Image {
        Rgba8Image::from_fn(w, h, |x, y| {
            let v = (x * 7 + y * 13 + k * (x ^ y)) % 256;
            let edge = if (x + 2 * y + k) % 37 < 18 { 255 } else { 0 };
            [v as u8, edge, ((x * y + k) % 256) as u8, 255]
        })
    }

    #[test]
    fn compare_flip_in_bands_equals_flip_of_whole_image() {
        let (w, h) = (61, 157);
        let (a, b) = (pattern(w, h, 0), pattern(w, h, 3));
        for ppd in [DEFAULT_PIXELS_PER_DEGREE, 20.0, 130.0] {
            let whole = flip_map(&a, &b, ppd, h as usize);
            for band in [1, 7, 40, 100] {
                assert_eq!(flip_map(&a, &b, ppd, band), whole, "ppd {ppd}, band {band}");
            }
        }
    }

    #[test]
    fn compare_flip_rejects_bad_pixels_per_degree() {
        let a = pattern(4, 4, 0);
        for ppd in [0.0, -1.0, f32::NAN, f32::INFINITY, 5000.0] {
            assert!(matches!(
                flip(&a, &a, ppd),
                Err(CompareError::PixelsPerDegree(_))
            ));
        }
    }
}
