//! Speed against accuracy of the glyphs' LOD factor (issue 3, section 5): for each LOD
//! factor, the triangles the primitive generator emits per glyph, the CPU oracle's frame
//! time, and the geometric error of the tessellated glyph on screen; and the chart of
//! them in `docs/glyphs.md`.
//!
//! The error is measured, not estimated. Every side triangle of every glyph (as
//! [`super::glyphs::tessellate_glyph`] runs the real stages) is sampled on a barycentric
//! grid of step 1/8 (edges and interior); each sample of the flat triangle is compared
//! with the point of the exact surface at the same height and angle (the unit cylinder
//! for the tail, the cone `r = 1 - y` for the head), both projected to the window, and
//! the largest distance in pixels over the whole scene is the error. Caps are flat discs
//! in their own plane, so their points lie on the exact surface; the rim's sag shows up
//! on the side triangles that share it.
//!
//! The frame time is wall-clock time ([`Instant`]) of [`render::render`], the median
//! of [`TIMING_RUNS`] runs after one warm-up: it is a measurement of this machine, so the
//! chart, unlike the other figures, differs from run to run.

use std::path::{Path, PathBuf};
use std::time::Instant;

use glam::Vec3;
use rayon::prelude::*;

use super::draw::{ACCENT, Canvas, GREY, INK, Rgba, WIRE, text_width};
use super::glyphs::{MARGIN, TEXT, TEXT_LINE, canvas, corners, tessellate_glyph, world_to_window};
use super::{FigureError, write_png};
use crate::glyph::evaluate::{bilinear, surface};
use crate::glyph::geometry::{is_cap, is_head};
use crate::glyph::transform::to_world;
use crate::glyph::{self, GlyphLayerError};
use crate::glyph::{GlyphInstance, GlyphLayer, GlyphUniforms};
use crate::render;
use crate::scene::Scene;

/// The LOD factors measured, in pixels per tessellated edge.
pub const LOD_FACTORS: [f32; 7] = [0.5, 1.0, 2.0, 4.0, 8.0, 16.0, 32.0];

/// Timed renders per LOD factor (after one untimed warm-up); the median is reported.
pub const TIMING_RUNS: usize = 5;

/// One LOD factor's measurements.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LodRow {
    /// Pixels per tessellated edge.
    pub lod_factor: f32,
    /// Glyphs placed.
    pub glyphs: usize,
    /// Triangles emitted by the primitive generator, over the glyphs placed.
    pub triangles_per_glyph: f64,
    /// Median wall-clock time of one CPU oracle frame, in milliseconds.
    pub frame_ms: f64,
    /// Largest screen distance between a tessellated glyph and its exact surface, px.
    pub max_error_px: f32,
}

/// The scene of the measurement: 640x480, the dune field seen obliquely, a few hundred
/// glyphs.
pub const LOD_SCENE: &str = r#"
[image]
width = 640
height = 480

[camera]
eye = [0.0, -50.0, 42.0]
target = [0.0, 0.0, 0.0]
fov_y = 45.0
near = 1.0
far = 400.0

[glyphs]
field = { analytic = "dunes", size = [96, 96], rect = [-48.0, -48.0, 48.0, 48.0] }
spacing_mode = "default"
goal_spacing = 40.0
"#;

/// [`LOD_SCENE`], parsed.
///
/// # Panics
/// Only if the built-in scene text is invalid, which the tests exercise.
#[must_use]
pub fn lod_scene() -> Scene {
    Scene::parse(LOD_SCENE, Path::new("<lod trade-off scene>"))
        .expect("the built-in LOD scene parses")
}

/// Measures `scene` at every LOD factor of [`LOD_FACTORS`] (the scene's own LOD factor is
/// replaced; a scene without glyphs gives rows of zeros).
pub fn lod_tradeoff(scene: &Scene) -> Result<Vec<LodRow>, GlyphLayerError> {
    LOD_FACTORS
        .iter()
        .map(|&lod| {
            let mut s = scene.clone();
            if let Some(g) = s.glyphs.as_mut() {
                g.insert("lod_factor".into(), f64::from(lod).into());
            }
            let layer = glyph::prepare(&s)?;
            let frame = render::render(&s, layer.as_ref());
            let mut times: Vec<f64> = (0..TIMING_RUNS)
                .map(|_| {
                    let t = Instant::now();
                    let f = render::render(&s, layer.as_ref());
                    let ms = t.elapsed().as_secs_f64() * 1e3;
                    std::hint::black_box(f);
                    ms
                })
                .collect();
            times.sort_by(f64::total_cmp);
            let glyphs = layer.as_ref().map_or(0, |l| l.instances.len());
            let triangles_per_glyph = if glyphs > 0 {
                frame.stats.triangles_in as f64 / glyphs as f64
            } else {
                0.0
            };
            Ok(LodRow {
                lod_factor: lod,
                glyphs,
                triangles_per_glyph,
                frame_ms: times[times.len() / 2],
                max_error_px: layer.as_ref().map_or(0.0, max_screen_error),
            })
        })
        .collect()
}

/// The barycentric sample grid of step 1/8 over a triangle: corners, edges and interior.
fn samples() -> Vec<(f32, f32, f32)> {
    const N: u32 = 8;
    let mut s = Vec::new();
    for i in 0..=N {
        for j in 0..=N - i {
            let (a, b) = (i as f32 / N as f32, j as f32 / N as f32);
            s.push((a, b, 1.0 - a - b));
        }
    }
    s
}

/// The largest screen distance, in pixels, between a tessellated glyph of `layer` and
/// its exact surface (see the module docs).
#[must_use]
pub fn max_screen_error(layer: &GlyphLayer) -> f32 {
    let grid = samples();
    layer
        .instances
        .par_iter()
        .enumerate()
        .map(|(i, inst)| glyph_error(inst, i as u32, &layer.uniforms, &grid))
        .reduce(|| 0.0, f32::max)
}

fn glyph_error(
    inst: &GlyphInstance,
    index: u32,
    u: &GlyphUniforms,
    grid: &[(f32, f32, f32)],
) -> f32 {
    let mut worst = 0.0f32;
    for p in tessellate_glyph(inst, index, u, None) {
        if is_cap(p.part) {
            continue;
        }
        let head = is_head(p.part);
        let c = corners(&p);
        let g = &p.verts[0];
        // The evaluation stage's local positions at the generated points.
        let local: Vec<Vec3> = p
            .tess
            .coords
            .iter()
            .map(|t| surface(bilinear(c, t[0], t[1]), t[0], t[1], false, head).0)
            .collect();
        let screen =
            |q: Vec3| world_to_window(u, to_world(q, head, g.length, u.size, g.dir, g.center));
        for tri in p.tess.indices.chunks_exact(3) {
            let [a, b, d] = [0, 1, 2].map(|k| local[tri[k] as usize]);
            for &(wa, wb, wd) in grid {
                let s = a * wa + b * wb + d * wd;
                let r = (s.x * s.x + s.z * s.z).sqrt();
                if r.is_nan() || r <= 0.0 {
                    continue;
                }
                let radius = if head { 1.0 - s.y } else { 1.0 };
                let exact = Vec3::new(s.x / r * radius, s.y, s.z / r * radius);
                if let (Some(ps), Some(pe)) = (screen(s), screen(exact)) {
                    worst = worst.max(ps.truncate().distance(pe.truncate()));
                }
            }
        }
    }
    worst
}

/// The rows as a markdown table.
#[must_use]
pub fn lod_table_markdown(rows: &[LodRow]) -> String {
    let mut s = String::from(
        "| LOD factor (px) | glyphs | triangles per glyph | max error (px) | CPU frame (ms) |\n\
         | ---: | ---: | ---: | ---: | ---: |\n",
    );
    for r in rows {
        s.push_str(&format!(
            "| {} | {} | {:.1} | {:.2} | {:.1} |\n",
            r.lod_factor, r.glyphs, r.triangles_per_glyph, r.max_error_px, r.frame_ms
        ));
    }
    s
}

/// Measures [`lod_scene`] and writes the chart `glyphs-lod-tradeoff.png` into `dir`.
///
/// # Panics
/// Only if the built-in scene cannot be placed, which the tests exercise.
pub fn write_lod_tradeoff(dir: &Path) -> Result<(PathBuf, Vec<LodRow>), FigureError> {
    let rows = lod_tradeoff(&lod_scene()).expect("the built-in LOD scene places");
    Ok((write_lod_chart(dir, &rows)?, rows))
}

/// The chart's file name.
pub const CHART_NAME: &str = "glyphs-lod-tradeoff.png";

/// Draws `rows` as the chart `glyphs-lod-tradeoff.png` in `dir`: error, triangles per
/// glyph and frame time against the LOD factor on a log axis. The same rows give the
/// same bytes.
pub fn write_lod_chart(dir: &Path, rows: &[LodRow]) -> Result<PathBuf, FigureError> {
    super::create_dir(dir)?;
    let (pw, ph) = (330.0f32, 250.0f32);
    let left = 70.0;
    let cell_w = left + pw + MARGIN * 2.0;
    let top = MARGIN + 3.0 * TEXT_LINE;
    let ch = top + ph + 3.0 * TEXT_LINE + MARGIN;
    let cw = MARGIN + 3.0 * cell_w;
    let mut c = canvas(cw as u32, ch as u32).map_err(|(width, height)| FigureError::Canvas {
        path: dir.join(CHART_NAME),
        width,
        height,
    })?;
    let xs: Vec<f32> = rows.iter().map(|r| r.lod_factor).collect();
    let series: [(&str, &str, Vec<f64>, bool, Rgba); 3] = [
        (
            "geometric error",
            "px",
            rows.iter().map(|r| f64::from(r.max_error_px)).collect(),
            false,
            ACCENT,
        ),
        (
            "triangles per glyph",
            "",
            rows.iter().map(|r| r.triangles_per_glyph).collect(),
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
    let glyphs = rows.first().map_or(0, |r| r.glyphs);
    let heading = format!("speed against accuracy: 640x480, {glyphs} glyphs");
    c.text(MARGIN, MARGIN, TEXT, &heading, INK);
    for (k, (title, unit, ys, log_y, color)) in series.iter().enumerate() {
        let x = MARGIN + k as f32 * cell_w + left;
        let area = Area {
            x,
            y: top,
            w: pw,
            h: ph,
        };
        let t = if unit.is_empty() {
            title.to_string()
        } else {
            format!("{title} ({unit})")
        };
        c.text(x, top - 2.0 * TEXT_LINE + 4.0, TEXT, &t, INK);
        plot(&mut c, area, &xs, ys, *log_y, *color);
    }
    write_png(&c.pixmap, dir, CHART_NAME)
}

/// A plot's data area, in canvas pixels.
#[derive(Clone, Copy)]
struct Area {
    x: f32,
    y: f32,
    w: f32,
    h: f32,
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
    if v == 0.0 || v.abs() >= 10.0 {
        format!("{v:.0}")
    } else if v.abs() >= 1.0 {
        format!("{v:.1}")
    } else {
        format!("{v:.2}")
    }
}

/// Axes, ticks, labels and the polyline of `ys` against `xs` (log2 axis).
fn plot(c: &mut Canvas, a: Area, xs: &[f32], ys: &[f64], log_y: bool, color: Rgba) {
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
    let y_max = ys.iter().copied().fold(0.0f64, f64::max);
    let (ylo, yhi, ticks): (f64, f64, Vec<f64>) = if log_y {
        let lo = ys
            .iter()
            .copied()
            .filter(|v| *v > 0.0)
            .fold(f64::INFINITY, f64::min);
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
    let xl = "lod factor (px, log scale)";
    c.text(
        a.x + (a.w - text_width(xl, TEXT)) * 0.5,
        a.y + a.h + 10.0 + TEXT_LINE,
        TEXT,
        xl,
        INK,
    );
    let pts: Vec<(f32, f32)> = xs.iter().zip(ys).map(|(&x, &y)| (px(x), py(y))).collect();
    let segs: Vec<_> = pts.windows(2).map(|w| (w[0], w[1])).collect();
    c.segments(&segs, color, 2.5);
    for &p in &pts {
        c.dot(p, 4.0, color);
    }
}
