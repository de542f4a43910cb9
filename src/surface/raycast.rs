//! The exact picture of a height-field surface, by ray casting in f64: the reference
//! the tessellated picture is measured against (watertightness, pixel accuracy). It
//! shares nothing with the program but the surface itself: no patch, no level, no f32.
//!
//! Each pixel centre's ray is intersected with the box of the surface (its domain times
//! its control points' height range) and the first root of `f(t) = z(t) - h(x(t), y(t))`
//! inside it is found by sphere tracing on `|f|`: `f` changes by at most `L` per unit of
//! `t`, with `L = |d_z| + |∇h|_max |d_xy|` and `|∇h|_max` bounded from the control net's
//! first differences, so a step of `|f| / L` cannot pass a root. The root is then
//! polished by bisection.

use glam::{DMat4, DVec3, DVec4, Mat4};

use crate::lr::{Evaluator, LrSurface};

/// What one pixel's ray hit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// World position.
    pub world: [f64; 3],
    /// Window depth in [0, 1] (GL's `z * 0.5 + 0.5` of NDC z).
    pub depth: f64,
}

/// A ray caster for one surface and one view.
pub struct RayCaster<'a> {
    eval: &'a Evaluator,
    domain: [f64; 4],
    zrange: [f64; 2],
    grad_max: f64,
    inv_view_proj: DMat4,
    view_proj: DMat4,
    size: [u32; 2],
}

/// The largest `|∇h|` of a height field, bounded from the Bezier net of every element.
#[must_use]
pub fn gradient_bound(s: &LrSurface) -> f64 {
    let [p, q] = s.order();
    let mut best: f64 = 0.0;
    for (e, el) in s.elements().iter().enumerate() {
        let Ok(c) = s.bezier_coefficients(e) else {
            continue;
        };
        let (hu, hv) = (el.rect[1] - el.rect[0], el.rect[3] - el.rect[2]);
        let (mut gu, mut gv) = (0.0f64, 0.0f64);
        for j in 0..q {
            for i in 0..p {
                if i + 1 < p {
                    gu = gu.max(((c[i + 1 + p * j] - c[i + p * j]) * (p - 1) as f64 / hu).abs());
                }
                if j + 1 < q {
                    gv = gv.max(((c[i + p * (j + 1)] - c[i + p * j]) * (q - 1) as f64 / hv).abs());
                }
            }
        }
        best = best.max((gu * gu + gv * gv).sqrt());
    }
    best
}

fn dmat(m: Mat4) -> DMat4 {
    DMat4::from_cols_array(&m.to_cols_array().map(f64::from))
}

impl<'a> RayCaster<'a> {
    /// A caster of the height field `s` (evaluated through `eval`) seen through
    /// `view_proj` on an image of `size` pixels.
    #[must_use]
    pub fn new(s: &LrSurface, eval: &'a Evaluator, view_proj: Mat4, size: [u32; 2]) -> Self {
        let mut zr = [f64::INFINITY, f64::NEG_INFINITY];
        for e in 0..s.num_elements() {
            if let Ok(c) = s.bezier_coefficients(e) {
                for &z in &c {
                    zr[0] = zr[0].min(z);
                    zr[1] = zr[1].max(z);
                }
            }
        }
        let vp = dmat(view_proj);
        RayCaster {
            eval,
            domain: s.domain(),
            zrange: zr,
            grad_max: gradient_bound(s),
            inv_view_proj: vp.inverse(),
            view_proj: vp,
            size,
        }
    }

    /// The on-screen distance, in pixels, between window position `(x, y, depth)` (a
    /// drawn point) and the point of the surface nearest to it in world space, or `None`
    /// where the nearest point falls outside the domain. This is the error the level of
    /// detail bounds: a drawn point off the surface along the view ray is not seen as
    /// displaced, one off it across the ray is.
    ///
    /// The nearest point is found by projecting onto the tangent plane at the foot of the
    /// point and moving the foot there, a few times (Newton's method for the distance).
    #[must_use]
    pub fn screen_error(&self, x: f64, y: f64, depth: f64) -> Option<f64> {
        let nx = 2.0 * x / self.size[0] as f64 - 1.0;
        let ny = 2.0 * y / self.size[1] as f64 - 1.0;
        let a = self.inv_view_proj * DVec4::new(nx, ny, 2.0 * depth - 1.0, 1.0);
        let p = a.truncate() / a.w;
        let (mut qx, mut qy) = (p.x, p.y);
        let mut out = [0.0f64; 3];
        for _ in 0..6 {
            if !self.eval.evaluate_into(qx, qy, 1, &mut out) {
                return None;
            }
            let s = DVec3::new(qx, qy, out[0]);
            let n = DVec3::new(-out[1], -out[2], 1.0);
            let q = p - n * ((p - s).dot(n) / n.length_squared());
            (qx, qy) = (q.x, q.y);
        }
        if !self.eval.evaluate_into(qx, qy, 0, &mut out) {
            return None;
        }
        let c = self.view_proj * DVec4::new(qx, qy, out[0], 1.0);
        let sx = (c.x / c.w * 0.5 + 0.5) * self.size[0] as f64;
        let sy = (c.y / c.w * 0.5 + 0.5) * self.size[1] as f64;
        Some(((sx - x).powi(2) + (sy - y).powi(2)).sqrt())
    }

    fn height(&self, x: f64, y: f64) -> Option<f64> {
        let mut out = [0.0f64; 1];
        self.eval.evaluate_into(x, y, 0, &mut out).then_some(out[0])
    }

    /// The ray through window position `(x, y)` (pixel units, y up): origin and
    /// direction.
    fn ray(&self, x: f64, y: f64) -> (DVec3, DVec3) {
        let nx = 2.0 * x / self.size[0] as f64 - 1.0;
        let ny = 2.0 * y / self.size[1] as f64 - 1.0;
        let a = self.inv_view_proj * DVec4::new(nx, ny, -1.0, 1.0);
        let b = self.inv_view_proj * DVec4::new(nx, ny, 1.0, 1.0);
        let (a, b) = (a.truncate() / a.w, b.truncate() / b.w);
        (a, b - a)
    }

    /// What the ray through window position `(x, y)` hits first, between the near and
    /// far planes.
    #[must_use]
    pub fn cast(&self, x: f64, y: f64) -> Option<Hit> {
        let (o, d) = self.ray(x, y);
        let lo = DVec3::new(self.domain[0], self.domain[2], self.zrange[0]);
        let hi = DVec3::new(self.domain[1], self.domain[3], self.zrange[1]);
        let (mut t0, mut t1) = (0.0f64, 1.0f64);
        for k in 0..3 {
            if d[k].abs() < 1e-300 {
                if o[k] < lo[k] || o[k] > hi[k] {
                    return None;
                }
                continue;
            }
            let (a, b) = ((lo[k] - o[k]) / d[k], (hi[k] - o[k]) / d[k]);
            t0 = t0.max(a.min(b));
            t1 = t1.min(a.max(b));
        }
        if t0 > t1 {
            return None;
        }
        let lip = d.z.abs() + self.grad_max * (d.x * d.x + d.y * d.y).sqrt();
        let f = |t: f64| -> Option<f64> {
            let p = o + d * t;
            let x = p.x.clamp(self.domain[0], self.domain[1]);
            let y = p.y.clamp(self.domain[2], self.domain[3]);
            self.height(x, y).map(|h| p.z - h)
        };
        let diag = (hi - lo).length().max(1e-12);
        // Steps in t never shorter than a billionth of the box, roots closer to the
        // surface than a ten-billionth of it.
        let eps = 1e-9 * diag / d.length();
        let close = 1e-10 * diag;
        let mut t = t0;
        let mut ft = f(t)?;
        let sign0 = ft.signum();
        let mut steps = 0;
        while t <= t1 && steps < 100_000 {
            if ft.abs() <= close {
                break;
            }
            let step = (ft.abs() / lip).max(eps);
            let tn = t + step;
            let fnext = f(tn.min(t1))?;
            if fnext.signum() != sign0 || fnext == 0.0 {
                // A root in [t, tn]: bisect.
                let (mut a, mut b) = (t, tn.min(t1));
                for _ in 0..80 {
                    let m = 0.5 * (a + b);
                    let fm = f(m)?;
                    if fm.signum() == sign0 && fm != 0.0 {
                        a = m;
                    } else {
                        b = m;
                    }
                }
                t = 0.5 * (a + b);
                ft = 0.0;
                break;
            }
            if tn > t1 {
                return None;
            }
            t = tn;
            ft = fnext;
            steps += 1;
        }
        if ft.abs() > close || t > t1 {
            return None;
        }
        let p = o + d * t;
        let c = self.view_proj * DVec4::new(p.x, p.y, p.z, 1.0);
        Some(Hit {
            world: [p.x, p.y, p.z],
            depth: (c.z / c.w) * 0.5 + 0.5,
        })
    }
}

#[cfg(test)]
mod tests {
    //! The reference checked against closed forms: the first root of the ray with a
    //! plane, a paraboloid and a surface with a C0 crease (a tent `|x|`, a double knot in
    //! a quadratic direction), at every pixel of a perspective view.

    use super::*;

    const SIZE: [u32; 2] = [40, 30];

    fn view_proj() -> Mat4 {
        let view = Mat4::look_at_rh(
            glam::Vec3::new(-1.7, -2.3, 2.1),
            glam::Vec3::new(0.1, 0.05, 0.2),
            glam::Vec3::Z,
        );
        Mat4::perspective_rh_gl(50f32.to_radians(), 4.0 / 3.0, 0.1, 20.0) * view
    }

    /// The surface on [-1, 1]^2 of orders `order` with knots `ku`, `kv` and the
    /// coefficients `c(i, j)`.
    fn surface(
        order: [usize; 2],
        ku: &[f64],
        kv: &[f64],
        c: impl Fn(usize, usize) -> f64,
    ) -> LrSurface {
        let (nu, nv) = (ku.len() - order[0], kv.len() - order[1]);
        let coefs: Vec<f64> = (0..nv)
            .flat_map(|j| (0..nu).map(move |i| (i, j)))
            .map(|(i, j)| c(i, j))
            .collect();
        LrSurface::from_tensor(order, ku, kv, &coefs, 1).expect("surface")
    }

    /// Every pixel: the caster's hit against `exact`, the smallest root `t` in [0, 1] of
    /// the pixel's ray (origin, direction) inside the domain, or `None`.
    fn check(s: &LrSurface, exact: impl Fn(DVec3, DVec3) -> Option<f64>) -> usize {
        let eval = Evaluator::new(s).expect("evaluator");
        let rc = RayCaster::new(s, &eval, view_proj(), SIZE);
        let mut hits = 0;
        for y in 0..SIZE[1] {
            for x in 0..SIZE[0] {
                let (px, py) = (f64::from(x) + 0.5, f64::from(y) + 0.5);
                let (o, d) = rc.ray(px, py);
                let want = exact(o, d).map(|t| o + d * t);
                let got = rc.cast(px, py);
                match (want, got) {
                    (None, None) => {}
                    (Some(w), Some(g)) => {
                        let g = DVec3::from(g.world);
                        assert!(
                            (w - g).length() < 1e-7,
                            "pixel ({x}, {y}): hit {g:?}, exact {w:?}"
                        );
                        // The hit is on the surface: no screen error at its own depth.
                        let hit = rc.cast(px, py).expect("hit");
                        let e = rc.screen_error(px, py, hit.depth).expect("inside");
                        assert!(e < 1e-6, "pixel ({x}, {y}): screen error {e} of a hit");
                        hits += 1;
                    }
                    (w, g) => panic!("pixel ({x}, {y}): hit {g:?}, exact {w:?}"),
                }
            }
        }
        hits
    }

    fn inside(p: DVec3) -> bool {
        p.x.abs() <= 1.0 && p.y.abs() <= 1.0
    }

    /// The smallest of `roots` in [0, 1] whose point lies inside the domain.
    fn first(o: DVec3, d: DVec3, roots: impl IntoIterator<Item = f64>) -> Option<f64> {
        roots
            .into_iter()
            .filter(|&t| (0.0..=1.0).contains(&t) && inside(o + d * t))
            .min_by(f64::total_cmp)
    }

    #[test]
    fn a_plane_is_hit_where_the_ray_meets_it() {
        // z = 0.3 x - 0.2 y + 0.1, bilinear.
        let k = [-1.0, -1.0, 1.0, 1.0];
        let h = |x: f64, y: f64| 0.3 * x - 0.2 * y + 0.1;
        let s = surface([2, 2], &k, &k, |i, j| {
            h(2.0 * i as f64 - 1.0, 2.0 * j as f64 - 1.0)
        });
        let n = check(&s, |o, d| {
            let t = (h(o.x, o.y) - o.z) / (d.z - 0.3 * d.x + 0.2 * d.y);
            first(o, d, [t])
        });
        assert!(n > 150, "only {n} pixels hit");
    }

    #[test]
    fn a_paraboloid_is_hit_at_the_first_root() {
        // z = x^2 + y^2 on [-1, 1]^2: one Bezier patch, x^2 has the control values
        // 1, -1, 1.
        let k = [-1.0, -1.0, -1.0, 1.0, 1.0, 1.0];
        let a = [1.0, -1.0, 1.0];
        let s = surface([3, 3], &k, &k, |i, j| a[i] + a[j]);
        let n = check(&s, |o, d| {
            // (o + d t)_x^2 + (o + d t)_y^2 - (o + d t)_z = 0.
            let qa = d.x * d.x + d.y * d.y;
            let qb = 2.0 * (o.x * d.x + o.y * d.y) - d.z;
            let qc = o.x * o.x + o.y * o.y - o.z;
            let disc = qb * qb - 4.0 * qa * qc;
            if disc < 0.0 {
                return None;
            }
            let r = disc.sqrt();
            first(o, d, [(-qb - r) / (2.0 * qa), (-qb + r) / (2.0 * qa)])
        });
        assert!(n > 150, "only {n} pixels hit");
    }

    #[test]
    fn a_c0_crease_is_hit_on_the_face_the_ray_meets_first() {
        // z = |x|: quadratic in u with a double knot at 0 (C0 there), coefficients the
        // tent at the Greville abscissae -1, -1/2, 0, 1/2, 1; constant in v.
        let ku = [-1.0, -1.0, -1.0, 0.0, 0.0, 1.0, 1.0, 1.0];
        let kv = [-1.0, -1.0, -1.0, 1.0, 1.0, 1.0];
        let tent = [1.0, 0.5, 0.0, 0.5, 1.0];
        let s = surface([3, 3], &ku, &kv, |i, _| tent[i]);
        let n = check(&s, |o, d| {
            // Each face z = x (x >= 0) and z = -x (x <= 0), the root on its own side.
            let right = (o.x - o.z) / (d.z - d.x);
            let left = (-o.x - o.z) / (d.z + d.x);
            let on = |t: f64, sign: f64| (sign * (o.x + d.x * t) >= 0.0).then_some(t);
            first(o, d, [on(right, 1.0), on(left, -1.0)].into_iter().flatten())
        });
        assert!(n > 150, "only {n} pixels hit");
    }
}
