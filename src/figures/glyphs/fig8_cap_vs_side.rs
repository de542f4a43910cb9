//! Fig. 8: caps against sides. A cap becomes a disc and needs rings; a side only needs
//! cutting around the circumference. The glyph from two views with caps and sides
//! wired in two colours, and the (u, v) domains the control stage's levels give them.

use glam::Vec3;
use tiny_skia::Pixmap;

use super::close_up::{CLOSE_UP_BIAS, Shot, close_up_layer, draw_wire, real_wire, render_real};
use super::stages::tessellate_glyph;
use super::{MARGIN, TEXT, TEXT_LINE, canvas, framed};
use crate::figures::CanvasSize;
use crate::figures::draw::{ACCENT, Canvas, INK, Rgba, WIRE};
use crate::glyph::GlyphPatch;
use crate::pipeline::PatchControl;
use crate::tess::Tessellation;

const WIRE_CAP: [f32; 4] = [0.92, 0.47, 0.0, 1.0];
const WIRE_SIDE: [f32; 4] = [0.12, 0.31, 0.78, 1.0];

const BEHIND: Shot = Shot {
    eye: Vec3::new(1.3, -7.0, 1.8),
    target: Vec3::new(0.0, -0.5, 0.0),
    up: Vec3::Z,
    fov_deg: 30.0,
    width: 300,
    height: 300,
};

const SIDE: Shot = Shot {
    eye: Vec3::new(6.5, -0.6, 1.4),
    target: Vec3::new(0.0, -0.25, 0.0),
    up: Vec3::Z,
    fov_deg: 30.0,
    width: 300,
    height: 300,
};

const FIG8_LOD: f32 = 12.0;

/// One patch's (u, v) domain with its triangles, in a `side`-pixel square at (x, y),
/// u to the right and v up.
fn domain(c: &mut Canvas, x: f32, y: f32, side: f32, t: &Tessellation, color: Rgba) {
    let at = |p: [f32; 3]| (x + p[0] * side, y + side - p[1] * side);
    let mut segs = Vec::new();
    for tri in t.indices.chunks_exact(3) {
        for k in 0..3 {
            let (a, b) = (tri[k] as usize, tri[(k + 1) % 3] as usize);
            segs.push((at(t.coords[a]), at(t.coords[b])));
        }
    }
    c.segments(&segs, color, 1.0);
}

fn levels_text(c: &PatchControl<GlyphPatch>) -> (String, String) {
    let f = |v: &[f32]| {
        v.iter()
            .map(|l| format!("{}", l.ceil()))
            .collect::<Vec<_>>()
            .join(" ")
    };
    (
        format!("outer {}", f(&c.outer)),
        format!("inner {}", f(&c.inner)),
    )
}

/// Fig. 8: the glyph from behind and from the side, caps and sides wired apart, then the
/// (u, v) domains of the tail's cap and one tail side.
pub(super) fn render() -> Result<Pixmap, CanvasSize> {
    let (w, h) = (BEHIND.width as f32, BEHIND.height as f32);
    let dside = 200.0;
    let top = MARGIN + 2.0 * TEXT_LINE;
    let cw = MARGIN + 2.0 * (w + MARGIN) + 2.0 * (dside + 5.0 * MARGIN);
    let ch = top + h + MARGIN;
    let mut c = canvas(cw as u32, ch as u32)?;
    let shots = [(BEHIND, "(a) from behind"), (SIDE, "(b) from the side")];
    for (k, (shot, title)) in shots.into_iter().enumerate() {
        let layer = close_up_layer(shot, FIG8_LOD);
        let (mut fb, _) = render_real(&layer);
        let (caps, sides) = real_wire(&layer);
        draw_wire(&mut fb, &sides, WIRE_SIDE, CLOSE_UP_BIAS);
        draw_wire(&mut fb, &caps, WIRE_CAP, CLOSE_UP_BIAS);
        let x = MARGIN + k as f32 * (w + MARGIN);
        framed(&mut c, &fb, x, top);
        c.text(x, MARGIN, TEXT, title, INK);
    }
    c.text(
        MARGIN,
        MARGIN + TEXT_LINE,
        TEXT,
        "orange: caps, blue: sides",
        INK,
    );
    // The (u, v) domains of the tail's cap and one tail side as the control stage
    // levels them in view (a).
    let layer = close_up_layer(BEHIND, FIG8_LOD);
    let patches = tessellate_glyph(&layer.instances[0], 0, &layer.uniforms, None);
    let cap = patches.iter().find(|p| p.part == 5);
    let side = patches.iter().find(|p| p.part == 6);
    let x0 = MARGIN + 2.0 * (w + MARGIN) + MARGIN;
    for (k, (p, name, color)) in [
        (cap, "(c) tail cap domain", ACCENT),
        (side, "(d) tail side domain", WIRE),
    ]
    .into_iter()
    .enumerate()
    {
        let x = x0 + k as f32 * (dside + 5.0 * MARGIN);
        c.text(x, MARGIN, TEXT, name, INK);
        let Some(p) = p else { continue };
        let y = top + 2.0 * TEXT_LINE;
        domain(&mut c, x, y, dside, &p.tess, color);
        let (o, i) = levels_text(&p.control);
        c.text(x, top, TEXT, &o, INK);
        c.text(x, top + TEXT_LINE, TEXT, &i, INK);
        c.text(x, y + dside + 6.0, 1, "u to the right, v up", INK);
    }
    Ok(c.pixmap)
}
