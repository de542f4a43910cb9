//! The time-series figure of a pipeline run: the dune crests of every epoch on one map
//! over the first epoch's DEM, so the crests' migration reads as offset lines.
//!
//! The crests are the workflow's to find (`workflow::crests`); this draws them: the DEM
//! as grey shades (deeper is darker), each epoch's crest cells as dots of its own
//! colour, a legend and a scale bar. Deterministic like every figure.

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

/// Draws the crest map into `path` (PNG): `dem` as the background, `crests[e]` the crest
/// cells (world `x, y`) of epoch `e + 1`.
pub fn write_crest_chart(
    path: &Path,
    dem: &Dem,
    crests: &[Vec<[f64; 2]>],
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
    let radius = (0.6 * cell[0]).clamp(1.0, 3.0);
    for (e, cells) in crests.iter().enumerate() {
        let color = EPOCH_COLORS[e % EPOCH_COLORS.len()];
        for &p in cells {
            c.dot(to_px(p), radius, color);
        }
    }
    let mut x = MARGIN;
    let y = MARGIN + map_h + 10.0;
    for e in 0..crests.len() {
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
