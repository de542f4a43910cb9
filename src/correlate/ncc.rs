//! Normalised cross-correlation of a plane-removed window of epoch 1 against epoch 2,
//! at whole-pixel offsets (the cost volume) and at sub-pixel ones (the refinement), and
//! the least-squares step that ends the refinement.
//!
//! Why plane-removed: a seabed window is dominated by its mean depth and its regional
//! slope, which both epochs share and which say nothing about where the dunes moved;
//! removing the best-fitting plane leaves the dune shapes to be matched. The window of
//! epoch 1 is projected once; for epoch 2 the projection is folded into the sums (the
//! plane basis 1, u, v is orthogonal on a square window), so each candidate costs one
//! pass over the window.

use super::image::{Image, keys_weights};

/// A plane-removed window of epoch 1 centred on a node.
pub(crate) struct Window {
    /// Half the side: the window spans `-hw..=hw` in both axes.
    pub hw: isize,
    /// The window's values minus their best-fitting plane, row-major.
    pub a: Vec<f64>,
    /// `|a|`.
    pub norm: f64,
    /// The raw window's mean, subtracted from epoch 2's samples before the sums (their
    /// heights are tens of metres; the dunes, decimetres).
    pub mean: f64,
    /// `sum(u^2)` over the window (the same for v).
    su2: f64,
    /// The RMS of `a`: the window's texture, in height units.
    pub texture: f64,
}

impl Window {
    /// The window of side `2 hw + 1` at pixel `(cx, cy)`; `None` where any of it is
    /// nodata or outside the grid.
    pub fn at(img: &Image, cx: isize, cy: isize, hw: isize) -> Option<Window> {
        let side = (2 * hw + 1) as usize;
        let n = (side * side) as f64;
        let mut a = Vec::with_capacity(side * side);
        for v in -hw..=hw {
            for u in -hw..=hw {
                let s = img.at(cx + u, cy + v);
                if s.is_nan() {
                    return None;
                }
                a.push(f64::from(s));
            }
        }
        let mean = a.iter().sum::<f64>() / n;
        let su2 = su2(hw);
        let (mut su, mut sv) = (0.0, 0.0);
        for (k, s) in a.iter_mut().enumerate() {
            *s -= mean;
            let (u, v) = uv(k, side, hw);
            su += *s * u;
            sv += *s * v;
        }
        let (bu, bv) = (su / su2, sv / su2);
        let mut nn = 0.0;
        for (k, s) in a.iter_mut().enumerate() {
            let (u, v) = uv(k, side, hw);
            *s -= bu * u + bv * v;
            nn += *s * *s;
        }
        Some(Window {
            hw,
            a,
            norm: nn.sqrt(),
            mean,
            su2,
            texture: (nn / n).sqrt(),
        })
    }

    fn side(&self) -> usize {
        (2 * self.hw + 1) as usize
    }

    /// The NCC against epoch 2's window centred at integer `(cx, cy)`; `None` where it
    /// touches nodata or the grid's edge.
    pub fn ncc_whole(&self, b: &Image, cx: isize, cy: isize) -> Option<f64> {
        let hw = self.hw;
        let mut s = Sums::default();
        let mut k = 0;
        for v in -hw..=hw {
            for u in -hw..=hw {
                let x = b.at(cx + u, cy + v);
                if x.is_nan() {
                    return None;
                }
                s.add(f64::from(x) - self.mean, self.a[k], u as f64, v as f64);
                k += 1;
            }
        }
        Some(self.finish(&s))
    }

    /// The NCC against epoch 2 sampled (Catmull-Rom) at the window's positions shifted
    /// to centre `(x, y)`; `None` where a sample's taps touch nodata or the grid's edge.
    pub fn ncc_at(&self, b: &Image, x: f64, y: f64, scratch: &mut Scratch) -> Option<f64> {
        let mut out = [None];
        self.ncc_block(b, &[x], &[y], |_, _| true, &mut out, scratch);
        out[0]
    }

    /// The NCCs at the centres `(xs[i], ys[j])` for which `want(i, j)`, into
    /// `out[j * xs.len() + i]` (the others are left as they are); `None` where a sample's
    /// taps touch nodata or the grid's edge.
    ///
    /// Every sample of a window shifted by `(x, y)` has the fractional part of `(x, y)`,
    /// so the bicubic is one horizontal pass per column of centres (over the rows all
    /// of its centres need) and one vertical pass per centre: the sums of
    /// [`Image::cubic`] in its order, with the taps' weights computed once per axis
    /// instead of once per sample.
    pub fn ncc_block(
        &self,
        b: &Image,
        xs: &[f64],
        ys: &[f64],
        want: impl Fn(usize, usize) -> bool,
        out: &mut [Option<f64>],
        scratch: &mut Scratch,
    ) {
        let hw = self.hw;
        let side = self.side();
        let nx = xs.len();
        // Per row of centres: the first tap row, the vertical weights.
        assert!(ys.len() <= 3, "a block is at most 3 rows of centres");
        let mut rows = [(0isize, [0.0f64; 4]); 3];
        for (r, &y) in rows.iter_mut().zip(ys) {
            let fy = libm::floor(y);
            *r = (fy as isize - 1 - hw, keys_weights(y - fy));
        }
        let wanted_rows = || (0..ys.len()).filter(|&j| (0..nx).any(|i| want(i, j)));
        let (Some(r0), Some(r1)) = (
            wanted_rows().map(|j| rows[j].0.max(0)).min(),
            wanted_rows()
                .map(|j| (rows[j].0 + side as isize + 3).min(b.h as isize))
                .max(),
        ) else {
            return;
        };
        for (i, &x) in xs.iter().enumerate() {
            if !(0..ys.len()).any(|j| want(i, j)) {
                continue;
            }
            let fx = libm::floor(x);
            let ix0 = fx as isize - 1 - hw;
            if ix0 < 0 || ix0 as usize + side + 3 > b.w || r1 <= r0 {
                for j in (0..ys.len()).filter(|&j| want(i, j)) {
                    out[j * nx + i] = None;
                }
                continue;
            }
            let wx = keys_weights(x - fx);
            let h = &mut scratch.h;
            h.clear();
            for r in r0..r1 {
                let row = &b.v[r as usize * b.w + ix0 as usize..][..side + 3];
                for u in 0..side {
                    let mut s = 0.0;
                    for t in 0..4 {
                        s += wx[t] * f64::from(row[u + t]);
                    }
                    h.push(s);
                }
            }
            for j in (0..ys.len()).filter(|&j| want(i, j)) {
                let (iy0, wy) = rows[j];
                if iy0 < 0 || iy0 as usize + side + 3 > b.h {
                    out[j * nx + i] = None;
                    continue;
                }
                let mut s = Sums::default();
                let mut k = 0;
                for q in 0..side {
                    let base = (iy0 - r0) as usize + q;
                    let v = (q as isize - hw) as f64;
                    for u in 0..side {
                        let mut val = 0.0;
                        for t in 0..4 {
                            val += wy[t] * h[(base + t) * side + u];
                        }
                        s.add(val - self.mean, self.a[k], (u as isize - hw) as f64, v);
                        k += 1;
                    }
                }
                // A nodata tap makes its samples NaN, and the sum of squares with them.
                out[j * nx + i] = (!s.bb.is_nan()).then(|| self.finish(&s));
            }
        }
    }

    /// One Gauss-Newton step of the least-squares match with an affine window: epoch 2
    /// is sampled at `(x, y) + (u, v) + m (u, v)` for window offset `(u, v)`, and the
    /// step `[dx, dy, m11, m12, m21, m22]` minimises `|P (a - b)|` to first order, P the
    /// plane removal (the two windows may differ by a plane, as the NCC allows). The
    /// affine part lets a window whose displacement varies across it (a stretching
    /// field) still give the displacement at its centre, where a translation would give
    /// a gradient-weighted mean over the window.
    #[allow(clippy::needless_range_loop)]
    pub fn least_squares_step(
        &self,
        b: &Image,
        x: f64,
        y: f64,
        m: [f64; 4],
        scratch: &mut Scratch,
    ) -> Option<[f64; 6]> {
        let hw = self.hw;
        let side = self.side();
        let n = (side * side) as f64;
        let rows = &mut scratch.rows;
        rows.clear();
        for v in -hw..=hw {
            for u in -hw..=hw {
                let (uf, vf) = (u as f64, v as f64);
                let px = x + uf + m[0] * uf + m[1] * vf;
                let py = y + vf + m[2] * uf + m[3] * vf;
                let [val, gx, gy] = b.cubic(px, py)?;
                let k = rows.len();
                rows.push((
                    [gx, gy, gx * uf, gx * vf, gy * uf, gy * vf],
                    self.a[k] - (val - self.mean),
                ));
            }
        }
        // Remove each Jacobian column's best plane; the residual needs none, as the
        // projected columns are orthogonal to the plane.
        let mut fit = [[0.0f64; 3]; 6];
        for (k, (j, _)) in rows.iter().enumerate() {
            let (u, v) = uv(k, side, hw);
            for c in 0..6 {
                fit[c][0] += j[c];
                fit[c][1] += j[c] * u;
                fit[c][2] += j[c] * v;
            }
        }
        for f in &mut fit {
            *f = [f[0] / n, f[1] / self.su2, f[2] / self.su2];
        }
        let mut h = [[0.0f64; 6]; 6];
        let mut g = [0.0f64; 6];
        for (k, (j, e)) in rows.iter().enumerate() {
            let (u, v) = uv(k, side, hw);
            let mut p = [0.0; 6];
            for c in 0..6 {
                p[c] = j[c] - fit[c][0] - fit[c][1] * u - fit[c][2] * v;
            }
            for r in 0..6 {
                g[r] += p[r] * e;
                for c in r..6 {
                    h[r][c] += p[r] * p[c];
                }
            }
        }
        for r in 0..6 {
            for c in 0..r {
                h[r][c] = h[c][r];
            }
        }
        solve6(h, g)
    }

    // NaN (an overflowed sum) must fail the tests too.
    #[allow(clippy::neg_cmp_op_on_partial_ord)]
    fn finish(&self, s: &Sums) -> f64 {
        let n = (self.side() * self.side()) as f64;
        let var = s.bb - s.b * s.b / n - (s.bu * s.bu + s.bv * s.bv) / self.su2;
        if !(var > 0.0) || !(self.norm > 0.0) {
            return 0.0;
        }
        (s.ab / (self.norm * var.sqrt())).clamp(-1.0, 1.0)
    }
}

/// Buffers a node's sub-pixel matching reuses from one candidate to the next, so that
/// the refinement allocates nothing per candidate.
#[derive(Default)]
pub(crate) struct Scratch {
    /// The horizontal pass of [`Window::ncc_block`], row-major, the window's width.
    h: Vec<f64>,
    /// The Jacobian rows and residuals of [`Window::least_squares_step`].
    rows: Vec<([f64; 6], f64)>,
}

/// The sums that make the NCC of a plane-removed `a` against `b` with `b`'s plane
/// removed: `a` is orthogonal to the plane, so `sum(a b)` needs no projection of `b`.
#[derive(Default)]
struct Sums {
    b: f64,
    bu: f64,
    bv: f64,
    bb: f64,
    ab: f64,
}

impl Sums {
    #[inline]
    fn add(&mut self, b: f64, a: f64, u: f64, v: f64) {
        self.b += b;
        self.bu += b * u;
        self.bv += b * v;
        self.bb += b * b;
        self.ab += a * b;
    }
}

/// The solution of `h x = g` by Gaussian elimination with partial pivoting; `None`
/// for a (nearly) singular `h`, as a window without texture in some direction gives.
// The indices are the matrix's: row and column loops read as the textbook does, and a
// NaN pivot must fail the test.
#[allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord)]
fn solve6(mut h: [[f64; 6]; 6], mut g: [f64; 6]) -> Option<[f64; 6]> {
    let scale = (0..6).map(|i| h[i][i].abs()).fold(0.0, f64::max);
    if !(scale > 0.0) {
        return None;
    }
    for col in 0..6 {
        let piv = (col..6)
            .max_by(|&a, &b| h[a][col].abs().total_cmp(&h[b][col].abs()))
            .expect("rows remain");
        if !(h[piv][col].abs() > 1e-12 * scale) {
            return None;
        }
        h.swap(col, piv);
        g.swap(col, piv);
        for r in col + 1..6 {
            let f = h[r][col] / h[col][col];
            for c in col..6 {
                h[r][c] -= f * h[col][c];
            }
            g[r] -= f * g[col];
        }
    }
    let mut x = [0.0; 6];
    for r in (0..6).rev() {
        let mut s = g[r];
        for c in r + 1..6 {
            s -= h[r][c] * x[c];
        }
        x[r] = s / h[r][r];
    }
    Some(x)
}

/// `sum(u^2)` for `u` in `-hw..=hw`, over the square window.
fn su2(hw: isize) -> f64 {
    let side = (2 * hw + 1) as f64;
    let s: f64 = (-hw..=hw).map(|u| (u * u) as f64).sum();
    s * side
}

#[inline]
fn uv(k: usize, side: usize, hw: isize) -> (f64, f64) {
    ((k % side) as f64 - hw as f64, (k / side) as f64 - hw as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn image(w: usize, h: usize, f: impl Fn(f64, f64) -> f64) -> Image {
        let mut v = Vec::new();
        for y in 0..h {
            for x in 0..w {
                v.push(f(x as f64, y as f64) as f32);
            }
        }
        Image { w, h, v }
    }

    fn bumps(x: f64, y: f64) -> f64 {
        libm::sin(0.7 * x) * libm::cos(0.45 * y) + 0.3 * libm::sin(0.3 * x + 0.9 * y)
    }

    #[test]
    fn a_plane_added_to_epoch_two_leaves_the_correlation_at_one() {
        let a = image(40, 40, bumps);
        let b = image(40, 40, |x, y| bumps(x, y) + 30.0 + 0.2 * x - 0.1 * y);
        let w = Window::at(&a, 20, 20, 7).unwrap();
        let c = w.ncc_whole(&b, 20, 20).unwrap();
        assert!((c - 1.0).abs() < 1e-9, "{c}");
        assert!(w.ncc_whole(&b, 22, 20).unwrap() < 0.9);
    }

    #[test]
    fn affine_least_squares_finds_the_centre_shift_of_a_stretched_window() {
        let a = image(60, 60, bumps);
        // Epoch 2 stretched by 3% in x about column 10: at column 30 the shift is 0.6.
        let b = image(60, 60, |x, y| bumps(10.0 + (x - 10.0) / 1.03, y));
        let w = Window::at(&a, 30, 30, 7).unwrap();
        let (mut x, mut y, mut m) = (30.6, 30.0, [0.0; 4]);
        for _ in 0..8 {
            let s = w.least_squares_step(&b, x, y, m, &mut Scratch::default()).unwrap();
            x += s[0];
            y += s[1];
            for i in 0..4 {
                m[i] += s[2 + i];
            }
        }
        assert!(
            (x - 30.6).abs() < 0.005 && (y - 30.0).abs() < 0.005,
            "{x} {y}"
        );
        assert!((m[0] - 0.03).abs() < 0.002, "{m:?}");
    }

    #[test]
    fn least_squares_finds_a_sub_pixel_shift() {
        let a = image(40, 40, bumps);
        let b = image(40, 40, |x, y| bumps(x - 0.37, y + 0.21));
        let w = Window::at(&a, 20, 20, 7).unwrap();
        let (mut x, mut y, mut m) = (20.0, 20.0, [0.0; 4]);
        for _ in 0..6 {
            let s = w.least_squares_step(&b, x, y, m, &mut Scratch::default()).unwrap();
            x += s[0];
            y += s[1];
            for i in 0..4 {
                m[i] += s[2 + i];
            }
        }
        assert!(m.iter().all(|v| v.abs() < 1e-3), "{m:?}");
        assert!(
            (x - 20.37).abs() < 0.01 && (y - 19.79).abs() < 0.01,
            "{x} {y}"
        );
    }
}
