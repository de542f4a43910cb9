//! The sub-pixel grid: window coordinates as n.8 fixed-point integers, and pixel
//! rectangles.
//!
//! D3D11 functional specification, "Fixed Point Rasterization": vertex positions are
//! converted to fixed point with 8 fractional bits before any coverage decision, with
//! round-to-nearest-even. Doing every coverage decision on integers is what makes the
//! rasterizer watertight and the result independent of how the screen is tiled.

/// Fractional bits of the sub-pixel grid.
pub const SUBPIXEL_BITS: u32 = 8;
/// One pixel on the sub-pixel grid.
pub const ONE: i64 = 1 << SUBPIXEL_BITS;
/// Half a pixel: the offset of a pixel centre from its lower-left corner.
pub const HALF: i64 = ONE / 2;
/// The largest |window coordinate| (pixels) accepted by the set-up functions: 2^15, so
/// that snapped coordinates stay within 2^23 and edge-function products within 2^49.
pub const MAX_WINDOW_COORD: f32 = 32768.0;

/// Snaps a window coordinate to the sub-pixel grid (round to nearest, ties to even);
/// `None` if it is not finite or beyond [`MAX_WINDOW_COORD`].
#[inline]
#[must_use]
pub fn snap(v: f32) -> Option<i64> {
    // The scale by 2^8 is exact in f32, so the only rounding is the one the spec names.
    if v.is_finite() && v.abs() <= MAX_WINDOW_COORD {
        Some(round_ties_even(v * ONE as f32) as i64)
    } else {
        None
    }
}

/// `y.round_ties_even()` for `|y| <= 2^23`, the range of snapped coordinates, in two
/// additions. On the baseline x86-64 target `f32::round_ties_even` is a call to libm's
/// `rintf`, a measurable share of a frame of small triangles. Adding 2^23 to `|y|` leaves
/// a sum in [2^23, 2^24], where the spacing of f32 is 1, so the addition itself rounds
/// `|y|` to an integer, to nearest with ties to even (the spacing is exactly 1 and 2^23
/// is even); the subtraction is exact.
#[inline]
#[must_use]
pub fn round_ties_even(y: f32) -> f32 {
    const TWO_23: f32 = 8_388_608.0;
    debug_assert!(y.abs() <= TWO_23 || y.is_nan());
    ((y.abs() + TWO_23) - TWO_23).copysign(y)
}

/// The pixel centre of column (or row) `i` on the sub-pixel grid.
#[inline]
#[must_use]
pub fn centre(i: i64) -> i64 {
    i * ONE + HALF
}

/// The first pixel index whose centre is at or after `f` (a sub-pixel position).
#[inline]
#[must_use]
pub fn first_centre_at_or_after(f: i64) -> i64 {
    // ceil((f - HALF) / ONE)
    -(HALF - f).div_euclid(ONE)
}

/// The last pixel index whose centre is at or before `f`.
#[inline]
#[must_use]
pub fn last_centre_at_or_before(f: i64) -> i64 {
    (f - HALF).div_euclid(ONE)
}

/// A half-open rectangle of pixels, `[x0, x1) x [y0, y1)`, row 0 at the bottom.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct Rect {
    /// First column inside.
    pub x0: u32,
    /// First row inside.
    pub y0: u32,
    /// First column past the right edge.
    pub x1: u32,
    /// First row past the top edge.
    pub y1: u32,
}

impl Rect {
    /// `[x0, x1) x [y0, y1)`; nothing checks that `x0 <= x1`: such a rectangle is empty.
    #[inline]
    #[must_use]
    pub fn new(x0: u32, y0: u32, x1: u32, y1: u32) -> Rect {
        Rect { x0, y0, x1, y1 }
    }

    /// Whether it holds no pixel.
    #[inline]
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.x0 >= self.x1 || self.y0 >= self.y1
    }

    /// Columns inside; 0 when empty.
    #[inline]
    #[must_use]
    pub fn width(&self) -> u32 {
        self.x1.saturating_sub(self.x0)
    }

    /// Rows inside; 0 when empty.
    #[inline]
    #[must_use]
    pub fn height(&self) -> u32 {
        self.y1.saturating_sub(self.y0)
    }

    /// The pixels in both; possibly empty, with `x0 > x1`.
    #[inline]
    #[must_use]
    pub fn intersect(&self, o: &Rect) -> Rect {
        Rect {
            x0: self.x0.max(o.x0),
            y0: self.y0.max(o.y0),
            x1: self.x1.min(o.x1),
            y1: self.y1.min(o.y1),
        }
    }

    /// Whether some pixel is in both.
    #[inline]
    #[must_use]
    pub fn overlaps(&self, o: &Rect) -> bool {
        !self.intersect(o).is_empty()
    }

    /// The pixels whose centres lie in the closed sub-pixel box `[lo, hi]`, clamped to
    /// non-negative indices (pixels left of or below the framebuffer do not exist).
    #[must_use]
    pub fn of_centres_in(lo: [i64; 2], hi: [i64; 2]) -> Rect {
        let clamp = |v: i64| v.clamp(0, u32::MAX as i64) as u32;
        Rect {
            x0: clamp(first_centre_at_or_after(lo[0])),
            y0: clamp(first_centre_at_or_after(lo[1])),
            x1: clamp(last_centre_at_or_before(hi[0]) + 1),
            y1: clamp(last_centre_at_or_before(hi[1]) + 1),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every tie (k + 1/2), its neighbours one ulp away, the range's ends and a spread of
    /// other values round as the library does.
    #[test]
    fn round_ties_even_matches_the_library_over_the_snapped_range() {
        let check = |y: f32| {
            for y in [y, -y] {
                assert_eq!(
                    round_ties_even(y).to_bits(),
                    y.round_ties_even().to_bits(),
                    "{y:e}"
                );
            }
        };
        for k in 0..(1u32 << 22) {
            let tie = k as f32 + 0.5;
            check(tie);
            check(f32::from_bits(tie.to_bits() - 1));
            check(f32::from_bits(tie.to_bits() + 1));
        }
        for y in [
            0.0,
            1e-30,
            0.49999997,
            8_388_607.0,
            8_388_607.5,
            8_388_608.0,
        ] {
            check(y);
        }
        // Every 65,537th f32 from 0 to 2^23 (a step coprime to the mantissa's length).
        let top = 8_388_608.0f32.to_bits();
        for bits in (0..=top).step_by(65_537) {
            check(f32::from_bits(bits));
        }
    }
}
