//! The displacement between two DEMs of the same seabed: where each patch of epoch 1's
//! dunes went in epoch 2, with a verdict per node.
//!
//! The scheme is MicMac's coarse-to-fine matching as the paper describes it:
//! epoch 2 is resampled onto epoch 1's grid by their georeferencing; both are reduced
//! to a 2x2 pyramid; at each level, from the coarsest, each node (every `step` pixels)
//! compares a plane-removed window of epoch 1 with epoch 2 at every whole-pixel offset
//! within the search range around the displacement carried from the coarser level
//! (normalised cross-correlation, [`ncc`], on the cells valid in both epochs where the
//! window touches nodata); the costs are aggregated along 8 directions by dynamic
//! programming ([`sgm`], semi-global: `p1` for a change of one pixel between
//! neighbours, `p2` for larger jumps), so the regularisation is part of the matching;
//! the best aggregated match is refined by oversampling (interpolated windows on grids
//! down to 1/20 px) and a least-squares step; at the finest level each match gets its
//! covariance ([`precision`]: the error ellipse, and the component across the crests
//! where straight crests leave it free along them); each node gets a [`Reason`].
//!
//! Public surface:
//! ```text
//! CorrelateOptions { window, search, step, levels, refine_radius, p1, p2,
//!                    min_correlation, min_texture, ambiguity, subpixel,
//!                    max_spread, min_valid, ridge_spread }                (Default)
//! correlate(a: &Dem, b: &Dem, &opts, progress: impl FnMut(LevelDone))
//!     -> Result<Displacement, CorrelateError>
//! LevelDone { level, levels, displacement: &Displacement, seconds }       (per level)
//! Displacement { width, height, level, origin, node_step_m, pixel_m, crs,
//!                dx, dy, east, north, correlation, cov_xx, cov_xy, cov_yy,
//!                sigma_major, sigma_minor, normal, normal_angle, valid, report }
//!     .rect_world() .rect_local(&a) .channels() .write_exr(path) .reason(k, l)
//! Report { median_dx_px, median_dy_px, p5/p95_dx_px, p5/p95_dy_px,
//!          valid_fraction, invalid: InvalidCounts, levels: [LevelReport], ... } (serde)
//! Reason: Valid 0, LowCorrelation 1, SearchBorder 2, LowTexture 3, Ambiguous 4, Nodata 5,
//!         AlongCrest 6
//! ```
//!
//! Conventions:
//! - `dx`, `dy` are epoch 2 minus epoch 1 in epoch 1's (finest-level) pixels, at every
//!   level: x along columns (east), y along rows (south), so a feature at column c in
//!   epoch 1 found at c + 3 in epoch 2 has dx = 3. `east = dx * cell_width`,
//!   `north = -dy * cell_height`, in the DEM's units (metres).
//! - Node `(k, l)` of a level sits on that level's pixel `(k step + step/2,
//!   l step + step/2)`; rows run top-down (row 0 north), as in the DEM.
//! - Channels are NaN where a node is not valid (`correlation` keeps the value found,
//!   NaN only for nodata), so a reader that skips NaN shows only what was measured.
//! - Deterministic: bit-identical channels for any thread count (work split by nodes,
//!   no reduction across them depends on scheduling); only the report's times vary.

mod image;
mod level;
mod ncc;
pub(crate) mod precision;
pub mod rate;
mod report;
mod sgm;
mod subpixel;

use std::path::Path;
use std::time::Instant;

use serde::{Deserialize, Serialize};

use crate::field::exr::{ExrFieldError, FieldChannels};
use crate::field::{Dem, Field, FieldError};

pub use report::{InvalidCounts, LevelReport, Report};

/// How to match. See the module docs for the scheme.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CorrelateOptions {
    /// Side of the matching window in pixels, odd, at least 3 (the same number of
    /// pixels at every level, so a coarse window sees more ground).
    pub window: usize,
    /// Largest displacement searched, in epoch 1's pixels, in each axis; a match at the
    /// edge of this range is flagged [`Reason::SearchBorder`].
    pub search: usize,
    /// Pixels between output nodes, at least 1.
    pub step: usize,
    /// Pyramid levels, at least 1 (1: the finest only). Levels whose grid would be
    /// too small for a window and its search are left out.
    pub levels: usize,
    /// Candidates `-r..=r` pixels around the carried displacement at the levels below
    /// the coarsest (the coarsest searches the whole range).
    pub refine_radius: usize,
    /// Penalty of a one-pixel change between neighbouring nodes, in units of
    /// `1 - NCC`.
    pub p1: f32,
    /// Penalty of a larger change.
    pub p2: f32,
    /// Below this NCC a match is [`Reason::LowCorrelation`].
    pub min_correlation: f64,
    /// Below this RMS height (DEM units) of a plane-removed window of epoch 1 the node
    /// is [`Reason::LowTexture`].
    pub min_texture: f64,
    /// A second NCC peak within this of the best makes the node [`Reason::Ambiguous`].
    pub ambiguity: f64,
    /// The finest sub-pixel step of the oversampling, in pixels (1/20 by default).
    pub subpixel: f64,
    /// At the finest level, the split of the matches by their precision: a match whose
    /// standard deviation along its error ellipse's major axis exceeds this many
    /// pixels keeps only its component along the minor axis
    /// ([`Reason::AlongCrest`]: straight crests pin a match across them, not along
    /// them), and one whose minor axis exceeds it too is [`Reason::LowTexture`]. The
    /// ellipse is that of the least-squares match's covariance (see
    /// docs/correlation.md). `None` (the default) turns the split off: every refined
    /// match is valid whatever its precision (its covariance is written all the same).
    /// On the demo's DEMs, smooth fits whose along-crest curvature is close to what
    /// their fit noise makes, 0.25 px keeps 124 of the 738 full vectors that are all
    /// within a pixel without it, so it is not on by default yet.
    pub max_spread: Option<f64>,
    /// The least share of a window's cells that must be valid in both epochs for a
    /// match to be scored (0.6 by default): the NCC, its plane removal, the
    /// oversampling and the least-squares step then use those cells only, so nodes
    /// near the survey's outline and its holes are measured instead of dropped. 1
    /// refuses any window touching nodata.
    pub min_valid: f64,
    /// The standard deviation (pixels) that makes a match's error ellipse a ridge for
    /// the ambiguity test (0.25 by default): a match ambiguous only through maxima on
    /// its own ridge (straight crests, along which the NCC has many) is
    /// [`Reason::AlongCrest`], its component across the crests kept, instead of
    /// [`Reason::Ambiguous`]. Valid matches stay valid, whatever their ellipse, unless
    /// [`CorrelateOptions::max_spread`] is set. `None` turns it off.
    pub ridge_spread: Option<f64>,
}

impl Default for CorrelateOptions {
    fn default() -> Self {
        CorrelateOptions {
            window: 15,
            search: 8,
            step: 2,
            levels: 3,
            refine_radius: 2,
            p1: 0.01,
            p2: 0.08,
            min_correlation: 0.7,
            min_texture: 0.005,
            ambiguity: 0.05,
            subpixel: 0.05,
            max_spread: None,
            min_valid: 0.6,
            ridge_spread: Some(0.25),
        }
    }
}

/// A node's verdict: 0 is valid, anything else says why it is not. Stored as its
/// number in the `reason` channel.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[repr(u8)]
pub enum Reason {
    /// A match to trust.
    Valid = 0,
    /// The best NCC is below [`CorrelateOptions::min_correlation`].
    LowCorrelation = 1,
    /// The best match lies on the edge of the search range: the true one may be beyond.
    SearchBorder = 2,
    /// Epoch 1's window is too flat to match ([`CorrelateOptions::min_texture`]), or its
    /// texture pins the match in no direction within
    /// [`CorrelateOptions::max_spread`].
    LowTexture = 3,
    /// A second peak nearly as high (periodic dunes shifted by about half a wavelength).
    Ambiguous = 4,
    /// Too little of the window or of its match is data (see
    /// [`CorrelateOptions::min_valid`]), or the match reaches the grid's edge.
    Nodata = 5,
    /// Along-crest unresolved: the match is pinned in one direction and free in the
    /// other ([`CorrelateOptions::max_spread`]). Only the component along the pinned
    /// direction is kept (the `normal` channel, with `normal_angle`); the full vector
    /// is NaN.
    AlongCrest = 6,
}

impl Reason {
    /// Every reason, by code.
    pub const ALL: [Reason; 7] = [
        Reason::Valid,
        Reason::LowCorrelation,
        Reason::SearchBorder,
        Reason::LowTexture,
        Reason::Ambiguous,
        Reason::Nodata,
        Reason::AlongCrest,
    ];

    /// The code stored in the `reason` channel.
    #[must_use]
    pub fn code(self) -> u8 {
        self as u8
    }

    /// The reason of a code, `None` for an unknown one.
    #[must_use]
    pub fn from_code(code: u8) -> Option<Reason> {
        Reason::ALL.get(usize::from(code)).copied()
    }

    /// Its name in the report and the docs.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Reason::Valid => "valid",
            Reason::LowCorrelation => "low_correlation",
            Reason::SearchBorder => "search_border",
            Reason::LowTexture => "low_texture",
            Reason::Ambiguous => "ambiguous",
            Reason::Nodata => "nodata",
            Reason::AlongCrest => "along_crest_unresolved",
        }
    }
}

/// A displacement field on a node grid geo-referenced like epoch 1's DEM. Every channel
/// is row-major, row 0 at the top (north), `width * height` long.
#[derive(Clone, Debug, PartialEq)]
pub struct Displacement {
    /// Nodes across.
    pub width: usize,
    /// Nodes down.
    pub height: usize,
    /// The pyramid level it was measured at (0: epoch 1's own grid).
    pub level: usize,
    /// World `(x, y)` of node (0, 0)'s centre, the north-west node.
    pub origin: [f64; 2],
    /// Spacing of the nodes in world units: `[east, south]`, both positive.
    pub node_step_m: [f64; 2],
    /// Epoch 1's cell size `[cell_width, cell_height]`: what a pixel of `dx`/`dy` is.
    pub pixel_m: [f64; 2],
    /// Epoch 1's CRS.
    pub crs: Option<String>,
    /// Epoch 2 minus epoch 1 along columns, epoch 1's pixels.
    pub dx: Vec<f32>,
    /// Epoch 2 minus epoch 1 along rows (down), epoch 1's pixels.
    pub dy: Vec<f32>,
    /// The displacement east, world units.
    pub east: Vec<f32>,
    /// The displacement north, world units.
    pub north: Vec<f32>,
    /// The NCC of the match.
    pub correlation: Vec<f32>,
    /// The match's covariance along columns, px^2 (NaN where it has none).
    pub cov_xx: Vec<f32>,
    /// Its covariance of columns and rows (down), px^2.
    pub cov_xy: Vec<f32>,
    /// Its covariance along rows (down), px^2.
    pub cov_yy: Vec<f32>,
    /// The error ellipse's standard deviation along its major axis, world units.
    pub sigma_major: Vec<f32>,
    /// Along its minor axis, world units: the precision of `normal`.
    pub sigma_minor: Vec<f32>,
    /// The displacement's component along the ellipse's minor axis (the direction
    /// the texture pins: across straight crests), world units, on the valid and the
    /// along-crest-unresolved nodes.
    pub normal: Vec<f32>,
    /// The direction `normal` is measured along, degrees counter-clockwise from east,
    /// in (-90, 90].
    pub normal_angle: Vec<f32>,
    /// [`Reason`] codes.
    pub valid: Vec<u8>,
    /// The summary (its `levels` list the levels run up to this one).
    pub report: Report,
}

/// What the progress callback is told when a level is done.
#[derive(Debug)]
pub struct LevelDone<'a> {
    /// The level (0 is the finest and last).
    pub level: usize,
    /// How many levels the run has.
    pub levels: usize,
    /// The level's field.
    pub displacement: &'a Displacement,
    /// Seconds the level took.
    pub seconds: f64,
}

/// Why two DEMs could not be correlated.
#[derive(Debug, thiserror::Error)]
pub enum CorrelateError {
    /// An option out of its range.
    #[error("correlate option `{name}` = {value}: expected {expected}")]
    Option {
        /// The option.
        name: &'static str,
        /// Its value, as given.
        value: String,
        /// What it must be.
        expected: &'static str,
    },
    /// The two DEMs name different reference systems.
    #[error("the DEMs are in different CRSs ({a} and {b}); reproject one first")]
    Crs {
        /// Epoch 1's.
        a: String,
        /// Epoch 2's.
        b: String,
    },
    /// Epoch 2 covers none of epoch 1's cells.
    #[error("the DEMs do not overlap (epoch 1 covers {a:?}, epoch 2 {b:?})")]
    NoOverlap {
        /// Epoch 1's extent.
        a: [f64; 4],
        /// Epoch 2's extent.
        b: [f64; 4],
    },
    /// Epoch 1's grid is smaller than one window and its search.
    #[error(
        "epoch 1's grid of {width}x{height} cells is too small for a window of {window} \
         and a search of {search}: it needs at least {needed} cells across and down"
    )]
    TooSmall {
        /// Columns.
        width: usize,
        /// Rows.
        height: usize,
        /// The window.
        window: usize,
        /// The search.
        search: usize,
        /// The smallest side that works.
        needed: usize,
    },
}

impl CorrelateOptions {
    /// Each option in its range, else the first that is not, named.
    pub fn check(&self) -> Result<(), CorrelateError> {
        let bad = |name, value: String, expected| {
            Err(CorrelateError::Option {
                name,
                value,
                expected,
            })
        };
        if self.window < 3 || self.window.is_multiple_of(2) || self.window > 255 {
            return bad(
                "window",
                self.window.to_string(),
                "an odd number from 3 to 255",
            );
        }
        if self.search == 0 || self.search > 1000 {
            return bad("search", self.search.to_string(), "1 to 1000 pixels");
        }
        if self.step == 0 || self.step > 1000 {
            return bad("step", self.step.to_string(), "1 to 1000 pixels");
        }
        if self.levels == 0 || self.levels > 12 {
            return bad("levels", self.levels.to_string(), "1 to 12");
        }
        if self.refine_radius == 0 || self.refine_radius > 16 {
            return bad("refine_radius", self.refine_radius.to_string(), "1 to 16");
        }
        if !(self.p1 >= 0.0 && self.p2 >= self.p1 && self.p2.is_finite()) {
            return bad(
                "p1/p2",
                format!("{}/{}", self.p1, self.p2),
                "finite penalties with 0 <= p1 <= p2",
            );
        }
        if !(self.min_correlation >= -1.0 && self.min_correlation <= 1.0) {
            return bad(
                "min_correlation",
                self.min_correlation.to_string(),
                "-1 to 1",
            );
        }
        if !(self.min_texture >= 0.0 && self.min_texture.is_finite()) {
            return bad(
                "min_texture",
                self.min_texture.to_string(),
                "a finite height >= 0",
            );
        }
        if !(self.ambiguity >= 0.0 && self.ambiguity <= 2.0) {
            return bad("ambiguity", self.ambiguity.to_string(), "0 to 2");
        }
        if !(self.subpixel >= 0.01 && self.subpixel <= 0.5) {
            return bad("subpixel", self.subpixel.to_string(), "0.01 to 0.5 pixels");
        }
        if let Some(s) = self.max_spread
            && !(s > 0.0 && s.is_finite())
        {
            return bad(
                "max_spread",
                s.to_string(),
                "a finite standard deviation > 0 pixels (or none: no split)",
            );
        }
        if let Some(s) = self.ridge_spread
            && !(s > 0.0 && s.is_finite())
        {
            return bad(
                "ridge_spread",
                s.to_string(),
                "a finite standard deviation > 0 pixels (or none)",
            );
        }
        if !(self.min_valid >= 0.25 && self.min_valid <= 1.0) {
            return bad(
                "min_valid",
                self.min_valid.to_string(),
                "a share of the window from 0.25 to 1",
            );
        }
        Ok(())
    }

    /// The fewest cells valid in both epochs a match is scored on.
    fn min_count(&self) -> usize {
        let n = self.window * self.window;
        (libm::ceil(self.min_valid * n as f64) as usize).clamp(1, n)
    }

    /// The smallest grid side a level with candidates `-r..=r` can be matched on.
    fn needed(&self, r: usize) -> usize {
        // The window, the candidates, and the interpolation's taps beyond them.
        self.window + 2 * (r + 2)
    }
}

/// The displacement of `b` (epoch 2) relative to `a` (epoch 1) on `a`'s grid. The
/// progress callback is told each level as soon as it is done, coarsest first; the
/// last call's field is the one returned.
pub fn correlate(
    a: &Dem,
    b: &Dem,
    opts: &CorrelateOptions,
    mut progress: impl FnMut(LevelDone),
) -> Result<Displacement, CorrelateError> {
    opts.check()?;
    if let (Some(ca), Some(cb)) = (a.crs(), b.crs())
        && ca != cb
    {
        return Err(CorrelateError::Crs {
            a: ca.into(),
            b: cb.into(),
        });
    }
    let a0 = image::Image::of_dem(a);
    let b0 = image::resample_onto(a, b);
    if b0.v.iter().all(|v| v.is_nan()) {
        return Err(CorrelateError::NoOverlap {
            a: a.extent(),
            b: b.extent(),
        });
    }
    let limit_at = |l: usize| -> i32 {
        let lim = opts.search as f64 / f64::from(1u32 << l);
        libm::ceil(lim) as i32 + 1
    };
    // The pyramid, as deep as asked and as the grid allows; its coarsest level searches
    // the whole range, so it must have room for it.
    let mut pyramid = vec![(a0, b0)];
    while pyramid.len() < opts.levels {
        let (pa, pb) = pyramid.last().expect("level 0 is there");
        let (na, nb) = (pa.half(), pb.half());
        if na.w.min(na.h) < opts.needed(opts.refine_radius) {
            break;
        }
        pyramid.push((na, nb));
    }
    let fits = |img: &image::Image, l: usize| img.w.min(img.h) >= opts.needed(limit_at(l) as usize);
    while pyramid.len() > 1 && !fits(&pyramid[pyramid.len() - 1].0, pyramid.len() - 1) {
        pyramid.pop();
    }
    if !fits(&pyramid[pyramid.len() - 1].0, pyramid.len() - 1) {
        return Err(CorrelateError::TooSmall {
            width: a.width(),
            height: a.height(),
            window: opts.window,
            search: opts.search,
            needed: opts.needed(limit_at(0) as usize),
        });
    }
    let levels = pyramid.len();
    let mut carried: Option<level::LevelResult> = None;
    let mut level_reports = Vec::new();
    let mut last = None;
    for l in (0..levels).rev() {
        let started = Instant::now();
        let (ia, ib) = &pyramid[l];
        let (nx, ny) = level::nodes(ia.w, ia.h, opts.step);
        let limit = limit_at(l);
        let (r, priors, inherited) = match &carried {
            None => (limit as isize, vec![[0, 0]; nx * ny], vec![false; nx * ny]),
            Some(c) => {
                let (p, amb) = level::carry(c, ia.w, ia.h, opts.step);
                (opts.refine_radius as isize, p, amb)
            }
        };
        let task = level::LevelTask {
            a: ia,
            b: ib,
            step: opts.step,
            r,
            limit,
            priors,
            inherited_ambiguity: inherited,
            // Coarse levels only steer the next one; the finest gets the full
            // refinement.
            finest: if l == 0 { opts.subpixel } else { 0.25 },
            strict_nodata: l == 0,
            min_count: opts.min_count(),
            max_spread: opts.max_spread.filter(|_| l == 0),
            ridge_spread: opts.ridge_spread.filter(|_| l == 0),
            covariance: l == 0,
        };
        let result = level::run(&task, opts);
        let seconds = started.elapsed().as_secs_f64();
        let mut disp = Displacement::of_level(a, l, &result, opts);
        level_reports.push(LevelReport {
            level: l,
            nodes: [result.nx, result.ny],
            valid_fraction: disp.report.valid_fraction,
            seconds,
        });
        disp.report.levels = level_reports.clone();
        progress(LevelDone {
            level: l,
            levels,
            displacement: &disp,
            seconds,
        });
        carried = Some(result);
        last = Some(disp);
    }
    Ok(last.expect("at least one level runs"))
}

/// The precision channels of a level as they are filled, node by node.
struct Precision {
    cov_xx: Vec<f32>,
    cov_xy: Vec<f32>,
    cov_yy: Vec<f32>,
    sigma_major: Vec<f32>,
    sigma_minor: Vec<f32>,
    normal: Vec<f32>,
    normal_angle: Vec<f32>,
}

impl Precision {
    fn with_capacity(n: usize) -> Precision {
        let v = || Vec::with_capacity(n);
        Precision {
            cov_xx: v(),
            cov_xy: v(),
            cov_yy: v(),
            sigma_major: v(),
            sigma_minor: v(),
            normal: v(),
            normal_angle: v(),
        }
    }

    /// One node: its covariance in its level's px^2, its displacement `d` in epoch
    /// 1's pixels, the level's `scale` (2^level), the cell size, and whether its
    /// across-crest component is kept.
    fn push(&mut self, cov: [f64; 3], d: [f64; 2], scale: f64, cell: [f64; 2], across: bool) {
        let s2 = scale * scale;
        let cov = cov.map(|c| c * s2);
        self.cov_xx.push(cov[0] as f32);
        self.cov_xy.push(cov[1] as f32);
        self.cov_yy.push(cov[2] as f32);
        if !cov.iter().all(|c| c.is_finite()) {
            for c in [
                &mut self.sigma_major,
                &mut self.sigma_minor,
                &mut self.normal,
                &mut self.normal_angle,
            ] {
                c.push(f32::NAN);
            }
            return;
        }
        let e = precision::Ellipse::of(cov);
        // Square cells in every DEM the workflow writes; the mean side converts pixels
        // to world units otherwise.
        let cell_m = 0.5 * (cell[0] + cell[1]);
        self.sigma_major.push((e.major * cell_m) as f32);
        self.sigma_minor.push((e.minor * cell_m) as f32);
        let keep = |v: f64| if across { v as f32 } else { f32::NAN };
        self.normal.push(keep(e.across(d) * cell_m));
        // Rows run down: the normal's north component is minus its row component.
        let angle = libm::atan2(-e.normal[1], e.normal[0]).to_degrees();
        self.normal_angle.push(keep(angle));
    }
}

impl Displacement {
    fn of_level(a: &Dem, l: usize, res: &level::LevelResult, opts: &CorrelateOptions) -> Self {
        let g = a.geo();
        let scale = f64::from(1u32 << l);
        let (cw, ch) = (g.cell_width * scale, g.cell_height * scale);
        let half = (res.step / 2) as f64 + 0.5;
        let n = res.nx * res.ny;
        let (mut dx, mut dy, mut east, mut north) = (
            Vec::with_capacity(n),
            Vec::with_capacity(n),
            Vec::with_capacity(n),
            Vec::with_capacity(n),
        );
        let mut correlation = Vec::with_capacity(n);
        let mut p = Precision::with_capacity(n);
        for i in 0..n {
            let ok = res.reason[i] == Reason::Valid;
            let [x, y] = res.d[i];
            let (px, py) = (x * scale, y * scale);
            let nan = |v: f64| if ok { v as f32 } else { f32::NAN };
            dx.push(nan(px));
            dy.push(nan(py));
            east.push(nan(px * g.cell_width));
            north.push(nan(-py * g.cell_height));
            correlation.push(res.correlation[i] as f32);
            let across = matches!(res.reason[i], Reason::Valid | Reason::AlongCrest);
            p.push(
                res.cov[i],
                [px, py],
                scale,
                [g.cell_width, g.cell_height],
                across,
            );
        }
        let report = Report::of(
            &report::Channels {
                dx: &dx,
                dy: &dy,
                east: &east,
                north: &north,
                correlation: &correlation,
                normal: &p.normal,
                sigma_major: &p.sigma_major,
                sigma_minor: &p.sigma_minor,
            },
            &res.reason,
            opts,
        );
        Displacement {
            width: res.nx,
            height: res.ny,
            level: l,
            origin: [g.left + half * cw, g.top - half * ch],
            node_step_m: [res.step as f64 * cw, res.step as f64 * ch],
            pixel_m: [g.cell_width, g.cell_height],
            crs: a.crs().map(str::to_string),
            dx,
            dy,
            east,
            north,
            correlation,
            cov_xx: p.cov_xx,
            cov_xy: p.cov_xy,
            cov_yy: p.cov_yy,
            sigma_major: p.sigma_major,
            sigma_minor: p.sigma_minor,
            normal: p.normal,
            normal_angle: p.normal_angle,
            valid: res.reason.iter().map(|r| r.code()).collect(),
            report,
        }
    }

    /// The reason of node `(k, l)` (column, row from the top).
    #[must_use]
    pub fn reason(&self, k: usize, l: usize) -> Reason {
        Reason::from_code(self.valid[l * self.width + k]).expect("codes are written from Reason")
    }

    /// The world rectangle `[x0, y0, x1, y1]` whose cells of `node_step_m` are centred
    /// on the nodes (lower-left, upper-right).
    #[must_use]
    pub fn rect_world(&self) -> [f64; 4] {
        let [sx, sy] = self.node_step_m;
        let x0 = self.origin[0] - 0.5 * sx;
        let y1 = self.origin[1] + 0.5 * sy;
        [
            x0,
            y1 - self.height as f64 * sy,
            x0 + self.width as f64 * sx,
            y1,
        ]
    }

    /// [`Displacement::rect_world`] in the local coordinates of a DEM (metres from its
    /// lower-left corner, as [`Dem::sample_local`]): the `rect` a glyph scene gives
    /// this field when it is drawn over that DEM.
    #[must_use]
    pub fn rect_local(&self, dem: &Dem) -> [f32; 4] {
        let [ex0, ey0, _, _] = dem.extent();
        let [x0, y0, x1, y1] = self.rect_world();
        [
            (x0 - ex0) as f32,
            (y0 - ey0) as f32,
            (x1 - ex0) as f32,
            (y1 - ey0) as f32,
        ]
    }

    /// The channels as the field layer stores them (rows bottom-up): `dx`, `dy`,
    /// `east`, `north`, `correlation`, `reason` (the reason code as a float, 0 valid),
    /// `normal`, `normal_angle`, `sigma_major`, `sigma_minor`, `cov_xx`, `cov_xy`,
    /// `cov_yy` (see the fields of [`Displacement`]).
    #[must_use]
    pub fn channels(&self) -> FieldChannels {
        let flip =
            |v: &[f32]| -> Vec<f32> { v.chunks(self.width).rev().flatten().copied().collect() };
        let reason: Vec<f32> = self.valid.iter().map(|&c| f32::from(c)).collect();
        FieldChannels {
            width: self.width,
            height: self.height,
            channels: vec![
                ("dx".into(), flip(&self.dx)),
                ("dy".into(), flip(&self.dy)),
                ("east".into(), flip(&self.east)),
                ("north".into(), flip(&self.north)),
                ("correlation".into(), flip(&self.correlation)),
                ("reason".into(), flip(&reason)),
                ("normal".into(), flip(&self.normal)),
                ("normal_angle".into(), flip(&self.normal_angle)),
                ("sigma_major".into(), flip(&self.sigma_major)),
                ("sigma_minor".into(), flip(&self.sigma_minor)),
                ("cov_xx".into(), flip(&self.cov_xx)),
                ("cov_xy".into(), flip(&self.cov_xy)),
                ("cov_yy".into(), flip(&self.cov_yy)),
            ],
        }
    }

    /// The field over `rect` (such as [`Displacement::rect_local`]), as the glyph layer
    /// would read the EXR file.
    pub fn to_field(&self, rect: [f32; 4]) -> Result<Field, FieldError> {
        let mut ch = self.channels().channels.into_iter();
        let (_, dx) = ch.next().expect("dx is first");
        let (_, dy) = ch.next().expect("dy is second");
        Field::new(self.width, self.height, rect, dx, dy, ch.collect())
    }

    /// Writes the EXR file the glyph layer reads (`field = { exr = ..., rect = ... }`),
    /// through a temporary file renamed into place.
    pub fn write_exr(&self, path: &Path) -> Result<(), ExrFieldError> {
        crate::field::exr::write(path, &self.channels())
    }
}
