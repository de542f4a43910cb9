//! One-pixel-wide lines, by exact integer stepping along the major axis.
//!
//! GL 4.6 section 14.5.1 defines non-antialiased lines by the diamond-exit rule and
//! allows any rule that produces the same fragments up to one pixel at the ends. This
//! module uses the column (row) form of that rule on the sub-pixel grid:
//!
//! - the major axis is x when `|dx| >= |dy|`, else y;
//! - for an x-major line, one fragment is produced in every column whose centre lies in
//!   the half-open range from the start to the end point (the start included, the end
//!   excluded, in the direction of travel), so the segments of a strip share no pixel;
//! - in that column the row is the one containing the line's exact y at the column
//!   centre (`floor(y)`, computed as an exact rational on the grid); a y exactly on a row
//!   boundary goes to the row above it, and, for a y-major line, a column boundary to
//!   the column right of it ([`LineTies::Up`], the default of [`Line::setup`]).
//!
//! [`LineTies::LowerLeft`] is the other choice at a boundary: the tie goes to the row
//! below, or to the column on the left, as if the line were the one-pixel-wide
//! rectangle around it rasterized with a rule that owns the rectangle's lower and left
//! sides. Measured on llvmpipe (Mesa 22.3.6, which draws lines as such rectangles):
//! horizontal and vertical lines on pixel boundaries land in the row below and the
//! column to the left. The pipeline uses it, so that both paths agree at ties.

use super::fixed::{ONE, Rect, centre, first_centre_at_or_after, last_centre_at_or_before, snap};

/// Where a line's pixel goes when its exact minor coordinate lies on a pixel boundary.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum LineTies {
    /// To the row above, or the column to the right.
    #[default]
    Up,
    /// To the row below, or the column to the left.
    LowerLeft,
}

/// A set-up line segment.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Line {
    /// Snapped end points, as given (start first).
    a: [i64; 2],
    b: [i64; 2],
    /// 0 when x is the major axis, 1 when y is.
    major: usize,
    /// 1 where a tie on the minor axis goes to the lower pixel, else 0.
    tie_low: i64,
    bounds: Rect,
}

impl Line {
    /// Sets up a segment from `p0` to `p1` in window coordinates; `None` if it has zero
    /// length after snapping, or its coordinates are not finite or out of range.
    #[must_use]
    pub fn setup(p0: [f32; 2], p1: [f32; 2]) -> Option<Line> {
        Line::setup_with(p0, p1, LineTies::Up)
    }

    /// [`Line::setup`] with the given rule at pixel boundaries.
    #[must_use]
    pub fn setup_with(p0: [f32; 2], p1: [f32; 2], ties: LineTies) -> Option<Line> {
        let a = [snap(p0[0])?, snap(p0[1])?];
        let b = [snap(p1[0])?, snap(p1[1])?];
        let (dx, dy) = ((b[0] - a[0]).abs(), (b[1] - a[1]).abs());
        if dx == 0 && dy == 0 {
            return None;
        }
        let major = usize::from(dy > dx);
        let lo = [a[0].min(b[0]), a[1].min(b[1])];
        let hi = [a[0].max(b[0]), a[1].max(b[1])];
        // The minor coordinate may round to the row containing an end point's
        // coordinate, one beyond the centres' box; widen the box by a pixel there.
        let mut bounds = Rect::of_centres_in(
            [
                lo[0] - ONE * (major == 1) as i64,
                lo[1] - ONE * (major == 0) as i64,
            ],
            [
                hi[0] + ONE * (major == 1) as i64,
                hi[1] + ONE * (major == 0) as i64,
            ],
        );
        if bounds.is_empty() {
            bounds = Rect::default();
        }
        Some(Line {
            a,
            b,
            major,
            tie_low: i64::from(ties == LineTies::LowerLeft),
            bounds,
        })
    }

    /// A rectangle containing every pixel the line covers.
    #[inline]
    #[must_use]
    pub fn bounds(&self) -> Rect {
        self.bounds
    }

    /// Calls `f(x, y, t)` for every covered pixel inside `clip`, in the direction of
    /// travel; `t` in [0, 1) is the screen-space parameter of the pixel's centre along
    /// the major axis (0 at the start point).
    pub fn rasterize(&self, clip: Rect, mut f: impl FnMut(u32, u32, f32)) {
        let (m, n) = (self.major, 1 - self.major);
        let (a_m, b_m) = (self.a[m], self.b[m]);
        let (a_n, b_n) = (self.a[n], self.b[n]);
        let d_m = b_m - a_m;
        let d_n = b_n - a_n;
        // Pixel indices along the major axis: [first, last] in the direction of travel.
        let (first, last, step) = if d_m > 0 {
            (
                first_centre_at_or_after(a_m),
                first_centre_at_or_after(b_m) - 1,
                1i64,
            )
        } else {
            (
                last_centre_at_or_before(a_m),
                last_centre_at_or_before(b_m) + 1,
                -1i64,
            )
        };
        let (clip_lo, clip_hi) = if m == 0 {
            (
                (clip.x0 as i64, clip.y0 as i64),
                (clip.x1 as i64, clip.y1 as i64),
            )
        } else {
            (
                (clip.y0 as i64, clip.x0 as i64),
                (clip.y1 as i64, clip.x1 as i64),
            )
        };
        if (last - first) * step < 0 {
            return;
        }
        // Visit only the major-axis pixels inside the clip rectangle, keeping the order.
        let (lo, hi) = (
            first.min(last).max(clip_lo.0),
            first.max(last).min(clip_hi.0 - 1),
        );
        if lo > hi {
            return;
        }
        let (start, end) = if step > 0 { (lo, hi) } else { (hi, lo) };
        let inv_d = 1.0 / d_m as f32;
        let mut i = start;
        loop {
            let c = centre(i);
            // Exact minor coordinate at the centre: a_n + (c - a_m) * d_n / d_m, floored
            // to a pixel: floor((a_n * d_m + (c - a_m) * d_n) / (d_m * ONE)); one less
            // in the numerator (the quantities are integers) sends a tie down instead.
            let num = a_n * d_m + (c - a_m) * d_n - self.tie_low * d_m.signum();
            let den = d_m * ONE;
            let j = if den > 0 {
                num.div_euclid(den)
            } else {
                (-num).div_euclid(-den)
            };
            if j >= clip_lo.1 && j < clip_hi.1 {
                let t = (c - a_m) as f32 * inv_d;
                let (x, y) = if m == 0 { (i, j) } else { (j, i) };
                f(x as u32, y as u32, t);
            }
            if i == end {
                break;
            }
            i += step;
        }
    }
}
