//! One least-squares step of the fit: the points bucketed by element, the sparse normal
//! equations with the thin-plate smoothing term, the multilevel update of the functions
//! least squares cannot determine, and the conjugate-gradient solve.
//!
//! The functionals, for the surface `S = sum_i c_i phi_i` (`phi_i = w_i B_i`):
//!
//! ```text
//!   J(c) = sum_p (S(x_p, y_p) - z_p)^2  +  lambda h^2 E(S)
//!   E(S) = integral of S_uu^2 + 2 S_uv^2 + S_vv^2 over the domain     (thin plate)
//! ```
//!
//! `h` is the mean point spacing (`sqrt(area / n)`), which makes `lambda` dimensionless:
//! for points spaced `h` apart the data term is about `integral r^2 / h^2`, so `lambda`
//! weighs the curvature of the surface at the scale of the point spacing.
//!
//! A function whose support holds fewer points than it has polynomial coefficients on an
//! element (`order_u * order_v`) is not determined by its data; least squares would give
//! it whatever the smoothing term says, and where the smoothing term is weak, wild
//! values. Such functions are *fixed*: they keep the coefficient carried over from the
//! coarser surface (refinement preserves the surface) plus the multilevel B-spline
//! update from the residuals of the points they do have (Lee, Wolberg and Shin 1997),
//! and enter the system for the free functions only through its right-hand side.
//!
//! Determinism: every sum runs in an order fixed by the data (points in element order,
//! elements in mesh order, CSR rows in column order, dot products in fixed chunks), so
//! the coefficients are the same bits for any number of threads.

use rayon::prelude::*;

use crate::lr::{BasisFunction, LrSurface};

/// Dot products are summed in chunks of this many entries, the chunk sums in order: the
/// split is fixed by the length, not by the threads.
const DOT_CHUNK: usize = 4096;

/// The points of the fit, in the surface's parameter plane, bucketed by element.
pub(crate) struct Buckets {
    /// Point indices sorted by element, in point order within an element.
    pub order: Vec<u32>,
    /// `start[e]..start[e + 1]` is element `e`'s range in `order`.
    pub start: Vec<usize>,
}

impl Buckets {
    /// Buckets the points (`[u, v, z]`) with `used[p]`. Every used point must lie in the
    /// domain, which the caller guarantees.
    pub fn new(surface: &LrSurface, pts: &[[f64; 3]], used: &[bool]) -> Buckets {
        let n_el = surface.num_elements();
        let elem: Vec<u32> = pts
            .par_iter()
            .zip(used.par_iter())
            .map(|(p, &u)| {
                if u {
                    surface
                        .element_at(p[0], p[1])
                        .map_or(u32::MAX, |e| e as u32)
                } else {
                    u32::MAX
                }
            })
            .collect();
        let mut count = vec![0usize; n_el + 1];
        for &e in &elem {
            if e != u32::MAX {
                count[e as usize + 1] += 1;
            }
        }
        for i in 0..n_el {
            count[i + 1] += count[i];
        }
        let start = count.clone();
        let mut next = count;
        let mut order = vec![0u32; start[n_el]];
        for (p, &e) in elem.iter().enumerate() {
            if e != u32::MAX {
                order[next[e as usize]] = p as u32;
                next[e as usize] += 1;
            }
        }
        Buckets { order, start }
    }

    /// The points of element `e`.
    pub fn of(&self, e: usize) -> &[u32] {
        &self.order[self.start[e]..self.start[e + 1]]
    }
}

/// The functions supported on one element, looked up once.
fn support(surface: &LrSurface, e: usize) -> Vec<(u32, &BasisFunction)> {
    surface.elements()[e]
        .support
        .iter()
        .filter_map(|&id| surface.basis_function(id).map(|b| (id, b)))
        .collect()
}

/// `phi_i(u, v)` (weight included) for the functions `funcs` on element `rect`.
fn values(rect: &[f64; 4], funcs: &[(u32, &BasisFunction)], u: f64, v: f64, out: &mut Vec<f64>) {
    out.clear();
    for (_, f) in funcs {
        let bu = crate::lr::basis::bspline_1d(&f.knots_u, rect[0], rect[1], u)[0];
        let bv = crate::lr::basis::bspline_1d(&f.knots_v, rect[2], rect[3], v)[0];
        out.push(f.weight * bu * bv);
    }
}

/// The surface's height at every used point minus the point's, `S(p) - z_p` (0 for
/// unused points), evaluated element by element.
pub(crate) fn residuals(surface: &LrSurface, pts: &[[f64; 3]], b: &Buckets) -> Vec<f64> {
    let per_element: Vec<Vec<(u32, f64)>> = (0..surface.num_elements())
        .into_par_iter()
        .map(|e| {
            let funcs = support(surface, e);
            let rect = surface.elements()[e].rect;
            let mut phi = Vec::with_capacity(funcs.len());
            b.of(e)
                .iter()
                .map(|&p| {
                    let q = pts[p as usize];
                    values(&rect, &funcs, q[0], q[1], &mut phi);
                    let s: f64 = phi
                        .iter()
                        .zip(&funcs)
                        .map(|(a, (_, f))| a * f.coef[0])
                        .sum();
                    (p, s - q[2])
                })
                .collect()
        })
        .collect();
    let mut r = vec![0.0; pts.len()];
    for list in per_element {
        for (p, x) in list {
            r[p as usize] = x;
        }
    }
    r
}

/// The settings of one solve.
pub(crate) struct SolveSettings {
    /// The dimensionless smoothing weight `lambda`.
    pub smoothing: f64,
    /// The mean point spacing `h`.
    pub spacing: f64,
    /// Functions with fewer points in their support are fixed.
    pub min_points: usize,
    /// Most conjugate-gradient iterations.
    pub max_cg: usize,
    /// Stop when the preconditioned residual has fallen by this factor.
    pub cg_tolerance: f64,
}

/// What one solve did.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct SolveStats {
    /// Functions solved for.
    pub free: usize,
    /// Functions fixed by the multilevel update.
    pub fixed: usize,
    /// Conjugate-gradient iterations.
    pub cg_iterations: usize,
}

/// One element's contribution: its support (as slab ids), the local matrix (row-major,
/// `n x n`), the local right-hand side, and the multilevel sums `sum phi^2 phi_c` and
/// `sum phi^2` per function.
struct Local {
    ids: Vec<u32>,
    m: Vec<f64>,
    rhs: Vec<f64>,
    mba_num: Vec<f64>,
    mba_den: Vec<f64>,
}

/// Gauss-Legendre nodes and weights on [0, 1] for up to 6 points (exact for degree
/// `2n - 1`), enough for the thin-plate integrand of orders up to 6.
fn gauss(n: usize) -> (&'static [f64], &'static [f64]) {
    const X2: [f64; 2] = [0.211_324_865_405_187_1, 0.788_675_134_594_812_9];
    const W2: [f64; 2] = [0.5, 0.5];
    const X3: [f64; 3] = [0.112_701_665_379_258_3, 0.5, 0.887_298_334_620_741_7];
    const W3: [f64; 3] = [5.0 / 18.0, 8.0 / 18.0, 5.0 / 18.0];
    const X4: [f64; 4] = [
        0.069_431_844_202_973_7,
        0.330_009_478_207_571_9,
        0.669_990_521_792_428_1,
        0.930_568_155_797_026_3,
    ];
    const W4: [f64; 4] = [
        0.173_927_422_568_726_9,
        0.326_072_577_431_273_1,
        0.326_072_577_431_273_1,
        0.173_927_422_568_726_9,
    ];
    const X6: [f64; 6] = [
        0.033_765_242_898_423_9,
        0.169_395_306_766_867_7,
        0.380_690_406_958_401_5,
        0.619_309_593_041_598_5,
        0.830_604_693_233_132_3,
        0.966_234_757_101_576_1,
    ];
    const W6: [f64; 6] = [
        0.085_662_246_189_585_2,
        0.180_380_786_524_069_3,
        0.233_956_967_286_345_5,
        0.233_956_967_286_345_5,
        0.180_380_786_524_069_3,
        0.085_662_246_189_585_2,
    ];
    match n {
        0..=2 => (&X2, &W2),
        3 => (&X3, &W3),
        4 => (&X4, &W4),
        _ => (&X6, &W6),
    }
}

fn local(
    surface: &LrSurface,
    e: usize,
    pts: &[[f64; 3]],
    resid: &[f64],
    b: &Buckets,
    tp_weight: f64,
) -> Local {
    let funcs = support(surface, e);
    let rect = surface.elements()[e].rect;
    let n = funcs.len();
    let mut m = vec![0.0; n * n];
    let mut rhs = vec![0.0; n];
    let mut mba_num = vec![0.0; n];
    let mut mba_den = vec![0.0; n];
    let mut phi = Vec::with_capacity(n);
    for &p in b.of(e) {
        let q = pts[p as usize];
        values(&rect, &funcs, q[0], q[1], &mut phi);
        let sq: f64 = phi.iter().map(|x| x * x).sum();
        // The multilevel update moves the surface towards the point by `-r`, spread
        // over the functions in proportion to their values.
        let r = resid[p as usize];
        for i in 0..n {
            let pi = phi[i];
            rhs[i] += pi * q[2];
            let row = &mut m[i * n..(i + 1) * n];
            for (mj, pj) in row.iter_mut().zip(&phi) {
                *mj += pi * pj;
            }
            if sq > 0.0 {
                let pc = -pi * r / sq;
                mba_num[i] += pi * pi * pc;
                mba_den[i] += pi * pi;
            }
        }
    }
    if tp_weight > 0.0 {
        let [o_u, o_v] = surface.order();
        let (xu, wu) = gauss(o_u);
        let (xv, wv) = gauss(o_v);
        let (du, dv) = (rect[1] - rect[0], rect[3] - rect[2]);
        let mut d2 = vec![[0.0f64; 3]; n];
        for (gv, &wvv) in xv.iter().zip(wv) {
            let v = rect[2] + gv * dv;
            for (gu, &wuu) in xu.iter().zip(wu) {
                let u = rect[0] + gu * du;
                for (k, (_, f)) in funcs.iter().enumerate() {
                    let d = f.eval_on(&rect, u, v);
                    d2[k] = [f.weight * d[3], f.weight * d[4], f.weight * d[5]];
                }
                let w = tp_weight * wuu * wvv * du * dv;
                for i in 0..n {
                    let a = d2[i];
                    let row = &mut m[i * n..(i + 1) * n];
                    for (mj, c) in row.iter_mut().zip(&d2) {
                        *mj += w * (a[0] * c[0] + 2.0 * a[1] * c[1] + a[2] * c[2]);
                    }
                }
            }
        }
    }
    Local {
        ids: funcs.iter().map(|(id, _)| *id).collect(),
        m,
        rhs,
        mba_num,
        mba_den,
    }
}

/// A symmetric sparse matrix in compressed rows.
struct Csr {
    start: Vec<usize>,
    cols: Vec<u32>,
    vals: Vec<f64>,
}

impl Csr {
    fn position(&self, row: usize, col: u32) -> usize {
        let s = self.start[row];
        let cols = &self.cols[s..self.start[row + 1]];
        s + cols
            .binary_search(&col)
            .expect("the pattern holds every pair of an element")
    }

    fn mul(&self, x: &[f64], y: &mut [f64]) {
        y.par_iter_mut().enumerate().for_each(|(r, yr)| {
            let s = self.start[r];
            let e = self.start[r + 1];
            *yr = self.cols[s..e]
                .iter()
                .zip(&self.vals[s..e])
                .map(|(&c, v)| v * x[c as usize])
                .sum();
        });
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    let parts: Vec<f64> = a
        .par_chunks(DOT_CHUNK)
        .zip(b.par_chunks(DOT_CHUNK))
        .map(|(x, y)| x.iter().zip(y).map(|(p, q)| p * q).sum())
        .collect();
    parts.iter().sum()
}

/// Solves for the coefficients on the current mesh, starting from the current ones, and
/// writes them into the surface. `resid` are the residuals of the current surface
/// (`S - z`), which refinement leaves unchanged.
pub(crate) fn solve(
    surface: &mut LrSurface,
    pts: &[[f64; 3]],
    resid: &[f64],
    b: &Buckets,
    s: &SolveSettings,
) -> Result<SolveStats, crate::lr::CoefError> {
    let n_el = surface.num_elements();
    let slab = surface
        .basis()
        .map(|(id, _)| id as usize + 1)
        .max()
        .unwrap_or(0);
    // Points in each function's support, from the element counts.
    let mut count = vec![0usize; slab];
    for (e, el) in surface.elements().iter().enumerate() {
        let k = b.start[e + 1] - b.start[e];
        for &id in &el.support {
            count[id as usize] += k;
        }
    }
    let mut col = vec![u32::MAX; slab];
    let mut free_ids = Vec::new();
    for (id, _) in surface.basis() {
        if count[id as usize] >= s.min_points {
            col[id as usize] = free_ids.len() as u32;
            free_ids.push(id);
        }
    }
    let nf = free_ids.len();
    let mut coef = vec![0.0; slab];
    for (id, f) in surface.basis() {
        coef[id as usize] = f.coef[0];
    }

    let tp_weight = s.smoothing * s.spacing * s.spacing;
    let locals: Vec<Local> = (0..n_el)
        .into_par_iter()
        .map(|e| local(surface, e, pts, resid, b, tp_weight))
        .collect();

    // The multilevel update of the fixed functions.
    let mut num = vec![0.0; slab];
    let mut den = vec![0.0; slab];
    for l in &locals {
        for (k, &id) in l.ids.iter().enumerate() {
            num[id as usize] += l.mba_num[k];
            den[id as usize] += l.mba_den[k];
        }
    }
    let mut fixed = 0;
    for (id, _) in surface.basis() {
        let i = id as usize;
        if col[i] == u32::MAX {
            fixed += 1;
            if den[i] > 0.0 {
                coef[i] += num[i] / den[i];
            }
        }
    }

    // The pattern: every pair of free functions sharing an element.
    let mut rows: Vec<Vec<u32>> = vec![Vec::new(); nf];
    for l in &locals {
        for &a in &l.ids {
            let ca = col[a as usize];
            if ca == u32::MAX {
                continue;
            }
            for &bb in &l.ids {
                let cb = col[bb as usize];
                if cb != u32::MAX {
                    rows[ca as usize].push(cb);
                }
            }
        }
    }
    let mut start = Vec::with_capacity(nf + 1);
    start.push(0);
    let mut cols = Vec::new();
    for r in &mut rows {
        r.sort_unstable();
        r.dedup();
        cols.extend_from_slice(r);
        start.push(cols.len());
    }
    drop(rows);
    let mut a = Csr {
        vals: vec![0.0; cols.len()],
        start,
        cols,
    };
    let mut rhs = vec![0.0; nf];
    for l in &locals {
        let n = l.ids.len();
        for i in 0..n {
            let ci = col[l.ids[i] as usize];
            if ci == u32::MAX {
                continue;
            }
            let ci = ci as usize;
            rhs[ci] += l.rhs[i];
            for j in 0..n {
                let id_j = l.ids[j] as usize;
                let cj = col[id_j];
                let mij = l.m[i * n + j];
                if cj == u32::MAX {
                    rhs[ci] -= mij * coef[id_j];
                } else {
                    let at = a.position(ci, cj);
                    a.vals[at] += mij;
                }
            }
        }
    }
    drop(locals);

    let mut x: Vec<f64> = free_ids.iter().map(|&id| coef[id as usize]).collect();
    let iterations = conjugate_gradient(&a, &rhs, &mut x, s.max_cg, s.cg_tolerance);
    for (k, &id) in free_ids.iter().enumerate() {
        coef[id as usize] = x[k];
    }
    // `set_coefficients` visits the functions in id order, as `basis()` lists them.
    let ids: Vec<u32> = surface.basis().map(|(id, _)| id).collect();
    let mut next = ids.iter();
    surface.set_coefficients(1, |_| {
        vec![next.next().map_or(0.0, |&id| coef[id as usize])]
    })?;
    Ok(SolveStats {
        free: nf,
        fixed,
        cg_iterations: iterations,
    })
}

/// Jacobi-preconditioned conjugate gradients from the initial `x`; returns the number of
/// iterations.
fn conjugate_gradient(a: &Csr, b: &[f64], x: &mut [f64], max_it: usize, tol: f64) -> usize {
    let n = b.len();
    if n == 0 {
        return 0;
    }
    let diag: Vec<f64> = (0..n)
        .map(|r| {
            let d = a.vals[a.position(r, r as u32)];
            if d > 0.0 { 1.0 / d } else { 1.0 }
        })
        .collect();
    let mut ax = vec![0.0; n];
    a.mul(x, &mut ax);
    let mut r: Vec<f64> = b.iter().zip(&ax).map(|(b, a)| b - a).collect();
    let mut z: Vec<f64> = r.iter().zip(&diag).map(|(r, d)| r * d).collect();
    let mut p = z.clone();
    let mut rz = dot(&r, &z);
    let bz: f64 = {
        let zb: Vec<f64> = b.iter().zip(&diag).map(|(b, d)| b * d).collect();
        dot(b, &zb)
    };
    let target = tol * tol * bz.max(f64::MIN_POSITIVE);
    let mut ap = vec![0.0; n];
    for it in 0..max_it {
        if rz <= target {
            return it;
        }
        a.mul(&p, &mut ap);
        let pap = dot(&p, &ap);
        if pap <= 0.0 {
            return it;
        }
        let alpha = rz / pap;
        x.par_iter_mut()
            .zip(p.par_iter())
            .for_each(|(x, p)| *x += alpha * p);
        r.par_iter_mut()
            .zip(ap.par_iter())
            .for_each(|(r, q)| *r -= alpha * q);
        z.par_iter_mut()
            .zip(r.par_iter().zip(diag.par_iter()))
            .for_each(|(z, (r, d))| *z = r * d);
        let rz_new = dot(&r, &z);
        let beta = rz_new / rz;
        rz = rz_new;
        p.par_iter_mut()
            .zip(z.par_iter())
            .for_each(|(p, z)| *p = z + beta * *p);
    }
    max_it
}
