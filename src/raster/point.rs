//! Square points of a size in pixels (`gl_PointSize`).
//!
//! GL 4.6 section 14.4.1: a non-antialiased point of size `s` covers the pixels whose
//! centres lie inside the square of side `s` centred on the point's window position.
//! The centre is snapped to the sub-pixel grid like any vertex, and the square is taken
//! half-open (left and bottom sides included, right and top excluded) so that two
//! abutting squares share no pixel. Sizes are clamped to [1, [`MAX_POINT_SIZE`]], the
//! aliased point size range GL lets an implementation expose.

use super::fixed::{HALF, Rect, first_centre_at_or_after, round_ties_even, snap};

/// The largest point size honoured.
pub const MAX_POINT_SIZE: f32 = 2048.0;

/// A set-up point: the pixels it covers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Point {
    bounds: Rect,
}

impl Point {
    /// Sets up a point; `None` if its centre or size is not finite or out of range.
    #[must_use]
    pub fn setup(centre: [f32; 2], size: f32) -> Option<Point> {
        if !size.is_finite() {
            return None;
        }
        let size = size.clamp(1.0, MAX_POINT_SIZE);
        let c = [snap(centre[0])?, snap(centre[1])?];
        // Half the side on the grid; the scale by 2^7 is exact.
        let half = round_ties_even(size * HALF as f32) as i64;
        let clamp = |v: i64| v.clamp(0, u32::MAX as i64) as u32;
        // Centres k with c - half <= k * ONE + HALF < c + half.
        let lo = |c: i64| first_centre_at_or_after(c - half);
        let hi = |c: i64| first_centre_at_or_after(c + half);
        let bounds = Rect::new(
            clamp(lo(c[0])),
            clamp(lo(c[1])),
            clamp(hi(c[0])),
            clamp(hi(c[1])),
        );
        Some(Point { bounds })
    }

    /// The pixels the point covers.
    #[inline]
    #[must_use]
    pub fn bounds(&self) -> Rect {
        self.bounds
    }

    /// Calls `f(x, y)` for every covered pixel inside `clip`, bottom row first.
    pub fn rasterize(&self, clip: Rect, mut f: impl FnMut(u32, u32)) {
        let r = self.bounds.intersect(&clip);
        for y in r.y0..r.y1 {
            for x in r.x0..r.x1 {
                f(x, y);
            }
        }
    }
}
