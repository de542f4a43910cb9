//! The time-series figures of a pipeline run: the dune crests of every epoch on one map
//! over the first epoch's DEM, so the crests' migration reads as offset lines, and the
//! migration of each tracked crest over time.
//!
//! The crests are the workflow's to find and track (`workflow::crests`,
//! `workflow::crest_track`); this draws them: the DEM as grey shades (deeper is darker),
//! each epoch's crest lines in its own colour with each crest's id at the middle of its
//! first line, a legend and a scale bar; and a chart of each crest's migration since it
//! was first seen against time. Deterministic like every figure.

use std::path::Path;

use super::FigureError;
use super::draw::{Canvas, INK, Rgba};
use crate::field::Dem;

/// Colours of the epochs, in order (cycled past six): distinct on grey.
const EPOCH_COLORS: [Rgba; 6] = [
    Rgba(0, 90, 200, 255),
    Rgba(230, 60, 20, 255),
    Rgba(240, 190, 0, 255),
    Rgba(20, 160, 70, 255),
    Rgba(160, 40, 180, 255),
    Rgba(0, 190, 210, 255),
];

/// Text scale of the labels.
const TEXT: u32 = 2;
/// Margin around the map, pixels.
const MARGIN: f32 = 16.0;
/// The map's width, pixels.
const MAP_W: f32 = 900.0;

/// One tracked crest line, as the figures draw it.
#[derive(Clone, Copy, Debug)]
pub struct Tracked<'a> {
    /// The epoch, from 1.
    pub epoch: usize,
    /// The crest's id.
    pub id: usize,
    /// The vertices, world `(x, y)`.
    pub points: &'a [[f64; 2]],
    /// Its migration since the epoch before, metres.
    pub migration_m: Option<f64>,
}

/// Draws the crest map into `path` (PNG): `dem` as the background, the lines of every
/// epoch (`epochs` of them) in the epoch's colour, each crest's id at its first line.
pub fn write_crest_chart(
    path: &Path,
    dem: &Dem,
    epochs: usize,
    lines: &[Tracked<'_>],
) -> Result<(), FigureError> {
    let [x0, y0, x1, y1] = dem.extent();
    let scale = MAP_W / (x1 - x0) as f32;
    let map_h = ((y1 - y0) as f32 * scale).round();
    let legend_h = 3.0 * 10.0 * TEXT as f32;
    let (w, h) = (MAP_W + 2.0 * MARGIN, map_h + 2.0 * MARGIN + legend_h);
    let mut c = Canvas::new(w as u32, h as u32).ok_or(FigureError::Canvas {
        path: path.to_path_buf(),
        width: w as u32,
        height: h as u32,
    })?;
    let (lo, hi) = dem.finite_range();
    let span = (hi - lo).max(1e-6);
    let cell = [
        dem.geo().cell_width as f32 * scale,
        dem.geo().cell_height as f32 * scale,
    ];
    for row in 0..dem.height() {
        for col in 0..dem.width() {
            let v = dem.value(col, row).unwrap_or(f32::NAN);
            if !v.is_finite() {
                continue;
            }
            let g = (90.0 + 150.0 * (v - lo) / span) as u8;
            c.rect(
                MARGIN + col as f32 * cell[0],
                MARGIN + row as f32 * cell[1],
                cell[0].max(1.0),
                cell[1].max(1.0),
                Rgba(g, g, g, 255),
            );
        }
    }
    let to_px = |p: [f64; 2]| {
        (
            MARGIN + (p[0] - x0) as f32 * scale,
            MARGIN + (y1 - p[1]) as f32 * scale,
        )
    };
    let width = (0.8 * cell[0]).clamp(1.5, 3.0);
    for l in lines {
        let color = EPOCH_COLORS[(l.epoch - 1) % EPOCH_COLORS.len()];
        let px: Vec<(f32, f32)> = l.points.iter().map(|&p| to_px(p)).collect();
        polyline(&mut c, &px, color, width);
    }
    // Each id once, at the middle of the first line that carries it.
    let mut labelled = std::collections::BTreeSet::new();
    for l in lines {
        if labelled.insert(l.id) {
            let (x, y) = to_px(l.points[l.points.len() / 2]);
            c.text(x + 4.0, y - 4.0, 1, &l.id.to_string(), INK);
        }
    }
    let mut x = MARGIN;
    let y = MARGIN + map_h + 10.0;
    for e in 0..epochs {
        let color = EPOCH_COLORS[e % EPOCH_COLORS.len()];
        c.dot((x + 6.0, y + 7.0), 5.0, color);
        x += 16.0;
        x += c.text(x, y, TEXT, &format!("epoch {}", e + 1), INK) + 20.0;
    }
    // A scale bar of a round length near a fifth of the map.
    let target = (x1 - x0) / 5.0;
    let bar = [
        10.0, 20.0, 50.0, 100.0, 200.0, 500.0, 1000.0, 2000.0, 5000.0,
    ]
    .into_iter()
    .rfind(|&b| b <= target)
    .unwrap_or(target);
    let bar_px = bar as f32 * scale;
    let bx = MAP_W + MARGIN - bar_px;
    c.rect(bx, y + 4.0, bar_px, 4.0, INK);
    c.text(bx, y + 12.0, TEXT, &format!("{bar} m"), INK);
    let dir = path.parent().unwrap_or(Path::new("."));
    let name = path
        .file_name()
        .map_or("crests.png".into(), |n| n.to_string_lossy());
    super::write_png(&c.pixmap, dir, &name).map(|_| ())
}

/// Draws the migration chart into `path` (PNG): for each crest seen in two epochs or
/// more, its migration since it was first seen (the sum of its migrations normal to it)
/// against `times[e]`, the time of epoch `e + 1` (`unit` names it: years, or epochs).
pub fn write_migration_chart(
    path: &Path,
    times: &[f64],
    unit: &str,
    lines: &[Tracked<'_>],
) -> Result<(), FigureError> {
    let (w, h) = (900.0f32, 520.0f32);
    let mut c = Canvas::new(w as u32, h as u32).ok_or(FigureError::Canvas {
        path: path.to_path_buf(),
        width: w as u32,
        height: h as u32,
    })?;
    let mut ids: Vec<usize> = lines.iter().map(|l| l.id).collect();
    ids.sort_unstable();
    ids.dedup();
    // Each crest's cumulative migration at each epoch it is seen in, from the epoch it
    // is first seen until one where it moved by no measured amount; an epoch's
    // migration of a crest in several pieces is the pieces' mean weighted by length.
    let mut series: Vec<(usize, Vec<(f64, f64)>)> = Vec::new();
    for id in ids {
        let of: Vec<&Tracked<'_>> = lines.iter().filter(|l| l.id == id).collect();
        let first = of.iter().map(|l| l.epoch).min().unwrap_or(1);
        let mut total = 0.0;
        let mut pts = vec![(times[first - 1], 0.0)];
        for e in first + 1..=times.len() {
            let (mut sum, mut len) = (0.0, 0.0);
            for l in of.iter().filter(|l| l.epoch == e) {
                if let Some(m) = l.migration_m {
                    let w = polyline_len(l.points);
                    sum += w * m;
                    len += w;
                }
            }
            if len == 0.0 {
                break;
            }
            total += sum / len;
            pts.push((times[e - 1], total));
        }
        if pts.len() >= 2 {
            series.push((id, pts));
        }
    }
    let (t0, t1) = (times[0], times[times.len() - 1].max(times[0] + 1e-9));
    let ys = series.iter().flat_map(|(_, p)| p.iter().map(|q| q.1));
    let (lo, hi) = ys.fold((0.0f64, 1.0f64), |(a, b), y| (a.min(y), b.max(y)));
    let (left, right, top, bottom) = (90.0f32, w - 30.0, 40.0f32, h - 70.0);
    let to_px = |t: f64, y: f64| {
        (
            left + ((t - t0) / (t1 - t0)) as f32 * (right - left),
            bottom - ((y - lo) / (hi - lo)) as f32 * (bottom - top),
        )
    };
    c.line((left, top), (left, bottom), INK, 1.5);
    c.line((left, bottom), (right, bottom), INK, 1.5);
    for (e, &t) in times.iter().enumerate() {
        let (x, _) = to_px(t, lo);
        c.line((x, bottom), (x, bottom + 5.0), INK, 1.0);
        c.text(x - 12.0, bottom + 10.0, TEXT, &format!("{}", e + 1), INK);
    }
    for k in 0..=4 {
        let y = lo + (hi - lo) * f64::from(k) / 4.0;
        let (_, py) = to_px(t0, y);
        c.line((left - 5.0, py), (left, py), INK, 1.0);
        c.text(8.0, py - 7.0, TEXT, &format!("{y:.1}"), INK);
    }
    c.text(
        left,
        10.0,
        TEXT,
        "migration since first seen (m), per crest",
        INK,
    );
    c.text(
        left,
        h - 30.0,
        TEXT,
        &format!("epoch, placed by its time ({unit})"),
        INK,
    );
    for (k, (id, pts)) in series.iter().enumerate() {
        let color = EPOCH_COLORS[k % EPOCH_COLORS.len()];
        let px: Vec<(f32, f32)> = pts.iter().map(|&(t, y)| to_px(t, y)).collect();
        polyline(&mut c, &px, color, 2.0);
        for &p in &px {
            c.dot(p, 3.0, color);
        }
        let (x, y) = px[px.len() - 1];
        c.text(x + 4.0, y - 4.0, 1, &id.to_string(), INK);
    }
    let dir = path.parent().unwrap_or(Path::new("."));
    let name = path
        .file_name()
        .map_or("crest-migration.png".into(), |n| n.to_string_lossy());
    super::write_png(&c.pixmap, dir, &name).map(|_| ())
}

/// An open polyline through `px`, stroked as one path.
fn polyline(c: &mut Canvas, px: &[(f32, f32)], color: Rgba, width: f32) {
    let segments: Vec<_> = px.windows(2).map(|w| (w[0], w[1])).collect();
    c.segments(&segments, color, width);
}

fn polyline_len(points: &[[f64; 2]]) -> f64 {
    points
        .windows(2)
        .map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]))
        .sum()
}
