//! The chart of the glyphs' LOD trade-off in `docs/glyphs.md`, `glyphs-lod-tradeoff.png`:
//! geometric error, triangles per glyph and the CPU oracle's frame time against the LOD
//! factor, drawn from the CSV file the benchmark writes ([`lod`](super::lod) says what
//! is in it and why the timing is not taken here). The same file gives the same bytes.

use std::path::{Path, PathBuf};

use super::draw::{ACCENT, Canvas, GREY, INK, Rgba, WIRE, text_width};
use super::glyphs::{MARGIN, TEXT, TEXT_LINE, canvas};
use super::lod::{CSV_NAME, LodRow, parse_csv};
use super::{FigureError, write_png};

/// The chart's file name.
pub const CHART_NAME: &str = "glyphs-lod-tradeoff.png";

/// Draws the chart into `dir` from `data/glyph-lod-tradeoff.csv`; `None` (and nothing
/// written) when there is no such file, as in a checkout without the benchmark's output.
pub fn write_lod_tradeoff(dir: &Path, data: &Path) -> Result<Option<PathBuf>, FigureError> {
    let Some((path, text)) = super::read_chart_data(data, CSV_NAME)? else {
        return Ok(None);
    };
    write_lod_chart(dir, &parse_csv(&path, &text)?).map(Some)
}

/// Draws `rows` as the chart `glyphs-lod-tradeoff.png` in `dir`: error, triangles per
/// glyph and frame time against the LOD factor on a log axis.
pub fn write_lod_chart(dir: &Path, rows: &[LodRow]) -> Result<PathBuf, FigureError> {
    super::create_dir(dir)?;
    let (mut c, panels) = three_panels(dir, CHART_NAME, 3.0)?;
    let xs: Vec<f32> = rows.iter().map(|r| r.measured.lod_factor).collect();
    let series: [(&str, &str, Vec<f64>, bool, Rgba); 3] = [
        (
            "geometric error",
            "px",
            rows.iter()
                .map(|r| f64::from(r.measured.max_error_px))
                .collect(),
            false,
            ACCENT,
        ),
        (
            "triangles per glyph",
            "",
            rows.iter()
                .map(|r| r.measured.triangles_per_glyph())
                .collect(),
            true,
            WIRE,
        ),
        (
            "cpu oracle frame time",
            "ms",
            rows.iter().map(|r| r.frame_ms).collect(),
            false,
            Rgba(40, 140, 60, 255),
        ),
    ];
    let glyphs = rows.first().map_or(0, |r| r.measured.glyphs);
    let heading = format!("speed against accuracy: 640x480, {glyphs} glyphs");
    c.text(MARGIN, MARGIN, TEXT, &heading, INK);
    for (k, (title, unit, ys, log_y, color)) in series.iter().enumerate() {
        let area = panels.area(k);
        let t = if unit.is_empty() {
            title.to_string()
        } else {
            format!("{title} ({unit})")
        };
        c.text(area.x, panels.top - 2.0 * TEXT_LINE + 4.0, TEXT, &t, INK);
        plot(
            &mut c,
            area,
            &xs,
            &[Series { ys, color: *color }],
            *log_y,
            "lod factor (px, log scale)",
            false,
        );
    }
    write_png(&c.pixmap, dir, CHART_NAME)
}

/// Three plots side by side, each 330 x 250 with room on its left for the tick labels,
/// under a heading of some lines of text: the layout of the trade-off charts.
pub(super) struct Panels {
    /// Where the plots' data areas start, from the top.
    pub(super) top: f32,
    cell_w: f32,
    left: f32,
}

impl Panels {
    /// The data area of plot `k` (0 to 2).
    pub(super) fn area(&self, k: usize) -> Area {
        Area {
            x: MARGIN + k as f32 * self.cell_w + self.left,
            y: self.top,
            w: 330.0,
            h: 250.0,
        }
    }
}

/// A canvas for three panels under `heading_lines` lines of text, and their layout; the
/// error names `dir/name`.
pub(super) fn three_panels(
    dir: &Path,
    name: &str,
    heading_lines: f32,
) -> Result<(Canvas, Panels), FigureError> {
    let (pw, ph) = (330.0f32, 250.0f32);
    let left = 70.0;
    let cell_w = left + pw + MARGIN * 2.0;
    let top = MARGIN + heading_lines * TEXT_LINE;
    let ch = top + ph + 3.0 * TEXT_LINE + MARGIN;
    let cw = MARGIN + 3.0 * cell_w;
    let c = canvas(cw as u32, ch as u32).map_err(|(width, height)| FigureError::Canvas {
        path: dir.join(name),
        width,
        height,
    })?;
    Ok((c, Panels { top, cell_w, left }))
}

/// A plot's data area, in canvas pixels.
#[derive(Clone, Copy)]
pub(super) struct Area {
    pub(super) x: f32,
    pub(super) y: f32,
    pub(super) w: f32,
    pub(super) h: f32,
}

/// The outline of a plot's data area and its x-axis label centred under the tick
/// labels: the frame every chart of the figures shares.
pub(super) fn frame(c: &mut Canvas, a: Area, x_label: &str) {
    c.outline(
        &[
            (a.x, a.y),
            (a.x + a.w, a.y),
            (a.x + a.w, a.y + a.h),
            (a.x, a.y + a.h),
        ],
        GREY,
        1.0,
    );
    c.text(
        a.x + (a.w - text_width(x_label, TEXT)) * 0.5,
        a.y + a.h + 10.0 + TEXT_LINE,
        TEXT,
        x_label,
        INK,
    );
}

/// One polyline of a plot. Points whose value is not finite (not measured) are left
/// out, and so are the segments to them.
pub(super) struct Series<'a> {
    pub(super) ys: &'a [f64],
    pub(super) color: Rgba,
}

/// A step of 1, 2 or 5 times a power of ten giving at most `ticks` steps up to `max`.
fn nice_step(max: f64, ticks: u32) -> f64 {
    let raw = (max / f64::from(ticks)).max(1e-12);
    let p = 10f64.powf(raw.log10().floor());
    [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * p)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * p)
}

fn tick_label(v: f64) -> String {
    if v.abs() >= 1e5 {
        // Powers of ten on a log axis: "1e6" fits where "1000000" would not.
        format!("{v:e}")
    } else if v == 0.0 || v.abs() >= 10.0 {
        format!("{v:.0}")
    } else if v.abs() >= 1.0 {
        format!("{v:.1}")
    } else {
        format!("{v:.2}")
    }
}

/// Axes, ticks, labels and the polylines of `series` against `xs` (log2 axis, labelled
/// `x_label`); with `diagonal`, the line y = x as well (and the y range holds it).
pub(super) fn plot(
    c: &mut Canvas,
    a: Area,
    xs: &[f32],
    series: &[Series<'_>],
    log_y: bool,
    x_label: &str,
    diagonal: bool,
) {
    let (Some(&x_lo), Some(&x_hi)) = (xs.first(), xs.last()) else {
        return;
    };
    let (lx0, lx1) = (f64::from(x_lo).log2(), f64::from(x_hi).log2());
    let px = |x: f32| {
        let t = if lx1 > lx0 {
            (f64::from(x).log2() - lx0) / (lx1 - lx0)
        } else {
            0.5
        };
        a.x + 8.0 + t as f32 * (a.w - 16.0)
    };
    let diagonal_ys: Vec<f64> = if diagonal {
        xs.iter().map(|&x| f64::from(x)).collect()
    } else {
        Vec::new()
    };
    let all = || {
        series
            .iter()
            .flat_map(|s| s.ys.iter().copied())
            .chain(diagonal_ys.iter().copied())
            .filter(|v| v.is_finite())
    };
    let y_max = all().fold(0.0f64, f64::max);
    let (ylo, yhi, ticks): (f64, f64, Vec<f64>) = if log_y {
        let lo = all().filter(|v| *v > 0.0).fold(f64::INFINITY, f64::min);
        let lo = if lo.is_finite() {
            lo.log10().floor()
        } else {
            0.0
        };
        let hi = y_max.max(1.0).log10().ceil().max(lo + 1.0);
        let t = (lo as i32..=hi as i32).map(|e| 10f64.powi(e)).collect();
        (lo, hi, t)
    } else {
        let step = nice_step(y_max.max(1e-6), 5);
        let hi = (y_max / step).ceil().max(1.0) * step;
        let n = (hi / step).round() as u32;
        (0.0, hi, (0..=n).map(|i| f64::from(i) * step).collect())
    };
    let py = |v: f64| {
        let t = if log_y {
            (v.max(1e-12).log10() - ylo) / (yhi - ylo)
        } else {
            (v - ylo) / (yhi - ylo)
        };
        a.y + a.h - t as f32 * a.h
    };
    // Grid and y ticks.
    for &t in &ticks {
        let y = py(t);
        c.line((a.x, y), (a.x + a.w, y), Rgba(225, 225, 230, 255), 1.0);
        let l = tick_label(t);
        c.text(a.x - 8.0 - text_width(&l, TEXT), y - 7.0, TEXT, &l, INK);
    }
    // x ticks.
    for &x in xs {
        let xp = px(x);
        c.line((xp, a.y + a.h), (xp, a.y + a.h + 5.0), INK, 1.0);
        let l = if x < 1.0 {
            format!("{x}")
        } else {
            format!("{x:.0}")
        };
        c.text(
            xp - text_width(&l, TEXT) * 0.5,
            a.y + a.h + 10.0,
            TEXT,
            &l,
            INK,
        );
    }
    frame(c, a, x_label);
    if diagonal {
        let (d0, d1) = (f64::from(x_lo), f64::from(x_hi));
        c.line((px(x_lo), py(d0)), (px(x_hi), py(d1)), GREY, 1.5);
    }
    for s in series {
        let pts: Vec<Option<(f32, f32)>> = xs
            .iter()
            .zip(s.ys)
            .map(|(&x, &y)| y.is_finite().then(|| (px(x), py(y))))
            .collect();
        let segs: Vec<_> = pts
            .windows(2)
            .filter_map(|w| Some((w[0]?, w[1]?)))
            .collect();
        c.segments(&segs, s.color, 2.5);
        for p in pts.iter().flatten() {
            c.dot(*p, 4.0, s.color);
        }
    }
}
