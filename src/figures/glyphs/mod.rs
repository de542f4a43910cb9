//! Figures of the arrow glyphs, for `docs/glyphs.md`: the paper's Figs. 4-9 (section
//! 3.3), its future work (Fig. 10) and the perspective placement (Fig. 11), each drawn
//! by the CPU oracle.
//!
//! Every shaded glyph in these figures comes out of [`pipeline::draw`] running either the
//! real [`GlyphProgram`] or, where a figure shows an intermediate construction step
//! (Fig. 7 steps 1-5) or a rejected alternative (Fig. 9's paper normal), a small variant
//! program defined beside its figure that reuses the real vertex and control stages and
//! changes only what the figure is about. Wireframes are the primitive generator's
//! triangles as the stages produce them (`stages::tessellate_glyph`), projected like the
//! pipeline projects them and drawn with the raster module's lines, depth-tested against
//! the shaded picture so that hidden edges stay hidden.
//!
//! One file per figure, and the pieces they share:
//!
//! - `stages`: the glyph stages run by hand (for wireframes and measurements) and the
//!   pipeline's viewport transform;
//! - `close_up`: one glyph in front of a camera, shaded and wired (Figs. 6-9);
//! - `dune_field`: the dune-field scene of Figs. 4 and 5;
//! - `fig4_zoom`, `fig5_color_sources`, `fig6_lod_levels`, `fig7_generation_steps`,
//!   `fig8_cap_vs_side`, `fig9_cone_normal`, `fig10_uncertainty_vertical`,
//!   `fig11_perspective_spacing`: the figures, each with what only it uses;
//! - this file: the layout every figure uses (margins, text lines, pasting
//!   framebuffers, colour bars).
//!
//! Conventions: a framebuffer's row 0 is its bottom row (window coordinates); panels
//! are flipped when pasted onto the figure canvas, whose y runs down.
//!
//! [`pipeline::draw`]: crate::pipeline::draw
//! [`GlyphProgram`]: crate::glyph::GlyphProgram

mod close_up;
mod dune_field;
mod fig10_uncertainty_vertical;
mod fig11_perspective_spacing;
mod fig4_zoom;
mod fig5_color_sources;
mod fig6_lod_levels;
mod fig7_generation_steps;
mod fig8_cap_vs_side;
mod fig9_cone_normal;
mod stages;

use std::path::{Path, PathBuf};

use tiny_skia::{IntSize, Pixmap, PixmapPaint, Transform};

use super::draw::{self, Canvas, INK};
use super::{CanvasSize, FigureError, Render, create_dir};
use crate::color::{ColorMap, Range, colorbar_rgba8};
use crate::raster::Framebuffer;
use crate::scene::Scene;

pub use fig6_lod_levels::FIG6_LOD_FACTORS;
pub use fig9_cone_normal::{PAPER_CONE_XZ, PAPER_CONE_Y, paper_normal_error};
pub(super) use stages::{corners, tessellate_glyph, world_to_window};

/// Writes Figs. 4-11 into `dir` (created if missing) and returns the written paths in a
/// fixed order. The bytes are the same on every run.
///
/// # Panics
/// Only if one of the figures' built-in scenes fails to parse or place, which the tests
/// exercise.
pub fn write_glyph_figures(dir: &Path) -> Result<Vec<PathBuf>, FigureError> {
    create_dir(dir)?;
    let figures: [(&str, Render); 8] = [
        ("glyphs-fig4-static-interactive-zoom.png", fig4_zoom::render),
        (
            "glyphs-fig5-color-by-length-and-channel.png",
            fig5_color_sources::render,
        ),
        (
            "glyphs-fig6-tessellation-low-mid-high.png",
            fig6_lod_levels::render,
        ),
        (
            "glyphs-fig7-generation-steps.png",
            fig7_generation_steps::render,
        ),
        ("glyphs-fig8-cap-vs-side.png", fig8_cap_vs_side::render),
        ("glyphs-fig9-cone-normal.png", fig9_cone_normal::render),
        (
            "glyphs-fig10-uncertainty-and-vertical-change.png",
            fig10_uncertainty_vertical::render,
        ),
        (
            "glyphs-fig11-perspective-one-spacing-and-local-scale.png",
            fig11_perspective_spacing::render,
        ),
    ];
    super::write_each(dir, &figures)
}

// The layout every figure uses.

pub(super) const MARGIN: f32 = 16.0;
/// Labels at twice the font's size.
pub(super) const TEXT: u32 = 2;
pub(super) const TEXT_LINE: f32 = (draw::LINE_HEIGHT * TEXT) as f32 + 2.0;
const BACKGROUND: [u8; 4] = [255, 255, 255, 255];
const COLORBAR_WIDTH: f32 = 18.0;
/// Room a vertical colour bar takes with its labels and a title of up to 11 letters.
const COLORBAR_ROOM: f32 = 12.0 * 12.0;

pub(super) fn canvas(width: u32, height: u32) -> Result<Canvas, CanvasSize> {
    Canvas::new(width, height).ok_or((width, height))
}

/// Pastes a framebuffer with its top-left corner at (x, y), rows flipped to the canvas's
/// y-down order. Framebuffers here are opaque, so straight and premultiplied alpha agree.
pub(super) fn paste(c: &mut Canvas, fb: &Framebuffer, x: f32, y: f32) {
    paste_rgba(c, fb.to_rgba8_top_down(), fb.width(), fb.height(), x, y);
}

/// [`paste`] framed by a one-pixel grey outline, as every panel of these figures is.
pub(super) fn framed(c: &mut Canvas, fb: &Framebuffer, x: f32, y: f32) {
    paste(c, fb, x, y);
    let (w, h) = (fb.width() as f32, fb.height() as f32);
    c.outline(
        &[(x, y), (x + w, y), (x + w, y + h), (x, y + h)],
        draw::GREY,
        1.0,
    );
}

fn paste_rgba(c: &mut Canvas, data: Vec<u8>, w: u32, h: u32, x: f32, y: f32) {
    let Some(size) = IntSize::from_wh(w, h) else {
        return;
    };
    if let Some(pm) = Pixmap::from_vec(data, size) {
        c.pixmap.draw_pixmap(
            x as i32,
            y as i32,
            pm.as_ref(),
            &PixmapPaint::default(),
            Transform::identity(),
            None,
        );
    }
}

/// A vertical colour bar at (x, y), `h` tall, with the range's ends labelled and a
/// title above it.
fn colorbar(c: &mut Canvas, x: f32, y: f32, h: f32, map: ColorMap, range: Range, title: &str) {
    let (w, hh) = (COLORBAR_WIDTH as u32, h as u32);
    paste_rgba(c, colorbar_rgba8(map, w, hh, false), w, hh, x, y);
    c.outline(
        &[(x, y), (x + w as f32, y), (x + w as f32, y + h), (x, y + h)],
        INK,
        1.0,
    );
    let lx = x + COLORBAR_WIDTH + 6.0;
    c.text(lx, y, TEXT, &label(range.max), INK);
    c.text(lx, y + h - 14.0, TEXT, &label(range.min), INK);
    c.text(x - 4.0, y - TEXT_LINE, TEXT, title, INK);
}

/// Scenes side by side, each drawn by the oracle with its title above it and the colour
/// bar of its layer to its right (Figs. 5 and 10). `panels`: scene, title, bar title.
fn panels_with_colorbars(panels: &[(&Scene, &str, &str)]) -> Result<Pixmap, CanvasSize> {
    let Some((first, _, _)) = panels.first() else {
        return canvas(1, 1).map(|c| c.pixmap);
    };
    let (w, h) = (first.image.width as f32, first.image.height as f32);
    let top = MARGIN + TEXT_LINE;
    let cw = MARGIN + panels.len() as f32 * (w + MARGIN + COLORBAR_ROOM);
    let ch = top + h + MARGIN + TEXT_LINE;
    let mut c = canvas(cw as u32, ch as u32)?;
    for (k, (scene, title, bar)) in panels.iter().enumerate() {
        let x = MARGIN + k as f32 * (w + MARGIN + COLORBAR_ROOM);
        let (fb, layer) = dune_field::render_scene(scene);
        framed(&mut c, &fb, x, top);
        c.text(x, MARGIN, TEXT, title, INK);
        let u = &layer.uniforms;
        colorbar(
            &mut c,
            x + w + 10.0,
            top + TEXT_LINE,
            h - TEXT_LINE,
            u.color_map,
            u.range,
            bar,
        );
    }
    Ok(c.pixmap)
}

/// Writes `fb` into `path` (PNG) with the colour bar of `map` over `range` to its right,
/// titled `title` (the quantity and its unit): the pipeline's glyph scenes, whose
/// colour carries data a reader must be able to read off.
pub fn write_with_colorbar(
    path: &std::path::Path,
    fb: &Framebuffer,
    map: ColorMap,
    range: Range,
    title: &str,
) -> Result<(), super::FigureError> {
    let (w, h) = (fb.width() as f32, fb.height() as f32);
    let top = MARGIN + TEXT_LINE;
    let (cw, ch) = (MARGIN + w + MARGIN + COLORBAR_ROOM, top + h + MARGIN);
    let mut c =
        canvas(cw as u32, ch as u32).map_err(|(width, height)| super::FigureError::Canvas {
            path: path.to_path_buf(),
            width,
            height,
        })?;
    framed(&mut c, fb, MARGIN, top);
    colorbar(
        &mut c,
        MARGIN + w + 10.0,
        top + TEXT_LINE,
        h - TEXT_LINE,
        map,
        range,
        title,
    );
    let dir = path.parent().unwrap_or(std::path::Path::new("."));
    let name = path
        .file_name()
        .map_or("glyphs.png".into(), |n| n.to_string_lossy());
    super::write_png(&c.pixmap, dir, &name).map(|_| ())
}

pub(super) fn label(v: f32) -> String {
    if v.abs() >= 100.0 {
        format!("{v:.0}")
    } else {
        format!("{v:.2}")
    }
}
