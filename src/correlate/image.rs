//! The rasters the matcher works on: epoch 2 resampled onto epoch 1's grid, the 2x2
//! pyramid, and the bicubic sampling of epoch 2 at sub-pixel positions.
//!
//! Both epochs must be on one grid before any window is compared, so that a window of
//! epoch 1 and a window of epoch 2 at the same indices cover the same ground; the
//! resampling is done once at the finest level, and every coarser level is made from it.

use crate::field::Dem;

/// Heights on a grid, row 0 at the top (the DEM's order), NaN for nodata.
#[derive(Clone, Debug)]
pub(crate) struct Image {
    pub w: usize,
    pub h: usize,
    pub v: Vec<f32>,
}

impl Image {
    pub fn of_dem(dem: &Dem) -> Image {
        Image {
            w: dem.width(),
            h: dem.height(),
            v: dem.values().to_vec(),
        }
    }

    /// The value at integer `(x, y)`, NaN outside the grid.
    #[inline]
    pub fn at(&self, x: isize, y: isize) -> f32 {
        if x < 0 || y < 0 || x as usize >= self.w || y as usize >= self.h {
            return f32::NAN;
        }
        self.v[y as usize * self.w + x as usize]
    }

    /// The next pyramid level: the mean of each 2x2 block, nodata where any of the four
    /// is nodata (a hole never shrinks on the way up).
    pub fn half(&self) -> Image {
        let (w, h) = (self.w / 2, self.h / 2);
        let mut v = Vec::with_capacity(w * h);
        for y in 0..h {
            for x in 0..w {
                let p = |dx: usize, dy: usize| self.v[(2 * y + dy) * self.w + 2 * x + dx];
                v.push(((p(0, 0) + p(1, 0)) + (p(0, 1) + p(1, 1))) * 0.25);
            }
        }
        Image { w, h, v }
    }

    /// Catmull-Rom (Keys, a = -1/2) sample and gradient at continuous pixel position
    /// `(x, y)` (pixel centres at integers); `None` when any of the 16 taps is nodata or
    /// outside. The cubic rather than bilinear interpolation matters: a bilinear window
    /// is smoothed by an amount that depends on the fractional shift, which pulls
    /// sub-pixel estimates toward whole pixels.
    #[inline]
    pub fn cubic(&self, x: f64, y: f64) -> Option<[f64; 3]> {
        let (fx, fy) = (floor(x), floor(y));
        let (tx, ty) = (x - fx, y - fy);
        let (ix, iy) = (fx as isize - 1, fy as isize - 1);
        if ix < 0 || iy < 0 || ix as usize + 4 > self.w || iy as usize + 4 > self.h {
            return None;
        }
        let (wx, gx) = keys(tx);
        let (wy, gy) = keys(ty);
        let (mut v, mut dvx, mut dvy) = (0.0, 0.0, 0.0);
        for (j, (&wyj, &gyj)) in wy.iter().zip(&gy).enumerate() {
            let row = &self.v[(iy as usize + j) * self.w + ix as usize..][..4];
            let (mut r, mut rg) = (0.0, 0.0);
            for i in 0..4 {
                let s = f64::from(row[i]);
                r += wx[i] * s;
                rg += gx[i] * s;
            }
            v += wyj * r;
            dvx += wyj * rg;
            dvy += gyj * r;
        }
        if v.is_nan() || dvx.is_nan() || dvy.is_nan() {
            return None;
        }
        Some([v, dvx, dvy])
    }
}

/// `floor(x)`, exact for the sample positions (far below 2^52 in magnitude), and
/// inlined: it runs for every interpolated sample, where a library floor is a call.
#[inline]
pub(crate) fn floor(x: f64) -> f64 {
    let t = x as i64 as f64;
    if t > x { t - 1.0 } else { t }
}

/// Catmull-Rom weights of the taps at -1, 0, 1, 2 for fraction `t`.
#[inline]
pub(crate) fn keys_weights(t: f64) -> [f64; 4] {
    let t2 = t * t;
    let t3 = t2 * t;
    [
        0.5 * (-t3 + 2.0 * t2 - t),
        0.5 * (3.0 * t3 - 5.0 * t2 + 2.0),
        0.5 * (-3.0 * t3 + 4.0 * t2 + t),
        0.5 * (t3 - t2),
    ]
}

/// Catmull-Rom weights of the taps at -1, 0, 1, 2 for fraction `t`, and their
/// derivatives in `t`.
#[inline]
pub(crate) fn keys(t: f64) -> ([f64; 4], [f64; 4]) {
    let t2 = t * t;
    let w = keys_weights(t);
    let g = [
        0.5 * (-3.0 * t2 + 4.0 * t - 1.0),
        0.5 * (9.0 * t2 - 10.0 * t),
        0.5 * (-9.0 * t2 + 8.0 * t + 1.0),
        0.5 * (3.0 * t2 - 2.0 * t),
    ];
    (w, g)
}

/// Epoch 2 on epoch 1's grid: each cell of `a` takes `b`'s bilinear sample at the same
/// world position (NaN where `b` has none). An identical grid is copied as it is.
pub(crate) fn resample_onto(a: &Dem, b: &Dem) -> Image {
    if a.geo() == b.geo() && a.width() == b.width() && a.height() == b.height() {
        return Image::of_dem(b);
    }
    let [bx0, by0, _, _] = b.extent();
    let mut v = Vec::with_capacity(a.width() * a.height());
    for row in 0..a.height() {
        for col in 0..a.width() {
            let [x, y] = a.cell_centre(col, row);
            v.push(b.sample_local(x - bx0, y - by0) as f32);
        }
    }
    Image {
        w: a.width(),
        h: a.height(),
        v,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ramp(w: usize, h: usize, f: impl Fn(f64, f64) -> f64) -> Image {
        let mut v = Vec::new();
        for y in 0..h {
            for x in 0..w {
                v.push(f(x as f64, y as f64) as f32);
            }
        }
        Image { w, h, v }
    }

    #[test]
    fn cubic_reproduces_a_quadratic_and_its_gradient() {
        let img = ramp(8, 8, |x, y| 0.25 * x * x + 0.5 * y + 1.0);
        let [v, gx, gy] = img.cubic(3.3, 4.6).unwrap();
        assert!(
            (v - (0.25 * 3.3 * 3.3 + 0.5 * 4.6 + 1.0)).abs() < 1e-5,
            "{v}"
        );
        assert!((gx - 0.5 * 3.3).abs() < 1e-5, "{gx}");
        assert!((gy - 0.5).abs() < 1e-5, "{gy}");
    }

    #[test]
    fn cubic_is_none_near_nodata_and_edges() {
        let mut img = ramp(8, 8, |x, _| x);
        assert!(img.cubic(0.5, 3.0).is_none());
        assert!(img.cubic(6.5, 3.0).is_none());
        img.v[3 * 8 + 4] = f32::NAN;
        assert!(img.cubic(3.5, 3.5).is_none());
        assert!(img.cubic(1.5, 1.5).is_some());
    }

    #[test]
    fn floor_matches_libm_on_both_sides_of_zero() {
        for x in [
            -2.5,
            -2.0,
            -1e-12,
            -0.0,
            0.0,
            0.3,
            1.0,
            7.999_999,
            1e9 + 0.5,
        ] {
            assert_eq!(floor(x), libm::floor(x), "{x}");
        }
    }

    #[test]
    fn half_keeps_holes() {
        let mut img = ramp(4, 4, |x, y| x + y);
        img.v[0] = f32::NAN;
        let h = img.half();
        assert_eq!((h.w, h.h), (2, 2));
        assert!(h.v[0].is_nan());
        assert_eq!(h.v[3], 5.0);
    }
}
