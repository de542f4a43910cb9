//! Bezier extraction: each element's functions rewritten in the Bernstein basis of the
//! element, and the element's Bezier coefficients. The renderer uploads the
//! coefficients; [`Evaluator`] evaluates through them, which costs a fixed
//! `order_u * order_v` products per point instead of one B-spline recursion per
//! supported function.
//!
//! Layout: Bernstein index `i + order_u * j` (u fastest); extraction rows follow the
//! element's support list (ascending function id) and include the function's weight,
//! as LRSplines' `getBezierExtraction` does.

use super::basis::BasisFunction;
use super::element::Element;
use super::surface::LrSurface;

/// Why an element's Bezier extraction could not be computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum BezierError {
    /// The index is not below the surface's element count.
    #[error("element {index} does not exist (the surface has {count} elements)")]
    NoSuchElement {
        /// The index asked for.
        index: usize,
        /// How many elements the surface has.
        count: usize,
    },
    /// The element's support list was not rebuilt after the basis or the element
    /// changed, so the functions it names are not the ones supported there.
    #[error("element {element} has a stale support list")]
    StaleSupport {
        /// The element asked for.
        element: usize,
    },
}

/// The arithmetic [`bernstein_1d_in`] runs in: `f64`, or exact modular arithmetic for
/// the linear independence check. Knot comparisons always use the `f64` knots.
pub(crate) trait Scalar: Copy {
    fn zero() -> Self;
    fn one() -> Self;
    /// The image of a knot value.
    fn knot(x: f64) -> Self;
    fn add(self, o: Self) -> Self;
    fn sub(self, o: Self) -> Self;
    fn mul(self, o: Self) -> Self;
    fn div(self, o: Self) -> Self;
}

impl Scalar for f64 {
    #[inline]
    fn zero() -> Self {
        0.0
    }
    #[inline]
    fn one() -> Self {
        1.0
    }
    #[inline]
    fn knot(x: f64) -> Self {
        x
    }
    #[inline]
    fn add(self, o: Self) -> Self {
        self + o
    }
    #[inline]
    fn sub(self, o: Self) -> Self {
        self - o
    }
    #[inline]
    fn mul(self, o: Self) -> Self {
        self * o
    }
    #[inline]
    fn div(self, o: Self) -> Self {
        self / o
    }
}

/// Coefficients of the univariate B-spline on knots `t` in the Bernstein basis of
/// `[a, b]` (an interval with no knot of `t` strictly inside), by inserting `a` and `b`
/// until each has full multiplicity (Boehm insertion, repeated).
#[must_use]
pub fn bernstein_1d(t: &[f64], a: f64, b: f64) -> Vec<f64> {
    bernstein_1d_in::<f64>(t, a, b)
}

/// [`bernstein_1d`] in the arithmetic `F`.
pub(crate) fn bernstein_1d_in<F: Scalar>(t: &[f64], a: f64, b: f64) -> Vec<F> {
    let k = t.len() - 1;
    let mut knots = t.to_vec();
    let mut coef = vec![F::one()];
    for z in [a, b] {
        loop {
            let have = knots.iter().filter(|&&x| x == z).count();
            if have >= k || z <= knots[0] || z >= knots[knots.len() - 1] {
                break;
            }
            // Insert z once into every function of the current sequence (Oslo step).
            let pos = knots.partition_point(|&x| x <= z);
            let mut next = vec![F::zero(); coef.len() + 1];
            let fz = F::knot(z);
            for (i, &c) in coef.iter().enumerate() {
                let u = &knots[i..=i + k];
                if z <= u[0] || z >= u[k] {
                    let at = if i + k < pos { i } else { i + 1 };
                    next[at] = next[at].add(c);
                    continue;
                }
                let a1 = if u[k - 1] <= z {
                    F::one()
                } else {
                    fz.sub(F::knot(u[0]))
                        .div(F::knot(u[k - 1]).sub(F::knot(u[0])))
                };
                let a2 = if z <= u[1] {
                    F::one()
                } else {
                    F::knot(u[k]).sub(fz).div(F::knot(u[k]).sub(F::knot(u[1])))
                };
                next[i] = next[i].add(c.mul(a1));
                next[i + 1] = next[i + 1].add(c.mul(a2));
            }
            knots.insert(pos, z);
            coef = next;
        }
    }
    // A function on [a, b] has only a's and b's as knots; with `na` a's it is the
    // Bernstein polynomial of index k - na (a function starting at a may have fewer
    // than k a's, as the virtual ones were never inserted).
    let mut out = vec![F::zero(); k];
    for (i, &c) in coef.iter().enumerate() {
        let w = &knots[i..=i + k];
        if w[0] >= a && w[k] <= b {
            let na = w.iter().filter(|&&x| x == a).count();
            if (1..=k).contains(&na) {
                out[k - na] = out[k - na].add(c);
            }
        }
    }
    out
}

impl LrSurface {
    /// Element `e` and the functions its support list names, or why not (the same
    /// staleness test as point evaluation: a dirty element, or an id with no function).
    fn extraction_support(&self, e: usize) -> Result<(&Element, Vec<&BasisFunction>), BezierError> {
        let el = self.elements.get(e).ok_or(BezierError::NoSuchElement {
            index: e,
            count: self.elements.len(),
        })?;
        let stale = BezierError::StaleSupport { element: e };
        if self.dirty_flag[e] {
            return Err(stale);
        }
        let funcs = el
            .support
            .iter()
            .map(|&b| self.basis[b as usize].as_ref())
            .collect::<Option<Vec<_>>>()
            .ok_or(stale)?;
        Ok((el, funcs))
    }

    /// The extraction rows of `funcs` on `el`.
    fn extraction_rows(&self, el: &Element, funcs: &[&BasisFunction]) -> Vec<Vec<f64>> {
        let [u0, u1, v0, v1] = el.rect;
        let (p, q) = (self.order[0], self.order[1]);
        funcs
            .iter()
            .map(|f| {
                let cu = bernstein_1d(&f.knots_u, u0, u1);
                let cv = bernstein_1d(&f.knots_v, v0, v1);
                let mut row = vec![0.0; p * q];
                for j in 0..q {
                    for i in 0..p {
                        row[i + p * j] = f.weight * cu[i] * cv[j];
                    }
                }
                row
            })
            .collect()
    }

    /// The extraction matrix of element `e`: one row per supported function (the
    /// element's support order), `order_u * order_v` columns, weights included.
    ///
    /// # Errors
    ///
    /// [`BezierError::NoSuchElement`] for an index past the elements, and
    /// [`BezierError::StaleSupport`] when the element's support list is out of date.
    pub fn bezier_extraction(&self, e: usize) -> Result<Vec<Vec<f64>>, BezierError> {
        let (el, funcs) = self.extraction_support(e)?;
        Ok(self.extraction_rows(el, &funcs))
    }

    /// The Bezier coefficients of element `e`: `order_u * order_v` points of `dim`
    /// values, Bernstein index `i + order_u * j`.
    ///
    /// # Errors
    ///
    /// As [`Self::bezier_extraction`].
    pub fn bezier_coefficients(&self, e: usize) -> Result<Vec<f64>, BezierError> {
        let (el, funcs) = self.extraction_support(e)?;
        let rows = self.extraction_rows(el, &funcs);
        let dim = self.dim;
        let n = self.order[0] * self.order[1];
        let mut out = vec![0.0; n * dim];
        for (row, f) in rows.iter().zip(&funcs) {
            for (k, r) in row.iter().enumerate() {
                for d in 0..dim {
                    out[k * dim + d] += r * f.coef[d];
                }
            }
        }
        Ok(out)
    }
}

pub use super::evaluator::Evaluator;

#[cfg(test)]
mod tests {
    use super::super::knots::MeshLine;
    use super::*;

    #[test]
    fn a_stale_support_list_is_not_reported_as_a_missing_element() {
        let k = [0.0, 0.0, 1.0, 2.0, 2.0];
        let tensor = LrSurface::from_tensor([2, 2], &k, &k, &[1.0; 9], 1).expect("tensor");
        let count = tensor.num_elements();
        let missing = BezierError::NoSuchElement {
            index: count,
            count,
        };
        assert_eq!(tensor.bezier_extraction(count), Err(missing));
        assert_eq!(tensor.bezier_coefficients(count), Err(missing));

        // A support list naming a removed function.
        let mut s = tensor.clone();
        let id = s.elements[0].support[0];
        let _ = s.remove_function(id);
        let stale = BezierError::StaleSupport { element: 0 };
        assert_eq!(s.bezier_extraction(0), Err(stale));
        assert_eq!(s.bezier_coefficients(0), Err(stale));
        assert_eq!(Evaluator::new(&s).err(), Some(stale));

        // A support list naming split functions whose ids now belong to their children.
        let mut s = tensor;
        s.insert_line_unchecked(MeshLine::const_u(0.5, 0.0, 2.0, 1));
        let element = s.element_at(0.25, 0.5).expect("inside");
        let stale = BezierError::StaleSupport { element };
        assert_eq!(s.bezier_extraction(element), Err(stale));
        assert_eq!(s.bezier_coefficients(element), Err(stale));
        assert!(Evaluator::new(&s).is_err());
        let count = s.num_elements();
        assert_eq!(
            s.bezier_extraction(count),
            Err(BezierError::NoSuchElement {
                index: count,
                count
            })
        );
        s.refresh_supports();
        assert!(s.bezier_extraction(element).is_ok());
        assert!(Evaluator::new(&s).is_ok());
    }
}
