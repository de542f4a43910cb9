//! Migration rates over a time series: per node, the velocity (metres per year) that
//! best explains the displacements of every correlated interval, by weighted least
//! squares, with its uncertainty and the misfit.
//!
//! Why a fit and not the mean of the intervals' speeds: intervals differ in length and
//! in precision (a long interval, or one between two good surveys, pins the rate
//! better), and with the covariance of each match ([`super::Displacement`]'s error
//! ellipse) the fit weighs each by what it measured. The model is a constant velocity
//! per node over the series, `d_i = v Δt_i`: dunes migrate steadily over months to
//! years, and the residual of the fit says where they did not.
//!
//! Two fits per node, on the node grid of a reference interval (the others are read at
//! the node nearest each reference node, within a quarter of a step, see
//! [`Interval::on_grid`]):
//! - **full vector**: over the intervals where the node is valid, `v` minimises
//!   `Σ (d_i - v Δt_i)ᵀ C_i⁻¹ (d_i - v Δt_i)`, `C_i` the match's covariance in metres
//!   (from `sigma_major`, `sigma_minor`, `normal_angle`); `cov(v) = (Σ Δt_i² C_i⁻¹)⁻¹`.
//! - **across the crests**: over the intervals that give the component along the crest
//!   normal (valid and along-crest-unresolved nodes), the scalar rate along the mean
//!   normal direction (each interval's full vector projected on it where it has one,
//!   else its normal component turned onto it), weighted by its variance along it; an
//!   interval whose normal turns more than [`MAX_NORMAL_TURN_DEG`] from the mean is
//!   left out (a crest normal that changes that much is not one direction to measure a
//!   rate along).
//!
//! A full rate is kept only where it is precise ([`RateOptions::max_sigma_share`]): on
//! straight crests the along-crest part of each match is poorly pinned, and a rate
//! built on it is the noise of that part divided by the time.
//!
//! Each fit needs [`MIN_INTERVALS`] intervals; the residual is the RMS misfit in
//! metres and `chi2` the full fit's misfit per degree of freedom in units of the
//! matches' own variances (near 1 where they are honest and the motion steady).
//! Deterministic: a fixed sequence of f64 operations per node.

use serde::Serialize;

use super::precision::compose;
use crate::field::exr::FieldChannels;

/// The fewest intervals a rate is fitted from.
pub const MIN_INTERVALS: usize = 2;

/// The most an interval's crest normal may turn from the node's mean normal, degrees.
pub const MAX_NORMAL_TURN_DEG: f64 = 10.0;

/// The default of [`RateOptions::max_sigma_share`].
pub const MAX_SIGMA_SHARE: f64 = 0.02;

/// How rates are fitted.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct RateOptions {
    /// A node keeps its full rate only where the rate's standard deviation along its
    /// least precise direction is at most this share of its speed; elsewhere it gives
    /// the across-crest rate alone. On the 4-epoch demo, 0.02 keeps the full rates of
    /// which 98 % are within 10 % of the truth; 0.05 would keep twice as many, a fifth
    /// of them further off (docs/workflow.md).
    pub max_sigma_share: f64,
}

impl Default for RateOptions {
    fn default() -> Self {
        RateOptions {
            max_sigma_share: MAX_SIGMA_SHARE,
        }
    }
}

/// One correlated interval: its length in years, where its nodes are and what they
/// measured.
#[derive(Clone, Debug)]
pub struct Interval {
    /// The interval's length, years (later epoch minus earlier).
    pub years: f64,
    /// The node rectangle in world units `[x0, y0, x1, y1]`
    /// ([`super::Displacement::rect_world`]).
    pub rect: [f64; 4],
    /// The displacement's channels as its EXR file holds them (rows bottom-up).
    pub channels: FieldChannels,
}

/// Why rates could not be fitted.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum RateError {
    /// No interval at all.
    #[error("no interval to fit rates from")]
    NoInterval,
    /// An interval lacks a channel the fit reads.
    #[error("interval {index}: no channel `{channel}`")]
    NoChannel {
        /// The interval, from 0 in the order given.
        index: usize,
        /// The channel.
        channel: &'static str,
    },
    /// An interval whose length is not a positive number of years.
    #[error("interval {index}: {years} years: expected a positive length")]
    Years {
        /// The interval, from 0.
        index: usize,
        /// Its length as given.
        years: f64,
    },
}

/// The channels of one interval the fit reads, on the reference grid (NaN where the
/// interval has no node there).
struct OnGrid {
    years: f64,
    east: Vec<f64>,
    north: Vec<f64>,
    normal: Vec<f64>,
    angle: Vec<f64>,
    major: Vec<f64>,
    minor: Vec<f64>,
}

impl Interval {
    /// The node nearest each node of a `width x height` grid over `rect` (bottom-up
    /// rows), or `None` where none is within a quarter of this interval's step.
    #[must_use]
    pub fn on_grid(&self, rect: [f64; 4], width: usize, height: usize) -> Vec<Option<usize>> {
        let (w, h) = (self.channels.width, self.channels.height);
        let [x0, y0, x1, y1] = self.rect;
        let (sx, sy) = ((x1 - x0) / w as f64, (y1 - y0) / h as f64);
        let (rsx, rsy) = (
            (rect[2] - rect[0]) / width as f64,
            (rect[3] - rect[1]) / height as f64,
        );
        let mut out = Vec::with_capacity(width * height);
        for r in 0..height {
            let y = rect[1] + (r as f64 + 0.5) * rsy;
            for c in 0..width {
                let x = rect[0] + (c as f64 + 0.5) * rsx;
                let (fc, fr) = ((x - x0) / sx - 0.5, (y - y0) / sy - 0.5);
                let (nc, nr) = (fc.round(), fr.round());
                let near = (fc - nc).abs() <= 0.25 && (fr - nr).abs() <= 0.25;
                let inside = nc >= 0.0 && nr >= 0.0 && nc < w as f64 && nr < h as f64;
                out.push((near && inside).then(|| nr as usize * w + nc as usize));
            }
        }
        out
    }

    fn read(
        &self,
        index: usize,
        rect: [f64; 4],
        width: usize,
        height: usize,
    ) -> Result<OnGrid, RateError> {
        let channel = |channel: &'static str| {
            self.channels
                .channel(channel)
                .ok_or(RateError::NoChannel { index, channel })
        };
        let map = self.on_grid(rect, width, height);
        let pick = |v: &[f32]| -> Vec<f64> {
            map.iter()
                .map(|m| m.map_or(f64::NAN, |i| f64::from(v[i])))
                .collect()
        };
        Ok(OnGrid {
            years: self.years,
            east: pick(channel("east")?),
            north: pick(channel("north")?),
            normal: pick(channel("normal")?),
            angle: pick(channel("normal_angle")?),
            major: pick(channel("sigma_major")?),
            minor: pick(channel("sigma_minor")?),
        })
    }
}

/// The rates of every node of the reference grid (rows bottom-up, as the EXR files).
#[derive(Clone, Debug, PartialEq)]
pub struct Rates {
    /// Nodes across.
    pub width: usize,
    /// Nodes down.
    pub height: usize,
    /// The node rectangle, world units (the reference interval's).
    pub rect: [f64; 4],
    /// The full rate east and north, m/yr.
    pub east: Vec<f32>,
    /// See `east`.
    pub north: Vec<f32>,
    /// The full rate's covariance `[ee, en, nn]`, (m/yr)².
    pub cov: Vec<[f32; 3]>,
    /// RMS length of the full fit's misfit vectors, metres.
    pub residual: Vec<f32>,
    /// The full fit's misfit per degree of freedom, in the matches' variances.
    pub chi2: Vec<f32>,
    /// Intervals in the full fit.
    pub intervals: Vec<f32>,
    /// The rate across the crests, m/yr, along `across_angle`.
    pub across: Vec<f32>,
    /// The direction `across` is measured along, degrees counter-clockwise from east, in
    /// (-90, 90].
    pub across_angle: Vec<f32>,
    /// The standard deviation of `across`, m/yr.
    pub sigma_across: Vec<f32>,
    /// RMS misfit of the across fit, metres.
    pub residual_across: Vec<f32>,
    /// Intervals in the across fit.
    pub intervals_across: Vec<f32>,
}

/// Fits the rates of `intervals` on the node grid of `intervals[reference]`.
pub fn fit(
    intervals: &[Interval],
    reference: usize,
    opts: &RateOptions,
) -> Result<Rates, RateError> {
    let first = intervals.get(reference).ok_or(RateError::NoInterval)?;
    for (index, i) in intervals.iter().enumerate() {
        if !(i.years.is_finite() && i.years > 0.0) {
            return Err(RateError::Years {
                index,
                years: i.years,
            });
        }
    }
    let (width, height, rect) = (first.channels.width, first.channels.height, first.rect);
    let grids = intervals
        .iter()
        .enumerate()
        .map(|(k, i)| i.read(k, rect, width, height))
        .collect::<Result<Vec<_>, _>>()?;
    let n = width * height;
    let nan = || vec![f32::NAN; n];
    let mut out = Rates {
        width,
        height,
        rect,
        east: nan(),
        north: nan(),
        cov: vec![[f32::NAN; 3]; n],
        residual: nan(),
        chi2: nan(),
        intervals: vec![0.0; n],
        across: nan(),
        across_angle: nan(),
        sigma_across: nan(),
        residual_across: nan(),
        intervals_across: vec![0.0; n],
    };
    for node in 0..n {
        let full = full_fit(&grids, node).filter(|f| {
            let (major, _, _) = super::precision::eigen(f.cov);
            major.sqrt() <= opts.max_sigma_share * f.v[0].hypot(f.v[1])
        });
        if let Some(a) = across_fit(&grids, node, full.as_ref().map(|f| f.v)) {
            out.across[node] = a.rate as f32;
            out.across_angle[node] = a.angle_deg as f32;
            out.sigma_across[node] = a.sigma as f32;
            out.residual_across[node] = a.residual as f32;
            out.intervals_across[node] = a.count as f32;
        }
        if let Some(f) = full {
            out.east[node] = f.v[0] as f32;
            out.north[node] = f.v[1] as f32;
            out.cov[node] = f.cov.map(|c| c as f32);
            out.residual[node] = f.residual as f32;
            out.chi2[node] = f.chi2 as f32;
            out.intervals[node] = f.count as f32;
        }
    }
    Ok(out)
}

struct FullFit {
    v: [f64; 2],
    cov: [f64; 3],
    residual: f64,
    chi2: f64,
    count: usize,
}

/// The weight matrix `C⁻¹` of a match from its error ellipse (world units, the minor
/// axis along `angle_deg`).
fn weight(major: f64, minor: f64, angle_deg: f64) -> [f64; 3] {
    let along = angle_deg.to_radians() + std::f64::consts::FRAC_PI_2;
    compose(1.0 / (major * major), 1.0 / (minor * minor), along)
}

fn full_fit(grids: &[OnGrid], node: usize) -> Option<FullFit> {
    let usable = |g: &OnGrid| {
        let v = [
            g.east[node],
            g.north[node],
            g.major[node],
            g.minor[node],
            g.angle[node],
        ];
        v.iter().all(|x| x.is_finite()) && g.minor[node] > 0.0 && g.major[node] > 0.0
    };
    let used: Vec<&OnGrid> = grids.iter().filter(|g| usable(g)).collect();
    if used.len() < MIN_INTERVALS {
        return None;
    }
    // Normal equations: A = Σ Δt² W, b = Σ Δt W d.
    let (mut a, mut b) = ([0.0f64; 3], [0.0f64; 2]);
    for g in &used {
        let w = weight(g.major[node], g.minor[node], g.angle[node]);
        let (t, d) = (g.years, [g.east[node], g.north[node]]);
        for k in 0..3 {
            a[k] += t * t * w[k];
        }
        b[0] += t * (w[0] * d[0] + w[1] * d[1]);
        b[1] += t * (w[1] * d[0] + w[2] * d[1]);
    }
    let det = a[0] * a[2] - a[1] * a[1];
    if !(det.is_finite() && det > 0.0) {
        return None;
    }
    let cov = [a[2] / det, -a[1] / det, a[0] / det];
    let v = [cov[0] * b[0] + cov[1] * b[1], cov[1] * b[0] + cov[2] * b[1]];
    let (mut sq, mut chi) = (0.0, 0.0);
    for g in &used {
        let w = weight(g.major[node], g.minor[node], g.angle[node]);
        let r = [
            g.east[node] - v[0] * g.years,
            g.north[node] - v[1] * g.years,
        ];
        sq += r[0] * r[0] + r[1] * r[1];
        chi += r[0] * (w[0] * r[0] + w[1] * r[1]) + r[1] * (w[1] * r[0] + w[2] * r[1]);
    }
    let count = used.len();
    let dof = (2 * count - 2) as f64;
    Some(FullFit {
        v,
        cov,
        residual: (sq / count as f64).sqrt(),
        chi2: chi / dof,
        count,
    })
}

struct AcrossFit {
    rate: f64,
    angle_deg: f64,
    sigma: f64,
    residual: f64,
    count: usize,
}

fn across_fit(grids: &[OnGrid], node: usize, full: Option<[f64; 2]>) -> Option<AcrossFit> {
    let usable = |g: &&OnGrid| {
        let v = [g.normal[node], g.angle[node], g.minor[node]];
        v.iter().all(|x| x.is_finite()) && g.minor[node] > 0.0
    };
    let given: Vec<&OnGrid> = grids.iter().filter(usable).collect();
    if given.len() < MIN_INTERVALS {
        return None;
    }
    // The mean axis: directions are axes (θ and θ + 180° are one), so the mean is taken
    // of the doubled angles, each weighted by its precision.
    let (mut s, mut c) = (0.0, 0.0);
    for g in &given {
        let w = 1.0 / (g.minor[node] * g.minor[node]);
        let t = 2.0 * g.angle[node].to_radians();
        s += w * libm::sin(t);
        c += w * libm::cos(t);
    }
    let mut mean = 0.5 * libm::atan2(s, c).to_degrees();
    if mean <= -90.0 {
        mean += 180.0;
    }
    // Each interval's component along the mean axis. Where the interval has the full
    // vector, it is projected (with its variance along the axis); else its own normal
    // component is turned onto the axis: with `δ` the turn, `a_i = cos δ (d·n) +
    // sin δ (d·t)`, and `d·t` (the along-crest part) is taken from the full rate where
    // the node has one, so a small tilt of the normal does not leak the along-crest
    // motion in. An axis more than 90° from the mean points the other way.
    let (n, t) = {
        let m = mean.to_radians();
        ([libm::cos(m), libm::sin(m)], [-libm::sin(m), libm::cos(m)])
    };
    let mut samples = Vec::with_capacity(given.len());
    for g in &given {
        let raw = g.angle[node] - mean;
        let turns = (raw / 180.0).round();
        let turn = raw - 180.0 * turns;
        if turn.abs() > MAX_NORMAL_TURN_DEG {
            continue;
        }
        let sign = if turns as i64 % 2 == 0 { 1.0 } else { -1.0 };
        let (cos, sin) = (libm::cos(turn.to_radians()), libm::sin(turn.to_radians()));
        let along = full.map_or(0.0, |v| (v[0] * t[0] + v[1] * t[1]) * g.years);
        let mut sample = (
            g.years,
            (sign * g.normal[node] - sin * along) / cos,
            g.minor[node] / cos,
        );
        // The projection of the full vector, where it is the more precise of the two
        // (a long major axis leaks into any axis it is not square to).
        let d = [g.east[node], g.north[node]];
        if d.iter().all(|x| x.is_finite()) && g.major[node].is_finite() {
            let c = compose(
                g.major[node] * g.major[node],
                g.minor[node] * g.minor[node],
                g.angle[node].to_radians() + std::f64::consts::FRAC_PI_2,
            );
            let var = n[0] * n[0] * c[0] + 2.0 * n[0] * n[1] * c[1] + n[1] * n[1] * c[2];
            if var.sqrt() < sample.2 {
                sample = (g.years, d[0] * n[0] + d[1] * n[1], var.sqrt());
            }
        }
        samples.push(sample);
    }
    if samples.len() < MIN_INTERVALS {
        return None;
    }
    let (mut stt, mut sta) = (0.0, 0.0);
    for &(t, a, sigma) in &samples {
        let w = 1.0 / (sigma * sigma);
        stt += w * t * t;
        sta += w * t * a;
    }
    let rate = sta / stt;
    let sq: f64 = samples
        .iter()
        .map(|&(t, a, _)| (a - rate * t).powi(2))
        .sum();
    Some(AcrossFit {
        rate,
        angle_deg: mean,
        sigma: 1.0 / stt.sqrt(),
        residual: (sq / samples.len() as f64).sqrt(),
        count: samples.len(),
    })
}

impl Rates {
    /// The channels of `rate.exr` (rows bottom-up): `rate_east`, `rate_north`,
    /// `sigma_rate_east`, `sigma_rate_north`, `rate_cov_en`, `residual`, `chi2`,
    /// `intervals`, `rate_across`, `rate_angle`, `sigma_rate_across`,
    /// `residual_across`, `intervals_across` (see the fields).
    #[must_use]
    pub fn channels(&self) -> FieldChannels {
        let sd = |k: usize| -> Vec<f32> { self.cov.iter().map(|c| c[k].sqrt()).collect() };
        FieldChannels {
            width: self.width,
            height: self.height,
            channels: vec![
                ("rate_east".into(), self.east.clone()),
                ("rate_north".into(), self.north.clone()),
                ("sigma_rate_east".into(), sd(0)),
                ("sigma_rate_north".into(), sd(2)),
                (
                    "rate_cov_en".into(),
                    self.cov.iter().map(|c| c[1]).collect(),
                ),
                ("residual".into(), self.residual.clone()),
                ("chi2".into(), self.chi2.clone()),
                ("intervals".into(), self.intervals.clone()),
                ("rate_across".into(), self.across.clone()),
                ("rate_angle".into(), self.across_angle.clone()),
                ("sigma_rate_across".into(), self.sigma_across.clone()),
                ("residual_across".into(), self.residual_across.clone()),
                ("intervals_across".into(), self.intervals_across.clone()),
            ],
        }
    }

    /// World `(x, y)` of node `i` (bottom-up rows).
    #[must_use]
    pub fn node_xy(&self, i: usize) -> [f64; 2] {
        let [x0, y0, x1, y1] = self.rect;
        let (c, r) = (i % self.width, i / self.width);
        [
            x0 + (c as f64 + 0.5) * (x1 - x0) / self.width as f64,
            y0 + (r as f64 + 0.5) * (y1 - y0) / self.height as f64,
        ]
    }

    /// The figures a report quotes.
    #[must_use]
    pub fn summary(&self) -> RateSummary {
        let finite = |v: &mut dyn Iterator<Item = f64>| -> Vec<f64> {
            v.filter(|x| x.is_finite()).collect()
        };
        let mut speed = finite(
            &mut self
                .east
                .iter()
                .zip(&self.north)
                .map(|(&e, &n)| f64::from(e).hypot(f64::from(n))),
        );
        let mut sigma = finite(&mut self.cov.iter().map(|c| f64::from(c[0] + c[2]).sqrt()));
        let mut across = finite(&mut self.across.iter().map(|&a| f64::from(a)));
        let mut sigma_across = finite(&mut self.sigma_across.iter().map(|&a| f64::from(a)));
        let mut residual = finite(&mut self.residual.iter().map(|&a| f64::from(a)));
        let mut chi2 = finite(&mut self.chi2.iter().map(|&a| f64::from(a)));
        let med = crate::numeric::median;
        RateSummary {
            nodes: self.east.len(),
            full: speed.len(),
            across: across.len(),
            median_speed_m_per_yr: med(&mut speed),
            median_sigma_m_per_yr: med(&mut sigma),
            median_across_m_per_yr: med(&mut across),
            median_sigma_across_m_per_yr: med(&mut sigma_across),
            median_residual_m: med(&mut residual),
            median_chi2: med(&mut chi2),
        }
    }
}

/// What a report says of the rates.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RateSummary {
    /// Nodes of the grid.
    pub nodes: usize,
    /// Nodes with a full rate.
    pub full: usize,
    /// Nodes with a rate across the crests.
    pub across: usize,
    /// Median speed of the full rates, m/yr.
    pub median_speed_m_per_yr: Option<f64>,
    /// Median of `sqrt(trace cov)` of the full rates, m/yr.
    pub median_sigma_m_per_yr: Option<f64>,
    /// Median across-crest rate, m/yr (signed along each node's normal).
    pub median_across_m_per_yr: Option<f64>,
    /// Median standard deviation of the across rates, m/yr.
    pub median_sigma_across_m_per_yr: Option<f64>,
    /// Median RMS misfit of the full fits, metres.
    pub median_residual_m: Option<f64>,
    /// Median misfit per degree of freedom of the full fits.
    pub median_chi2: Option<f64>,
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// A standard normal draw (Box-Muller).
    fn normal(rng: &mut ChaCha8Rng) -> f64 {
        let u: f64 = rng.random_range(f64::EPSILON..1.0);
        let v: f64 = rng.random_range(0.0..1.0);
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    }

    /// A grid of `w x h` nodes over `rect` where every node moved by `v * years`
    /// plus noise drawn along an ellipse of `major` x `minor` (minor along `angle`).
    #[allow(clippy::too_many_arguments)]
    fn interval(
        rng: &mut ChaCha8Rng,
        years: f64,
        rect: [f64; 4],
        (w, h): (usize, usize),
        v: [f64; 2],
        (major, minor, angle): (f64, f64, f64),
        full: bool,
    ) -> Interval {
        let n = w * h;
        let (mut e, mut no, mut nl, mut an, mut ma, mut mi) =
            (vec![], vec![], vec![], vec![], vec![], vec![]);
        let a = angle.to_radians();
        let (nrm, tan) = ([a.cos(), a.sin()], [-a.sin(), a.cos()]);
        for _ in 0..n {
            let (p, q) = (normal(rng) * minor, normal(rng) * major);
            let d = [
                v[0] * years + p * nrm[0] + q * tan[0],
                v[1] * years + p * nrm[1] + q * tan[1],
            ];
            let across = d[0] * nrm[0] + d[1] * nrm[1];
            e.push(if full { d[0] as f32 } else { f32::NAN });
            no.push(if full { d[1] as f32 } else { f32::NAN });
            nl.push(across as f32);
            an.push(angle as f32);
            ma.push(if full { major as f32 } else { f32::NAN });
            mi.push(minor as f32);
        }
        Interval {
            years,
            rect,
            channels: FieldChannels {
                width: w,
                height: h,
                channels: vec![
                    ("east".into(), e),
                    ("north".into(), no),
                    ("normal".into(), nl),
                    ("normal_angle".into(), an),
                    ("sigma_major".into(), ma),
                    ("sigma_minor".into(), mi),
                ],
            },
        }
    }

    /// Three intervals of unequal length and precision, one of them only across the
    /// crests: the rates come back within their sigmas (the normalised error has a
    /// standard deviation near 1 per component), chi2 near 1, and the across rate is
    /// the true velocity's component along the normal.
    #[test]
    fn rates_of_noisy_steady_motion_are_the_velocity_within_their_sigmas() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let rect = [0.0, 0.0, 400.0, 400.0];
        let v = [4.0, -1.5];
        let dims = (50, 50);
        let ivs = vec![
            interval(&mut rng, 0.5, rect, dims, v, (0.4, 0.08, 20.0), true),
            interval(&mut rng, 1.25, rect, dims, v, (0.3, 0.05, 25.0), true),
            interval(&mut rng, 0.75, rect, dims, v, (2.0, 0.06, 29.0), false),
        ];
        let r = fit(
            &ivs,
            0,
            &RateOptions {
                max_sigma_share: f64::INFINITY,
            },
        )
        .unwrap();
        let (mut ze, mut zn, mut za, mut chi) = (vec![], vec![], vec![], vec![]);
        for i in 0..r.east.len() {
            assert_eq!(r.intervals[i], 2.0);
            assert_eq!(r.intervals_across[i], 3.0);
            ze.push((f64::from(r.east[i]) - v[0]) / f64::from(r.cov[i][0]).sqrt());
            zn.push((f64::from(r.north[i]) - v[1]) / f64::from(r.cov[i][2]).sqrt());
            let a = f64::from(r.across_angle[i]).to_radians();
            let truth = v[0] * a.cos() + v[1] * a.sin();
            za.push((f64::from(r.across[i]) - truth) / f64::from(r.sigma_across[i]));
            chi.push(f64::from(r.chi2[i]));
        }
        let sd = |z: &[f64]| (z.iter().map(|x| x * x).sum::<f64>() / z.len() as f64).sqrt();
        for (name, z) in [("east", &ze), ("north", &zn), ("across", &za)] {
            let s = sd(z);
            assert!((0.9..1.1).contains(&s), "{name}: error / sigma has sd {s}");
        }
        let m = chi.iter().sum::<f64>() / chi.len() as f64;
        assert!((0.85..1.15).contains(&m), "mean chi2 {m}");
        let angle = f64::from(r.across_angle[0]);
        assert!((angle - 24.5).abs() < 1.5, "mean normal {angle}");
    }

    /// Exact data give the exact rate; a normal written as the opposite direction of
    /// nearly the same axis (-88° beside 88°) has its component's sign flipped; an
    /// interval whose normal turns too far is left out; one interval is too few.
    #[test]
    fn exact_motion_gives_the_exact_rate_and_axes_are_signed() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let rect = [10.0, 20.0, 18.0, 28.0];
        let v = [1.0, 3.0];
        let mut ivs = vec![
            interval(&mut rng, 0.5, rect, (1, 1), v, (0.0, 0.0, 88.0), true),
            interval(&mut rng, 1.0, rect, (1, 1), v, (0.0, 0.0, -88.0), true),
        ];
        // Noise-free, but with sigmas to weigh by.
        for iv in &mut ivs {
            for (name, val) in [("sigma_major", 0.5f32), ("sigma_minor", 0.05)] {
                let ch = iv
                    .channels
                    .channels
                    .iter_mut()
                    .find(|c| c.0 == name)
                    .unwrap();
                ch.1[0] = val;
            }
        }
        let r = fit(
            &ivs,
            0,
            &RateOptions {
                max_sigma_share: f64::INFINITY,
            },
        )
        .unwrap();
        assert!((f64::from(r.east[0]) - 1.0).abs() < 1e-5, "{}", r.east[0]);
        assert!((f64::from(r.north[0]) - 3.0).abs() < 1e-5, "{}", r.north[0]);
        assert!(f64::from(r.residual[0]) < 1e-5);
        assert_eq!(r.intervals_across[0], 2.0, "{:?}", r.across_angle);
        assert!((f64::from(r.across_angle[0]).abs() - 90.0).abs() < 1e-3);
        // Along the vertical axis the rate is the north component (either sign of the
        // axis, as the mean came out), within what the 2° tilts leak of the east one.
        let up = f64::from(r.across_angle[0]).to_radians().sin();
        assert!(
            (f64::from(r.across[0]) * up - 3.0).abs() < 0.04,
            "{}",
            r.across[0]
        );
        // Turned by 30°: out of the across fit, which then has too few intervals.
        let angle = ivs[1]
            .channels
            .channels
            .iter_mut()
            .find(|c| c.0 == "normal_angle");
        angle.unwrap().1[0] = 58.0;
        let r = fit(
            &ivs,
            0,
            &RateOptions {
                max_sigma_share: f64::INFINITY,
            },
        )
        .unwrap();
        assert!(r.across[0].is_nan());
        let r = fit(&ivs[..1], 0, &RateOptions::default()).unwrap();
        assert!(r.east[0].is_nan() && r.across[0].is_nan());
        assert_eq!(
            fit(&[], 0, &RateOptions::default()).unwrap_err(),
            RateError::NoInterval
        );
        ivs[0].years = 0.0;
        assert!(matches!(
            fit(
                &ivs,
                0,
                &RateOptions {
                    max_sigma_share: f64::INFINITY
                }
            ),
            Err(RateError::Years { index: 0, .. })
        ));
    }

    /// Grids that differ: a node is read from the interval's node nearest it, only
    /// within a quarter of a step.
    #[test]
    fn intervals_are_read_at_the_nearest_node_within_a_quarter_step() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        // 4 x 3 nodes of 8 m; the reference starts one node east and 1 m north.
        let other = interval(
            &mut rng,
            1.0,
            [0.0, 0.0, 32.0, 24.0],
            (4, 3),
            [1.0, 0.0],
            (1.0, 0.1, 0.0),
            true,
        );
        let map = other.on_grid([8.0, 1.0, 40.0, 25.0], 4, 3);
        assert_eq!(map[0], Some(1));
        assert_eq!(map[3], None, "east of the other grid");
        assert_eq!(map[8], Some(9));
        let off = other.on_grid([8.0, 3.0, 40.0, 27.0], 4, 3);
        assert!(
            off.iter().all(Option::is_none),
            "3 m is more than a quarter step"
        );
    }
}
