//! Fig. 9: the cone normal. The paper's normal for the head's sides belongs to a taller
//! cone than the one built; the figure shows both normals on the head's profile and the
//! real program beside a variant that shades with the paper's normal.

use glam::{Vec2, Vec3, Vec4};
use tiny_skia::Pixmap;

use super::close_up::{Shot, close_up_layer, render_program, render_real};
use super::{MARGIN, TEXT, TEXT_LINE, canvas, framed};
use crate::figures::CanvasSize;
use crate::figures::draw::{ACCENT, Canvas, GREY, INK, Px, Rgba, WIRE};
use crate::glyph::evaluate::{CONE_NORMAL, bilinear};
use crate::glyph::geometry::{PATCHES_PER_GLYPH, is_cap, is_head};
use crate::glyph::transform::rotate;
use crate::glyph::{GlyphInstance, GlyphPatch, GlyphVertex};
use crate::pipeline::{Fragment, FragmentOut, PatchControl, Program, TessLayout, Varyings};
use crate::stage_math::transform::mat3_vec;

/// by 1.25/sqrt(1.25).
pub const PAPER_CONE_Y: f32 = 0.447_213_6;
/// The factor the paper scales the cone normal's x-z part by, 1.25/sqrt(1.25).
pub const PAPER_CONE_XZ: f32 = 1.118_034;

/// The angle in degrees between the paper's cone normal and the exact normal of the cone
/// as built (apex one unit above a unit-radius base: 45 degrees), and the paper normal's
/// length.
#[must_use]
pub fn paper_normal_error() -> (f32, f32) {
    let paper = Vec2::new(PAPER_CONE_XZ, PAPER_CONE_Y);
    let exact = Vec2::new(CONE_NORMAL, CONE_NORMAL);
    let cos = paper.dot(exact) / (paper.length() * exact.length());
    (libm::acosf(cos.min(1.0)).to_degrees(), paper.length())
}

/// The real program with the head's side normals replaced by the paper's.
struct PaperNormalProgram {
    real: crate::glyph::GlyphProgram,
}

impl Program for PaperNormalProgram {
    type Input = Vec<GlyphInstance>;
    type Vertex = GlyphVertex;
    type Patch = GlyphPatch;

    fn patch_vertices(&self) -> usize {
        self.real.patch_vertices()
    }

    fn layout(&self) -> TessLayout {
        self.real.layout()
    }

    fn vertex(&self, input: &Vec<GlyphInstance>, instance: u32, v: u32) -> GlyphVertex {
        self.real.vertex(input, instance, v)
    }

    fn control(&self, v: &[GlyphVertex], primitive_id: u32) -> PatchControl<GlyphPatch> {
        self.real.control(v, primitive_id)
    }

    fn evaluate(&self, v: &[GlyphVertex], patch: &GlyphPatch, tc: [f32; 3]) -> (Vec4, Varyings) {
        let (pos, mut out) = self.real.evaluate(v, patch, tc);
        let part = patch.primitive_id % PATCHES_PER_GLYPH;
        if is_head(part) && !is_cap(part) {
            let p = bilinear(
                [v[0].local, v[1].local, v[2].local, v[3].local],
                tc[0],
                tc[1],
            );
            let r = libm::sqrtf(p.x * p.x + p.z * p.z);
            if r > 0.0 {
                let n = Vec3::new(
                    p.x / r * PAPER_CONE_XZ,
                    PAPER_CONE_Y,
                    p.z / r * PAPER_CONE_XZ,
                );
                let u = &self.real.uniforms;
                let ne = mat3_vec(&u.view, rotate(n, v[0].dir, v[0].tilt));
                out.0[3..6].copy_from_slice(&[ne.x, ne.y, ne.z]);
            }
        }
        (pos, out)
    }

    fn fragment(&self, v: &Varyings, f: &Fragment) -> Option<FragmentOut> {
        self.real.fragment(v, f)
    }
}

const CONE_SHOT: Shot = Shot {
    eye: Vec3::new(5.2, 1.8, 2.6),
    target: Vec3::new(0.0, -0.2, 0.0),
    up: Vec3::Z,
    fov_deg: 36.0,
    width: 300,
    height: 300,
};

/// An arrow from `a` along `d` (canvas pixels).
fn arrow(c: &mut Canvas, a: Px, d: Px, color: Rgba) {
    let b = (a.0 + d.0, a.1 + d.1);
    c.line(a, b, color, 2.5);
    let len = (d.0 * d.0 + d.1 * d.1).sqrt().max(1e-6);
    let (ux, uy) = (d.0 / len, d.1 / len);
    let s = 9.0;
    let l = (b.0 - ux * s - uy * s * 0.5, b.1 - uy * s + ux * s * 0.5);
    let r = (b.0 - ux * s + uy * s * 0.5, b.1 - uy * s - ux * s * 0.5);
    c.polygon(&[b, l, r], color);
}

/// Fig. 9: the head's profile with both normals, then the real program beside
/// [`PaperNormalProgram`].
pub(super) fn render() -> Result<Pixmap, CanvasSize> {
    let (w, h) = (CONE_SHOT.width as f32, CONE_SHOT.height as f32);
    let top = MARGIN + 2.0 * TEXT_LINE;
    let profile_w = 340.0;
    let cw = MARGIN + profile_w + MARGIN + 2.0 * (w + MARGIN);
    let ch = top + h + MARGIN + 4.0 * TEXT_LINE;
    let mut c = canvas(cw as u32, ch as u32)?;
    let (err, len) = paper_normal_error();

    // (a) the head's profile, r to the right and y (the glyph's axis) up.
    let scale = 120.0;
    let (ox, oy) = (MARGIN + profile_w * 0.5, top + h * 0.72);
    let at = |r: f32, y: f32| (ox + r * scale, oy - y * scale);
    c.polygon(
        &[at(-1.0, 0.0), at(0.0, 1.0), at(1.0, 0.0)],
        Rgba(200, 225, 200, 255),
    );
    c.polygon(
        &[at(-0.5, 0.0), at(0.5, 0.0), at(0.5, -0.6), at(-0.5, -0.6)],
        Rgba(235, 200, 195, 255),
    );
    c.outline(&[at(-1.0, 0.0), at(0.0, 1.0), at(1.0, 0.0)], INK, 1.5);
    c.line(at(0.0, -0.7), at(0.0, 1.25), GREY, 1.0);
    c.text(at(0.0, 1.25).0 + 4.0, at(0.0, 1.25).1, TEXT, "y", INK);
    c.text(at(1.0, 0.0).0 + 4.0, at(1.0, 0.0).1 - 20.0, TEXT, "r", INK);
    let exact = Vec2::new(CONE_NORMAL, CONE_NORMAL);
    let paper = Vec2::new(PAPER_CONE_XZ, PAPER_CONE_Y);
    let arrow_len = 0.55;
    for t in [0.2f32, 0.5, 0.8] {
        let base = at(1.0 - t, t);
        let d = |n: Vec2| (n.x * arrow_len * scale, -n.y * arrow_len * scale);
        arrow(&mut c, base, d(paper), ACCENT);
        arrow(&mut c, base, d(exact), WIRE);
    }
    c.text(MARGIN, MARGIN, TEXT, "(a) the cone as built", INK);
    c.text(
        MARGIN,
        MARGIN + TEXT_LINE,
        TEXT,
        "r = 1 - y, apex at y = 1",
        INK,
    );
    let ly = top + h + 4.0;
    c.text(MARGIN, ly, TEXT, "blue: exact, unit, 45.0 deg", WIRE);
    let paper_label = format!("orange: paper, length {len:.2}, {:.1} deg", 45.0 - err);
    c.text(MARGIN, ly + TEXT_LINE, TEXT, &paper_label, ACCENT);

    // (b), (c): the real program against the paper's normal, at a fine LOD so that only
    // the normals differ.
    let layer = close_up_layer(CONE_SHOT, 2.0);
    let (exact_fb, _) = render_real(&layer);
    let paper_program = PaperNormalProgram {
        real: layer.program(),
    };
    let (paper_fb, _) = render_program(&paper_program, &layer);
    let x1 = MARGIN + profile_w + MARGIN;
    let panels = [
        (&exact_fb, "(b) exact normal", "(what both paths use)"),
        (&paper_fb, "(c) the paper normal", ""),
    ];
    for (k, (fb, title, sub)) in panels.into_iter().enumerate() {
        let x = x1 + k as f32 * (w + MARGIN);
        framed(&mut c, fb, x, top);
        c.text(x, MARGIN, TEXT, title, INK);
        c.text(x, MARGIN + TEXT_LINE, TEXT, sub, INK);
    }
    let e = format!("angular error {err:.1} deg");
    c.text(x1 + w + MARGIN, MARGIN + TEXT_LINE, TEXT, &e, INK);
    let note = "the fragment stage normalises the normal: only its direction counts";
    c.text(MARGIN, ly + 2.5 * TEXT_LINE, TEXT, note, INK);
    Ok(c.pixmap)
}
