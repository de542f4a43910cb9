//! One tess factor, prepared for placing points along one edge or axis.
//!
//! This is the reference's `TESS_FACTOR_CONTEXT` with its three helpers,
//! `ComputeTessFactorContext`, `NumPointsForTessFactor` and `PlacePointIn1D`. The
//! reference keeps the parity in tessellator-wide state set before every call; here each
//! context carries its own parity, which is equivalent (the reference always sets the
//! parity of the context it is about to use) and removes the hidden state.
//!
//! A fractional factor lies between two whole tessellations, the "floor" and the
//! "ceil" one. Points are numbered on one half of the edge (the other half mirrors it);
//! each point's location is a lerp between its position on the floor and on the ceil
//! tessellation. The point at which the floor tessellation has one point fewer is the
//! split point, chosen by the ruler function (`RemoveMSB`) so that points appear in a
//! stable order as the factor grows.

use super::Spacing;
use super::fixed::{self, Fxp, d3d_max, d3d_min};

/// Whether a factor is tessellated with an odd or an even number of segments.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Parity {
    /// An even number of segments (equal and fractional_even spacing, levels rounded
    /// to even).
    Even,
    /// An odd number of segments (fractional_odd spacing).
    Odd,
}

/// Where a point falls on the floor and on the ceil tessellation of its factor.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Placed {
    /// The point is the edge midpoint (placed exactly at 1/2).
    Middle,
    /// The point lies on the first half at `floor`/`ceil` segment indices, mirrored to
    /// the second half (`1 - x`) when `flip` is set.
    Lerp {
        /// Segment index on the floor tessellation.
        floor: u32,
        /// Segment index on the ceil tessellation.
        ceil: u32,
        /// Whether the point is on the second half.
        flip: bool,
    },
}

/// The reference's `TESS_FACTOR_CONTEXT`: one level's floor and ceil tessellations
/// and where they split.
#[derive(Clone, Copy, Debug)]
pub struct FactorCtx {
    /// Whether the segments come in odd or even numbers.
    pub parity: Parity,
    /// The clamped (and, for equal spacing, rounded up) level in f32, before the
    /// fixed-point conversion. Only the `spec` mode reads it.
    pub level: f32,
    /// The level in 16.16.
    pub fixed: Fxp,
    /// How far the half level lies past the floor half (`fxpHalfTessFactorFraction`):
    /// the lerp weight between the floor and the ceil positions.
    pub half_fraction: Fxp,
    /// Points on one half of the edge, the end included (`numHalfTessFactorPoints`).
    pub num_half_points: i32,
    /// The point past which the floor tessellation has one point fewer
    /// (`splitPointOnFloorHalfTessFactor`).
    pub split_point: i32,
    /// Segments of the floor tessellation.
    pub floor_segments: i32,
    /// Segments of the ceil tessellation.
    pub ceil_segments: i32,
    /// `1 / floor_segments` in 16.16, from [`fixed::RECIPROCAL`].
    pub inv_floor_segments: Fxp,
    /// `1 / ceil_segments` in 16.16, from [`fixed::RECIPROCAL`].
    pub inv_ceil_segments: Fxp,
}

impl FactorCtx {
    /// `ComputeTessFactorContext` for a level already clamped for its spacing.
    pub fn new(level: f32, parity: Parity) -> FactorCtx {
        let fixed = fixed::float_to_fixed(level);
        let odd = parity == Parity::Odd;
        let mut half = (fixed + 1) / 2;
        // A level of 1 in an even context is treated as even level 2 with its midpoint
        // (half == 1/2 only happens for level 1).
        if odd || half == fixed::ONE_HALF {
            half += fixed::ONE_HALF;
        }
        let floor_half = fixed::floor(half);
        let ceil_half = fixed::ceil(half);
        let num_half_points = ceil_half >> fixed::FRACTION_BITS;
        let split_point = if ceil_half == floor_half {
            num_half_points + 1 // never reached: no split
        } else if odd {
            if floor_half == fixed::ONE {
                0
            } else {
                (fixed::remove_msb((floor_half >> fixed::FRACTION_BITS) - 1) << 1) + 1
            }
        } else {
            (fixed::remove_msb(floor_half >> fixed::FRACTION_BITS) << 1) + 1
        };
        let mut floor_segments = (floor_half * 2) >> fixed::FRACTION_BITS;
        let mut ceil_segments = (ceil_half * 2) >> fixed::FRACTION_BITS;
        if odd {
            floor_segments -= 1;
            ceil_segments -= 1;
        }
        FactorCtx {
            parity,
            level,
            fixed,
            half_fraction: half - floor_half,
            num_half_points,
            split_point,
            floor_segments,
            ceil_segments,
            inv_floor_segments: fixed::RECIPROCAL[floor_segments as usize],
            inv_ceil_segments: fixed::RECIPROCAL[ceil_segments as usize],
        }
    }

    /// `NumPointsForTessFactor`: the number of points along the whole edge, both ends
    /// included.
    pub fn num_points(&self) -> i32 {
        if self.parity == Parity::Odd {
            (fixed::ceil(fixed::ONE_HALF + (self.fixed + 1) / 2) * 2) >> fixed::FRACTION_BITS
        } else {
            ((fixed::ceil((self.fixed + 1) / 2) * 2) >> fixed::FRACTION_BITS) + 1
        }
    }

    /// The first half of `PlacePointIn1D`: which segment indices point `point` takes on
    /// the floor and the ceil tessellation.
    pub fn place(&self, point: i32) -> Placed {
        let mut point = point;
        let flip = point >= self.num_half_points;
        if flip {
            point = (self.num_half_points << 1) - point;
            if self.parity == Parity::Odd {
                point -= 1;
            }
        }
        if point == self.num_half_points {
            return Placed::Middle;
        }
        let ceil = point as u32;
        let floor = if point > self.split_point {
            ceil - 1
        } else {
            ceil
        };
        Placed::Lerp { floor, ceil, flip }
    }

    /// The second half of `PlacePointIn1D`: the location in 16.16.
    pub fn place_fixed(&self, point: i32) -> Fxp {
        match self.place(point) {
            Placed::Middle => fixed::ONE_HALF,
            Placed::Lerp { floor, ceil, flip } => {
                // Both products are at most 1/2 in 16.16, so the lerp below stays under
                // 2^31; i64 keeps that argument out of the way.
                let on_floor = floor as i64 * self.inv_floor_segments as i64;
                let on_ceil = ceil as i64 * self.inv_ceil_segments as i64;
                let frac = self.half_fraction as i64;
                let lerp = on_floor * (fixed::ONE as i64 - frac) + on_ceil * frac;
                let location = ((lerp + fixed::ONE_HALF as i64) >> fixed::FRACTION_BITS) as Fxp;
                if flip {
                    fixed::ONE - location
                } else {
                    location
                }
            }
        }
    }
}

// Level processing shared by every domain: clamping to the spacing's range, rounding
// for equal spacing, the parity that picks the ruler, and the odd-spacing picture frame.

/// 2^-16, the smallest 16.16 fraction.
const EPSILON: f32 = 1.0 / 65536.0;
/// `MIN_ODD_TESSFACTOR + EPSILON/2`: a factor above this is > 1 once in 16.16.
const ONE_PLUS_HALF_EPSILON: f32 = 1.0 + EPSILON / 2.0;

/// Clamp bounds of a spacing: [1, 64] equal, [2, 64] even, [1, 63] odd.
pub(super) fn bounds(spacing: Spacing) -> (f32, f32) {
    match spacing {
        Spacing::Equal => (1.0, 64.0),
        Spacing::FractionalEven => (2.0, 64.0),
        Spacing::FractionalOdd => (1.0, 63.0),
    }
}

pub(super) fn clamp(x: f32, lo: f32, hi: f32) -> f32 {
    d3d_min(hi, d3d_max(lo, x))
}

/// The parity of a level: fixed by a fractional spacing; for equal spacing that of the
/// rounded level, with an inner level of 1 counting as even (`inner_one_even`).
pub(super) fn parity_of(spacing: Spacing, level: f32, inner_one_even: bool) -> Parity {
    match spacing {
        Spacing::FractionalEven => Parity::Even,
        Spacing::FractionalOdd => Parity::Odd,
        Spacing::Equal => {
            if (level as i32) & 1 == 0 || (inner_one_even && level == 1.0) {
                Parity::Even
            } else {
                Parity::Odd
            }
        }
    }
}

/// Clamps and (for equal spacing) rounds the levels; `None` when the patch is culled.
/// Returns the outer and inner levels, in that order, as the generator sees them.
/// `inner_in_frame_test`: whether the raw inner levels take part in the odd-spacing
/// picture-frame test (they do for quads, not for triangles).
pub(super) fn process_levels(
    spacing: Spacing,
    outer: &[f32],
    inner: &[f32],
    inner_in_frame_test: bool,
) -> Option<(Vec<f32>, Vec<f32>)> {
    // `!(x > 0)` so that NaN culls too.
    #[allow(clippy::neg_cmp_op_on_partial_ord)]
    if outer.iter().any(|&x| !(x > 0.0)) {
        return None;
    }
    let (lo, hi) = bounds(spacing);
    let round = |x: f32| {
        if spacing == Spacing::Equal {
            x.ceil()
        } else {
            x
        }
    };
    let outer: Vec<f32> = outer.iter().map(|&x| round(clamp(x, lo, hi))).collect();
    let mut inner_lo = lo;
    if spacing == Spacing::FractionalOdd
        && (outer.iter().any(|&x| x > ONE_PLUS_HALF_EPSILON)
            || (inner_in_frame_test && inner.iter().any(|&x| x > ONE_PLUS_HALF_EPSILON)))
    {
        // Force a "picture frame": with any factor above 1, the inner factors must
        // be above 1 too, or the outer ring would have nothing to stitch to.
        inner_lo = 1.0 + EPSILON;
    }
    let inner: Vec<f32> = inner
        .iter()
        .map(|&x| round(clamp(x, inner_lo, hi)))
        .collect();
    Some((outer, inner))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn edge(level: f32, parity: Parity) -> Vec<f32> {
        let ctx = FactorCtx::new(level, parity);
        (0..ctx.num_points())
            .map(|p| fixed::fixed_to_float(ctx.place_fixed(p)))
            .collect()
    }

    #[test]
    fn equal_thirds_are_fixed_point_thirds() {
        let pts = edge(3.0, Parity::Odd);
        assert_eq!(pts.len(), 4);
        assert_eq!(pts[1].to_bits(), 0x3eaa_aa00); // 21845/65536
        assert_eq!(pts[2], 1.0 - pts[1]);
    }

    #[test]
    fn fractional_even_two_and_a_half_puts_short_segments_in_the_middle() {
        assert_eq!(edge(2.5, Parity::Even), vec![0.0, 0.4375, 0.5, 0.5625, 1.0]);
    }

    #[test]
    fn fifths() {
        let pts = edge(5.0, Parity::Odd);
        assert_eq!(pts[1].to_bits(), 0x3e4c_cc00);
    }
}
