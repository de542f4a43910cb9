//! Normalised cross-correlation of a plane-removed window of epoch 1 against epoch 2,
//! at whole-pixel offsets (the cost volume) and at sub-pixel ones (the refinement), and
//! the least-squares step that ends the refinement.
//!
//! Why plane-removed: a seabed window is dominated by its mean depth and its regional
//! slope, which both epochs share and which say nothing about where the dunes moved;
//! removing the best-fitting plane leaves the dune shapes to be matched. The window of
//! epoch 1 is projected once; for epoch 2 the projection is folded into the sums (the
//! plane basis 1, u, v is orthogonal on a square window).
//!
//! Why the sums are split as they are: at whole-pixel offsets, epoch 2's sums (`b`,
//! `u b`, `v b`, `b^2`) over a window depend on the window's position only, and the
//! candidates of neighbouring nodes overlap, so they are computed once per level for
//! every position ([`BoxSums`]) and a candidate sums only the cross term `a b`. At
//! sub-pixel offsets every sample of a shifted window has the same fractional part, so
//! the bicubic interpolation is separable into passes shared by the candidates of a
//! climb ([`Window::ncc_block`]). The least-squares step's normal equations are
//! accumulated in one pass from raw sums, the plane removal being a projection.

mod masked;

use rayon::prelude::*;

use super::image::{Image, floor, keys_weights};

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
    /// `sum(a)`: zero but for rounding, kept so that `sum(a b)` can be taken on the raw
    /// heights of epoch 2.
    sa: f64,
    /// The RMS of `a`: the window's texture, in height units.
    pub texture: f64,
    /// The raw values minus `mean`, NaN at the holes: what a masked match refits its
    /// plane to.
    centred: Vec<f64>,
    /// Whether some of the window's cells are nodata (then every match is masked).
    holes: bool,
    /// The fewest cells valid in both epochs a match is scored on; the window's full
    /// count turns masking off.
    min_count: usize,
}

impl Window {
    /// The window of side `2 hw + 1` at pixel `(cx, cy)`, its matches scored on at
    /// least `min_count` cells valid in both epochs; `None` where fewer of its own cells
    /// are valid (outside the grid counts as nodata). With `min_count` the window's
    /// full count, any nodata cell refuses the window, and a full window is the same
    /// whatever `min_count`.
    pub fn at(img: &Image, cx: isize, cy: isize, hw: isize, min_count: usize) -> Option<Window> {
        let side = (2 * hw + 1) as usize;
        let n = (side * side) as f64;
        let mut a = Vec::with_capacity(side * side);
        let mut holes = 0;
        for v in -hw..=hw {
            for u in -hw..=hw {
                let s = img.at(cx + u, cy + v);
                holes += usize::from(s.is_nan());
                a.push(f64::from(s));
            }
        }
        let su2 = su2(hw);
        if holes > 0 {
            if side * side - holes < min_count {
                return None;
            }
            let (mean, a, count) = masked::plane_removed(&a, hw);
            let nn: f64 = a.iter().map(|s| s * s).sum();
            let centred = (0..side * side)
                .map(|k| {
                    let (u, v) = ((k % side) as isize - hw, (k / side) as isize - hw);
                    f64::from(img.at(cx + u, cy + v)) - mean
                })
                .collect();
            return Some(Window {
                hw,
                sa: a.iter().sum(),
                norm: nn.sqrt(),
                texture: (nn / count as f64).sqrt(),
                a,
                mean,
                su2,
                centred,
                holes: true,
                min_count,
            });
        }
        let mean = a.iter().sum::<f64>() / n;
        let centred = a.iter().map(|s| s - mean).collect();
        let (mut su, mut sv) = (0.0, 0.0);
        for (k, s) in a.iter_mut().enumerate() {
            *s -= mean;
            let (u, v) = uv(k, side, hw);
            su += *s * u;
            sv += *s * v;
        }
        let (bu, bv) = (su / su2, sv / su2);
        let (mut nn, mut sa) = (0.0, 0.0);
        for (k, s) in a.iter_mut().enumerate() {
            let (u, v) = uv(k, side, hw);
            *s -= bu * u + bv * v;
            nn += *s * *s;
            sa += *s;
        }
        Some(Window {
            hw,
            a,
            norm: nn.sqrt(),
            mean,
            su2,
            sa,
            texture: (nn / n).sqrt(),
            centred,
            holes: false,
            min_count: min_count.min(side * side),
        })
    }

    /// Whether matches may be scored on part of the window.
    fn masking(&self) -> bool {
        self.min_count < self.side() * self.side()
    }

    fn side(&self) -> usize {
        (2 * self.hw + 1) as usize
    }

    /// The NCC against epoch 2's window centred at integer `(cx, cy)`; `None` where it
    /// touches nodata or the grid's edge. `boxes` holds epoch 2's window sums, so only
    /// the cross term is summed here.
    pub fn ncc_whole(&self, b: &Image, boxes: &BoxSums, cx: isize, cy: isize) -> Option<f64> {
        if self.holes {
            return self.masked_whole(b, cx, cy);
        }
        match self.full_whole(b, boxes, cx, cy) {
            None if self.masking() => self.masked_whole(b, cx, cy),
            found => found,
        }
    }

    /// [`Window::ncc_whole`] of a full window against a full one, from the box sums.
    fn full_whole(&self, b: &Image, boxes: &BoxSums, cx: isize, cy: isize) -> Option<f64> {
        let hw = self.hw;
        let side = self.side();
        let (x0, y0) = (cx - hw, cy - hw);
        if x0 < 0 || y0 < 0 || x0 as usize + side > b.w || y0 as usize + side > b.h {
            return None;
        }
        let i = cy as usize * b.w + cx as usize;
        let bb = boxes.s2[i];
        // A nodata sample makes the window's sum of squares NaN.
        if bb.is_nan() {
            return None;
        }
        let mut ab = 0.0;
        for (v, ar) in self.a.chunks_exact(side).enumerate() {
            let row = &b.v[(y0 as usize + v) * b.w + x0 as usize..][..side];
            ab += dot(ar, row);
        }
        // As `sum(a (b - mean))`, the form the interpolated windows use.
        Some(self.finish_var(ab - self.mean * self.sa, boxes.var(i)))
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
        let nx = xs.len();
        if !self.holes {
            self.full_block(b, xs, ys, &want, out, scratch);
            if !self.masking() {
                return;
            }
        }
        // A window with holes, or centres whose samples reach one: masked, one by one.
        for (j, &y) in ys.iter().enumerate() {
            for (i, &x) in xs.iter().enumerate() {
                if want(i, j) && (self.holes || out[j * nx + i].is_none()) {
                    out[j * nx + i] = self.masked_at(b, x, y);
                }
            }
        }
    }

    /// [`Window::ncc_block`] of a full window, every sample's taps data.
    fn full_block(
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
            let fy = floor(y);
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
            let fx = floor(x);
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
            let taps = &mut scratch.taps;
            for r in r0..r1 {
                let row = &b.v[r as usize * b.w + ix0 as usize..][..side + 3];
                taps.clear();
                taps.extend(row.iter().map(|&v| f64::from(v)));
                for u in 0..side {
                    h.push(
                        wx[0] * taps[u]
                            + wx[1] * taps[u + 1]
                            + wx[2] * taps[u + 2]
                            + wx[3] * taps[u + 3],
                    );
                }
            }
            for j in (0..ys.len()).filter(|&j| want(i, j)) {
                let (iy0, wy) = rows[j];
                if iy0 < 0 || iy0 as usize + side + 3 > b.h {
                    out[j * nx + i] = None;
                    continue;
                }
                let mut s = Sums::default();
                let vals = &mut scratch.row;
                vals.resize(side, 0.0);
                for (q, ar) in self.a.chunks_exact(side).enumerate() {
                    let base = (iy0 - r0) as usize + q;
                    let rows = &h[base * side..(base + 4) * side];
                    let (h0, h1, h2, h3) = (
                        &rows[..side],
                        &rows[side..2 * side],
                        &rows[2 * side..3 * side],
                        &rows[3 * side..],
                    );
                    for u in 0..side {
                        vals[u] = (wy[0] * h0[u] + wy[1] * h1[u] + wy[2] * h2[u]) + wy[3] * h3[u]
                            - self.mean;
                    }
                    let r = row_sums(ar, vals, hw as f64);
                    let v = (q as isize - hw) as f64;
                    s.b += r[0];
                    s.bu += r[1];
                    s.bv += v * r[0];
                    s.bb += r[2];
                    s.ab += r[3];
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
    pub fn least_squares_step(&self, b: &Image, x: f64, y: f64, m: [f64; 4]) -> Option<LsStep> {
        if self.holes {
            return self.masked_least_squares_step(b, x, y, m);
        }
        match self.full_least_squares_step(b, x, y, m) {
            None if self.masking() => self.masked_least_squares_step(b, x, y, m),
            found => found,
        }
    }

    /// [`Window::least_squares_step`] of a full window, every sample's taps data.
    #[allow(clippy::needless_range_loop)]
    fn full_least_squares_step(&self, b: &Image, x: f64, y: f64, m: [f64; 4]) -> Option<LsStep> {
        let hw = self.hw;
        let side = self.side();
        let n = (side * side) as f64;
        // One pass: the normal equations of the plane-removed Jacobian columns follow
        // from the raw sums, `P` being a projection (`sum(p_r p_c) = sum(j_r j_c)` less
        // the columns' plane fits; `sum(p_r e) = sum(j_r e)` less the fits against the
        // residual's), so no row is stored and read again. Every column is a gradient
        // component times 1, u or v, so every sum is one of a few quantities (the
        // gradient, its products, its products with the residual) times `u^p v^q`:
        // those are summed along each row in powers of u, then down the rows in
        // powers of v.
        let mut tg = [[[0.0f64; 3]; 3]; 2];
        let mut tp = [[[0.0f64; 3]; 3]; 3];
        let mut tq = [[[0.0f64; 2]; 2]; 2];
        let mut te = [[0.0f64; 2]; 2];
        let mut ee = 0.0f64;
        let mut rough = [0.0f64; 2];
        let mut k = 0;
        for v in -hw..=hw {
            let vf = v as f64;
            let mut prev = None;
            let mut rg = [[0.0f64; 3]; 2];
            let mut rp = [[0.0f64; 3]; 3];
            let mut rq = [[0.0f64; 2]; 2];
            let mut re = [0.0f64; 2];
            for u in -hw..=hw {
                let uf = u as f64;
                let u2 = uf * uf;
                let px = x + uf + m[0] * uf + m[1] * vf;
                let py = y + vf + m[2] * uf + m[3] * vf;
                let [val, gx, gy] = b.cubic(px, py)?;
                let e = self.a[k] - (val - self.mean);
                k += 1;
                if let Some(p) = prev.replace(e) {
                    rough[0] += (e - p) * (e - p);
                    rough[1] += 1.0;
                }
                let gr = [gx, gy];
                let pr = [gx * gx, gx * gy, gy * gy];
                let qr = [gx * e, gy * e];
                for c in 0..2 {
                    rg[c][0] += gr[c];
                    rg[c][1] += gr[c] * uf;
                    rg[c][2] += gr[c] * u2;
                    rq[c][0] += qr[c];
                    rq[c][1] += qr[c] * uf;
                }
                for c in 0..3 {
                    rp[c][0] += pr[c];
                    rp[c][1] += pr[c] * uf;
                    rp[c][2] += pr[c] * u2;
                }
                re[0] += e;
                ee += e * e;
                re[1] += e * uf;
            }
            let vq = [1.0, vf, vf * vf];
            for p in 0..3 {
                for q in 0..3 - p {
                    for c in 0..2 {
                        tg[c][p][q] += rg[c][p] * vq[q];
                    }
                    for c in 0..3 {
                        tp[c][p][q] += rp[c][p] * vq[q];
                    }
                }
            }
            for p in 0..2 {
                for q in 0..2 - p {
                    for c in 0..2 {
                        tq[c][p][q] += rq[c][p] * vq[q];
                    }
                    te[p][q] += re[p] * vq[q];
                }
            }
        }
        // Column r of the Jacobian: gradient component COLS[r].0 times u^p v^q with
        // [p, q] = COLS[r].1; the plane basis 1, u, v as powers.
        const COLS: [(usize, [usize; 2]); 6] = [
            (0, [0, 0]),
            (1, [0, 0]),
            (0, [1, 0]),
            (0, [0, 1]),
            (1, [1, 0]),
            (1, [0, 1]),
        ];
        const BASIS: [[usize; 2]; 3] = [[0, 0], [1, 0], [0, 1]];
        let sj: [[f64; 3]; 6] = std::array::from_fn(|r| {
            let (c, [p, q]) = COLS[r];
            std::array::from_fn(|t| tg[c][p + BASIS[t][0]][q + BASIS[t][1]])
        });
        let je: [f64; 6] = std::array::from_fn(|r| {
            let (c, [p, q]) = COLS[r];
            tq[c][p][q]
        });
        let se: [f64; 3] = std::array::from_fn(|t| te[BASIS[t][0]][BASIS[t][1]]);
        let jj = |r: usize, c: usize| {
            let ((cr, [pr, qr]), (cc, [pc, qc])) = (COLS[r], COLS[c]);
            tp[cr + cc][pr + pc][qr + qc]
        };
        let fit =
            |s: &[f64; 3], t: &[f64; 3]| s[0] * t[0] / n + (s[1] * t[1] + s[2] * t[2]) / self.su2;
        let mut h = [[0.0f64; 6]; 6];
        let mut g = [0.0f64; 6];
        for r in 0..6 {
            g[r] = je[r] - fit(&sj[r], &se);
            for c in r..6 {
                h[r][c] = jj(r, c) - fit(&sj[r], &sj[c]);
                h[c][r] = h[r][c];
            }
        }
        let basis = [n, 0.0, 0.0, self.su2, 0.0, self.su2];
        LsStep::of(h, g, ee - fit(&se, &se), side * side, basis, rough)
    }

    /// The covariance `[xx, xy, yy]` (px^2) of the match at `(x, y)` with affine part
    /// `m`: the residual variance of the least-squares match there times the
    /// translation block of its inverse normal matrix. `None` where the step has no
    /// solution or no degrees of freedom.
    pub fn covariance(&self, b: &Image, x: f64, y: f64, m: [f64; 4]) -> Option<[f64; 3]> {
        let step = self.least_squares_step(b, x, y, m)?;
        step.covariance(x - floor(x), y - floor(y))
    }

    fn finish(&self, s: &Sums) -> f64 {
        let n = (self.side() * self.side()) as f64;
        let var = s.bb - s.b * s.b / n - (s.bu * s.bu + s.bv * s.bv) / self.su2;
        self.finish_var(s.ab, var)
    }

    /// The NCC from the cross term and epoch 2's plane-removed sum of squares `var`.
    // NaN (an overflowed sum) must fail the tests too.
    #[allow(clippy::neg_cmp_op_on_partial_ord)]
    fn finish_var(&self, ab: f64, var: f64) -> f64 {
        if !(var > 0.0) || !(self.norm > 0.0) {
            return 0.0;
        }
        (ab / (self.norm * var.sqrt())).clamp(-1.0, 1.0)
    }
}

/// One Gauss-Newton step of the least-squares match ([`Window::least_squares_step`])
/// and what it says of the match's precision.
pub(crate) struct LsStep {
    /// `[dx, dy, m11, m12, m21, m22]`.
    pub delta: [f64; 6],
    /// The normal matrix `J^T P J` (the curvature of the residual at the match).
    normal: [[f64; 6]; 6],
    /// `|P e|^2` after the step, to first order.
    residual: f64,
    /// The cells the sums ran over.
    count: usize,
    /// `[n, Σu, Σv, Σuu, Σuv, Σvv]` over those cells.
    basis: [f64; 6],
    /// The sum of the squared differences of the residuals of cells side by side in a
    /// row, and how many pairs: the residual's white part (see
    /// [`LsStep::covariance`]).
    rough: [f64; 2],
}

impl LsStep {
    /// The step solving `h delta = g`, with `|P e|^2 = e2` before it.
    fn of(
        h: [[f64; 6]; 6],
        g: [f64; 6],
        e2: f64,
        count: usize,
        basis: [f64; 6],
        rough: [f64; 2],
    ) -> Option<LsStep> {
        let delta = crate::numeric::solve6(h, g)?;
        let gain: f64 = g.iter().zip(&delta).map(|(g, d)| g * d).sum();
        Some(LsStep {
            delta,
            normal: h,
            residual: (e2 - gain).max(0.0),
            count,
            basis,
            rough,
        })
    }

    /// `[xx, xy, yy]` for a match at the fractional position `(tx, ty)`: the residual
    /// variance per degree of freedom (the cells less the 6 parameters and the 3 of
    /// the plane) times the translation block of the inverse normal matrix, the
    /// classical precision of a least-squares match, with one correction.
    ///
    /// Why the correction: the normal matrix is built from epoch 2's gradients, and
    /// those carry its noise. Along a direction the seabed does not pin (straight
    /// crests) the true gradients vanish, but the noise's do not, so the matrix alone
    /// claims about 1/sqrt(cells) px whatever the noise: on rippled crests with 1 cm of
    /// noise, 0.05 px where the matches spread over 0.5. The noise's expected share of
    /// the matrix (its variance, from the residual, times what the interpolation's
    /// derivative weights make of it) is taken out first; a direction left with no
    /// curvature has no precision (an infinite deviation, stored as 1e12 px^2).
    pub fn covariance(&self, tx: f64, ty: f64) -> Option<[f64; 3]> {
        let dof = self.count.checked_sub(9).filter(|&d| d > 0)? as f64;
        let s2 = self.residual / dof;
        let (wx, gx) = super::image::keys(tx);
        let (wy, gy) = super::image::keys(ty);
        let sum = |a: &[f64; 4], b: &[f64; 4]| a.iter().zip(b).map(|(a, b)| a * b).sum::<f64>();
        let interp = sum(&wx, &wx) * sum(&wy, &wy);
        // Epoch 2's noise variance: the residual holds both epochs' (taken alike), the
        // second's through the interpolation. Only its white part makes noisy
        // gradients, and a white residual's neighbours differ by twice its variance,
        // where a smooth misfit (a motion that is not quite affine over the window)
        // hardly differs: the residual's roughness measures the noise, its size alone
        // would take the misfit for noise and take curvature that is there away.
        let white = match self.rough {
            [sum, pairs] if pairs > 0.0 => (0.5 * sum / pairs).min(s2),
            _ => s2,
        };
        let noise = white / (1.0 + interp);
        // The noise's variance in the gradient components, per cell.
        let g = [
            [sum(&gx, &gx) * sum(&wy, &wy), sum(&gx, &wx) * sum(&wy, &gy)],
            [sum(&gx, &wx) * sum(&wy, &gy), sum(&wx, &wx) * sum(&gy, &gy)],
        ];
        // The noise's share is taken out of the translation's block of the normal
        // matrix (columns: the gradient components times 1). The affine columns are
        // left alone, so that their block stays positive definite: the translation
        // block of the inverse is then the inverse of a Schur complement whose signs
        // it shares, and a direction the correction leaves without curvature shows as
        // a non-positive eigenvalue there. (Corrected too, the affine block can turn
        // indefinite and its inverse hide that.)
        let n = self.basis[0];
        // The plane removal takes its share of the noise columns too. A sum of n
        // squared noise gradients strays from its expectation by about sqrt(2 / n) of
        // it, so three of those are taken out as well: a direction is pinned only by
        // curvature that stands out of what the noise alone could give.
        let kept = (n - 3.0).max(0.0) / n * (1.0 + 3.0 * (2.0 / n.max(1.0)).sqrt());
        let mut h = self.normal;
        for r in 0..2 {
            for c in 0..2 {
                h[r][c] -= noise * kept * g[r][c] * n;
            }
        }
        let c0 = crate::numeric::solve6(h, [1.0, 0.0, 0.0, 0.0, 0.0, 0.0])?;
        let c1 = crate::numeric::solve6(h, [0.0, 1.0, 0.0, 0.0, 0.0, 0.0])?;
        let [a, b, c] = [c0[0], 0.5 * (c0[1] + c1[0]), c1[1]];
        if ![a, b, c].iter().all(|v| v.is_finite()) {
            return None;
        }
        let (k1, k2, theta) = super::precision::eigen([a, b, c]);
        let fix = |k: f64| if k > 0.0 { (s2 * k).min(1e12) } else { 1e12 };
        Some(super::precision::compose(fix(k1), fix(k2), theta))
    }
}

/// Buffers a node's sub-pixel matching reuses from one candidate to the next, so that
/// the refinement allocates nothing per candidate.
#[derive(Default)]
pub(crate) struct Scratch {
    /// The horizontal pass of [`Window::ncc_block`], row-major, the window's width.
    h: Vec<f64>,
    /// One row of its vertical pass.
    row: Vec<f64>,
    /// One row of epoch 2's taps, as f64.
    taps: Vec<f64>,
}

/// Epoch 2's sums over the window centred on each pixel, for the whole-pixel NCC:
/// every candidate of every node reads them instead of summing its window again. The
/// heights are taken relative to one offset (their mean), so that the sums of
/// squares keep their precision; `NaN` where the window touches nodata, unset (NaN)
/// where it leaves the grid.
pub(crate) struct BoxSums {
    /// `sum(b)`, `sum(u b)`, `sum(v b)`, `sum(b^2)` with `b` relative to `offset`.
    s0: Vec<f64>,
    su: Vec<f64>,
    sv: Vec<f64>,
    s2: Vec<f64>,
    n: f64,
    su2: f64,
}

impl BoxSums {
    /// The sums of `img` over windows of side `2 hw + 1`: a pass along the rows and one
    /// down the columns, each output summed on its own (no running sum carries
    /// rounding from one pixel to the next).
    pub fn of(img: &Image, hw: isize) -> BoxSums {
        let (w, h) = (img.w, img.h);
        let side = (2 * hw + 1) as usize;
        let finite: Vec<f64> = img
            .v
            .iter()
            .filter(|v| !v.is_nan())
            .map(|&v| f64::from(v))
            .collect();
        let offset = if finite.is_empty() {
            0.0
        } else {
            finite.iter().sum::<f64>() / finite.len() as f64
        };
        // Along the rows: [sum(b), sum(u b), sum(b^2)] centred on each column.
        let rows: Vec<[f64; 3]> = img
            .v
            .par_chunks(w)
            .flat_map_iter(|row| {
                (0..w).map(move |x| {
                    if x < hw as usize || x + hw as usize >= w {
                        return [f64::NAN; 3];
                    }
                    let mut s = [0.0; 3];
                    for (u, &v) in row[x - hw as usize..][..side].iter().enumerate() {
                        let d = f64::from(v) - offset;
                        let uf = (u as isize - hw) as f64;
                        s[0] += d;
                        s[1] += uf * d;
                        s[2] += d * d;
                    }
                    s
                })
            })
            .collect();
        let cols: Vec<[f64; 4]> = (0..h)
            .into_par_iter()
            .flat_map_iter(|y| {
                let rows = &rows;
                (0..w).map(move |x| {
                    if y < hw as usize || y + hw as usize >= h {
                        return [f64::NAN; 4];
                    }
                    let mut s = [0.0; 4];
                    for v in 0..side {
                        let r = rows[(y - hw as usize + v) * w + x];
                        let vf = (v as isize - hw) as f64;
                        s[0] += r[0];
                        s[1] += r[1];
                        s[2] += vf * r[0];
                        s[3] += r[2];
                    }
                    s
                })
            })
            .collect();
        BoxSums {
            s0: cols.iter().map(|c| c[0]).collect(),
            su: cols.iter().map(|c| c[1]).collect(),
            sv: cols.iter().map(|c| c[2]).collect(),
            s2: cols.iter().map(|c| c[3]).collect(),
            n: (side * side) as f64,
            su2: su2(hw),
        }
    }

    /// The plane-removed sum of squares of the window centred on pixel `i`.
    fn var(&self, i: usize) -> f64 {
        let (b, bu, bv) = (self.s0[i], self.su[i], self.sv[i]);
        self.s2[i] - b * b / self.n - (bu * bu + bv * bv) / self.su2
    }
}

/// `sum(a b)` over one row, in four interleaved partial sums (a fixed order, whatever
/// the row's length) so that the additions need not wait on each other.
#[inline]
fn dot(a: &[f64], b: &[f32]) -> f64 {
    let mut acc = [0.0f64; 4];
    let (ac, bc) = (a.chunks_exact(4), b.chunks_exact(4));
    let (ar, br) = (ac.remainder(), bc.remainder());
    for (a, b) in ac.zip(bc) {
        for k in 0..4 {
            acc[k] += a[k] * f64::from(b[k]);
        }
    }
    for (k, (a, b)) in ar.iter().zip(br).enumerate() {
        acc[k] += a * f64::from(*b);
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3])
}

/// `[sum(d), sum(u d), sum(d^2), sum(a d)]` over one row of the window (`u` the
/// column offset, `-hw..=hw`), in four interleaved partial sums (a fixed order) so that the
/// additions need not wait on each other.
#[inline]
fn row_sums(a: &[f64], d: &[f64], hw: f64) -> [f64; 4] {
    let mut acc = [[0.0f64; 4]; 4];
    let n = a.len().min(d.len());
    let (a, d) = (&a[..n], &d[..n]);
    let u = |c: usize| c as f64 - hw;
    let full = n / 4 * 4;
    for c in (0..full).step_by(4) {
        for k in 0..4 {
            let x = d[c + k];
            acc[0][k] += x;
            acc[1][k] += u(c + k) * x;
            acc[2][k] += x * x;
            acc[3][k] += a[c + k] * x;
        }
    }
    for (k, c) in (full..n).enumerate() {
        let x = d[c];
        acc[0][k] += x;
        acc[1][k] += u(c) * x;
        acc[2][k] += x * x;
        acc[3][k] += a[c] * x;
    }
    acc.map(|s| (s[0] + s[1]) + (s[2] + s[3]))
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

    /// The cell count of a window of half side 7: no masking.
    const FULL: usize = 225;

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
        let w = Window::at(&a, 20, 20, 7, FULL).unwrap();
        let boxes = BoxSums::of(&b, 7);
        let c = w.ncc_whole(&b, &boxes, 20, 20).unwrap();
        assert!((c - 1.0).abs() < 1e-9, "{c}");
        assert!(w.ncc_whole(&b, &boxes, 22, 20).unwrap() < 0.9);
    }

    #[test]
    fn straight_crests_leave_the_match_free_along_them_and_texture_pins_it() {
        // Crests along the diagonal (the height depends on x + y only), with a little
        // noise in each epoch: the covariance's major axis lies along the crests and is
        // orders of magnitude longer than its minor one, across them; the same profile
        // with texture across the diagonal pins both.
        let noise = |x: f64, y: f64, e: f64| 0.01 * libm::sin(12.9898 * x + 78.233 * y + e);
        let crest = |x: f64, y: f64| libm::sin(0.3 * (x + y)) + 0.4 * libm::sin(0.11 * (x + y));
        let textured = |x: f64, y: f64| crest(x, y) + 0.5 * libm::sin(0.4 * (x - y));
        let ellipse = |f: &dyn Fn(f64, f64) -> f64| {
            let a = image(60, 60, |x, y| f(x, y) + noise(x, y, 0.0));
            let b = image(60, 60, |x, y| f(x, y) + noise(x, y, 1.7));
            let w = Window::at(&a, 30, 30, 7, FULL).unwrap();
            let cov = w.covariance(&b, 30.0, 30.0, [0.0; 4]).unwrap();
            crate::correlate::precision::Ellipse::of(cov)
        };
        let flat = ellipse(&crest);
        assert!(flat.major > 100.0 * flat.minor, "{flat:?}");
        // The minor axis is across the crests, (1, 1) / sqrt 2.
        let r = std::f64::consts::FRAC_1_SQRT_2;
        assert!((flat.normal[0] - r).abs() < 0.05 && (flat.normal[1] - r).abs() < 0.05);
        let pinned = ellipse(&textured);
        assert!(
            pinned.major < 0.05 && pinned.major < 3.0 * pinned.minor,
            "{pinned:?}"
        );
        // The noise sets the scale: ten times the noise, ten times the deviations.
        let a = image(60, 60, |x, y| textured(x, y) + 10.0 * noise(x, y, 0.0));
        let b = image(60, 60, |x, y| textured(x, y) + 10.0 * noise(x, y, 1.7));
        let w = Window::at(&a, 30, 30, 7, FULL).unwrap();
        let loud = crate::correlate::precision::Ellipse::of(
            w.covariance(&b, 30.0, 30.0, [0.0; 4]).unwrap(),
        );
        assert!(
            (loud.minor / pinned.minor - 10.0).abs() < 2.0,
            "{loud:?} {pinned:?}"
        );
    }

    /// The NCC of `w` against `b` sampled at `(x + u, y + v)` by `sample`, summed
    /// directly: the plane-removed correlation the fast paths must reproduce.
    fn direct_ncc(w: &Window, sample: impl Fn(isize, isize) -> Option<f64>) -> Option<f64> {
        let hw = w.hw;
        let mut s = Sums::default();
        let mut k = 0;
        for v in -hw..=hw {
            for u in -hw..=hw {
                let d = sample(u, v)? - w.mean;
                let (uf, vf) = (u as f64, v as f64);
                s.b += d;
                s.bu += d * uf;
                s.bv += d * vf;
                s.bb += d * d;
                s.ab += w.a[k] * d;
                k += 1;
            }
        }
        Some(w.finish(&s))
    }

    #[test]
    fn window_sums_give_the_nccs_of_windows_summed_one_by_one() {
        let a = image(40, 40, bumps);
        let mut b = image(40, 40, |x, y| bumps(x - 1.0, y + 2.0) + 300.0 + 0.3 * x);
        b.v[5 * 40 + 30] = f32::NAN;
        let boxes = BoxSums::of(&b, 7);
        let w = Window::at(&a, 20, 20, 7, FULL).unwrap();
        for (cx, cy) in [
            (20, 20),
            (21, 18),
            (17, 23),
            (28, 12),
            (7, 7),
            (6, 20),
            (33, 33),
        ] {
            let fast = w.ncc_whole(&b, &boxes, cx, cy);
            let direct = direct_ncc(&w, |u, v| {
                Some(f64::from(b.at(cx + u, cy + v))).filter(|s| !s.is_nan())
            });
            match (fast, direct) {
                (Some(f), Some(d)) => assert!((f - d).abs() < 1e-9, "{cx},{cy}: {f} {d}"),
                (f, d) => assert_eq!(f.is_some(), d.is_some(), "{cx},{cy}"),
            }
        }
        // The hole at (30, 5) and the grid's edge.
        assert!(w.ncc_whole(&b, &boxes, 28, 12).is_none());
        assert!(w.ncc_whole(&b, &boxes, 6, 20).is_none());
        assert!(w.ncc_whole(&b, &boxes, 21, 18).is_some());
    }

    #[test]
    fn a_block_of_shifted_windows_gives_the_nccs_of_windows_sampled_one_by_one() {
        let a = image(40, 40, bumps);
        let mut b = image(40, 40, |x, y| bumps(x - 0.37, y + 0.21) + 50.0);
        b.v[34 * 40 + 12] = f32::NAN;
        let w = Window::at(&a, 20, 20, 7, FULL).unwrap();
        let mut scratch = Scratch::default();
        for (x, y, s) in [(20.0, 20.0, 0.5), (20.35, 19.8, 0.05), (11.2, 24.9, 0.25)] {
            let xs = [x - s, x, x + s];
            let ys = [y - s, y, y + s];
            let want = |i: usize, j: usize| (i + j) % 4 != 1;
            let mut out = [Some(f64::NAN); 9];
            w.ncc_block(&b, &xs, &ys, want, &mut out, &mut scratch);
            for j in 0..3 {
                for i in 0..3 {
                    let got = out[j * 3 + i];
                    if !want(i, j) {
                        assert!(got.unwrap().is_nan(), "untouched");
                        continue;
                    }
                    let direct = direct_ncc(&w, |u, v| {
                        b.cubic(xs[i] + u as f64, ys[j] + v as f64).map(|c| c[0])
                    });
                    match (got, direct) {
                        (Some(g), Some(d)) => assert!((g - d).abs() < 1e-9, "{x},{y}: {g} {d}"),
                        (g, d) => assert_eq!(g.is_some(), d.is_some(), "{x},{y} {i} {j}"),
                    }
                }
            }
        }
        // Windows whose taps reach the hole at (12, 34) or the edge have none.
        assert!(w.ncc_at(&b, 11.2, 28.9, &mut scratch).is_none());
        assert!(w.ncc_at(&b, 7.5, 20.0, &mut scratch).is_none());
        assert!(w.ncc_at(&b, 8.0, 20.0, &mut scratch).is_some());
        assert!(w.ncc_at(&b, 20.35, 19.8, &mut scratch).is_some());
    }

    #[test]
    fn affine_least_squares_finds_the_centre_shift_of_a_stretched_window() {
        let a = image(60, 60, bumps);
        // Epoch 2 stretched by 3% in x about column 10: at column 30 the shift is 0.6.
        let b = image(60, 60, |x, y| bumps(10.0 + (x - 10.0) / 1.03, y));
        let w = Window::at(&a, 30, 30, 7, FULL).unwrap();
        let (mut x, mut y, mut m) = (30.6, 30.0, [0.0; 4]);
        for _ in 0..8 {
            let s = w.least_squares_step(&b, x, y, m).unwrap().delta;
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
        let w = Window::at(&a, 20, 20, 7, FULL).unwrap();
        let (mut x, mut y, mut m) = (20.0, 20.0, [0.0; 4]);
        for _ in 0..6 {
            let s = w.least_squares_step(&b, x, y, m).unwrap().delta;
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
