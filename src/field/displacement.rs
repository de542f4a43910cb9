//! The displacement field the glyphs show: dx, dy (and optional extra channels such as
//! the correlation coefficient) on a regular grid of cells over a world rectangle.
//!
//! The field is the one input of glyph placement that is data rather than a setting, so
//! both paths read it only through [`Field::sample`]: placement is CPU-side preparation
//! shared by the oracle and the GPU path (DESIGN.md, "the two paths share the programs'
//! CPU-side preparation").
//!
//! Conventions:
//! - Cell `(i, j)` (column i, row j) covers `[x0 + i*cw, x0 + (i+1)*cw] x [y0 + j*ch, ...]`
//!   with `cw = (x1 - x0) / width`, `ch = (y1 - y0) / height`; its value sits at the cell
//!   centre `x0 + (i + 0.5) * cw`. Storage is row-major, row 0 at `y0`.
//! - NaN is nodata. Infinities are accepted by [`Field::new`] (a correlation step may
//!   overflow) but placement treats them like nodata.
//! - Border rule of [`Field::sample`]: the field covers its whole rectangle. Inside the
//!   hull of the cell centres sampling is bilinear; in the outer half cell between that
//!   hull and the rectangle's edge the sample coordinate is clamped onto the hull (so the
//!   edge cells extend to the edge, as pixels of an image do); outside the rectangle the
//!   sample is NaN. A sample is NaN as soon as one of its four taps is NaN, even one with
//!   weight zero, so that a hole never shrinks depending on where a glyph lands.

use std::f64::consts::PI;

/// Why [`Field::new`] refused its arguments.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum FieldError {
    /// A grid without cells.
    #[error("field size {width}x{height}: both must be at least 1")]
    EmptyGrid {
        /// Columns asked for.
        width: usize,
        /// Rows asked for.
        height: usize,
    },
    /// A rectangle that is not finite or has no area.
    #[error("field rectangle {rect:?}: expected finite x0 < x1 and y0 < y1")]
    BadRect {
        /// x0, y0, x1, y1 as given.
        rect: [f32; 4],
    },
    /// A channel without one value per cell.
    #[error("channel `{name}` has {len} values; a {width}x{height} field needs {expected}")]
    ChannelLength {
        /// The channel.
        name: String,
        /// Values given.
        len: usize,
        /// Columns of the field.
        width: usize,
        /// Rows of the field.
        height: usize,
        /// Values needed: `width * height`.
        expected: usize,
    },
    /// A channel name given twice, or an extra channel called dx or dy.
    #[error("channel `{name}` appears twice (dx and dy are reserved)")]
    DuplicateChannel {
        /// The name.
        name: String,
    },
    /// A name that is none of [`ANALYTIC_FIELDS`].
    #[error("unknown analytic field `{name}`; expected one of {}", ANALYTIC_FIELDS.join(", "))]
    UnknownAnalytic {
        /// The name given.
        name: String,
    },
}

/// A displacement field over a world rectangle. See the module docs for the layout and
/// the border rule.
#[derive(Clone, Debug, PartialEq)]
pub struct Field {
    width: usize,
    height: usize,
    rect: [f32; 4],
    dx: Vec<f32>,
    dy: Vec<f32>,
    channels: Vec<(String, Vec<f32>)>,
}

/// The names [`Field::analytic`] knows.
pub const ANALYTIC_FIELDS: [&str; 6] = ["uniform", "vortex", "dunes", "seabed", "zero", "huge"];

impl Field {
    /// A field from its grid: `width x height` cells over `rect = [x0, y0, x1, y1]`, dx and
    /// dy row-major with row 0 at y0, and extra named channels of the same size.
    pub fn new(
        width: usize,
        height: usize,
        rect: [f32; 4],
        dx: Vec<f32>,
        dy: Vec<f32>,
        channels: Vec<(String, Vec<f32>)>,
    ) -> Result<Field, FieldError> {
        if width == 0 || height == 0 {
            return Err(FieldError::EmptyGrid { width, height });
        }
        let [x0, y0, x1, y1] = rect;
        if !(rect.iter().all(|v| v.is_finite()) && x0 < x1 && y0 < y1) {
            return Err(FieldError::BadRect { rect });
        }
        let expected = width * height;
        let check = |name: &str, len: usize| {
            if len == expected {
                Ok(())
            } else {
                Err(FieldError::ChannelLength {
                    name: name.to_string(),
                    len,
                    width,
                    height,
                    expected,
                })
            }
        };
        check("dx", dx.len())?;
        check("dy", dy.len())?;
        for (k, (name, values)) in channels.iter().enumerate() {
            check(name, values.len())?;
            if name == "dx" || name == "dy" || channels[..k].iter().any(|(n, _)| n == name) {
                return Err(FieldError::DuplicateChannel { name: name.clone() });
            }
        }
        Ok(Field {
            width,
            height,
            rect,
            dx,
            dy,
            channels,
        })
    }

    /// Columns of cells.
    #[must_use]
    pub fn width(&self) -> usize {
        self.width
    }

    /// Rows of cells.
    #[must_use]
    pub fn height(&self) -> usize {
        self.height
    }

    /// The world rectangle `[x0, y0, x1, y1]`.
    #[must_use]
    pub fn rect(&self) -> [f32; 4] {
        self.rect
    }

    /// The x displacement per cell, row-major.
    #[must_use]
    pub fn dx(&self) -> &[f32] {
        &self.dx
    }

    /// The y displacement per cell, row-major.
    #[must_use]
    pub fn dy(&self) -> &[f32] {
        &self.dy
    }

    /// The extra channels in the order given.
    #[must_use]
    pub fn channels(&self) -> &[(String, Vec<f32>)] {
        &self.channels
    }

    /// A channel by name: `dx`, `dy` or an extra one.
    #[must_use]
    pub fn channel(&self, name: &str) -> Option<&[f32]> {
        match name {
            "dx" => Some(&self.dx),
            "dy" => Some(&self.dy),
            _ => self
                .channels
                .iter()
                .find(|(n, _)| n == name)
                .map(|(_, v)| v.as_slice()),
        }
    }

    /// The world position of cell `(i, j)`'s centre.
    #[must_use]
    pub fn cell_centre(&self, i: usize, j: usize) -> [f32; 2] {
        let [x0, y0, x1, y1] = self.rect;
        let cw = (x1 - x0) / self.width as f32;
        let ch = (y1 - y0) / self.height as f32;
        [x0 + (i as f32 + 0.5) * cw, y0 + (j as f32 + 0.5) * ch]
    }

    /// Bilinear sample of `values` (one of this field's channels) at world `(x, y)`, with
    /// the border rule of the module docs. NaN outside the rectangle or next to nodata.
    #[must_use]
    pub fn sample(&self, values: &[f32], x: f32, y: f32) -> f32 {
        let [x0, y0, x1, y1] = self.rect;
        // Written as negated comparisons so that a NaN coordinate is outside too.
        if !(x >= x0 && x <= x1 && y >= y0 && y <= y1) {
            return f32::NAN;
        }
        let (i, fx) = axis(x, x0, x1, self.width);
        let (j, fy) = axis(y, y0, y1, self.height);
        let i1 = (i + 1).min(self.width - 1);
        let j1 = (j + 1).min(self.height - 1);
        let at = |i: usize, j: usize| values[j * self.width + i];
        let (v00, v10, v01, v11) = (at(i, j), at(i1, j), at(i, j1), at(i1, j1));
        if v00.is_nan() || v10.is_nan() || v01.is_nan() || v11.is_nan() {
            return f32::NAN;
        }
        // Weighted sums rather than `a + (b - a) * f`: the difference of two values of
        // opposite sign near f32::MAX overflows, the weighted sum does not.
        let (gx, gy) = (1.0 - fx, 1.0 - fy);
        let a = v00 * gx + v10 * fx;
        let b = v01 * gx + v11 * fx;
        a * gy + b * fy
    }

    /// `(dx, dy)` at world `(x, y)`.
    #[must_use]
    pub fn sample_displacement(&self, x: f32, y: f32) -> [f32; 2] {
        [self.sample(&self.dx, x, y), self.sample(&self.dy, x, y)]
    }

    /// A named analytic field on a `width x height` grid over `rect`, for tests and
    /// scenes. With `u, v` the cell centre's position in the rectangle as fractions in
    /// [0, 1] (f64, cast to f32 once at the end), and `e = min(x1-x0, y1-y0)`:
    ///
    /// - `uniform`: dx = 1, dy = 0.5 everywhere.
    /// - `vortex`: solid-body rotation about the rectangle's centre,
    ///   dx = -(y - yc) / (e/2), dy = (x - xc) / (e/2); |d| is 1 on the inscribed circle.
    /// - `dunes`: migration of crests along a dominant direction a = (cos 30°, sin 30°).
    ///   With the along-direction coordinate s = (p - p0)·a / e + 0.03 sin(2π·3 q) (q the
    ///   coordinate across a, which makes the crests sinuous) and the phase φ = 2π·5 s,
    ///   the displacement is m·a + 0.15 m cos φ · a⊥ with m = 0.6 + 0.4 sin φ (crests move
    ///   further than troughs, a slight lateral wobble). Channel `correlation` =
    ///   clamp(0.6 + 0.4 sin φ, 0, 1): 1 on the crests, down to 0.2 in the troughs.
    ///   Two circular holes of radius 0.08 (fractions of the rectangle) centred at
    ///   (0.3, 0.7) and (0.72, 0.28) are NaN in every channel (nodata where correlation
    ///   failed).
    /// - `seabed`: `dunes` with the seabed it moves: channel `z` = A sin φ, the crests'
    ///   height with A = 0.025 e, and channel `dz` = -(∂z/∂s_a)·m, the height change as
    ///   the profile moves by m along a (erosion on the stoss side, deposition on the lee),
    ///   ignoring the crests' sinuosity; both NaN in the holes.
    /// - `zero`: dx = dy = 0 (every glyph degenerates to its head).
    /// - `huge`: magnitudes near f32's limit: dx = ±3e38 and dy = ±1e38 in a checkerboard
    ///   of signs, with every fourth column at dx = f32::MAX, dy = 0 (overflows any naive
    ///   length computation).
    pub fn analytic(
        name: &str,
        width: usize,
        height: usize,
        rect: [f32; 4],
    ) -> Result<Field, FieldError> {
        if !ANALYTIC_FIELDS.contains(&name) {
            return Err(FieldError::UnknownAnalytic {
                name: name.to_string(),
            });
        }
        if width == 0 || height == 0 {
            return Err(FieldError::EmptyGrid { width, height });
        }
        let n = width * height;
        let (mut dx, mut dy) = (Vec::with_capacity(n), Vec::with_capacity(n));
        let mut corr = Vec::new();
        let (mut z, mut dz) = (Vec::new(), Vec::new());
        let [x0, y0, x1, y1] = rect.map(f64::from);
        let (w, h) = (x1 - x0, y1 - y0);
        let e = w.min(h);
        for j in 0..height {
            for i in 0..width {
                let u = (i as f64 + 0.5) / width as f64;
                let v = (j as f64 + 0.5) / height as f64;
                let (x, y) = (x0 + u * w, y0 + v * h);
                let (ddx, ddy) = match name {
                    "uniform" => (1.0, 0.5),
                    "vortex" => {
                        let r = 0.5 * e;
                        (-(y - (y0 + 0.5 * h)) / r, (x - (x0 + 0.5 * w)) / r)
                    }
                    "dunes" | "seabed" => {
                        let (c, s) = (libm::cos(PI / 6.0), libm::sin(PI / 6.0));
                        let along = ((x - x0) * c + (y - y0) * s) / e;
                        let across = (-(x - x0) * s + (y - y0) * c) / e;
                        let sd = along + 0.03 * libm::sin(2.0 * PI * 3.0 * across);
                        let phi = 2.0 * PI * 5.0 * sd;
                        let m = 0.6 + 0.4 * libm::sin(phi);
                        let lateral = 0.15 * m * libm::cos(phi);
                        let hole = |cu: f64, cv: f64| {
                            let (du, dv) = (u - cu, v - cv);
                            du * du + dv * dv < 0.08 * 0.08
                        };
                        if hole(0.3, 0.7) || hole(0.72, 0.28) {
                            corr.push(f32::NAN);
                            z.push(f32::NAN);
                            dz.push(f32::NAN);
                            (f64::NAN, f64::NAN)
                        } else {
                            corr.push((0.6 + 0.4 * libm::sin(phi)).clamp(0.0, 1.0) as f32);
                            // The crests' height profile, and its change as the crests
                            // move by m along a: minus the slope along a times m.
                            let amp = 0.025 * e;
                            z.push((amp * libm::sin(phi)) as f32);
                            let slope = amp * libm::cos(phi) * 2.0 * PI * 5.0 / e;
                            dz.push((-slope * m) as f32);
                            (m * c - lateral * s, m * s + lateral * c)
                        }
                    }
                    "zero" => (0.0, 0.0),
                    _ => {
                        if i % 4 == 3 {
                            (f64::from(f32::MAX), 0.0)
                        } else {
                            let sign = if (i + j) % 2 == 0 { 1.0 } else { -1.0 };
                            (3e38 * sign, -1e38 * sign)
                        }
                    }
                };
                dx.push(ddx as f32);
                dy.push(ddy as f32);
            }
        }
        let channels = match name {
            "dunes" => vec![("correlation".to_string(), corr)],
            "seabed" => vec![
                ("correlation".to_string(), corr),
                ("z".to_string(), z),
                ("dz".to_string(), dz),
            ],
            _ => Vec::new(),
        };
        Field::new(width, height, rect, dx, dy, channels)
    }
}

/// The tap index and weight along one axis: the continuous cell index of `x` clamped onto
/// the centres' hull (the border rule), split into its integer part (capped so that the
/// second tap exists) and fraction.
fn axis(x: f32, lo: f32, hi: f32, cells: usize) -> (usize, f32) {
    crate::numeric::tap_f32((x - lo) / (hi - lo) * cells as f32 - 0.5, cells)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ramp() -> Field {
        // value = column + 10 * row
        let (w, h) = (4, 3);
        let v: Vec<f32> = (0..w * h)
            .map(|k| (k % w) as f32 + 10.0 * (k / w) as f32)
            .collect();
        Field::new(w, h, [0.0, 0.0, 4.0, 3.0], v.clone(), v, vec![]).unwrap()
    }

    #[test]
    fn sample_at_cell_centres_is_the_cell_value() {
        let f = ramp();
        for j in 0..3 {
            for i in 0..4 {
                let [x, y] = f.cell_centre(i, j);
                assert_eq!(f.sample(f.dx(), x, y), i as f32 + 10.0 * j as f32);
            }
        }
    }

    #[test]
    fn sample_is_bilinear_between_centres() {
        let f = ramp();
        assert_eq!(f.sample(f.dx(), 1.0, 0.5), 0.5);
        assert_eq!(f.sample(f.dx(), 1.0, 1.0), 5.5);
    }

    #[test]
    fn sample_clamps_in_the_outer_half_cell_and_is_nan_outside() {
        let f = ramp();
        assert_eq!(f.sample(f.dx(), 0.0, 0.0), 0.0);
        assert_eq!(f.sample(f.dx(), 4.0, 3.0), 23.0);
        assert!(f.sample(f.dx(), -0.01, 1.0).is_nan());
        assert!(f.sample(f.dx(), 1.0, 3.01).is_nan());
        assert!(f.sample(f.dx(), f32::NAN, 1.0).is_nan());
    }

    #[test]
    fn sample_next_to_nodata_is_nan() {
        let mut v = vec![1.0; 16];
        v[15] = f32::NAN;
        let f = Field::new(4, 4, [0.0, 0.0, 4.0, 4.0], v.clone(), v, vec![]).unwrap();
        assert!(f.sample(f.dx(), 3.5, 3.5).is_nan());
        // Weight zero still counts: the centre of cell (2, 2) touches the hole.
        assert!(f.sample(f.dx(), 2.5, 2.5).is_nan());
        assert_eq!(f.sample(f.dx(), 1.5, 1.5), 1.0);
    }

    #[test]
    fn new_rejects_bad_input() {
        let r = [0.0, 0.0, 1.0, 1.0];
        assert!(matches!(
            Field::new(0, 1, r, vec![], vec![], vec![]),
            Err(FieldError::EmptyGrid { .. })
        ));
        assert!(matches!(
            Field::new(1, 1, [0.0, 0.0, 0.0, 1.0], vec![0.0], vec![0.0], vec![]),
            Err(FieldError::BadRect { .. })
        ));
        assert!(matches!(
            Field::new(2, 1, r, vec![0.0], vec![0.0, 0.0], vec![]),
            Err(FieldError::ChannelLength { .. })
        ));
        assert!(matches!(
            Field::new(
                1,
                1,
                r,
                vec![0.0],
                vec![0.0],
                vec![("dx".into(), vec![0.0])]
            ),
            Err(FieldError::DuplicateChannel { .. })
        ));
    }

    #[test]
    fn analytic_dunes_has_holes_and_correlation_in_unit_range() {
        let f = Field::analytic("dunes", 64, 64, [0.0, 0.0, 100.0, 100.0]).unwrap();
        let c = f.channel("correlation").unwrap();
        assert!(f.dx().iter().any(|v| v.is_nan()));
        assert!(
            c.iter()
                .filter(|v| !v.is_nan())
                .all(|&v| (0.0..=1.0).contains(&v))
        );
        let lo = c
            .iter()
            .copied()
            .filter(|v| !v.is_nan())
            .fold(1.0f32, f32::min);
        assert!(lo < 0.3, "correlation drops in troughs, min {lo}");
        assert!(Field::analytic("nope", 2, 2, [0.0, 0.0, 1.0, 1.0]).is_err());
    }

    #[test]
    fn analytic_seabed_is_dunes_with_a_height_and_its_change_by_the_migration() {
        let rect = [0.0, 0.0, 100.0, 100.0];
        let d = Field::analytic("dunes", 64, 64, rect).unwrap();
        let s = Field::analytic("seabed", 64, 64, rect).unwrap();
        assert_eq!(
            d.dx().iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
            s.dx().iter().map(|v| v.to_bits()).collect::<Vec<_>>()
        );
        let (z, dz) = (s.channel("z").unwrap(), s.channel("dz").unwrap());
        // The height moved by the displacement: z(p) - z(p - d) ≈ dz to first order,
        // checked by finite differences along the dominant direction at the cells'
        // centres (the sinuous term left out of dz is 3% of the phase).
        let a = (
            libm::cosf(std::f32::consts::PI / 6.0),
            libm::sinf(std::f32::consts::PI / 6.0),
        );
        let mut worst = 0.0f32;
        let mut rms = (0.0f64, 0usize);
        for j in 8..56 {
            for i in 8..56 {
                let [x, y] = s.cell_centre(i, j);
                let k = j * 64 + i;
                if dz[k].is_nan() {
                    continue;
                }
                let h = 0.05;
                let zp = s.sample(z, x + a.0 * h, y + a.1 * h);
                let zm = s.sample(z, x - a.0 * h, y - a.1 * h);
                let m = s.dx()[k] * a.0 + s.dy()[k] * a.1;
                if zp.is_nan() || zm.is_nan() {
                    continue;
                }
                let want = -(zp - zm) / (2.0 * h) * m;
                worst = worst.max(dz[k].abs());
                rms.0 += f64::from((want - dz[k]).powi(2));
                rms.1 += 1;
            }
        }
        let rms = (rms.0 / rms.1 as f64).sqrt();
        assert!(worst > 0.3, "dz reaches {worst}");
        assert!(rms < 0.25 * f64::from(worst), "rms {rms} against {worst}");
    }
}
