//! LR B-spline basis functions: a tensor product of two univariate B-splines, each
//! given by its own local knot vector (order + 1 knots), scaled by a weight.
//!
//! The weight is what keeps the basis a partition of unity through refinement: when a
//! function is split by knot insertion, its children inherit the weight times the
//! insertion coefficient, and children that coincide with an existing function are
//! merged by adding weights (Dokken, Lyche, Pettersen 2013, section 7).

/// One basis function `w * B[knots_u](u) * B[knots_v](v)` and its coefficient.
///
/// The surface is `sum_i w_i c_i B_i(u, v)` over all basis functions.
#[derive(Clone, Debug, PartialEq)]
pub struct BasisFunction {
    /// Local knot vector in u: `order_u + 1` non-decreasing knots.
    pub knots_u: Vec<f64>,
    /// Local knot vector in v: `order_v + 1` non-decreasing knots.
    pub knots_v: Vec<f64>,
    /// The partition-of-unity weight.
    pub weight: f64,
    /// The coefficient (control point), `dim` values.
    pub coef: Vec<f64>,
}

impl BasisFunction {
    /// The support as `[umin, umax, vmin, vmax]`.
    #[inline]
    #[must_use]
    pub fn support(&self) -> [f64; 4] {
        [
            self.knots_u[0],
            self.knots_u[self.knots_u.len() - 1],
            self.knots_v[0],
            self.knots_v[self.knots_v.len() - 1],
        ]
    }

    /// How many times `x` occurs in the local knot vector of direction `dir` (0 = u).
    #[must_use]
    pub fn multiplicity(&self, dir: usize, x: f64) -> u32 {
        let k = if dir == 0 {
            &self.knots_u
        } else {
            &self.knots_v
        };
        k.iter().filter(|&&t| t == x).count() as u32
    }

    /// Value and derivatives of the (unweighted) function on element `e`
    /// (`[umin, umax, vmin, vmax]`) at `(u, v)`, in the order value, du, dv, duu, duv,
    /// dvv. Evaluating "on an element" fixes which polynomial piece is used, which is how
    /// the surface gets its one-sided continuity at knot lines.
    #[must_use]
    pub fn eval_on(&self, e: &[f64; 4], u: f64, v: f64) -> [f64; 6] {
        let bu = bspline_1d(&self.knots_u, e[0], e[1], u);
        let bv = bspline_1d(&self.knots_v, e[2], e[3], v);
        [
            bu[0] * bv[0],
            bu[1] * bv[0],
            bu[0] * bv[1],
            bu[2] * bv[0],
            bu[1] * bv[1],
            bu[0] * bv[2],
        ]
    }
}

/// Value, first and second derivative of the univariate B-spline with local knots `t`
/// at `x`, using the polynomial piece on the knot interval that contains `[a, b]`.
///
/// Cox-de Boor recursion (de Boor, A Practical Guide to Splines, ch. IX) from the degree
/// 0 piece selected by `[a, b]`; the derivatives come from differentiating the last one
/// or two recursion steps, `B' = d (B_lo / (t_d - t_0) - B_hi / (t_{d+1} - t_1))`.
#[must_use]
pub fn bspline_1d(t: &[f64], a: f64, b: f64, x: f64) -> [f64; 3] {
    let k = t.len() - 1; // order
    // n[j] holds the degree-r functions on knots t[j..=j+r+1], j = 0..k-r.
    let mut n = [0.0f64; 16];
    let mut found = false;
    for j in 0..k {
        if t[j] <= a && b <= t[j + 1] && t[j] < t[j + 1] {
            n[j] = 1.0;
            found = true;
            break;
        }
    }
    if !found || k > 15 {
        return [0.0; 3];
    }
    // Keep the degree d-1 and d-2 tables for the derivative formulas.
    let mut n1 = [0.0f64; 16];
    let mut n2 = [0.0f64; 16];
    for r in 1..k {
        if r == k - 1 {
            n1 = n;
        }
        if r + 1 == k - 1 {
            n2 = n;
        }
        for j in 0..(k - r) {
            let d0 = t[j + r] - t[j];
            let d1 = t[j + r + 1] - t[j + 1];
            let left = if d0 > 0.0 {
                (x - t[j]) / d0 * n[j]
            } else {
                0.0
            };
            let right = if d1 > 0.0 {
                (t[j + r + 1] - x) / d1 * n[j + 1]
            } else {
                0.0
            };
            n[j] = left + right;
        }
    }
    let value = n[0];
    if k == 1 {
        return [value, 0.0, 0.0];
    }
    let d = (k - 1) as f64;
    // First derivative from the two degree d-1 functions.
    let q = |tab: &[f64; 16], j: usize, r: usize| -> f64 {
        let den = t[j + r] - t[j];
        if den > 0.0 { tab[j] / den } else { 0.0 }
    };
    let first = d * (q(&n1, 0, k - 1) - q(&n1, 1, k - 1));
    let second = if k >= 3 {
        // Derivatives of the two degree d-1 functions, each from two degree d-2 ones.
        let dm1 = d - 1.0;
        let da = dm1 * (q(&n2, 0, k - 2) - q(&n2, 1, k - 2));
        let db = dm1 * (q(&n2, 1, k - 2) - q(&n2, 2, k - 2));
        let den0 = t[k - 1] - t[0];
        let den1 = t[k] - t[1];
        d * ((if den0 > 0.0 { da / den0 } else { 0.0 })
            - (if den1 > 0.0 { db / den1 } else { 0.0 }))
    } else {
        0.0
    };
    [value, first, second]
}

/// Split the univariate B-spline on knots `t` at `x` (strictly inside its support):
/// `B[t] = a1 B[first] + a2 B[second]`, where `first` and `second` are the first and last
/// `t.len()` knots of `t` with `x` inserted (Boehm's knot insertion for one function).
#[must_use]
pub fn split_1d(t: &[f64], x: f64) -> (Vec<f64>, f64, Vec<f64>, f64) {
    let k = t.len() - 1;
    let mut ext = Vec::with_capacity(k + 2);
    let pos = t.iter().position(|&y| y > x).unwrap_or(t.len());
    ext.extend_from_slice(&t[..pos]);
    ext.push(x);
    ext.extend_from_slice(&t[pos..]);
    let (a1, a2) = split_weights(t, x);
    (ext[..=k].to_vec(), a1, ext[1..].to_vec(), a2)
}

/// The weights `a1`, `a2` of the two children of inserting `x` into the local knots `t`
/// ([`split_1d`]).
pub(crate) fn split_weights(t: &[f64], x: f64) -> (f64, f64) {
    let k = t.len() - 1;
    let a1 = if x <= t[k - 1] {
        (x - t[0]) / (t[k - 1] - t[0])
    } else {
        1.0
    };
    let a2 = if x >= t[1] {
        (t[k] - x) / (t[k] - t[1])
    } else {
        1.0
    };
    (a1, a2)
}

impl BasisFunction {
    /// The key LRSplines orders its function sets by (a packed `log2` of the knots).
    ///
    /// Refinement strategies break ties between equally good functions by visiting them
    /// in this order, so the same ordering is needed to reproduce LRSplines' meshes.
    #[must_use]
    pub fn lrsplines_order_key(&self) -> i64 {
        let nk = (self.knots_u.len() + self.knots_v.len()) as i64;
        let each = 64 / nk;
        let mut left = 64 % nk;
        let mut offset: u32 = 0;
        let mut h: i64 = 0;
        for k in [&self.knots_u, &self.knots_v] {
            for &x in &k[..k.len() - 1] {
                let r: i64 = if x == 0.0 {
                    0
                } else {
                    (x.abs().log2() * 120000.0) as i64
                };
                let bits = (each + i64::from(left > 0)) as u32;
                let mask: i64 = (1i64 << bits.min(62)) - 1;
                h |= (r & mask).wrapping_shl(offset);
                offset += bits;
                left -= 1;
            }
        }
        h
    }
}
