//! Approximating a survey's point cloud by an LR B-spline surface, refined locally until
//! it is within a tolerance of the points (the paper's service 09; the method of Skytt,
//! Barrowclough and Dokken 2015).
//!
//! ```text
//!   points --spike test--> used points
//!   coarse tensor mesh over the data's box (biquadratic, `initial_elements` along the
//!   longer side)
//!   loop:
//!     least squares + thin-plate smoothing for the functions the data determines,
//!     the multilevel update for the others                           (system.rs)
//!     residual of every point; report the iteration
//!     stop at the tolerance or `max_iterations`
//!     refine by full span every element with a point beyond the tolerance
//!     (refinement keeps the surface, so the next solve starts from this one)
//! ```
//!
//! The surface is a height field over the local `(x, y)` of the cloud's frame: its
//! parameter is `(x, y)` minus the origin and its one coefficient is the height minus the
//! origin's `z`, so the georeferencing ([`Georef`]) is all it takes to place it.
//!
//! Where the issue's method leaves a choice, the choices made here:
//! - An element with a point beyond the tolerance is refined only while it holds at
//!   least `order_u * order_v` points. Past that, its functions would outnumber its
//!   points and splitting it could only fit the noise of those few points: the fit stops
//!   at the data's resolution (`stopped_by: "resolution"`), and what is left beyond the
//!   tolerance there is reported, not chased.
//! - Spikes are flagged once, before fitting, by a robust local test ([`spikes`]), and
//!   left out; they are counted in the report.
//! - The fit is a function of the points and the extent only (no state, no randomness,
//!   no thread-dependent sums), so a tile of a larger survey can be fitted alone, and
//!   the same input gives a byte-identical `.lr` file for any thread count. Conditions on
//!   a tile's boundary (for continuity across tiles) are a later extension of
//!   [`FitOptions`].

mod spikes;
mod system;

use std::time::Instant;

use serde::Serialize;

use super::cloud::PointCloud;
use super::georef::Georef;
use crate::lr::{LrSurface, RefineOptions, Strategy};

pub use spikes::{SpikeTest, spikes};

/// How to fit.
#[derive(Clone, Debug, PartialEq)]
pub struct FitOptions {
    /// Largest allowed |surface - point| in height units.
    pub tolerance: f64,
    /// Orders (degree + 1) in x and y; biquadratic by default.
    pub order: [usize; 2],
    /// Elements of the initial tensor mesh along the longer side of the extent.
    pub initial_elements: usize,
    /// Most refinement iterations (the first solve on the initial mesh is iteration 0).
    pub max_iterations: usize,
    /// The dimensionless thin-plate weight `lambda` (see `system.rs`).
    pub smoothing: f64,
    /// The spike test, or `None` to use every point.
    pub spikes: Option<SpikeTest>,
    /// The extent fitted, `[xmin, xmax, ymin, ymax]` in the cloud's local frame (points
    /// outside are left out); the points' bounding box when `None`.
    pub extent: Option<[f64; 4]>,
}

impl Default for FitOptions {
    fn default() -> Self {
        FitOptions {
            tolerance: 0.05,
            order: [3, 3],
            initial_elements: 8,
            max_iterations: 10,
            smoothing: 0.01,
            spikes: Some(SpikeTest {
                sigmas: 6.0,
                floor: 0.5,
            }),
            extent: None,
        }
    }
}

/// One iteration, as the JSON report lists it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct IterationReport {
    /// 0 for the solve on the initial mesh.
    pub iteration: usize,
    /// Basis functions.
    pub functions: usize,
    /// Elements.
    pub elements: usize,
    /// Functions solved for by least squares.
    pub free_functions: usize,
    /// Functions set by the multilevel update (too few points in their support).
    pub fixed_functions: usize,
    /// Conjugate-gradient iterations of the solve.
    pub cg_iterations: usize,
    /// Largest |surface - point| over the fitted points.
    pub max_error: f64,
    /// Mean |surface - point|.
    pub mean_error: f64,
    /// Root mean square of surface - point.
    pub rms_error: f64,
    /// Share of fitted points within the tolerance, 0 to 1.
    pub within_tolerance: f64,
    /// Seconds since the fit began.
    pub time_s: f64,
}

/// The whole fit, as `--report` writes it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FitReport {
    /// The tolerance aimed at.
    pub tolerance: f64,
    /// Points read.
    pub points: usize,
    /// Points left out as spikes.
    pub spikes: usize,
    /// Points outside the extent.
    pub outside_extent: usize,
    /// The local origin of the surface's frame.
    pub origin: [f64; 3],
    /// The CRS, where known.
    pub crs: Option<String>,
    /// Whether every fitted point is within the tolerance.
    pub converged: bool,
    /// Why the loop ended: `tolerance`, `max_iterations` or `resolution` (no element
    /// beyond the tolerance holds enough points to refine).
    pub stopped_by: &'static str,
    /// The iterations, in order.
    pub iterations: Vec<IterationReport>,
}

/// A fitted surface with its frame and report.
#[derive(Clone, Debug)]
pub struct Fitted {
    /// The surface, dimension 1, over the local `(x, y)`.
    pub surface: LrSurface,
    /// Its origin and CRS.
    pub georef: Georef,
    /// What happened.
    pub report: FitReport,
    /// Per input point: surface minus point height, or NaN for points not fitted
    /// (spikes, outside the extent).
    pub errors: Vec<f64>,
    /// Per input point: whether the spike test flagged it.
    pub spike: Vec<bool>,
}

impl Fitted {
    /// The fitted points of `cloud` (the cloud this was fitted to) whose |error| is at
    /// least `min_error`, as `x y z error` lines in the CRS's coordinates after one
    /// comment line: what `dunetess fit --errors` writes (with 0), and the points a
    /// surface scene draws beyond a threshold.
    #[must_use]
    pub fn errors_xyz(&self, cloud: &super::PointCloud, min_error: f64) -> String {
        use std::fmt::Write as _;
        let mut s = String::from(
            "# x y z error: the fitted points in the CRS's coordinates, error = surface - z\n",
        );
        for (p, e) in cloud.absolute_points().zip(&self.errors) {
            if e.is_finite() && e.abs() >= min_error {
                let _ = writeln!(s, "{} {} {} {}", p[0], p[1], p[2], e);
            }
        }
        s
    }
}

/// Why a cloud cannot be fitted.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum FitError {
    /// A setting out of range.
    #[error("{field}: {why}")]
    Setting {
        /// The option's name as the command line spells it.
        field: &'static str,
        /// What was expected.
        why: String,
    },
    /// Too few points left to fit (after spikes and the extent).
    #[error("{points} point(s) to fit; a surface of order {order:?} needs at least {needed}")]
    TooFewPoints {
        /// Points left.
        points: usize,
        /// The orders.
        order: [usize; 2],
        /// Points needed.
        needed: usize,
    },
    /// The points lie on a line (or a point), so no surface is determined.
    #[error(
        "the points are collinear (their (x, y) spread across the line is {across:.3e} of \
         the spread along it); a surface needs points spread in two directions"
    )]
    Collinear {
        /// The ratio of the small to the large standard deviation.
        across: f64,
    },
    /// The refinement or a solve failed (a bug or an extreme input), with the iteration.
    #[error("iteration {iteration}: {why}")]
    Numerical {
        /// The iteration.
        iteration: usize,
        /// What failed.
        why: String,
    },
}

impl FitOptions {
    fn check(&self) -> Result<(), FitError> {
        let bad = |field, why: &str| {
            Err(FitError::Setting {
                field,
                why: why.to_string(),
            })
        };
        if !(self.tolerance.is_finite() && self.tolerance > 0.0) {
            return bad("--tolerance", "expected a positive number");
        }
        if !self.order.iter().all(|o| (2..=6).contains(o)) {
            return bad("--order", "expected orders from 2 (bilinear) to 6");
        }
        if !(1..=4096).contains(&self.initial_elements) {
            return bad("--initial-elements", "expected 1 to 4096");
        }
        if !(self.smoothing.is_finite() && self.smoothing >= 0.0) {
            return bad("--smoothing", "expected a number at least 0");
        }
        if let Some(t) = self.spikes
            && !(t.sigmas.is_finite() && t.sigmas > 0.0 && t.floor.is_finite() && t.floor >= 0.0)
        {
            return bad("--spike-sigmas", "expected a positive number of sigmas");
        }
        if let Some(e) = self.extent
            && !(e.iter().all(|x| x.is_finite()) && e[0] < e[1] && e[2] < e[3])
        {
            return bad("--extent", "expected xmin < xmax and ymin < ymax");
        }
        Ok(())
    }
}

/// Fits `cloud`, calling `progress` after every iteration.
pub fn fit(
    cloud: &PointCloud,
    opts: &FitOptions,
    mut progress: impl FnMut(&IterationReport),
) -> Result<Fitted, FitError> {
    opts.check()?;
    let t0 = Instant::now();
    let pts = cloud.relative();
    let n = pts.len();
    let needed = opts.order[0] * opts.order[1];

    let mut used: Vec<bool> = match opts.extent {
        Some(e) => pts
            .iter()
            .map(|p| e[0] <= p[0] && p[0] <= e[1] && e[2] <= p[1] && p[1] <= e[3])
            .collect(),
        None => vec![true; n],
    };
    let outside = used.iter().filter(|&&u| !u).count();
    let inside: Vec<[f64; 3]> = pts
        .iter()
        .zip(&used)
        .filter(|(_, u)| **u)
        .map(|(p, _)| *p)
        .collect();
    if inside.len() < needed {
        return Err(FitError::TooFewPoints {
            points: inside.len(),
            order: opts.order,
            needed,
        });
    }
    let across = spread_ratio(&inside);
    if across < 1e-9 {
        return Err(FitError::Collinear { across });
    }
    let domain = opts.extent.unwrap_or_else(|| bounding_box(&inside));
    let area = (domain[1] - domain[0]) * (domain[3] - domain[2]);
    let spacing = (area / inside.len() as f64).sqrt();

    let mut spike = vec![false; n];
    if let Some(test) = opts.spikes {
        let flags = spikes(&inside, spacing, test);
        let mut k = 0;
        for (p, u) in used.iter_mut().enumerate() {
            if *u {
                if flags[k] {
                    spike[p] = true;
                    *u = false;
                }
                k += 1;
            }
        }
    }
    let n_spikes = spike.iter().filter(|&&s| s).count();
    let fitted = used.iter().filter(|&&u| u).count();
    if fitted < needed {
        return Err(FitError::TooFewPoints {
            points: fitted,
            order: opts.order,
            needed,
        });
    }

    let mean_z = pts
        .iter()
        .zip(&used)
        .filter(|(_, u)| **u)
        .map(|(p, _)| p[2])
        .sum::<f64>()
        / fitted as f64;
    let mut surface = initial_mesh(domain, opts, mean_z)
        .map_err(|why| FitError::Numerical { iteration: 0, why })?;

    let settings = system::SolveSettings {
        smoothing: opts.smoothing,
        spacing,
        min_points: needed,
        max_cg: 2000,
        cg_tolerance: 1e-10,
    };
    let refine = RefineOptions {
        strategy: Strategy::FullSpan,
        ..RefineOptions::default()
    };
    let mut iterations = Vec::new();
    let mut resid = vec![0.0; n];
    let mut buckets = system::Buckets::new(&surface, pts, &used);
    // The residuals of the initial (constant) surface, for the first multilevel update.
    for (p, r) in resid.iter_mut().enumerate() {
        *r = mean_z - pts[p][2];
    }
    let stopped_by;
    let mut it = 0;
    loop {
        let stats = system::solve(&mut surface, pts, &resid, &buckets, &settings).map_err(|e| {
            FitError::Numerical {
                iteration: it,
                why: e.to_string(),
            }
        })?;
        resid = system::residuals(&surface, pts, &buckets);
        let report = iteration_report(it, &surface, &stats, &resid, &used, opts, t0);
        progress(&report);
        let done = report.max_error <= opts.tolerance;
        iterations.push(report);
        if done {
            stopped_by = "tolerance";
            break;
        }
        if it >= opts.max_iterations {
            stopped_by = "max_iterations";
            break;
        }
        let to_refine: Vec<usize> = (0..surface.num_elements())
            .filter(|&e| {
                let ps = buckets.of(e);
                ps.len() >= needed && ps.iter().any(|&p| resid[p as usize].abs() > opts.tolerance)
            })
            .collect();
        if to_refine.is_empty() {
            stopped_by = "resolution";
            break;
        }
        surface
            .refine_elements(&to_refine, &refine)
            .map_err(|e| FitError::Numerical {
                iteration: it,
                why: e.to_string(),
            })?;
        buckets = system::Buckets::new(&surface, pts, &used);
        it += 1;
    }

    let errors = resid
        .iter()
        .zip(&used)
        .map(|(r, u)| if *u { *r } else { f64::NAN })
        .collect();
    let georef = Georef::of_cloud(cloud);
    Ok(Fitted {
        surface,
        report: FitReport {
            tolerance: opts.tolerance,
            points: n,
            spikes: n_spikes,
            outside_extent: outside,
            origin: georef.origin,
            crs: georef.crs.clone(),
            converged: stopped_by == "tolerance",
            stopped_by,
            iterations,
        },
        georef,
        errors,
        spike,
    })
}

fn bounding_box(pts: &[[f64; 3]]) -> [f64; 4] {
    let mut b = [f64::MAX, f64::MIN, f64::MAX, f64::MIN];
    for p in pts {
        b[0] = b[0].min(p[0]);
        b[1] = b[1].max(p[0]);
        b[2] = b[2].min(p[1]);
        b[3] = b[3].max(p[1]);
    }
    b
}

/// The ratio of the smaller to the larger standard deviation of the points' `(x, y)`
/// (from the eigenvalues of their covariance): 0 for collinear points.
fn spread_ratio(pts: &[[f64; 3]]) -> f64 {
    let n = pts.len() as f64;
    let (mx, my) = pts
        .iter()
        .fold((0.0, 0.0), |(a, b), p| (a + p[0], b + p[1]));
    let (mx, my) = (mx / n, my / n);
    let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
    for p in pts {
        let (dx, dy) = (p[0] - mx, p[1] - my);
        sxx += dx * dx;
        sxy += dx * dy;
        syy += dy * dy;
    }
    let tr = sxx + syy;
    if tr <= 0.0 {
        return 0.0;
    }
    let disc = ((sxx - syy) * (sxx - syy) + 4.0 * sxy * sxy).sqrt();
    let big = 0.5 * (tr + disc);
    let small = (0.5 * (tr - disc)).max(0.0);
    (small / big).sqrt()
}

/// The initial tensor mesh: uniform knots, `initial_elements` along the longer side and
/// proportionally many along the shorter, every coefficient `z`.
fn initial_mesh(domain: [f64; 4], opts: &FitOptions, z: f64) -> Result<LrSurface, String> {
    let (w, h) = (domain[1] - domain[0], domain[3] - domain[2]);
    let long = w.max(h);
    let ne = |len: f64| ((opts.initial_elements as f64 * len / long).round() as usize).max(1);
    let knots = |lo: f64, hi: f64, k: usize, order: usize| {
        let mut t = vec![lo; order];
        for i in 1..k {
            t.push(lo + (hi - lo) * i as f64 / k as f64);
        }
        t.extend(std::iter::repeat_n(hi, order));
        t
    };
    let (nu, nv) = (ne(w), ne(h));
    let ku = knots(domain[0], domain[1], nu, opts.order[0]);
    let kv = knots(domain[2], domain[3], nv, opts.order[1]);
    let count = (ku.len() - opts.order[0]) * (kv.len() - opts.order[1]);
    LrSurface::from_tensor(opts.order, &ku, &kv, &vec![z; count], 1).map_err(|e| e.to_string())
}

fn iteration_report(
    it: usize,
    surface: &LrSurface,
    stats: &system::SolveStats,
    resid: &[f64],
    used: &[bool],
    opts: &FitOptions,
    t0: Instant,
) -> IterationReport {
    let (mut max, mut sum, mut sq, mut within, mut k) = (0.0f64, 0.0, 0.0, 0usize, 0usize);
    for (r, u) in resid.iter().zip(used) {
        if *u {
            let a = r.abs();
            max = max.max(a);
            sum += a;
            sq += r * r;
            within += usize::from(a <= opts.tolerance);
            k += 1;
        }
    }
    let k = k.max(1) as f64;
    IterationReport {
        iteration: it,
        functions: surface.num_basis(),
        elements: surface.num_elements(),
        free_functions: stats.free,
        fixed_functions: stats.fixed,
        cg_iterations: stats.cg_iterations,
        max_error: max,
        mean_error: sum / k,
        rms_error: (sq / k).sqrt(),
        within_tolerance: within as f64 / k,
        time_s: t0.elapsed().as_secs_f64(),
    }
}
