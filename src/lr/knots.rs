//! Knot values and mesh lines.
//!
//! A knot is an `f64`, and every `f64` is an exact dyadic rational. The module never
//! compares knots with a tolerance: two knots are the same line exactly when their bits
//! are equal. New knots only ever come from [`midpoint`], which refuses to produce a
//! value that is not strictly between its two neighbours. Together these make the
//! mesh's topology exact: a refinement can never make two "nearly equal" knot lines, a
//! zero-width element, or a function whose local knot vector disagrees with the mesh
//! by an ulp (the failure mode of tolerance-based implementations, see
//! `docs/lr-splines.md`).

/// A parametric direction: `U` is the first parameter, `V` the second.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Dir {
    /// The first parameter, u.
    U,
    /// The second parameter, v.
    V,
}

impl Dir {
    /// 0 for `U`, 1 for `V`: the index of this direction in `[u, v]` pairs.
    #[inline]
    #[must_use]
    pub fn index(self) -> usize {
        match self {
            Dir::U => 0,
            Dir::V => 1,
        }
    }

    /// The other direction.
    #[inline]
    #[must_use]
    pub fn other(self) -> Dir {
        match self {
            Dir::U => Dir::V,
            Dir::V => Dir::U,
        }
    }
}

impl std::fmt::Display for Dir {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Dir::U => "u",
            Dir::V => "v",
        })
    }
}

/// One end of a knot vector.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum End {
    /// The first knots.
    Lower,
    /// The last knots.
    Upper,
}

impl std::fmt::Display for End {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            End::Lower => "lower",
            End::Upper => "upper",
        })
    }
}

/// A knot vector that starts or ends with more than `order` equal knots.
///
/// A B-spline of order `k` spans `k + 1` consecutive knots, so with `k + 1` equal knots
/// at an end some function has a support of zero width: it is zero everywhere, yet it
/// takes a coefficient and a place in the basis, which is then linearly dependent.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{found} equal knots at the {end} end, at most {allowed} (the order) allowed")]
pub struct EndMultiplicity {
    /// Which end.
    pub end: End,
    /// How many knots there equal the end knot.
    pub found: usize,
    /// The most allowed: the order.
    pub allowed: usize,
}

/// Checks that neither end of the non-decreasing knot vector `t` repeats its end knot
/// more than `order` times (the lower end is reported first).
pub fn check_end_multiplicity(t: &[f64], order: usize) -> Result<(), EndMultiplicity> {
    let (Some(&first), Some(&last)) = (t.first(), t.last()) else {
        return Ok(());
    };
    let lower = t.iter().take_while(|&&x| x == first).count();
    let upper = t.iter().rev().take_while(|&&x| x == last).count();
    for (end, found) in [(End::Lower, lower), (End::Upper, upper)] {
        if found > order {
            return Err(EndMultiplicity {
                end,
                found,
                allowed: order,
            });
        }
    }
    Ok(())
}

/// A mesh line segment: the set `{const_dir = value, start <= other <= stop}` with a
/// multiplicity.
///
/// `const_dir == Dir::U` is a line of constant u that runs in v (LRSplines writes it
/// `u x [start, stop] (m)`); `Dir::V` is a line of constant v (`[start, stop] x v (m)`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeshLine {
    /// The direction whose parameter is constant along the line.
    pub const_dir: Dir,
    /// The constant parameter value.
    pub value: f64,
    /// Start of the segment in the other direction.
    pub start: f64,
    /// End of the segment in the other direction.
    pub stop: f64,
    /// How many times the knot `value` is repeated along the segment.
    pub multiplicity: u32,
}

impl MeshLine {
    /// A line of constant u at `u`, running from `v0` to `v1`.
    #[must_use]
    pub fn const_u(u: f64, v0: f64, v1: f64, multiplicity: u32) -> Self {
        MeshLine {
            const_dir: Dir::U,
            value: u,
            start: v0,
            stop: v1,
            multiplicity,
        }
    }

    /// A line of constant v at `v`, running from `u0` to `u1`.
    #[must_use]
    pub fn const_v(v: f64, u0: f64, u1: f64, multiplicity: u32) -> Self {
        MeshLine {
            const_dir: Dir::V,
            value: v,
            start: u0,
            stop: u1,
            multiplicity,
        }
    }

    /// The segment as a (degenerate) rectangle `[umin, umax, vmin, vmax]`.
    #[must_use]
    pub fn rect(&self) -> [f64; 4] {
        match self.const_dir {
            Dir::U => [self.value, self.value, self.start, self.stop],
            Dir::V => [self.start, self.stop, self.value, self.value],
        }
    }

    /// Whether the line cuts the rectangle `r` in two: the constant value lies strictly
    /// inside `r` and the segment covers `r` completely in the other direction.
    #[inline]
    #[must_use]
    pub fn crosses(&self, r: &[f64; 4]) -> bool {
        let (lo, hi, olo, ohi) = match self.const_dir {
            Dir::U => (r[0], r[1], r[2], r[3]),
            Dir::V => (r[2], r[3], r[0], r[1]),
        };
        lo < self.value && self.value < hi && self.start <= olo && self.stop >= ohi
    }
}

/// The midpoint of two knots, or `None` when `f64` has no value strictly between them.
///
/// For knots made by repeated bisection of a dyadic interval the midpoint is exact;
/// otherwise it is the nearest `f64` to the exact midpoint. Either way it is a single
/// well-defined value that every caller computing the midpoint of the same two knots
/// gets, so refinement never produces two different knots for one line.
#[inline]
#[must_use]
pub fn midpoint(a: f64, b: f64) -> Option<f64> {
    // Halving first cannot overflow; the sum of halves is the midpoint up to one
    // rounding (exact unless a half underflows, which the range check below catches).
    let m = a * 0.5 + b * 0.5;
    let (lo, hi) = if a < b { (a, b) } else { (b, a) };
    (lo < m && m < hi).then_some(m)
}

/// An order-preserving map from finite `f64` to `u64`, so knots can key ordered maps and
/// hash tables by their exact bits (with -0.0 folded into +0.0).
#[inline]
#[must_use]
pub fn key(x: f64) -> u64 {
    let x = if x == 0.0 { 0.0 } else { x };
    let b = x.to_bits();
    if b >> 63 == 1 { !b } else { b | (1 << 63) }
}

/// Folds -0.0 into +0.0 so that knots compare and hash by bits consistently.
#[inline]
#[must_use]
pub fn canon(x: f64) -> f64 {
    if x == 0.0 { 0.0 } else { x }
}
