//! Fig. 6: what the LOD factor does to one glyph, shaded and wired at three factors.

use glam::Vec3;
use tiny_skia::Pixmap;

use super::close_up::{CLOSE_UP_BIAS, Shot, close_up_layer, draw_wire, real_wire, render_real};
use super::{MARGIN, TEXT, TEXT_LINE, canvas, framed};
use crate::figures::CanvasSize;
use crate::figures::draw::INK;

/// The wireframe drawn over shaded glyphs: dark enough to read on every viridis colour.
const WIRE_DARK: [f32; 4] = [0.05, 0.05, 0.1, 1.0];

const OBLIQUE: Shot = Shot {
    eye: Vec3::new(4.4, 2.6, 3.2),
    target: Vec3::new(0.0, -0.3, 0.0),
    up: Vec3::Z,
    fov_deg: 30.0,
    width: 300,
    height: 300,
};

/// The LOD factors of Fig. 6: coarse, middle, fine.
pub const FIG6_LOD_FACTORS: [f32; 3] = [24.0, 8.0, 2.0];

/// Fig. 6: the glyph shaded (top row) and with its triangles (bottom row) at three LOD
/// factors.
pub(super) fn render() -> Result<Pixmap, CanvasSize> {
    let (w, h) = (OBLIQUE.width as f32, OBLIQUE.height as f32);
    let top = MARGIN + 2.0 * TEXT_LINE;
    let cw = MARGIN + 3.0 * (w + MARGIN);
    let ch = top + 2.0 * h + 2.0 * MARGIN;
    let mut c = canvas(cw as u32, ch as u32)?;
    let names = ["low", "middle", "high"];
    for (k, lod) in FIG6_LOD_FACTORS.into_iter().enumerate() {
        let layer = close_up_layer(OBLIQUE, lod);
        let (shaded, stats) = render_real(&layer);
        let mut wired = shaded.clone();
        let (caps, sides) = real_wire(&layer);
        draw_wire(&mut wired, &caps, WIRE_DARK, CLOSE_UP_BIAS);
        draw_wire(&mut wired, &sides, WIRE_DARK, CLOSE_UP_BIAS);
        let x = MARGIN + k as f32 * (w + MARGIN);
        for (row, fb) in [&shaded, &wired].into_iter().enumerate() {
            let y = top + row as f32 * (h + MARGIN);
            framed(&mut c, fb, x, y);
        }
        let title = format!(
            "({}) {}: lod {} px",
            (b'a' + k as u8) as char,
            names[k],
            lod
        );
        c.text(x, MARGIN, TEXT, &title, INK);
        let sub = format!("{} triangles", stats.triangles_in);
        c.text(x, MARGIN + TEXT_LINE, TEXT, &sub, INK);
    }
    Ok(c.pixmap)
}
