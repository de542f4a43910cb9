//! How much model a surveyed seabed needs: regular DEMs, a TIN and LR B-spline surfaces
//! fitted to the same points, each measured by its error at held-out points against its
//! size (degrees of freedom) and its fitting time. The paper argues (section 3.1) that
//! LR B-splines adapt to the terrain where DEMs cannot; this module is the measurement
//! (`docs/terrain.md`, "Model no more than the scene needs").
//!
//! ```text
//!   cloud --spike test (fit's)--> clean points --every k-th--> held out
//!                                              \--the rest---> fit set
//!   fit set --bin (mean per cell)----------------> DEM at each resolution     (bins.rs)
//!           --greedy insertion (spade)----------> TIN at each threshold       (tin.rs)
//!           --terrain::fit, no spike test-------> LR surface at each tolerance
//!   each model at the held-out points inside the fit set's convex hull:
//!       |model - z| (RMS, 95th percentile, max), and |model - truth| where known
//! ```
//!
//! Where the measurement leaves a choice, the choices made here:
//! - Spikes are flagged once, with [`fit`]'s own test, before
//!   the split, and left out of every model and of the held-out set: greedy insertion
//!   would otherwise spend its first vertices on them and a mean would smear them into
//!   a cell, which measures the spike filter and not the model.
//! - Every `hold_out_every`-th clean point (in the cloud's order) is held out. Survey
//!   order is line by line, so the held-out points cover the survey evenly.
//! - Errors are measured over the held-out points inside the convex hull of the fit set,
//!   the region every model claims. A DEM's bilinear sample is missing where one of its
//!   four cells holds no point; such points are counted as `uncovered` (a share) and
//!   left out of that DEM's errors.
//! - Degrees of freedom: a DEM's cells with data, a TIN's vertices (each a survey point
//!   with its own height; the x, y it sits at are not counted), an LR surface's basis
//!   functions (one coefficient each).
//! - Time: wall seconds to build the model from the fit set on one machine, in the run
//!   that writes the CSV. The TIN is built once: its rows are the moments the largest
//!   error first fell under each threshold, with the time up to then (greedy insertion
//!   to a threshold is the prefix of insertion to a smaller one), measured without the
//!   evaluation in between.
//!
//! Everything but the time column is a function of the input alone.

pub mod bins;
pub mod csv;
pub mod tin;

use std::time::Instant;

use super::PointCloud;
use super::fit::{FitError, FitOptions, SpikeTest, fit, spikes};
use super::synth::{SynthError, SynthSpec, generate};
use crate::lr::{BezierError, Evaluator};

pub use bins::{BinError, bin};
pub use csv::{CSV_HEADER, parse_csv, table_markdown, to_csv};
pub use tin::{Tin, TinError};

/// The model families compared.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Model {
    /// A regular DEM, cells the mean of their points.
    Dem,
    /// A TIN by greedy insertion.
    Tin,
    /// An LR B-spline surface from [`fit`].
    Lr,
}

impl Model {
    /// The name the CSV uses.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Model::Dem => "dem",
            Model::Tin => "tin",
            Model::Lr => "lr",
        }
    }

    /// The model of a CSV name.
    #[must_use]
    pub fn from_name(name: &str) -> Option<Model> {
        [Model::Dem, Model::Tin, Model::Lr]
            .into_iter()
            .find(|m| m.name() == name)
    }
}

/// The true height of a synthetic survey at a point of the cloud's frame, relative to
/// the cloud's origin.
pub type TruthFn = Box<dyn Fn(f64, f64) -> f64 + Send + Sync>;

/// One survey to compare the models on.
pub struct Survey {
    /// The name the CSV gives it.
    pub name: String,
    /// The points.
    pub cloud: PointCloud,
    /// The noise-free seabed, where known.
    pub truth: Option<TruthFn>,
}

impl Survey {
    /// The first epoch of the synthetic survey `spec`, with its truth.
    pub fn synthetic(name: &str, spec: &SynthSpec) -> Result<Survey, SynthError> {
        let mut s = generate(spec)?;
        let epoch = s.epochs.swap_remove(0);
        let cloud = epoch.cloud;
        let o = cloud.origin();
        let (dx, dy) = (o[0] - spec.origin[0], o[1] - spec.origin[1]);
        let truth = s.truth;
        Ok(Survey {
            name: name.into(),
            cloud,
            truth: Some(Box::new(move |x, y| truth.height(0, x + dx, y + dy) - o[2])),
        })
    }
}

/// What to compare.
#[derive(Clone, Debug, PartialEq)]
pub struct ModelsOptions {
    /// Every this many clean points, one is held out (at least 2).
    pub hold_out_every: usize,
    /// DEM resolutions as multiples of the power of two nearest the fit set's mean
    /// point spacing.
    pub dem_scales: Vec<f64>,
    /// Largest-error thresholds of the TIN and tolerances of the LR fits, height units.
    pub tolerances: Vec<f64>,
    /// The TIN stops at this many vertices if a threshold is not reached before.
    pub tin_max_vertices: usize,
    /// The spike test applied before the split, or `None`.
    pub spikes: Option<SpikeTest>,
    /// The LR fit's settings (its tolerance and spike test are replaced).
    pub fit: FitOptions,
}

impl Default for ModelsOptions {
    fn default() -> Self {
        let fit = FitOptions::default();
        ModelsOptions {
            hold_out_every: 10,
            dem_scales: vec![0.5, 1.0, 2.0, 4.0, 8.0, 16.0],
            tolerances: vec![2.0, 1.0, 0.5, 0.25, 0.1],
            tin_max_vertices: usize::MAX,
            spikes: fit.spikes,
            fit,
        }
    }
}

/// Errors of a model over the held-out points it covers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ErrorStats {
    /// Root mean square.
    pub rms: f64,
    /// 95th percentile of the absolute error.
    pub p95: f64,
    /// Largest absolute error.
    pub max: f64,
}

/// One model of one survey: a row of the CSV.
#[derive(Clone, Debug, PartialEq)]
pub struct ModelRow {
    /// The survey's name.
    pub survey: String,
    /// The family.
    pub model: Model,
    /// The DEM's resolution, the TIN's threshold or the LR fit's tolerance.
    pub setting: f64,
    /// Degrees of freedom (see the module docs).
    pub dof: usize,
    /// Points fitted.
    pub fit_points: usize,
    /// Held-out points inside the fit set's hull.
    pub held_out: usize,
    /// Share of those the model does not cover, 0 to 1.
    pub uncovered: f64,
    /// |model - z| over the covered held-out points; `None` when none is covered.
    pub error: Option<ErrorStats>,
    /// |model - truth| at the same points, where the truth is known.
    pub truth_error: Option<ErrorStats>,
    /// Wall seconds to build the model.
    pub time_s: f64,
    /// Why it stopped: `tolerance`, `max_iterations` or `resolution` for LR fits,
    /// `threshold` or `vertices` for the TIN, `binned` for DEMs.
    pub stop: String,
}

/// Why a comparison could not run; each names the survey.
#[derive(Debug, thiserror::Error)]
pub enum ModelsError {
    /// A setting out of range.
    #[error("{field}: {why}")]
    Setting {
        /// The option.
        field: &'static str,
        /// What was expected.
        why: String,
    },
    /// The survey has too few clean points to split.
    #[error("survey {survey}: {points} clean point(s); the comparison needs at least 100")]
    TooFewPoints {
        /// The survey.
        survey: String,
        /// Clean points.
        points: usize,
    },
    /// The DEM could not be binned.
    #[error("survey {survey}: {source}")]
    Bin {
        /// The survey.
        survey: String,
        /// Why.
        source: BinError,
    },
    /// The TIN could not be built.
    #[error("survey {survey}: TIN: {source}")]
    Tin {
        /// The survey.
        survey: String,
        /// Why.
        source: TinError,
    },
    /// The LR fit failed.
    #[error("survey {survey}: LR fit at tolerance {tolerance}: {source}")]
    Fit {
        /// The survey.
        survey: String,
        /// The tolerance.
        tolerance: f64,
        /// Why.
        source: FitError,
    },
    /// The fitted surface's evaluator could not be built.
    #[error("survey {survey}: LR surface at tolerance {tolerance}: {source}")]
    Evaluator {
        /// The survey.
        survey: String,
        /// The tolerance.
        tolerance: f64,
        /// Why.
        source: BezierError,
    },
}

/// The survey's points split as the module docs say: `(fit set, held-out set)`, both in
/// the cloud's frame and order.
#[must_use]
pub fn split(points: &[[f64; 3]], every: usize) -> (Vec<[f64; 3]>, Vec<[f64; 3]>) {
    let every = every.max(2);
    let mut fit_set = Vec::with_capacity(points.len());
    let mut held = Vec::with_capacity(points.len() / every + 1);
    for (i, p) in points.iter().enumerate() {
        if i % every == every - 1 {
            held.push(*p);
        } else {
            fit_set.push(*p);
        }
    }
    (fit_set, held)
}

/// RMS, 95th percentile and max of `errors` (absolute values taken here); `None` when
/// empty. The sum runs in order and the percentile is of a sorted copy, so the result
/// depends on the values and their order only.
#[must_use]
pub fn stats(errors: &[f64]) -> Option<ErrorStats> {
    if errors.is_empty() {
        return None;
    }
    let mut a: Vec<f64> = errors.iter().map(|e| e.abs()).collect();
    let rms = (a.iter().map(|e| e * e).sum::<f64>() / a.len() as f64).sqrt();
    a.sort_by(f64::total_cmp);
    Some(ErrorStats {
        rms,
        p95: crate::numeric::percentile(&a, 0.95)?,
        max: a[a.len() - 1],
    })
}

/// The power of two nearest `spacing` (in log scale).
fn nearest_power_of_two(spacing: f64) -> f64 {
    2f64.powf(spacing.log2().round())
}

/// The held-out points and their truths, with each model's predictions made into rows.
struct Judge<'a> {
    survey: &'a str,
    held: Vec<[f64; 3]>,
    truth: Option<Vec<f64>>,
    fit_points: usize,
}

impl Judge<'_> {
    fn row(
        &self,
        model: Model,
        setting: f64,
        dof: usize,
        time_s: f64,
        stop: &str,
        predict: impl Fn(f64, f64) -> Option<f64>,
    ) -> ModelRow {
        let mut err = Vec::with_capacity(self.held.len());
        let mut terr = Vec::new();
        for (i, p) in self.held.iter().enumerate() {
            let Some(h) = predict(p[0], p[1]).filter(|h| h.is_finite()) else {
                continue;
            };
            err.push(h - p[2]);
            if let Some(t) = &self.truth {
                terr.push(h - t[i]);
            }
        }
        let n = self.held.len();
        ModelRow {
            survey: self.survey.to_string(),
            model,
            setting,
            dof,
            fit_points: self.fit_points,
            held_out: n,
            uncovered: if n == 0 {
                0.0
            } else {
                (n - err.len()) as f64 / n as f64
            },
            error: stats(&err),
            truth_error: if self.truth.is_some() {
                stats(&terr)
            } else {
                None
            },
            time_s,
            stop: stop.to_string(),
        }
    }
}

/// Compares the models on `survey` (see the module docs), calling `progress` with each
/// row as it is measured; the rows come back in the order DEMs, TIN, LR, each by
/// setting as given.
pub fn compare(
    survey: &Survey,
    opts: &ModelsOptions,
    mut progress: impl FnMut(&ModelRow),
) -> Result<Vec<ModelRow>, ModelsError> {
    if opts.hold_out_every < 2 {
        return Err(ModelsError::Setting {
            field: "hold_out_every",
            why: format!("{}: expected at least 2", opts.hold_out_every),
        });
    }
    if let Some(t) = opts
        .tolerances
        .iter()
        .chain(&opts.dem_scales)
        .find(|t| !(t.is_finite() && **t > 0.0))
    {
        return Err(ModelsError::Setting {
            field: "tolerances / dem_scales",
            why: format!("{t}: expected finite numbers above 0"),
        });
    }
    let name = survey.name.as_str();
    let all = survey.cloud.relative();
    let (lo, hi) = bounds(all);
    let area = ((hi[0] - lo[0]) * (hi[1] - lo[1])).max(f64::MIN_POSITIVE);
    let spacing_all = (area / all.len() as f64).sqrt();
    let clean: Vec<[f64; 3]> = match opts.spikes {
        Some(test) => {
            let flags = spikes(all, spacing_all, test);
            all.iter()
                .zip(flags)
                .filter(|(_, s)| !s)
                .map(|(p, _)| *p)
                .collect()
        }
        None => all.to_vec(),
    };
    if clean.len() < 100 {
        return Err(ModelsError::TooFewPoints {
            survey: name.into(),
            points: clean.len(),
        });
    }
    let (fit_set, held_all) = split(&clean, opts.hold_out_every);
    let spacing = (area / fit_set.len() as f64).sqrt();
    let tin_err = |source| ModelsError::Tin {
        survey: name.into(),
        source,
    };

    // The TIN first, untimed, for the hull the held-out points are judged inside.
    let hull = Tin::new(&fit_set).map_err(tin_err)?;
    let held: Vec<[f64; 3]> = held_all
        .into_iter()
        .filter(|p| hull.height(p[0], p[1]).is_some())
        .collect();
    drop(hull);
    let truth = survey
        .truth
        .as_ref()
        .map(|t| held.iter().map(|p| t(p[0], p[1])).collect());
    let judge = Judge {
        survey: name,
        held,
        truth,
        fit_points: fit_set.len(),
    };
    let mut rows = Vec::new();
    let mut emit = |row: ModelRow, rows: &mut Vec<ModelRow>| {
        progress(&row);
        rows.push(row);
    };

    let base = nearest_power_of_two(spacing);
    for &scale in &opts.dem_scales {
        let res = base * scale;
        let t = Instant::now();
        let dem = bin(&fit_set, res).map_err(|source| ModelsError::Bin {
            survey: name.into(),
            source,
        })?;
        let time_s = t.elapsed().as_secs_f64();
        let row = judge.row(
            Model::Dem,
            res,
            bins::cells_with_data(&dem),
            time_s,
            "binned",
            |x, y| Some(dem.sample_local(x, y)),
        );
        emit(row, &mut rows);
    }

    let mut thresholds = opts.tolerances.clone();
    thresholds.sort_by(|a, b| b.total_cmp(a));
    let t = Instant::now();
    let mut tin = Tin::new(&fit_set).map_err(tin_err)?;
    let mut elapsed = t.elapsed().as_secs_f64();
    for &threshold in &thresholds {
        let t = Instant::now();
        let reached = tin
            .refine_to(threshold, opts.tin_max_vertices)
            .map_err(tin_err)?;
        elapsed += t.elapsed().as_secs_f64();
        let stop = if reached { "threshold" } else { "vertices" };
        let row = judge.row(
            Model::Tin,
            threshold,
            tin.vertices(),
            elapsed,
            stop,
            |x, y| tin.height(x, y),
        );
        emit(row, &mut rows);
    }
    drop(tin);

    // The fit set as a cloud of its own: its frame may differ from the survey's by the
    // whole units its origin was rounded to.
    let cloud =
        PointCloud::from_absolute(&fit_set, None, None).map_err(|_| ModelsError::TooFewPoints {
            survey: name.into(),
            points: fit_set.len(),
        })?;
    let shift = cloud.origin();
    for &tolerance in &opts.tolerances {
        let fit_opts = FitOptions {
            tolerance,
            spikes: None,
            ..opts.fit.clone()
        };
        let t = Instant::now();
        let fitted = fit(&cloud, &fit_opts, |_| {}).map_err(|source| ModelsError::Fit {
            survey: name.into(),
            tolerance,
            source,
        })?;
        let time_s = t.elapsed().as_secs_f64();
        let eval = Evaluator::new(&fitted.surface).map_err(|source| ModelsError::Evaluator {
            survey: name.into(),
            tolerance,
            source,
        })?;
        let functions = fitted.report.iterations.last().map_or(0, |i| i.functions);
        let row = judge.row(
            Model::Lr,
            tolerance,
            functions,
            time_s,
            fitted.report.stopped_by,
            |x, y| {
                let mut h = [0.0];
                eval.evaluate_into(x - shift[0], y - shift[1], 0, &mut h)
                    .then(|| h[0] + shift[2])
            },
        );
        emit(row, &mut rows);
    }
    Ok(rows)
}

fn bounds(pts: &[[f64; 3]]) -> ([f64; 2], [f64; 2]) {
    let mut lo = [f64::MAX; 2];
    let mut hi = [f64::MIN; 2];
    for p in pts {
        for k in 0..2 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    (lo, hi)
}
