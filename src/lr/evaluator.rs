//! The fast evaluator: a read-only snapshot of a surface holding every element's Bezier
//! coefficients in one flat array, and an element lookup over the global knot grid.
//!
//! A point costs a lookup (a bucket read and a short search in each direction, then a
//! table read) and one tensor Bernstein sum of `order_u * order_v` terms. For orders 2
//! to 4 and up to first derivatives the Bernstein values are written out in closed form
//! and the sum is monomorphised per order pair and dimension, with no allocation and no
//! loop over supported functions (what LRSplines' `point()` does, with heap-allocated
//! tables per function). Other orders and second derivatives take a general path with
//! the same structure.
//!
//! Batches ([`Evaluator::evaluate_batch`]) run on rayon; each point is computed by the
//! same code whatever the thread that takes it, so results are bit-identical for any
//! thread count.

use rayon::prelude::*;

use super::bezier::BezierError;
use super::surface::LrSurface;

/// Bernstein values and first and second derivatives (with respect to `s` in [0, 1]).
#[inline]
// Index loops mirror the recurrences' subscripts.
#[allow(clippy::needless_range_loop)]
fn bernstein(k: usize, s: f64, out: &mut [[f64; 3]; 16]) {
    // Degree d values from the de Casteljau-style triangle; derivatives from the
    // degree d-1 and d-2 rows (Farin, Curves and Surfaces for CAGD, 5.3).
    let d = k - 1;
    let t = 1.0 - s;
    let lower = |deg: usize| {
        let mut c = [0.0f64; 16];
        c[0] = 1.0;
        for r in 1..=deg {
            let mut prev = 0.0;
            for i in 0..r {
                let x = c[i];
                c[i] = prev + t * x;
                prev = s * x;
            }
            c[r] = prev;
        }
        c
    };
    let b0 = lower(d);
    let b1 = if d >= 1 { lower(d - 1) } else { [0.0; 16] };
    let b2 = if d >= 2 { lower(d - 2) } else { [0.0; 16] };
    let df = d as f64;
    let g = |c: &[f64; 16], j: isize, deg: usize| {
        if j < 0 || j as usize > deg {
            0.0
        } else {
            c[j as usize]
        }
    };
    for i in 0..k {
        let v = b0[i];
        let i = i as isize;
        // B'_{i,d} = d (B_{i-1,d-1} - B_{i,d-1})
        let d1 = if d >= 1 {
            df * (g(&b1, i - 1, d - 1) - g(&b1, i, d - 1))
        } else {
            0.0
        };
        let d2 = if d >= 2 {
            df * (df - 1.0) * (g(&b2, i - 2, d - 2) - 2.0 * g(&b2, i - 1, d - 2) + g(&b2, i, d - 2))
        } else {
            0.0
        };
        out[i as usize] = [v, d1, d2];
    }
}

/// Bernstein values `b` and first derivatives `db` of order `K` (2, 3 or 4) at `s`,
/// written out (`B_i = C(d, i) s^i t^(d-i)`, `B'_i = d (B_{i-1,d-1} - B_{i,d-1})`).
#[inline(always)]
fn bernstein_d1<const K: usize>(s: f64) -> ([f64; K], [f64; K]) {
    let t = 1.0 - s;
    let mut b = [0.0; K];
    let mut db = [0.0; K];
    match K {
        2 => {
            b[0] = t;
            b[1] = s;
            db[0] = -1.0;
            db[1] = 1.0;
        }
        3 => {
            b[0] = t * t;
            b[1] = 2.0 * s * t;
            b[2] = s * s;
            db[0] = -2.0 * t;
            db[1] = 2.0 * (t - s);
            db[2] = 2.0 * s;
        }
        4 => {
            let (tt, st, ss) = (t * t, s * t, s * s);
            b[0] = tt * t;
            b[1] = 3.0 * st * t;
            b[2] = 3.0 * st * s;
            b[3] = ss * s;
            db[0] = -3.0 * tt;
            db[1] = 3.0 * (tt - 2.0 * st);
            db[2] = 3.0 * (2.0 * st - ss);
            db[3] = 3.0 * ss;
        }
        _ => unreachable!("orders 2 to 4 only"),
    }
    (b, db)
}

/// Value and first derivatives of one element, orders `P x Q`, dimension `D`.
/// `c` holds `P * Q * D` coefficients, Bernstein index `i + P * j`.
#[inline(always)]
fn tensor_d1<const P: usize, const Q: usize, const D: usize>(
    c: &[f64],
    su: f64,
    sv: f64,
    inv_hu: f64,
    inv_hv: f64,
    derivs: usize,
    out: &mut [f64],
) {
    let c = &c[..P * Q * D];
    let (bu, dbu) = bernstein_d1::<P>(su);
    let (bv, dbv) = bernstein_d1::<Q>(sv);
    let mut val = [0.0; D];
    let mut du = [0.0; D];
    let mut dv = [0.0; D];
    for j in 0..Q {
        // Sum along u first: the row's value and u-derivative, then weight by v.
        let mut rv = [0.0; D];
        let mut ru = [0.0; D];
        for i in 0..P {
            let cc = &c[(i + P * j) * D..(i + P * j + 1) * D];
            for d in 0..D {
                rv[d] += bu[i] * cc[d];
                ru[d] += dbu[i] * cc[d];
            }
        }
        for d in 0..D {
            val[d] += bv[j] * rv[d];
            du[d] += bv[j] * ru[d];
            dv[d] += dbv[j] * rv[d];
        }
    }
    out[..D].copy_from_slice(&val);
    if derivs >= 1 {
        for d in 0..D {
            out[D + d] = du[d] * inv_hu;
            out[2 * D + d] = dv[d] * inv_hv;
        }
    }
}

/// Per-direction element lookup: `grid` are the distinct knots, and `bucket[b]` the
/// index of the grid interval containing the left end of uniform bucket `b`, so a point
/// is located by a bucket read and a binary search over the few intervals in its bucket.
#[derive(Clone, Debug)]
struct Axis {
    grid: Vec<f64>,
    lo: f64,
    scale: f64,
    bucket: Vec<u32>,
}

impl Axis {
    fn new(grid: Vec<f64>) -> Axis {
        let n = grid.len() - 1;
        let (lo, hi) = (grid[0], grid[n]);
        let nb = 2 * n;
        let scale = nb as f64 / (hi - lo);
        let bucket = (0..=nb)
            .map(|b| {
                let x = lo + b as f64 / scale;
                (grid.partition_point(|&g| g <= x).clamp(1, n) - 1) as u32
            })
            .collect();
        Axis {
            grid,
            lo,
            scale,
            bucket,
        }
    }

    /// The interval `i` with `grid[i] <= x < grid[i + 1]` (the last one for the upper
    /// end), for `x` inside the grid.
    #[inline(always)]
    fn locate(&self, x: f64) -> usize {
        let n = self.grid.len() - 1;
        let nb = self.bucket.len() - 1;
        let b = (((x - self.lo) * self.scale) as usize).min(nb - 1);
        // The bucket's rounding may be off by one either way: widen by one interval.
        let a = (self.bucket[b] as usize).saturating_sub(1);
        let z = (self.bucket[b + 1] as usize + 2).min(n + 1);
        let g = &self.grid[a..z];
        (a + g.partition_point(|&t| t <= x)).clamp(1, n) - 1
    }
}

/// A read-only snapshot of a surface for fast evaluation (see the module docs).
#[derive(Clone, Debug)]
pub struct Evaluator {
    order: [usize; 2],
    dim: usize,
    domain: [f64; 4],
    au: Axis,
    av: Axis,
    cell: Vec<u32>,
    /// Per element `[u0, v0, 1 / (u1 - u0), 1 / (v1 - v0)]`.
    frames: Vec<[f64; 4]>,
    coefs: Vec<f64>,
}

impl Evaluator {
    /// Builds the snapshot (cost: one extraction per element).
    ///
    /// # Errors
    ///
    /// [`BezierError::StaleSupport`] for the first element whose support list is out
    /// of date: the snapshot would otherwise hold wrong coefficients there.
    pub fn new(s: &LrSurface) -> Result<Self, BezierError> {
        let grid = |lo: usize| {
            let mut g: Vec<f64> = s
                .elements
                .iter()
                .flat_map(|e| [e.rect[lo], e.rect[lo + 1]])
                .collect();
            g.sort_by(f64::total_cmp);
            g.dedup();
            g
        };
        let (au, av) = (Axis::new(grid(0)), Axis::new(grid(2)));
        let (nu, nv) = (au.grid.len() - 1, av.grid.len() - 1);
        let mut cell = vec![0u32; nu * nv];
        let n = s.order[0] * s.order[1] * s.dim;
        let mut coefs = Vec::with_capacity(n * s.elements.len());
        let mut frames = Vec::with_capacity(s.elements.len());
        for (e, el) in s.elements.iter().enumerate() {
            let [u0, u1, v0, v1] = el.rect;
            let i0 = au.grid.partition_point(|&x| x < u0);
            let i1 = au.grid.partition_point(|&x| x < u1);
            let j0 = av.grid.partition_point(|&x| x < v0);
            let j1 = av.grid.partition_point(|&x| x < v1);
            for j in j0..j1 {
                for i in i0..i1 {
                    cell[i + nu * j] = e as u32;
                }
            }
            coefs.extend(s.bezier_coefficients(e)?);
            frames.push([u0, v0, 1.0 / (u1 - u0), 1.0 / (v1 - v0)]);
        }
        Ok(Evaluator {
            order: s.order,
            dim: s.dim,
            domain: s.domain,
            au,
            av,
            cell,
            frames,
            coefs,
        })
    }

    /// Values per point for `derivs` (0, 1 or 2): `dim * {1, 3, 6}`.
    #[must_use]
    pub fn stride(&self, derivs: usize) -> usize {
        self.dim * [1, 3, 6][derivs.min(2)]
    }

    /// The element containing `(u, v)` (same convention as [`LrSurface::element_at`]).
    #[inline]
    #[must_use]
    pub fn element_at(&self, u: f64, v: f64) -> Option<usize> {
        let d = self.domain;
        if !(d[0] <= u && u <= d[1] && d[2] <= v && v <= d[3]) {
            return None;
        }
        let nu = self.au.grid.len() - 1;
        Some(self.cell[self.au.locate(u) + nu * self.av.locate(v)] as usize)
    }

    /// Writes value and derivatives up to `derivs` (0, 1 or 2) into `out`
    /// ([`Self::stride`] values: value, du, dv, duu, duv, dvv, each `dim` long).
    /// Returns false outside the domain.
    #[inline]
    pub fn evaluate_into(&self, u: f64, v: f64, derivs: usize, out: &mut [f64]) -> bool {
        let Some(e) = self.element_at(u, v) else {
            return false;
        };
        let [u0, v0, iu, iv] = self.frames[e];
        let (su, sv) = ((u - u0) * iu, (v - v0) * iv);
        let n = self.order[0] * self.order[1] * self.dim;
        let c = &self.coefs[e * n..(e + 1) * n];
        if derivs <= 1 {
            macro_rules! fast {
                ($($p:literal $q:literal $d:literal),*) => {
                    match (self.order[0], self.order[1], self.dim) {
                        $(($p, $q, $d) => {
                            tensor_d1::<$p, $q, $d>(c, su, sv, iu, iv, derivs, out);
                            return true;
                        })*
                        _ => {}
                    }
                };
            }
            fast!(4 4 3, 4 4 1, 3 3 3, 3 3 1, 2 2 3, 2 2 1, 4 3 1, 4 3 3, 3 4 1, 3 4 3);
        }
        self.general(c, su, sv, iu, iv, derivs, out);
        true
    }

    /// Any orders, up to second derivatives.
    #[allow(clippy::too_many_arguments)]
    fn general(
        &self,
        c: &[f64],
        su: f64,
        sv: f64,
        iu: f64,
        iv: f64,
        derivs: usize,
        out: &mut [f64],
    ) {
        let (p, q, dim) = (self.order[0], self.order[1], self.dim);
        let mut bu = [[0.0; 3]; 16];
        let mut bv = [[0.0; 3]; 16];
        bernstein(p, su, &mut bu);
        bernstein(q, sv, &mut bv);
        let nout = [1, 3, 6][derivs.min(2)];
        out[..nout * dim].fill(0.0);
        let scale = [1.0, iu, iv, iu * iu, iu * iv, iv * iv];
        for j in 0..q {
            for i in 0..p {
                let w = [
                    bu[i][0] * bv[j][0],
                    bu[i][1] * bv[j][0],
                    bu[i][0] * bv[j][1],
                    bu[i][2] * bv[j][0],
                    bu[i][1] * bv[j][1],
                    bu[i][0] * bv[j][2],
                ];
                let cc = &c[(i + p * j) * dim..(i + p * j + 1) * dim];
                for k in 0..nout {
                    for d in 0..dim {
                        out[k * dim + d] += w[k] * cc[d];
                    }
                }
            }
        }
        for k in 1..nout {
            for d in 0..dim {
                out[k * dim + d] *= scale[k];
            }
        }
    }

    /// Evaluates every point of `uv` into `out` ([`Self::stride`] values per point, in
    /// point order) on the rayon pool; a point outside the domain gets NaNs. Returns
    /// the number of such points. Bit-identical results for any number of threads.
    ///
    /// # Panics
    /// If `out` is shorter than `uv.len() * stride(derivs)`.
    pub fn evaluate_batch(&self, uv: &[[f64; 2]], derivs: usize, out: &mut [f64]) -> usize {
        const CHUNK: usize = 1024;
        let k = self.stride(derivs);
        assert!(out.len() >= uv.len() * k, "output too short");
        out[..uv.len() * k]
            .par_chunks_mut(CHUNK * k)
            .zip(uv.par_chunks(CHUNK))
            .map(|(o, pts)| {
                let mut missed = 0;
                for (p, o) in pts.iter().zip(o.chunks_exact_mut(k)) {
                    if !self.evaluate_into(p[0], p[1], derivs, o) {
                        o.fill(f64::NAN);
                        missed += 1;
                    }
                }
                missed
            })
            .sum()
    }
}
