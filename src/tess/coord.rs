//! The two coordinate arithmetics the generator runs with.
//!
//! Point layout and connectivity are the same in both modes; only the arithmetic that
//! turns "point p of this factor" into a number differs:
//!
//! - [`Fixed`] is the D3D11 reference's 16.16 integer arithmetic, bit-exact with Mesa.
//! - [`Exact`] computes the same points in exact rational arithmetic as GL 4.6 section
//!   11.2.2 describes them: a level `f` with `n` segments has `n - 2` segments of length
//!   `1/f` and two shorter ones of equal length `(1 - (n - 2)/f) / 2` (for whole levels,
//!   `n` segments of `1/n`); the shorter segments sit where the D3D11 ruler function puts
//!   them. Each value is then rounded once, to the 2^-24 grid, symmetrically: values at
//!   or above 1/2 round to nearest-even f32, and a value `x` below 1/2 is stored as
//!   `1 - round(1 - x)`. On that grid `1 - x` is exact in f32, so the symmetry rule of
//!   GL 4.6 Appendix A.4 holds bit for bit.

use super::factor::{FactorCtx, Placed};
use super::fixed::{self, Fxp};

/// The operations the point generators need on a coordinate.
pub trait Arith {
    /// A coordinate: 16.16 fixed point, or an exact ratio.
    type C: Copy + std::fmt::Debug;
    /// 0.
    fn zero(&self) -> Self::C;
    /// 1.
    fn one(&self) -> Self::C;
    /// 1/2, the midpoint of an edge.
    fn half(&self) -> Self::C;
    /// The triangle's centre coordinate (1/3).
    fn third(&self) -> Self::C;
    /// `PlacePointIn1D`.
    fn place(&self, ctx: &FactorCtx, point: i32) -> Self::C;
    /// `a - b`: mirrors a location (`1 - x`) and steps in from an edge.
    fn sub(&self, a: Self::C, b: Self::C) -> Self::C;
    /// Maps a ring's 1D location to its distance from the triangle's edge in barycentric
    /// units (`* 2/3` in the reference).
    fn tri_perp(&self, perp: Self::C) -> Self::C;
    /// Shifts an edge-parallel parameter as the ring is pushed into the triangle
    /// (`param - perp / 2` in the reference).
    fn tri_along(&self, param: Self::C, perp: Self::C) -> Self::C;
    /// The f32 the generator emits for `c`.
    fn to_f32(&self, c: Self::C) -> f32;
}

/// The D3D11 reference arithmetic.
pub struct Fixed;

impl Arith for Fixed {
    type C = Fxp;
    fn zero(&self) -> Fxp {
        0
    }
    fn one(&self) -> Fxp {
        fixed::ONE
    }
    fn half(&self) -> Fxp {
        fixed::ONE_HALF
    }
    fn third(&self) -> Fxp {
        fixed::ONE_THIRD
    }
    fn place(&self, ctx: &FactorCtx, point: i32) -> Fxp {
        ctx.place_fixed(point)
    }
    fn sub(&self, a: Fxp, b: Fxp) -> Fxp {
        a - b
    }
    fn tri_perp(&self, perp: Fxp) -> Fxp {
        // Rounded multiply by the truncated 2/3.
        (perp * fixed::TWO_THIRDS + fixed::ONE_HALF) >> fixed::FRACTION_BITS
    }
    fn tri_along(&self, param: Fxp, perp: Fxp) -> Fxp {
        param - (perp + 1) / 2
    }
    fn to_f32(&self, c: Fxp) -> f32 {
        fixed::fixed_to_float(c)
    }
}

/// An exact rational number; denominators stay small (a level's mantissa times a power
/// of two, times 3 on triangles), so i128 never overflows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Ratio {
    num: i128,
    den: i128,
}

fn gcd(mut a: i128, mut b: i128) -> i128 {
    a = a.abs();
    b = b.abs();
    while b != 0 {
        (a, b) = (b, a % b);
    }
    a
}

impl Ratio {
    /// `num / den` in lowest terms, with a positive denominator.
    pub fn new(num: i128, den: i128) -> Ratio {
        debug_assert!(den != 0);
        let g = gcd(num, den).max(1);
        let s = if den < 0 { -1 } else { 1 };
        Ratio {
            num: s * num / g,
            den: s * den / g,
        }
    }
    /// The whole number `n`.
    pub fn int(n: i128) -> Ratio {
        Ratio { num: n, den: 1 }
    }
    /// The exact value of a finite f32.
    pub fn from_f32(x: f32) -> Ratio {
        let bits = x.to_bits();
        let exp = ((bits >> 23) & 0xff) as i32;
        let mant = (bits & 0x7f_ffff) as i128;
        let (m, e) = if exp == 0 {
            (mant, -149)
        } else {
            (mant | 0x80_0000, exp - 150)
        };
        let m = if x.is_sign_negative() { -m } else { m };
        if e >= 0 {
            Ratio::int(m << e)
        } else {
            Ratio::new(m, 1i128 << -e)
        }
    }
    /// Rounds `self * 2^24` to the nearest integer, ties to even.
    fn grid_units(self) -> i128 {
        let scaled = self.num << 24;
        let q = scaled.div_euclid(self.den);
        let r = scaled.rem_euclid(self.den);
        match (2 * r).cmp(&self.den) {
            std::cmp::Ordering::Less => q,
            std::cmp::Ordering::Greater => q + 1,
            std::cmp::Ordering::Equal => q + (q & 1),
        }
    }

    /// Rounds once to the 2^-24 grid, symmetrically about 1/2 (see the module doc).
    pub fn to_f32_symmetric(self) -> f32 {
        const UNIT: f32 = 1.0 / 16_777_216.0;
        let half = Ratio::new(1, 2);
        let units = if (self - half).num >= 0 {
            self.grid_units()
        } else {
            (1 << 24) - (Ratio::int(1) - self).grid_units()
        };
        // |units| <= 2^24 for coordinates in [0, 1]: exact in f32.
        units as f32 * UNIT
    }
}

impl std::ops::Add for Ratio {
    type Output = Ratio;
    fn add(self, o: Ratio) -> Ratio {
        Ratio::new(self.num * o.den + o.num * self.den, self.den * o.den)
    }
}

impl std::ops::Sub for Ratio {
    type Output = Ratio;
    fn sub(self, o: Ratio) -> Ratio {
        Ratio::new(self.num * o.den - o.num * self.den, self.den * o.den)
    }
}

impl std::ops::Mul for Ratio {
    type Output = Ratio;
    fn mul(self, o: Ratio) -> Ratio {
        Ratio::new(self.num * o.num, self.den * o.den)
    }
}

impl std::ops::Div for Ratio {
    type Output = Ratio;
    fn div(self, o: Ratio) -> Ratio {
        Ratio::new(self.num * o.den, self.den * o.num)
    }
}

/// The exact arithmetic of the `spec` mode.
pub struct Exact;

impl Arith for Exact {
    type C = Ratio;
    fn zero(&self) -> Ratio {
        Ratio::int(0)
    }
    fn one(&self) -> Ratio {
        Ratio::int(1)
    }
    fn half(&self) -> Ratio {
        Ratio::new(1, 2)
    }
    fn third(&self) -> Ratio {
        Ratio::new(1, 3)
    }
    fn place(&self, ctx: &FactorCtx, point: i32) -> Ratio {
        match ctx.place(point) {
            Placed::Middle => Ratio::new(1, 2),
            Placed::Lerp { floor, ceil, flip } => {
                let n = ctx.ceil_segments as i128;
                let loc = if ctx.floor_segments == ctx.ceil_segments {
                    Ratio::new(ceil as i128, n)
                } else {
                    // n - 2 long segments of 1/f, two short ones; `short` counts whether
                    // this point lies past its half's short segment.
                    let f = Ratio::from_f32(ctx.level);
                    let one = Ratio::int(1);
                    let long = one / f;
                    let short_len = (one - Ratio::int(n - 2) * long) * Ratio::new(1, 2);
                    let short = (ceil - floor) as i128;
                    Ratio::int(ceil as i128 - short) * long + Ratio::int(short) * short_len
                };
                if flip { Ratio::int(1) - loc } else { loc }
            }
        }
    }
    fn sub(&self, a: Ratio, b: Ratio) -> Ratio {
        a - b
    }
    fn tri_perp(&self, perp: Ratio) -> Ratio {
        perp * Ratio::new(2, 3)
    }
    fn tri_along(&self, param: Ratio, perp: Ratio) -> Ratio {
        param - perp * Ratio::new(1, 2)
    }
    fn to_f32(&self, c: Ratio) -> f32 {
        c.to_f32_symmetric()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn symmetric_rounding_makes_one_minus_x_exact() {
        for n in 1..=64 {
            for i in 0..=n {
                let a = Ratio::new(i, n).to_f32_symmetric();
                let b = Ratio::new(n - i, n).to_f32_symmetric();
                assert_eq!((1.0 - a).to_bits(), b.to_bits(), "{i}/{n}");
            }
        }
    }

    #[test]
    fn values_at_or_above_one_half_are_nearest_f32() {
        for n in 1..=64i128 {
            for i in (n + 1) / 2..=n {
                let want = (i as f64 / n as f64) as f32;
                assert_eq!(Ratio::new(i, n).to_f32_symmetric(), want, "{i}/{n}");
            }
        }
    }

    #[test]
    fn from_f32_is_exact() {
        assert_eq!(Ratio::from_f32(2.5), Ratio::new(5, 2));
        assert_eq!(Ratio::from_f32(0.1), Ratio::new(13_421_773, 134_217_728));
    }
}
