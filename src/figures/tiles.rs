//! The tiled DEM as a figure: the whole DEM hill-shaded with the tile borders drawn thin,
//! and a close-up across a corner where four tiles meet, sampled from the fitted tiles
//! (a seam shows as a crease in the shading) and from the stitched ones, with what the
//! stitch changed between them.
//!
//! Hill shading shows what a height colour map hides: a jump of a few centimetres in a
//! seabed tens of metres deep is invisible in colour, but a jump in slope turns the
//! light. The light comes from the north-west, 45 degrees up, the usual convention;
//! heights are exaggerated by [`EXAGGERATION`] so a gentle dune flank still shades, and
//! five times more in the close-ups, which are shaded with their mean slope taken out.

use std::path::Path;

use tiny_skia::{ColorU8, Pixmap};

use super::FigureError;
use super::draw::{Canvas, INK, Rgba};
use crate::field::Dem;

/// Vertical exaggeration of the overview's shading.
pub const EXAGGERATION: f64 = 4.0;
/// Vertical exaggeration of the close-ups: a seam is a jump in slope of a few percent.
pub const CLOSE_EXAGGERATION: f64 = 20.0;
/// The overview's width in pixels.
const OVERVIEW_W: u32 = 640;
/// Cells each way in the close-ups, centred on the corner.
const CLOSE_CELLS: usize = 48;
/// Pixels per cell in the close-ups.
const CLOSE_PX: u32 = 5;
const MARGIN: u32 = 16;
const TITLE: u32 = 28;
const BORDER: Rgba = Rgba(220, 40, 30, 200);

/// The gradient `(dz/dx, dz/dy)` at cell `(col, row)`, central differences (NaN at the
/// edge and next to nodata).
fn gradient(dem: &Dem, col: usize, row: usize) -> [f64; 2] {
    let z = |c: usize, r: usize| f64::from(dem.value(c, r).unwrap_or(f32::NAN));
    let (w, h) = (dem.width(), dem.height());
    if col == 0 || row == 0 || col + 1 >= w || row + 1 >= h {
        return [f64::NAN; 2];
    }
    let g = dem.geo();
    // Rows run southwards.
    [
        (z(col + 1, row) - z(col - 1, row)) / (2.0 * g.cell_width),
        (z(col, row - 1) - z(col, row + 1)) / (2.0 * g.cell_height),
    ]
}

/// The shade in 0..=1 of a cell of gradient `[dzdx, dzdy]` less `tilt` (NaN stays NaN).
fn shade(dem: &Dem, col: usize, row: usize, exaggeration: f64, tilt: [f64; 2]) -> f64 {
    let [dzdx, dzdy] = gradient(dem, col, row);
    let n = [
        -exaggeration * (dzdx - tilt[0]),
        -exaggeration * (dzdy - tilt[1]),
        1.0,
    ];
    let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
    let light = [-0.5, 0.5, std::f64::consts::FRAC_1_SQRT_2];
    ((n[0] * light[0] + n[1] * light[1] + n[2] * light[2]) / len).max(0.0)
}

fn grey(s: f64) -> ColorU8 {
    if !s.is_finite() {
        return ColorU8::from_rgba(255, 255, 255, 255);
    }
    let g = (40.0 + 215.0 * s).round().clamp(0.0, 255.0) as u8;
    ColorU8::from_rgba(g, g, g, 255)
}

/// Paints `dem`'s `window` (`[first column, first row, columns, rows]`) at `px` pixels
/// per cell, its top-left corner at `at` of `pixmap`.
fn paint(
    pixmap: &mut Pixmap,
    dem: &Dem,
    at: (u32, u32),
    window: [usize; 4],
    px: u32,
    tilt: [f64; 2],
) {
    let [c0, r0, cols, rows] = window;
    let width = pixmap.width() as usize;
    let pixels = pixmap.pixels_mut();
    for r in 0..rows {
        for c in 0..cols {
            let color = grey(shade(dem, c0 + c, r0 + r, CLOSE_EXAGGERATION, tilt)).premultiply();
            for dy in 0..px {
                for dx in 0..px {
                    let x = at.0 as usize + c * px as usize + dx as usize;
                    let y = at.1 as usize + r * px as usize + dy as usize;
                    pixels[y * width + x] = color;
                }
            }
        }
    }
}

/// Draws the figure into `path` (PNG): `stitched` whole with the borders of tiles of
/// `tile_size`, and close-ups of `unstitched` and `stitched` around the grid point
/// `corner` (CRS). Both DEMs share one grid.
pub fn write_tile_map(
    path: &Path,
    stitched: &Dem,
    unstitched: &Dem,
    tile_size: f64,
    corner: [f64; 2],
) -> Result<(), FigureError> {
    let (w, h) = (stitched.width(), stitched.height());
    let step = (w as f64 / f64::from(OVERVIEW_W)).ceil().max(1.0) as usize;
    let (ow, oh) = ((w / step) as u32, (h / step) as u32);
    let close = CLOSE_CELLS as u32 * CLOSE_PX;
    let width = MARGIN * 3 + ow + close;
    let height = (MARGIN * 2 + TITLE + oh).max(MARGIN * 4 + 3 * (TITLE + close));
    let mut c = Canvas::new(width, height).ok_or(FigureError::Canvas {
        path: path.to_path_buf(),
        width,
        height,
    })?;
    // The overview, one cell in `step` each way.
    {
        let pw = c.pixmap.width() as usize;
        let pixels = c.pixmap.pixels_mut();
        for r in 0..oh as usize {
            for col in 0..ow as usize {
                let color = grey(shade(
                    stitched,
                    col * step,
                    r * step,
                    EXAGGERATION,
                    [0.0; 2],
                ))
                .premultiply();
                let (x, y) = (MARGIN as usize + col, (MARGIN + TITLE) as usize + r);
                pixels[y * pw + x] = color;
            }
        }
    }
    let g = stitched.geo();
    let to_px = |x: f64, y: f64| {
        (
            MARGIN as f32 + ((x - g.left) / g.cell_width / step as f64) as f32,
            (MARGIN + TITLE) as f32 + ((g.top - y) / g.cell_height / step as f64) as f32,
        )
    };
    let [x0, y0, x1, y1] = stitched.extent();
    let mut k = (x0 / tile_size).ceil();
    while k * tile_size < x1 {
        c.line(
            to_px(k * tile_size, y0),
            to_px(k * tile_size, y1),
            BORDER,
            1.0,
        );
        k += 1.0;
    }
    let mut k = (y0 / tile_size).ceil();
    while k * tile_size < y1 {
        c.line(
            to_px(x0, k * tile_size),
            to_px(x1, k * tile_size),
            BORDER,
            1.0,
        );
        k += 1.0;
    }
    c.text(
        MARGIN as f32,
        MARGIN as f32,
        2,
        "stitched tiles, borders in red",
        INK,
    );
    // The close-ups' window, centred on the corner.
    let cc = ((corner[0] - g.left) / g.cell_width).round() as usize;
    let cr = ((g.top - corner[1]) / g.cell_height).round() as usize;
    let half = CLOSE_CELLS / 2;
    let c0 = cc.saturating_sub(half).min(w.saturating_sub(CLOSE_CELLS));
    let r0 = cr.saturating_sub(half).min(h.saturating_sub(CLOSE_CELLS));
    let window = [c0, r0, CLOSE_CELLS.min(w), CLOSE_CELLS.min(h)];
    let (a, b) = (
        to_px(
            g.left + c0 as f64 * g.cell_width,
            g.top - r0 as f64 * g.cell_height,
        ),
        to_px(
            g.left + (c0 + CLOSE_CELLS) as f64 * g.cell_width,
            g.top - (r0 + CLOSE_CELLS) as f64 * g.cell_height,
        ),
    );
    c.outline(&[a, (b.0, a.1), b, (a.0, b.1), a], INK, 1.5);
    // The close-ups are shaded with the window's mean slope taken out, so the light
    // turns with the slope's changes, where a seam is, not with the flank it lies on.
    let (mut sum, mut n) = ([0.0f64; 2], 0.0);
    for r in r0..r0 + window[3] {
        for col in c0..c0 + window[2] {
            let g = gradient(stitched, col, r);
            if g[0].is_finite() && g[1].is_finite() {
                sum = [sum[0] + g[0], sum[1] + g[1]];
                n += 1.0;
            }
        }
    }
    let tilt = if n > 0.0 {
        [sum[0] / n, sum[1] / n]
    } else {
        [0.0; 2]
    };
    let cx = MARGIN * 2 + ow;
    for (n, (dem, label)) in [
        (unstitched, "fitted, not stitched"),
        (stitched, "stitched C1"),
    ]
    .into_iter()
    .enumerate()
    {
        let y = MARGIN + n as u32 * (TITLE + close + MARGIN);
        c.text(cx as f32, y as f32, 2, label, INK);
        paint(&mut c.pixmap, dem, (cx, y + TITLE), window, CLOSE_PX, tilt);
    }
    // What the stitch changed: stitched minus fitted, red up and blue down, white at 0,
    // full colour at the window's largest change.
    let diff = |col: usize, r: usize| {
        let (a, b) = (stitched.value(col, r), unstitched.value(col, r));
        match (a, b) {
            (Some(a), Some(b)) if a.is_finite() && b.is_finite() => f64::from(a - b),
            _ => f64::NAN,
        }
    };
    let mut largest = 0.0f64;
    for r in r0..r0 + window[3] {
        for col in c0..c0 + window[2] {
            let d = diff(col, r);
            if d.is_finite() {
                largest = largest.max(d.abs());
            }
        }
    }
    let y = MARGIN + 2 * (TITLE + close + MARGIN);
    c.text(
        cx as f32,
        y as f32,
        2,
        &format!("change, +-{:.3} m", largest),
        INK,
    );
    {
        let pw = c.pixmap.width() as usize;
        let pixels = c.pixmap.pixels_mut();
        for r in 0..window[3] {
            for col in 0..window[2] {
                let d = diff(c0 + col, r0 + r) / largest.max(1e-12);
                let color = if d.is_finite() {
                    let t = (255.0 * (1.0 - d.abs().min(1.0))).round() as u8;
                    if d >= 0.0 {
                        ColorU8::from_rgba(255, t, t, 255)
                    } else {
                        ColorU8::from_rgba(t, t, 255, 255)
                    }
                } else {
                    ColorU8::from_rgba(255, 255, 255, 255)
                }
                .premultiply();
                for dy in 0..CLOSE_PX as usize {
                    for dx in 0..CLOSE_PX as usize {
                        let px = cx as usize + col * CLOSE_PX as usize + dx;
                        let py = (y + TITLE) as usize + r * CLOSE_PX as usize + dy;
                        pixels[py * pw + px] = color;
                    }
                }
            }
        }
    }
    let dir = path.parent().unwrap_or(Path::new("."));
    let name = path
        .file_name()
        .map_or("tiles.png".into(), |n| n.to_string_lossy());
    super::write_png(&c.pixmap, dir, &name).map(|_| ())
}
