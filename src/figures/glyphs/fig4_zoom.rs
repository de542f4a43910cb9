//! Fig. 4: why glyphs rather than a static image. A static image of the length, the
//! glyphs over the same view, and the view zoomed in with power-of-two spacing, where
//! every glyph stays and new ones appear between them.

use glam::{Mat4, Vec2, Vec3, Vec4};
use tiny_skia::Pixmap;

use super::dune_field::{dunes_scene, render_scene};
use super::stages::world_to_window;
use super::{BACKGROUND, COLORBAR_ROOM, MARGIN, TEXT, TEXT_LINE, canvas, colorbar, framed};
use crate::color::to_u8;
use crate::figures::CanvasSize;
use crate::figures::draw::{ACCENT, INK, Px, Rgba};
use crate::glyph::{GlyphLayer, GlyphUniforms};
use crate::raster::Framebuffer;
use crate::scene::Scene;

/// A window position to the canvas position of a panel at (x, y) that is `h` tall.
fn on_canvas(p: Vec3, x: f32, y: f32, h: f32) -> Px {
    (x + p.x, y + h - p.y)
}

/// The point of the plane z = 0 seen at window position (x, y), if the ray meets it in
/// front of the eye.
fn ground_point(inv_view_proj: &Mat4, u: &GlyphUniforms, x: f32, y: f32) -> Option<Vec2> {
    let ndc = Vec2::new(x / u.viewport[0] * 2.0 - 1.0, y / u.viewport[1] * 2.0 - 1.0);
    let a = *inv_view_proj * Vec4::new(ndc.x, ndc.y, -1.0, 1.0);
    let b = *inv_view_proj * Vec4::new(ndc.x, ndc.y, 1.0, 1.0);
    let (a, b) = (a.truncate() / a.w, b.truncate() / b.w);
    if (a.z > 0.0) == (b.z > 0.0) || a.z == b.z {
        return None;
    }
    let t = a.z / (a.z - b.z);
    Some((a + (b - a) * t).truncate())
}

/// The static image of Fig. 4 (a): every pixel shows the colour-mapped |d| of the field
/// cell its ray meets on the ground (nearest cell, as a DEM is drawn), light grey on
/// nodata, the background off the field.
fn static_image(scene: &Scene, layer: &GlyphLayer) -> Framebuffer {
    let field = &super::dune_field::field(scene);
    let u = &layer.uniforms;
    let inv = (u.proj * u.view).inverse();
    let [x0, y0, x1, y1] = field.rect();
    let (fw, fh) = (field.width(), field.height());
    let mut fb = Framebuffer::new(scene.image.width, scene.image.height, BACKGROUND).unwrap();
    for py in 0..fb.height() {
        for px in 0..fb.width() {
            let Some(p) = ground_point(&inv, u, px as f32 + 0.5, py as f32 + 0.5) else {
                continue;
            };
            if !(p.x >= x0 && p.x < x1 && p.y >= y0 && p.y < y1) {
                continue;
            }
            let i = (((p.x - x0) / (x1 - x0) * fw as f32) as usize).min(fw - 1);
            let j = (((p.y - y0) / (y1 - y0) * fh as f32) as usize).min(fh - 1);
            let k = j * fw + i;
            let m = crate::glyph::placement::length(field.dx()[k], field.dy()[k]);
            let rgba = if m.is_finite() {
                let c = u.color_map.sample(u.range.normalize(m));
                [to_u8(c[0]), to_u8(c[1]), to_u8(c[2]), 255]
            } else {
                [215, 215, 220, 255]
            };
            let idx = fb.index(px, py);
            fb.color_mut()[idx] = rgba;
        }
    }
    fb
}

/// Fig. 4: a static image, interactive glyphs over the same view, and a view zoomed in
/// by two in which every glyph of the middle panel stays and new ones appear between.
pub(super) fn render() -> Result<Pixmap, CanvasSize> {
    let scene = dunes_scene();
    let (glyphs, layer) = render_scene(&scene);
    let still = static_image(&scene, &layer);
    // 2.5 times closer, centred near a nodata hole: the power of two closest to the goal
    // doubles the glyphs per axis, so every glyph of (b) stays and they all grow by 1.25.
    let mut zoom = scene.clone();
    let shift = Vec3::new(-11.0, 10.0, 0.0);
    zoom.camera.eye = (Vec3::from(scene.camera.eye) + shift).to_array();
    zoom.camera.target = (Vec3::from(scene.camera.target) + shift).to_array();
    zoom.camera.height = scene.camera.height * 0.4;
    let (zoomed, zoom_layer) = render_scene(&zoom);

    let (w, h) = (scene.image.width as f32, scene.image.height as f32);
    let top = MARGIN + 2.0 * TEXT_LINE;
    let cw = MARGIN + 3.0 * (w + MARGIN) + COLORBAR_ROOM;
    let ch = top + h + MARGIN + TEXT_LINE;
    let mut c = canvas(cw as u32, ch as u32)?;
    let xs = [MARGIN, MARGIN + w + MARGIN, MARGIN + 2.0 * (w + MARGIN)];
    framed(&mut c, &still, xs[0], top);
    framed(&mut c, &glyphs, xs[1], top);
    framed(&mut c, &zoomed, xs[2], top);
    let n = |l: &GlyphLayer| {
        let [x0, _, x1, _] = super::dune_field::field(&scene).rect();
        ((x1 - x0) / l.spacing).round() as u32
    };
    c.text(xs[0], MARGIN, TEXT, "(a) static image of the length", INK);
    c.text(
        xs[0],
        MARGIN + TEXT_LINE,
        TEXT,
        "one colour per field cell",
        INK,
    );
    c.text(xs[1], MARGIN, TEXT, "(b) interactive glyphs", INK);
    let sub_b = format!(
        "{} glyphs, {} per field width",
        layer.instances.len(),
        n(&layer)
    );
    c.text(xs[1], MARGIN + TEXT_LINE, TEXT, &sub_b, INK);
    c.text(xs[2], MARGIN, TEXT, "(c) zoomed in by 2.5", INK);
    let sub_c = format!("{} per field width; dots: (b)", n(&zoom_layer));
    c.text(xs[2], MARGIN + TEXT_LINE, TEXT, &sub_c, INK);

    // (b): where (c) looks, the ground under its viewport's corners.
    let zu = &zoom_layer.uniforms;
    let zinv = (zu.proj * zu.view).inverse();
    let (zw, zh) = (zu.viewport[0], zu.viewport[1]);
    let footprint: Option<Vec<Px>> = [(0.0, 0.0), (zw, 0.0), (zw, zh), (0.0, zh)]
        .iter()
        .map(|&(x, y)| {
            let g = ground_point(&zinv, zu, x, y)?;
            let p = world_to_window(&layer.uniforms, g.extend(0.0))?;
            Some(on_canvas(p, xs[1], top, h))
        })
        .collect();
    if let Some(f) = footprint {
        c.outline(&f, ACCENT, 2.0);
    }
    // (c): the glyphs of (b), which stay where they were.
    for inst in &layer.instances {
        if let Some(p) = world_to_window(zu, inst.center)
            && p.x >= 2.0
            && p.x <= w - 2.0
            && p.y >= 2.0
            && p.y <= h - 2.0
        {
            let q = on_canvas(p, xs[2], top, h);
            c.dot(q, 3.5, Rgba(255, 255, 255, 255));
            c.dot(q, 2.2, INK);
        }
    }
    let u = &layer.uniforms;
    colorbar(
        &mut c,
        xs[2] + w + MARGIN + 4.0,
        top + TEXT_LINE,
        h - TEXT_LINE,
        u.color_map,
        u.range,
        "length",
    );
    Ok(c.pixmap)
}
