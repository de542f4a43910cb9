//! Built-in LR B-spline surfaces for tests, benchmarks and figures: an analytic field of
//! sand dunes, and any DEM, each approximated on a locally refined mesh.
//!
//! The surface program needs terrain that is genuinely locally refined (elements of
//! different sizes, T-joints) and that looks like the seabed it is made for, without
//! depending on the fitting workflow. Both surfaces here are made the same way:
//!
//! ```text
//!   coarse tensor mesh --> quasi-interpolate --> error per element --> refine the worst
//!          ^                                                                |
//!          +------------------ coefficients recomputed ---------------------+
//! ```
//!
//! The quasi-interpolant is Schoenberg's: each basis function's coefficient is the
//! target's value at one point, so it needs no linear system, it is fast, local (a
//! coefficient depends on the target near its function only) and exactly reproducible.
//! On a tensor mesh the point is the function's Greville point, the averages of the
//! inner knots of its knot vectors ([`greville`]), and the operator reproduces linear
//! functions. On an LR mesh the Greville points of the functions' own local knot vectors
//! do not: where a refining line splits a function but not its neighbour, the child
//! that would have merged with the neighbour's child keeps its parent's share, and the
//! identity map's coefficient of that child is no longer its own Greville point (the
//! tests show a linear function missed by centimetres). So the sample points are carried
//! through refinement instead ([`QuasiInterpolant`]): the mesh is refined as a
//! dimension-2 surface holding the identity map `(u, v) -> (u, v)`, whose tensor
//! coefficients are the Greville points, and knot insertion, which reproduces a surface
//! exactly, keeps each function's coefficient the point `p_i` that makes
//! `sum_i w_i p_i B_i(u, v) = (u, v)`. Sampling the target at those points reproduces
//! every linear function on any LR mesh. Such a point is inherited from, or averaged
//! over, the points of the functions its function was split from: it stays near its
//! function, but not always inside its support (for order 4 on the dune mesh some lie a
//! fraction of an element outside), which makes the operator a little less local than
//! one sampling inside each support. The error on a smooth target is of the order of
//! the squared element size times the second derivatives, which is what local
//! refinement reduces.
//!
//! Refinement is [`LrSurface::refine_by_error`] with the full-span strategy and the
//! library's defaults, fed the largest absolute error of each element at sample points
//! (the dune field) or at the DEM's cell centres. Everything runs in one thread in a
//! fixed order, so the same arguments give the same surface, bit for bit, on any
//! machine and for any thread count of the caller.

use std::f64::consts::PI;

use crate::field::Dem;
use crate::lr::surface::MAX_ORDER;
use crate::lr::{BasisFunction, BuildError, CoefError, LrSurface, RefineError, RefineOptions};

/// The dune surface's domain `[x0, x1, y0, y1]` in metres; the parameters are x and y.
pub const DUNE_DOMAIN: [f64; 4] = [0.0, 200.0, 0.0, 150.0];

/// Knot spacing of the dune surface's initial tensor mesh, in metres (8 x 6 elements).
pub const DUNE_COARSE_SPACING: f64 = 25.0;

/// Sample points per element and direction at which the dune surface's error is
/// measured for refinement (at the centres of an even sub-grid).
pub const DUNE_ERROR_SAMPLES: usize = 4;

/// How much each refinement step of [`dem_surface`] grows the basis: the number of
/// functions by the factor `1 + DEM_REFINE_GROWTH`.
pub const DEM_REFINE_GROWTH: f64 = 0.3;

/// The most elements [`dune_surface`] is asked for (about a million), so that a typing
/// slip cannot make it refine until memory runs out.
pub const MAX_DUNE_ELEMENTS: usize = 1 << 20;

/// Refinement steps of [`dune_surface`] grow the basis by at most this factor minus
/// one, so that the element count approaches its target in steps it can stop between.
const DUNE_MAX_GROWTH: f64 = 0.25;
/// ...and by at least this much, so that a target just above the count is reached.
const DUNE_MIN_GROWTH: f64 = 0.02;

/// Why a built-in surface could not be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SampleError {
    /// An order below 2 or above [`MAX_ORDER`].
    #[error("order {0}: expected 2..={MAX_ORDER}")]
    Order(usize),
    /// An element target above [`MAX_DUNE_ELEMENTS`].
    #[error("{0} elements: expected at most {MAX_DUNE_ELEMENTS}")]
    TooManyElements(usize),
    /// A knot spacing of zero cells.
    #[error("knot spacing 0: expected at least 1 cell")]
    KnotSpacing,
    /// A DEM whose every cell is nodata.
    #[error("the DEM has no data: every one of its {0} cells is nodata")]
    NoData(usize),
    /// The initial tensor surface was refused (a DEM whose extent is too small to hold
    /// distinct knots).
    #[error("initial mesh: {0}")]
    Build(#[from] BuildError),
    /// Refinement was refused (an element too small to halve in f64).
    #[error("refinement: {0}")]
    Refine(#[from] RefineError),
    /// A coefficient was not finite (a target value overflowed).
    #[error("coefficients: {0}")]
    Coefficients(#[from] CoefError),
}

/// The height in metres of an analytic field of asymmetric sand dunes at `(x, y)`
/// metres, over [`DUNE_DOMAIN`] (defined everywhere).
///
/// With the crest offset `b(y) = 6 sin(2π y / 150) + 2.5 sin(2π y / 53 + 1.3)` (crests
/// roughly perpendicular to x that bend along y), the dune height
/// `H(y) = 2 (1 + 0.25 sin(2π y / 110 + 0.7))` (1.5 to 2.5 m), the phase
/// `θ = 2π (x - b(y)) / 40` (wavelength 40 m) and the skewness `r = 0.7`:
///
/// ```text
///   profile(θ) = atan2(r sin θ, 1 - r cos θ) / asin(r)          in [-1, 1]
///   height     = -20 + 0.01 x + 0.005 y  -  H(y)/2 · profile(θ)
/// ```
///
/// `atan2(r sin θ, 1 - r cos θ) = Σ r^n sin(nθ) / n` is a smoothed sawtooth: with the
/// sign above, going towards +x each dune rises over a stoss side about 30 m long
/// (slopes up to 5° for a 2 m dune) and drops over a lee side about 10 m long (slopes up
/// to 25°, 31° for the highest), on a seabed sloping by 1 in 100 in x and 1 in 200 in y.
/// The field is analytic, so a spline's error on it falls with element size everywhere;
/// the crests and lee sides are where refinement goes. Transcendentals are `libm`'s, so
/// the value is the same on every machine.
#[must_use]
pub fn dune_height(x: f64, y: f64) -> f64 {
    let tau = 2.0 * PI;
    let bend = 6.0 * libm::sin(tau * y / 150.0) + 2.5 * libm::sin(tau * y / 53.0 + 1.3);
    let h = 2.0 * (1.0 + 0.25 * libm::sin(tau * y / 110.0 + 0.7));
    let theta = tau * (x - bend) / 40.0;
    let r = 0.7;
    let profile = libm::atan2(r * libm::sin(theta), 1.0 - r * libm::cos(theta)) / libm::asin(r);
    -20.0 + 0.01 * x + 0.005 * y - 0.5 * h * profile
}

/// The Greville point of a basis function: in each direction the average of the inner
/// knots of its local knot vector (all but the first and the last). On a tensor mesh it
/// is the quasi-interpolant's sample point; on an LR mesh see [`QuasiInterpolant`].
#[must_use]
pub fn greville(b: &BasisFunction) -> [f64; 2] {
    let g = |t: &[f64]| {
        let inner = &t[1..t.len() - 1];
        inner.iter().sum::<f64>() / inner.len() as f64
    };
    [g(&b.knots_u), g(&b.knots_v)]
}

/// An LR mesh with the sample points of its quasi-interpolant: a dimension-2 surface
/// whose coefficients are the points `p_i` with `sum_i w_i p_i B_i(u, v) = (u, v)`
/// (see the module docs). Refine it, then [`QuasiInterpolant::fit`] a target on it.
#[derive(Clone, Debug)]
pub struct QuasiInterpolant {
    identity: LrSurface,
}

impl QuasiInterpolant {
    /// A tensor mesh of order `order` in both directions with open knot vectors through
    /// the breakpoints `breaks_u`, `breaks_v` (increasing, at least two each).
    pub fn tensor(order: usize, breaks_u: &[f64], breaks_v: &[f64]) -> Result<Self, SampleError> {
        if !(2..=MAX_ORDER).contains(&order) {
            return Err(SampleError::Order(order));
        }
        let (tu, tv) = (open_knots(breaks_u, order), open_knots(breaks_v, order));
        let n = tu.len().saturating_sub(order) * tv.len().saturating_sub(order);
        let mut identity = LrSurface::from_tensor([order, order], &tu, &tv, &vec![0.0; n], 1)?;
        // On a tensor mesh the identity's coefficients are the knot averages (de Boor,
        // A Practical Guide to Splines, ch. IX, from Marsden's identity).
        identity.set_coefficients(2, |b| greville(b).to_vec())?;
        Ok(QuasiInterpolant { identity })
    }

    /// The mesh, as the dimension-2 surface of the identity map.
    #[must_use]
    pub fn mesh(&self) -> &LrSurface {
        &self.identity
    }

    /// The sample point of each basis function, by function id.
    pub fn points(&self) -> impl Iterator<Item = (u32, [f64; 2])> + '_ {
        self.identity
            .basis()
            .map(|(id, b)| (id, [b.coef[0], b.coef[1]]))
    }

    /// [`LrSurface::refine_by_error`] on the mesh; the sample points follow.
    pub fn refine_by_error(
        &mut self,
        errors: &[f64],
        beta: f64,
        opts: &RefineOptions,
    ) -> Result<(), RefineError> {
        self.identity.refine_by_error(errors, beta, opts)
    }

    /// The dimension-1 surface on this mesh whose coefficients are `f` at the sample
    /// points. A point is clamped onto the domain first: merging averages points, and
    /// an average of points on the domain's edge may round past it.
    pub fn fit(&self, f: impl Fn(f64, f64) -> f64) -> Result<LrSurface, CoefError> {
        let [u0, u1, v0, v1] = self.identity.domain();
        let mut s = self.identity.clone();
        s.set_coefficients(1, |b| {
            vec![f(b.coef[0].clamp(u0, u1), b.coef[1].clamp(v0, v1))]
        })?;
        Ok(s)
    }
}

/// The dimension-1 surface's value at `(u, v)` on element `e` (which must contain the
/// point), through the functions supported there.
fn value_on(s: &LrSurface, e: usize, u: f64, v: f64) -> f64 {
    let el = &s.elements()[e];
    el.support
        .iter()
        .filter_map(|&b| s.basis_function(b))
        .map(|f| f.weight * f.coef[0] * f.eval_on(&el.rect, u, v)[0])
        .sum()
}

/// An open knot vector of order `k` through the breakpoints `breaks` (increasing).
fn open_knots(breaks: &[f64], k: usize) -> Vec<f64> {
    // No breakpoints give no knots, which the tensor constructor refuses as too few.
    let (Some(&first), Some(&last)) = (breaks.first(), breaks.last()) else {
        return Vec::new();
    };
    let mut t = vec![first; k - 1];
    t.extend_from_slice(breaks);
    t.extend(std::iter::repeat_n(last, k - 1));
    t
}

/// The dune field as an LR surface of order `order` (degree + 1) in both directions
/// over [`DUNE_DOMAIN`], refined where its error is largest until it has at least
/// `elements_target` elements (a few percent more, at most: refinement steps grow the
/// basis by at most 25%, and less as the target nears).
///
/// It starts from a tensor mesh of [`DUNE_COARSE_SPACING`]; a target at or below its 48
/// elements gives that mesh. Each step measures, per element, the largest absolute
/// difference from [`dune_height`] at [`DUNE_ERROR_SAMPLES`]² points; see the module
/// docs for the rest.
pub fn dune_surface(elements_target: usize, order: usize) -> Result<LrSurface, SampleError> {
    dune_mesh(elements_target, order).map(|(_, s)| s)
}

/// [`dune_surface`] with the mesh it was fitted on, to fit other targets on.
pub fn dune_mesh(
    elements_target: usize,
    order: usize,
) -> Result<(QuasiInterpolant, LrSurface), SampleError> {
    if elements_target > MAX_DUNE_ELEMENTS {
        return Err(SampleError::TooManyElements(elements_target));
    }
    let [x0, x1, y0, y1] = DUNE_DOMAIN;
    let breaks = |a: f64, b: f64| {
        let n = ((b - a) / DUNE_COARSE_SPACING) as usize;
        (0..=n)
            .map(|i| a + i as f64 * DUNE_COARSE_SPACING)
            .collect::<Vec<_>>()
    };
    let mut q = QuasiInterpolant::tensor(order, &breaks(x0, x1), &breaks(y0, y1))?;
    let mut s = q.fit(dune_height)?;
    let opts = RefineOptions::default();
    while s.num_elements() < elements_target {
        let errors = dune_errors(&s);
        let growth = (elements_target as f64 / s.num_elements() as f64 - 1.0)
            .clamp(DUNE_MIN_GROWTH, DUNE_MAX_GROWTH);
        q.refine_by_error(&errors, growth, &opts)?;
        s = q.fit(dune_height)?;
    }
    Ok((q, s))
}

/// The largest absolute error of each element against [`dune_height`].
fn dune_errors(s: &LrSurface) -> Vec<f64> {
    let n = DUNE_ERROR_SAMPLES;
    (0..s.num_elements())
        .map(|e| {
            let [u0, u1, v0, v1] = s.elements()[e].rect;
            let mut worst = 0.0f64;
            for j in 0..n {
                let v = v0 + (v1 - v0) * (j as f64 + 0.5) / n as f64;
                for i in 0..n {
                    let u = u0 + (u1 - u0) * (i as f64 + 0.5) / n as f64;
                    worst = worst.max((value_on(s, e, u, v) - dune_height(u, v)).abs());
                }
            }
            worst
        })
        .collect()
}

/// A DEM as an LR surface of order `order` in both directions, in the DEM's local
/// coordinates (x, y from the lower-left corner of its extent in the file's units; see
/// [`crate::field::dem`]), heights as stored.
///
/// The initial tensor mesh has a knot every `knot_spacing_cells` cells in each direction
/// from the lower-left corner; where the grid's size is not a multiple of the spacing,
/// the last interval is the remainder, or the remainder joined to the interval before it
/// when it is under half a spacing. Coefficients sample the DEM bilinearly
/// ([`Dem::sample_local`]) at the sample points of [`QuasiInterpolant`]. Then,
/// `refine_steps` times: the error of each element is the largest absolute difference
/// between the surface and the DEM at the cell centres inside it (an element holding
/// none counts as exact, so elements are not split below the DEM's resolution for
/// nothing), the basis is grown by [`DEM_REFINE_GROWTH`] where it is largest, and the
/// coefficients are recomputed.
///
/// Nodata cells are filled before fitting, so that the surface is defined over the
/// whole extent: each pass gives every nodata cell with a valid one among its eight
/// neighbours the mean of those neighbours, until no hole is left. Filled cells are
/// never counted in the errors, so they do not attract refinement. A DEM with no valid
/// cell is refused.
pub fn dem_surface(
    dem: &Dem,
    knot_spacing_cells: usize,
    refine_steps: usize,
    order: usize,
) -> Result<LrSurface, SampleError> {
    if !(2..=MAX_ORDER).contains(&order) {
        return Err(SampleError::Order(order));
    }
    if knot_spacing_cells == 0 {
        return Err(SampleError::KnotSpacing);
    }
    let filled = filled(dem)?;
    let g = dem.geo();
    let breaks = |cells: usize, size: f64| {
        let step = knot_spacing_cells;
        let mut b: Vec<f64> = (0..cells.div_ceil(step))
            .map(|i| (i * step) as f64 * size)
            .collect();
        let rest = cells - (b.len() - 1) * step;
        if b.len() > 1 && 2 * rest < step {
            b.pop();
        }
        b.push(cells as f64 * size);
        b
    };
    let mut q = QuasiInterpolant::tensor(
        order,
        &breaks(dem.width(), g.cell_width),
        &breaks(dem.height(), g.cell_height),
    )?;
    let fit = |q: &QuasiInterpolant| q.fit(|x, y| filled.sample_local(x, y));
    let mut s = fit(&q)?;
    let opts = RefineOptions::default();
    for _ in 0..refine_steps {
        let errors = dem_errors(&s, dem);
        q.refine_by_error(&errors, DEM_REFINE_GROWTH, &opts)?;
        s = fit(&q)?;
    }
    Ok(s)
}

/// The largest absolute error of each element at the valid cell centres it contains.
fn dem_errors(s: &LrSurface, dem: &Dem) -> Vec<f64> {
    let mut errors = vec![0.0f64; s.num_elements()];
    for row in 0..dem.height() {
        for col in 0..dem.width() {
            let Some(z) = dem.value(col, row).filter(|z| !z.is_nan()) else {
                continue;
            };
            let [x, y] = dem.local_cell_centre(col, row);
            if let Some(e) = s.element_at(x, y) {
                let d = (value_on(s, e, x, y) - f64::from(z)).abs();
                errors[e] = errors[e].max(d);
            }
        }
    }
    errors
}

/// `dem` with its nodata cells filled from their neighbours (see [`dem_surface`]).
fn filled(dem: &Dem) -> Result<Dem, SampleError> {
    let (w, h) = (dem.width(), dem.height());
    let mut values = dem.values().to_vec();
    let mut holes: Vec<usize> = (0..values.len()).filter(|&i| values[i].is_nan()).collect();
    if holes.is_empty() {
        return Ok(dem.clone());
    }
    if holes.len() == values.len() {
        return Err(SampleError::NoData(values.len()));
    }
    while !holes.is_empty() {
        // Every cell of a pass reads the previous pass, so the result does not depend
        // on the order in which holes are visited.
        let mut fills = Vec::new();
        let mut left = Vec::new();
        for &i in &holes {
            let (c, r) = (i % w, i / w);
            let (mut sum, mut n) = (0.0f64, 0u32);
            for dr in -1i64..=1 {
                for dc in -1i64..=1 {
                    let (cc, rr) = (c as i64 + dc, r as i64 + dr);
                    if (dc, dr) == (0, 0) || cc < 0 || rr < 0 || cc >= w as i64 || rr >= h as i64 {
                        continue;
                    }
                    let v = values[rr as usize * w + cc as usize];
                    if !v.is_nan() {
                        sum += f64::from(v);
                        n += 1;
                    }
                }
            }
            if n > 0 {
                fills.push((i, (sum / f64::from(n)) as f32));
            } else {
                left.push(i);
            }
        }
        for (i, v) in fills {
            values[i] = v;
        }
        holes = left;
    }
    Ok(
        Dem::new(w, h, values, dem.geo(), dem.crs().map(str::to_string))
            .expect("same grid as a valid DEM"),
    )
}
