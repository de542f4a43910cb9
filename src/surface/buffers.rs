//! The view-independent half of the surface program's preparation: an LR B-spline
//! surface turned into the flat f32 buffers both paths read as they are (the GPU path
//! uploads them as shader storage buffers, the CPU twins index the same slices).
//!
//! - `coefs`: every element's Bezier coefficients, `order_u * order_v` points of `dim`
//!   values each, Bernstein index `i + order_u * j` (as [`crate::lr::bezier`]).
//! - `frames`: per element `[u0, v0, 1 / (u1 - u0), 1 / (v1 - v0)]`, so that the
//!   evaluation stage maps a parameter into the element with a subtraction and a
//!   product, the same on both paths (a division is not pinned by GLSL's precision rules).
//! - the lookup: the distinct knot values in u and in v (`knots_u`, `knots_v`) cut the
//!   domain into cells; `cells[i + (knots_u.len() - 1) * j]` is the element covering
//!   cell `(i, j)`. A parameter is located by a binary search per direction
//!   ([`locate`]), in f32, with the same comparisons on both paths.
//! - per element, view-independent bounds for the level of detail ([`ElementBound`]):
//!   the largest second derivatives of the world position over the element and the box
//!   of its Bezier control points (which holds the element, the convex hull property).
//!
//! - the creases (`creases`): the interior knot values in u and in v where some mesh line
//!   has a multiplicity of at least the degree, so that the surface is only C0 across it
//!   (or not even that). The patch grid puts a grid line on each ([`super::grid`]): the
//!   error bound is a bound on second derivatives, which holds on a patch only where the
//!   surface is C1, and a triangle spanning a kink cuts through it by up to the jump in
//!   slope times a quarter of its width, whatever the second derivatives on either side.
//!
//! A surface of dimension 1 is a height field: world `(u, v, h(u, v))`. A surface of
//! dimension 3 is drawn as it is: world `(x, y, z)(u, v)`.

use rayon::prelude::*;

use crate::lr::{BezierError, Dir, LrSurface};

/// The highest order per direction the GLSL evaluation stage unrolls (bicubic).
pub const MAX_ORDER: usize = 4;

/// Why a surface cannot be drawn.
#[derive(Debug, thiserror::Error)]
pub enum BufferError {
    /// Only height fields (dimension 1) and space surfaces (dimension 3) are drawn.
    #[error(
        "the surface has dimension {0}; the renderer draws dimension 1 (heights) or 3 (x, y, z)"
    )]
    Dimension(usize),
    /// An order above [`MAX_ORDER`].
    #[error("the surface has orders {0:?}; the renderer draws orders up to {MAX_ORDER}")]
    Order([usize; 2]),
    /// Rational surfaces are not drawn.
    #[error("the surface is rational; the renderer draws polynomial surfaces")]
    Rational,
    /// An element's extraction failed.
    #[error(transparent)]
    Bezier(#[from] BezierError),
    /// A knot or coefficient that does not fit in f32, or two knots that f32 cannot tell
    /// apart.
    #[error("{0}")]
    Precision(String),
}

/// View-independent data of one element for the level of detail: bounds on the second
/// derivatives of the world position with respect to the surface's parameters
/// (`|S_uu|`, `|S_uv|`, `|S_vv|`, Euclidean norms) and the box of its control points.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ElementBound {
    /// Upper bounds of `|S_uu|`, `|S_uv|`, `|S_vv|` over the element.
    pub second: [f64; 3],
    /// Lowest world x, y, z of the control points.
    pub lo: [f64; 3],
    /// Highest world x, y, z of the control points.
    pub hi: [f64; 3],
}

impl ElementBound {
    /// The bound holding both.
    #[must_use]
    pub fn union(&self, o: &ElementBound) -> ElementBound {
        ElementBound {
            second: std::array::from_fn(|k| self.second[k].max(o.second[k])),
            lo: std::array::from_fn(|k| self.lo[k].min(o.lo[k])),
            hi: std::array::from_fn(|k| self.hi[k].max(o.hi[k])),
        }
    }

    /// Nothing: the identity of [`Self::union`].
    #[must_use]
    pub fn empty() -> ElementBound {
        ElementBound {
            second: [0.0; 3],
            lo: [f64::INFINITY; 3],
            hi: [f64::NEG_INFINITY; 3],
        }
    }
}

/// The flat buffers of one surface (see the module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct SurfaceBuffers {
    /// Orders in u and v.
    pub order: [u32; 2],
    /// 1 (height field) or 3.
    pub dim: u32,
    /// The parameter domain `[u0, u1, v0, v1]`, as the f64 surface has it.
    pub domain: [f64; 4],
    /// Distinct knot values in u, ascending.
    pub knots_u: Vec<f32>,
    /// Distinct knot values in v, ascending.
    pub knots_v: Vec<f32>,
    /// The element of each knot cell, u fastest.
    pub cells: Vec<u32>,
    /// Interior knot values, ascending, in u and in v, across which the surface is at
    /// most C0 (see the module docs); each is bit for bit an entry of `knots_u` or
    /// `knots_v`.
    pub creases: [Vec<f32>; 2],
    /// Per element `[u0, v0, 1 / (u1 - u0), 1 / (v1 - v0)]`.
    pub frames: Vec<[f32; 4]>,
    /// Per element `order_u * order_v * dim` Bezier coefficients.
    pub coefs: Vec<f32>,
    /// Per element, the level-of-detail bounds.
    pub bounds: Vec<ElementBound>,
    /// The element rectangles `[u0, u1, v0, v1]` (for overlays and picking).
    pub rects: Vec<[f64; 4]>,
    /// The lowest and highest height (dimension 1) or z (dimension 3) of all control
    /// points: the automatic colour range.
    pub height_range: [f32; 2],
}

fn to_f32(x: f64, what: &str) -> Result<f32, BufferError> {
    let y = x as f32;
    if y.is_finite() {
        Ok(y)
    } else {
        Err(BufferError::Precision(format!(
            "{what} {x} does not fit in f32"
        )))
    }
}

/// The index `i` with `knots[i] <= x < knots[i + 1]`, clamped to the cells
/// `0..knots.len() - 1` (so the upper end and anything beyond fall in the last cell):
/// the binary search both paths run, with the same comparisons.
#[must_use]
#[inline]
pub fn locate(knots: &[f32], x: f32) -> usize {
    let mut lo = 0usize;
    let mut hi = knots.len() - 1;
    while hi - lo > 1 {
        let mid = (lo + hi) / 2;
        if knots[mid] <= x {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}

impl SurfaceBuffers {
    /// Extracts every element of `s`.
    ///
    /// # Errors
    /// A dimension other than 1 or 3, an order above [`MAX_ORDER`], a rational surface,
    /// a stale element, or values f32 cannot hold.
    pub fn new(s: &LrSurface) -> Result<SurfaceBuffers, BufferError> {
        let dim = s.dim();
        if dim != 1 && dim != 3 {
            return Err(BufferError::Dimension(dim));
        }
        let order = s.order();
        if order.iter().any(|&p| p > MAX_ORDER) {
            return Err(BufferError::Order(order));
        }
        if s.rational() {
            return Err(BufferError::Rational);
        }
        let grid = |lo: usize| -> Result<Vec<f32>, BufferError> {
            let mut g: Vec<f64> = s
                .elements()
                .iter()
                .flat_map(|e| [e.rect[lo], e.rect[lo + 1]])
                .collect();
            g.sort_by(f64::total_cmp);
            g.dedup();
            let f = g
                .iter()
                .map(|&x| to_f32(x, "knot"))
                .collect::<Result<Vec<f32>, _>>()?;
            if f.windows(2).any(|w| w[0] >= w[1]) {
                return Err(BufferError::Precision(
                    "two distinct knots round to the same f32".into(),
                ));
            }
            Ok(f)
        };
        let (knots_u, knots_v) = (grid(0)?, grid(2)?);
        let creases = creases(s);
        let (nu, nv) = (knots_u.len() - 1, knots_v.len() - 1);
        let mut cells = vec![0u32; nu * nv];
        let (p, q) = (order[0], order[1]);
        let n = p * q * dim;
        let ne = s.num_elements();
        // Extraction is per element and independent: in parallel, collected in element
        // order, so the buffers do not depend on the thread count.
        let per_element: Vec<(Vec<f32>, [f32; 4], ElementBound)> = s
            .elements()
            .par_iter()
            .enumerate()
            .map(|(e, el)| -> Result<_, BufferError> {
                let [u0, u1, v0, v1] = el.rect;
                let c = s.bezier_coefficients(e)?;
                let coefs = c
                    .iter()
                    .map(|&x| to_f32(x, "coefficient"))
                    .collect::<Result<Vec<f32>, _>>()?;
                let frame = [
                    to_f32(u0, "knot")?,
                    to_f32(v0, "knot")?,
                    (1.0 / (u1 - u0)) as f32,
                    (1.0 / (v1 - v0)) as f32,
                ];
                let points = control_points(&c, el.rect, order, dim);
                Ok((coefs, frame, element_bound(&points, el.rect, order)))
            })
            .collect::<Result<_, _>>()?;
        let mut coefs = Vec::with_capacity(n * ne);
        let mut frames = Vec::with_capacity(ne);
        let mut bounds = Vec::with_capacity(ne);
        let mut rects = Vec::with_capacity(ne);
        let (mut hmin, mut hmax) = (f64::INFINITY, f64::NEG_INFINITY);
        for (e, (el, (c, frame, bound))) in s.elements().iter().zip(per_element).enumerate() {
            let [u0, u1, v0, v1] = el.rect;
            let (fu0, fu1) = (u0 as f32, u1 as f32);
            let (fv0, fv1) = (v0 as f32, v1 as f32);
            let i0 = knots_u.partition_point(|&x| x < fu0);
            let i1 = knots_u.partition_point(|&x| x < fu1);
            let j0 = knots_v.partition_point(|&x| x < fv0);
            let j1 = knots_v.partition_point(|&x| x < fv1);
            for j in j0..j1 {
                for i in i0..i1 {
                    cells[i + nu * j] = e as u32;
                }
            }
            coefs.extend_from_slice(&c);
            frames.push(frame);
            hmin = hmin.min(bound.lo[2]);
            hmax = hmax.max(bound.hi[2]);
            bounds.push(bound);
            rects.push(el.rect);
        }
        Ok(SurfaceBuffers {
            order: [p as u32, q as u32],
            dim: dim as u32,
            domain: s.domain(),
            knots_u,
            knots_v,
            cells,
            creases,
            frames,
            coefs,
            bounds,
            rects,
            height_range: [hmin as f32, hmax as f32],
        })
    }

    /// The element whose cell holds `(u, v)` in f32, as the evaluation stage finds it.
    #[must_use]
    pub fn element_at(&self, u: f32, v: f32) -> u32 {
        let i = locate(&self.knots_u, u);
        let j = locate(&self.knots_v, v);
        self.cells[i + (self.knots_u.len() - 1) * j]
    }

    /// Elements.
    #[must_use]
    pub fn num_elements(&self) -> usize {
        self.frames.len()
    }
}

/// The interior values of the mesh lines of multiplicity at least the degree in their
/// direction (a line of constant u is a crease in u), as f32, ascending, each once.
fn creases(s: &LrSurface) -> [Vec<f32>; 2] {
    let d = s.domain();
    let order = s.order();
    let mut out = [Vec::new(), Vec::new()];
    for line in s.lines() {
        let k = match line.const_dir {
            Dir::U => 0,
            Dir::V => 1,
        };
        let (lo, hi) = (d[2 * k], d[2 * k + 1]);
        if line.multiplicity as usize + 1 >= order[k] && line.value > lo && line.value < hi {
            out[k].push(line.value as f32);
        }
    }
    for c in &mut out {
        c.sort_by(f32::total_cmp);
        c.dedup();
    }
    out
}

/// The world control points of one element: for a height field the Bezier ordinates
/// stand over equally spaced abscissae (the Bezier form of the linear functions u, v).
fn control_points(c: &[f64], rect: [f64; 4], order: [usize; 2], dim: usize) -> Vec<[f64; 3]> {
    let [u0, u1, v0, v1] = rect;
    let (p, q) = (order[0], order[1]);
    let mut out = Vec::with_capacity(p * q);
    for j in 0..q {
        for i in 0..p {
            let k = i + p * j;
            out.push(if dim == 1 {
                let a = i as f64 / (p - 1) as f64;
                let b = j as f64 / (q - 1) as f64;
                [u0 + (u1 - u0) * a, v0 + (v1 - v0) * b, c[k]]
            } else {
                [c[3 * k], c[3 * k + 1], c[3 * k + 2]]
            });
        }
    }
    out
}

fn norm(a: [f64; 3]) -> f64 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}

/// The second derivatives of a Bezier patch are Bezier patches whose coefficients are
/// the control net's second differences times `d (d - 1)` (or `d_u d_v` for the mixed
/// one); by the convex hull property the largest coefficient norm bounds the derivative.
/// Converted from the element's local coordinates to the surface's parameters by the
/// squared element widths.
fn element_bound(pts: &[[f64; 3]], rect: [f64; 4], order: [usize; 2]) -> ElementBound {
    let (p, q) = (order[0], order[1]);
    let (hu, hv) = (rect[1] - rect[0], rect[3] - rect[2]);
    let at = |i: usize, j: usize| pts[i + p * j];
    let sub = |a: [f64; 3], b: [f64; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    let (du, dv) = ((p - 1) as f64, (q - 1) as f64);
    let mut m = [0.0f64; 3];
    for j in 0..q {
        for i in 0..p {
            if i + 2 < p {
                let d2 = sub(sub(at(i + 2, j), at(i + 1, j)), sub(at(i + 1, j), at(i, j)));
                m[0] = m[0].max(du * (du - 1.0) * norm(d2) / (hu * hu));
            }
            if i + 1 < p && j + 1 < q {
                let d2 = sub(
                    sub(at(i + 1, j + 1), at(i, j + 1)),
                    sub(at(i + 1, j), at(i, j)),
                );
                m[1] = m[1].max(du * dv * norm(d2) / (hu * hv));
            }
            if j + 2 < q {
                let d2 = sub(sub(at(i, j + 2), at(i, j + 1)), sub(at(i, j + 1), at(i, j)));
                m[2] = m[2].max(dv * (dv - 1.0) * norm(d2) / (hv * hv));
            }
        }
    }
    let mut b = ElementBound {
        second: m,
        ..ElementBound::empty()
    };
    for pt in pts {
        b.lo = std::array::from_fn(|k| b.lo[k].min(pt[k]));
        b.hi = std::array::from_fn(|k| b.hi[k].max(pt[k]));
    }
    b
}
