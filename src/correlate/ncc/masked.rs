//! Windows with holes: the NCC and the least-squares step over the cells valid in both
//! epochs, each epoch's plane fitted to those cells alone.
//!
//! Why a second path: the fast sums of the parent module rest on a full square window,
//! on which the plane basis 1, u, v is orthogonal and epoch 2's sums are shared by every
//! candidate. A window that overlaps the survey's outline or a hole has a different set
//! of cells for every candidate, so its plane is a small least-squares fit of its own
//! and nothing is shared. Only such windows come here (a full window keeps the fast path
//! and its numbers), so the extra cost is confined to the nodes along the holes, and a
//! minimum share of valid cells of 1 gives exactly the unmasked correlation.

use glam::{DMat3, DVec3};

use super::{LsStep, Window};
use crate::correlate::image::Image;

/// The sums over the valid pairs `(a, b)` at window offsets `(u, v)` from which the
/// plane-removed NCC follows: every quantity is a sum of products with 1, u, v.
#[derive(Default)]
struct Pairs {
    /// `[n, Σu, Σv, Σuu, Σuv, Σvv]`.
    basis: [f64; 6],
    /// `[Σa, Σau, Σav]` and `[Σb, Σbu, Σbv]`.
    pa: [f64; 3],
    pb: [f64; 3],
    /// `Σaa`, `Σbb`, `Σab`.
    aa: f64,
    bb: f64,
    ab: f64,
}

impl Pairs {
    fn add(&mut self, u: f64, v: f64, a: f64, b: f64) {
        let s = &mut self.basis;
        s[0] += 1.0;
        s[1] += u;
        s[2] += v;
        s[3] += u * u;
        s[4] += u * v;
        s[5] += v * v;
        for (p, x) in [(&mut self.pa, a), (&mut self.pb, b)] {
            p[0] += x;
            p[1] += x * u;
            p[2] += x * v;
        }
        self.aa += a * a;
        self.bb += b * b;
        self.ab += a * b;
    }

    fn count(&self) -> usize {
        self.basis[0] as usize
    }

    /// The inverse of the plane basis' Gram matrix, `None` when the cells lie on a
    /// line (no plane is determined).
    fn gram_inverse(&self) -> Option<DMat3> {
        let [n, su, sv, suu, suv, svv] = self.basis;
        let m = DMat3::from_cols_array(&[n, su, sv, su, suu, suv, sv, suv, svv]);
        let det = m.determinant();
        (det > 1e-9 * n * suu.max(1.0) * svv.max(1.0)).then(|| m.inverse())
    }

    /// The NCC of the two plane-removed sets, 0 where either is flat (as the fast
    /// path), `None` where no plane is determined.
    fn ncc(&self) -> Option<f64> {
        let inv = self.gram_inverse()?;
        let (pa, pb) = (DVec3::from_array(self.pa), DVec3::from_array(self.pb));
        let var_a = self.aa - pa.dot(inv * pa);
        let var_b = self.bb - pb.dot(inv * pb);
        let cross = self.ab - pa.dot(inv * pb);
        if !(var_a > 0.0 && var_b > 0.0) {
            return Some(0.0);
        }
        Some((cross / (var_a * var_b).sqrt()).clamp(-1.0, 1.0))
    }
}

/// Epoch 1's cells of a window with holes, for [`Window::at`]: the mean of the valid
/// ones, their plane-removed values (0 at the holes) and their count.
pub(super) fn plane_removed(raw: &[f64], hw: isize) -> (f64, Vec<f64>, usize) {
    let side = (2 * hw + 1) as usize;
    let valid: Vec<f64> = raw.iter().copied().filter(|v| !v.is_nan()).collect();
    let mean = valid.iter().sum::<f64>() / valid.len().max(1) as f64;
    let mut pairs = Pairs::default();
    for (k, &s) in raw.iter().enumerate() {
        if !s.is_nan() {
            let (u, v) = super::uv(k, side, hw);
            pairs.add(u, v, s - mean, 0.0);
        }
    }
    let coef = pairs
        .gram_inverse()
        .map_or(DVec3::ZERO, |inv| inv * DVec3::from_array(pairs.pa));
    let a = raw
        .iter()
        .enumerate()
        .map(|(k, &s)| {
            if s.is_nan() {
                return 0.0;
            }
            let (u, v) = super::uv(k, side, hw);
            s - mean - (coef.x + coef.y * u + coef.z * v)
        })
        .collect();
    (mean, a, valid.len())
}

impl Window {
    /// The masked NCC against epoch 2 as `sample` gives it at window offset `(u, v)`
    /// (`None` where it has no value): `None` when fewer than the window's minimum of
    /// cells are valid in both epochs.
    fn masked_ncc(&self, sample: impl Fn(isize, isize) -> Option<f64>) -> Option<f64> {
        let hw = self.hw;
        let side = self.side();
        let mut pairs = Pairs::default();
        for (k, &a) in self.centred.iter().enumerate() {
            if a.is_nan() {
                continue;
            }
            let (u, v) = super::uv(k, side, hw);
            if let Some(b) = sample(u as isize, v as isize) {
                pairs.add(u, v, a, b - self.mean);
            }
        }
        if pairs.count() < self.min_count {
            return None;
        }
        pairs.ncc()
    }

    /// [`Window::ncc_whole`] over the cells valid in both epochs.
    pub(super) fn masked_whole(&self, b: &Image, cx: isize, cy: isize) -> Option<f64> {
        self.masked_ncc(|u, v| Some(f64::from(b.at(cx + u, cy + v))).filter(|s| !s.is_nan()))
    }

    /// [`Window::ncc_at`] over the cells valid in both epochs, epoch 2 interpolated
    /// where its taps are all data.
    pub(super) fn masked_at(&self, b: &Image, x: f64, y: f64) -> Option<f64> {
        self.masked_ncc(|u, v| b.cubic(x + u as f64, y + v as f64).map(|c| c[0]))
    }

    /// [`Window::least_squares_step`] over the cells valid in both epochs: the same
    /// Gauss-Newton step, the plane removed by the general projection onto the valid
    /// cells' plane basis instead of the square window's orthogonal one.
    #[allow(clippy::needless_range_loop)]
    pub(super) fn masked_least_squares_step(
        &self,
        b: &Image,
        x: f64,
        y: f64,
        m: [f64; 4],
    ) -> Option<LsStep> {
        let hw = self.hw;
        let side = self.side();
        // J^T J, J^T Φ, Φ^T Φ, J^T e and Φ^T e over the valid cells, Φ = [1, u, v].
        let mut jj = [[0.0f64; 6]; 6];
        let mut jp = [[0.0f64; 3]; 6];
        let mut pairs = Pairs::default();
        let mut je = [0.0f64; 6];
        let mut ee = 0.0f64;
        let mut rough = [0.0f64; 2];
        let mut prev: Option<(usize, f64)> = None;
        for (k, &centred) in self.centred.iter().enumerate() {
            if centred.is_nan() {
                continue;
            }
            let (u, v) = super::uv(k, side, hw);
            let px = x + u + m[0] * u + m[1] * v;
            let py = y + v + m[2] * u + m[3] * v;
            let Some([val, gx, gy]) = b.cubic(px, py) else {
                continue;
            };
            let e = self.a[k] - (val - self.mean);
            // Cells side by side in a row, both with a residual.
            if let Some((pk, p)) = prev.replace((k, e))
                && pk + 1 == k
                && k % side != 0
            {
                rough[0] += (e - p) * (e - p);
                rough[1] += 1.0;
            }
            let j = [gx, gy, gx * u, gx * v, gy * u, gy * v];
            let phi = [1.0, u, v];
            for r in 0..6 {
                for c in r..6 {
                    jj[r][c] += j[r] * j[c];
                }
                for c in 0..3 {
                    jp[r][c] += j[r] * phi[c];
                }
                je[r] += j[r] * e;
            }
            pairs.add(u, v, e, 0.0);
            ee += e * e;
        }
        if pairs.count() < self.min_count {
            return None;
        }
        let inv = pairs.gram_inverse()?;
        let pe = DVec3::from_array(pairs.pa);
        let rows: [DVec3; 6] = std::array::from_fn(|r| DVec3::from_array(jp[r]));
        let mut h = [[0.0f64; 6]; 6];
        let mut g = [0.0f64; 6];
        for r in 0..6 {
            g[r] = je[r] - rows[r].dot(inv * pe);
            for c in r..6 {
                h[r][c] = jj[r][c] - rows[r].dot(inv * rows[c]);
                h[c][r] = h[r][c];
            }
        }
        LsStep::of(
            h,
            g,
            ee - pe.dot(inv * pe),
            pairs.count(),
            pairs.basis,
            rough,
        )
    }
}
