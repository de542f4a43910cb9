//! All metrics of one comparison in a [`Report`], and the [`Tolerance`] a scene accepts.

use std::fmt;
use std::path::{Path, PathBuf};

use super::diff::{DiffStyle, diff_image, flip_image};
use super::flip::{DEFAULT_PIXELS_PER_DEGREE, FlipOutput, FlipStats, flip};
use super::io::{read_png, sibling_path, write_png};
use super::metrics::{ExactMatch, ThresholdStats, TolerantStats, exact, threshold, tolerant};
use super::{CompareError, Rgba8Image};
use crate::color::ColorMap;

/// What [`compare`] measures.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CompareOptions {
    /// Per-channel threshold of the threshold and tolerant metrics. The default, 1,
    /// forgives the one-step rounding differences of unorm conversion between
    /// implementations and nothing more.
    pub threshold: u8,
    /// Whether to run FLIP, the slowest metric.
    pub flip: bool,
    /// FLIP's viewing condition.
    pub pixels_per_degree: f32,
}

impl Default for CompareOptions {
    fn default() -> Self {
        CompareOptions {
            threshold: 1,
            flip: true,
            pixels_per_degree: DEFAULT_PIXELS_PER_DEGREE,
        }
    }
}

/// Every metric of one comparison of a reference (a) with an actual image (b).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Report {
    /// Width of both images.
    pub width: u32,
    /// Height of both images.
    pub height: u32,
    /// Exactly equal pixels.
    pub exact: ExactMatch,
    /// Per-channel threshold statistics.
    pub threshold: ThresholdStats,
    /// Position-tolerant comparison, both directions.
    pub tolerant: TolerantStats,
    /// FLIP statistics, when FLIP was run.
    pub flip: Option<FlipStats>,
}

/// A [`Report`] with the FLIP error map it was computed from, for drawing.
#[derive(Clone, Debug, PartialEq)]
pub struct Comparison {
    /// The metrics.
    pub report: Report,
    /// FLIP's per-pixel errors, when FLIP was run.
    pub flip: Option<FlipOutput>,
}

/// Compares `actual` with `reference` (same size) by every metric `options` asks for.
pub fn compare(
    reference: &Rgba8Image,
    actual: &Rgba8Image,
    options: &CompareOptions,
) -> Result<Comparison, CompareError> {
    let exact = exact(reference, actual)?;
    let threshold = threshold(reference, actual, options.threshold)?;
    let tolerant = tolerant(reference, actual, options.threshold)?;
    let flip = if options.flip {
        Some(flip(reference, actual, options.pixels_per_degree)?)
    } else {
        None
    };
    Ok(Comparison {
        report: Report {
            width: reference.width(),
            height: reference.height(),
            exact,
            threshold,
            tolerant,
            flip: flip.as_ref().map(|f| f.stats),
        },
        flip,
    })
}

/// Reads two PNGs and compares them; errors name the files.
pub fn compare_files(
    reference: &Path,
    actual: &Path,
    options: &CompareOptions,
) -> Result<(Comparison, Rgba8Image, Rgba8Image), CompareError> {
    let a = read_png(reference)?;
    let b = read_png(actual)?;
    let c = compare(&a, &b, options).map_err(|e| {
        e.with_names(
            &reference.display().to_string(),
            &actual.display().to_string(),
        )
    })?;
    Ok((c, a, b))
}

impl Comparison {
    /// Writes `actual` at `actual_path`, and beside it the difference image
    /// (`<stem>.diff.png`, in `style`) and, when FLIP ran, its error map in magma
    /// (`<stem>.flip.png`). Returns the paths written.
    pub fn write_images(
        &self,
        actual_path: &Path,
        reference: &Rgba8Image,
        actual: &Rgba8Image,
        style: DiffStyle,
    ) -> Result<Vec<PathBuf>, CompareError> {
        let mut written = Vec::new();
        write_png(actual_path, actual)?;
        written.push(actual_path.to_owned());
        let diff_path = sibling_path(actual_path, "diff");
        write_png(&diff_path, &diff_image(reference, actual, style)?)?;
        written.push(diff_path);
        if let Some(f) = &self.flip {
            let flip_path = sibling_path(actual_path, "flip");
            write_png(&flip_path, &flip_image(f, ColorMap::Magma)?)?;
            written.push(flip_path);
        }
        Ok(written)
    }
}

fn percent(share: f64) -> f64 {
    share * 100.0
}

impl fmt::Display for Report {
    /// One line per metric, so that logs can be grepped by the metric's name.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let total = self.exact.total;
        writeln!(f, "size: {}x{} ({total} pixels)", self.width, self.height)?;
        writeln!(
            f,
            "exact: {} of {total} pixels equal ({:.4}%)",
            self.exact.matching,
            percent(self.exact.share())
        )?;
        let t = &self.threshold;
        writeln!(
            f,
            "threshold: {} of {total} pixels within {} per channel ({:.4}%), max channel difference {}",
            t.within,
            t.threshold,
            percent(t.share()),
            t.max_diff
        )?;
        let bins: Vec<String> = t
            .histogram
            .iter()
            .enumerate()
            .filter(|&(_, &n)| n > 0)
            .map(|(d, n)| format!("{d}:{n}"))
            .collect();
        writeln!(
            f,
            "difference histogram (max channel difference:pixels): {}",
            bins.join(" ")
        )?;
        writeln!(
            f,
            "tolerant (1 px, threshold {}): {} pixels of a unmatched in b, {} pixels of b unmatched in a",
            self.tolerant.threshold, self.tolerant.a_unmatched, self.tolerant.b_unmatched
        )?;
        match &self.flip {
            Some(s) => write!(
                f,
                "flip (ppd {:.2}): mean {:.6}, median {:.6}, p95 {:.6}, p99 {:.6}, max {:.6}",
                s.pixels_per_degree, s.mean, s.median, s.p95, s.p99, s.max
            ),
            None => write!(f, "flip: not computed"),
        }
    }
}

/// The differences a scene accepts; an unset bound is not checked. Each bound set in a
/// scene should carry a comment naming the implementation detail that bounds it.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Deserialize, serde::Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct Tolerance {
    /// Smallest accepted share of exactly equal pixels, in [0, 1].
    pub exact_share_min: Option<f64>,
    /// Largest accepted difference of any channel of any pixel.
    pub max_channel_diff: Option<u8>,
    /// Largest accepted count of pixels unmatched by the position-tolerant comparison, in
    /// each direction.
    pub tolerant_mismatch_max: Option<usize>,
    /// Largest accepted FLIP mean.
    pub flip_mean_max: Option<f32>,
}

/// Which way a position-tolerant count goes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Direction {
    /// Pixels of the reference (a) with no match near them in b.
    AInB,
    /// Pixels of b with no match near them in the reference.
    BInA,
}

impl fmt::Display for Direction {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Direction::AInB => "a unmatched in b",
            Direction::BInA => "b unmatched in a",
        })
    }
}

/// One bound of a [`Tolerance`] that a [`Report`] exceeds, with the measured and the
/// allowed value.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum ToleranceFailure {
    /// Too few exactly equal pixels.
    #[error(
        "exact-match share {share:.6} ({matching} of {total} pixels) is below the allowed minimum {min}"
    )]
    ExactShare {
        /// The share measured.
        share: f64,
        /// Exactly equal pixels.
        matching: u64,
        /// All pixels.
        total: u64,
        /// The bound.
        min: f64,
    },
    /// A channel differs by more than allowed.
    #[error("max channel difference {diff} exceeds the allowed {max}")]
    MaxChannelDiff {
        /// The largest difference measured.
        diff: u8,
        /// The bound.
        max: u8,
    },
    /// Too many pixels without a match within 1 px, in one direction.
    #[error("tolerant mismatch ({direction}) {pixels} pixels exceeds the allowed {max}")]
    TolerantMismatch {
        /// Which image's pixels are unmatched.
        direction: Direction,
        /// How many.
        pixels: u64,
        /// The bound.
        max: usize,
    },
    /// The FLIP mean is above the bound (or NaN).
    #[error("FLIP mean {mean:.6} exceeds the allowed {max}")]
    FlipMean {
        /// The mean measured.
        mean: f32,
        /// The bound.
        max: f32,
    },
    /// The FLIP mean is bounded but FLIP did not run.
    #[error("FLIP mean is bounded by {max} but FLIP was not computed")]
    FlipMissing {
        /// The bound.
        max: f32,
    },
}

impl Tolerance {
    /// Checks `report` against every bound; on failure lists each exceeded bound with the
    /// measured and the allowed value.
    pub fn check(&self, report: &Report) -> Result<(), Vec<ToleranceFailure>> {
        let mut failures = Vec::new();
        if let Some(min) = self.exact_share_min {
            let share = report.exact.share();
            if share < min {
                failures.push(ToleranceFailure::ExactShare {
                    share,
                    matching: report.exact.matching,
                    total: report.exact.total,
                    min,
                });
            }
        }
        if let Some(max) = self.max_channel_diff {
            let diff = report.threshold.max_diff;
            if diff > max {
                failures.push(ToleranceFailure::MaxChannelDiff { diff, max });
            }
        }
        if let Some(max) = self.tolerant_mismatch_max {
            let t = &report.tolerant;
            for (pixels, direction) in [
                (t.a_unmatched, Direction::AInB),
                (t.b_unmatched, Direction::BInA),
            ] {
                if pixels > max as u64 {
                    failures.push(ToleranceFailure::TolerantMismatch {
                        direction,
                        pixels,
                        max,
                    });
                }
            }
        }
        if let Some(max) = self.flip_mean_max {
            match &report.flip {
                Some(s) if s.mean.is_nan() || s.mean > max => {
                    failures.push(ToleranceFailure::FlipMean { mean: s.mean, max })
                }
                Some(_) => {}
                None => failures.push(ToleranceFailure::FlipMissing { max }),
            }
        }
        if failures.is_empty() {
            Ok(())
        } else {
            Err(failures)
        }
    }
}
