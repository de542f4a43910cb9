//! The log-log plot shared by the charts whose quantities span decades (error against
//! model size or time): whole-decade axes, their grid and labels, and the polylines
//! drawn over them. One frame for every such chart keeps them alike.

use super::chart::{self, Area};
use super::draw::{Canvas, INK, Rgba, text_width};
use super::glyphs::{TEXT, TEXT_LINE};

/// A log-log plot's data area over `[10^x0, 10^x1] x [10^y0, 10^y1]`.
#[derive(Clone, Copy)]
pub(super) struct Axes {
    pub(super) x: f32,
    pub(super) y: f32,
    pub(super) w: f32,
    pub(super) h: f32,
    /// `[x0, x1, y0, y1]`, the decades' exponents.
    pub(super) decades: [i32; 4],
}

impl Axes {
    /// Where the value `(vx, vy)` lands on the canvas.
    pub(super) fn at(&self, (vx, vy): (f64, f64)) -> (f32, f32) {
        let [x0, x1, y0, y1] = self.decades.map(f64::from);
        let tx = (vx.log10() - x0) / (x1 - x0);
        let ty = (vy.log10() - y0) / (y1 - y0);
        (
            self.x + tx as f32 * self.w,
            self.y + self.h - ty as f32 * self.h,
        )
    }
}

/// Whole decades around the positive finite values of `v`.
pub(super) fn decades(v: impl Iterator<Item = f64>) -> [i32; 2] {
    let (lo, hi) = v
        .filter(|x| x.is_finite() && *x > 0.0)
        .fold((f64::INFINITY, 0.0f64), |(lo, hi), x| {
            (lo.min(x), hi.max(x))
        });
    if !lo.is_finite() {
        return [0, 1];
    }
    let a = lo.log10().floor() as i32;
    let b = (hi.log10().ceil() as i32).max(a + 1);
    [a, b]
}

fn decade_label(e: i32) -> String {
    if (-3..0).contains(&e) {
        format!("{:.*}", e.unsigned_abs() as usize, 10f64.powi(e))
    } else if (0..=4).contains(&e) {
        format!("{:.0}", 10f64.powi(e))
    } else {
        format!("1e{e}")
    }
}

/// One polyline with dots, in the order given.
pub(super) struct Line {
    pub(super) pts: Vec<(f64, f64)>,
    pub(super) color: Rgba,
}

/// Axes, decade grid and labels, then the lines.
pub(super) fn plot(c: &mut Canvas, a: Axes, lines: &[Line], x_label: &str, y_label: &str) {
    frame(c, a, x_label, y_label);
    for l in lines {
        let pts: Vec<(f32, f32)> = l.pts.iter().map(|&p| a.at(p)).collect();
        let segs: Vec<_> = pts.windows(2).map(|w| (w[0], w[1])).collect();
        c.segments(&segs, l.color, 2.5);
        for &p in &pts {
            c.dot(p, 4.0, l.color);
        }
    }
}

/// The decade grid and its labels, the outline and the axes' labels.
pub(super) fn frame(c: &mut Canvas, a: Axes, x_label: &str, y_label: &str) {
    let [x0, x1, y0, y1] = a.decades;
    let light = Rgba(225, 225, 230, 255);
    for e in y0..=y1 {
        let (_, y) = a.at((10f64.powi(x0), 10f64.powi(e)));
        c.line((a.x, y), (a.x + a.w, y), light, 1.0);
        let l = decade_label(e);
        c.text(a.x - 8.0 - text_width(&l, TEXT), y - 7.0, TEXT, &l, INK);
    }
    for e in x0..=x1 {
        let (x, _) = a.at((10f64.powi(e), 10f64.powi(y0)));
        c.line((x, a.y), (x, a.y + a.h), light, 1.0);
        c.line((x, a.y + a.h), (x, a.y + a.h + 5.0), INK, 1.0);
        let l = decade_label(e);
        c.text(
            x - text_width(&l, TEXT) * 0.5,
            a.y + a.h + 10.0,
            TEXT,
            &l,
            INK,
        );
    }
    let area = Area {
        x: a.x,
        y: a.y,
        w: a.w,
        h: a.h,
    };
    chart::frame(c, area, x_label);
    c.text(a.x, a.y - TEXT_LINE, TEXT, y_label, INK);
}
