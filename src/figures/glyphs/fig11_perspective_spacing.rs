//! Fig. 11: why the spacing follows the local scale. A perspective view low over the
//! dune field, with (a) one world spacing for the whole field, the one the reference
//! point gets (the rule before the placement followed the local scale), and (b) the
//! placement, each region of the field at its own level.

use glam::{Vec3, Vec4};
use tiny_skia::Pixmap;

use super::dune_field::{DUNES_GLYPHS, parse_scene, render_scene, settings};
use super::{BACKGROUND, MARGIN, TEXT, TEXT_LINE, canvas, framed};
use crate::figures::CanvasSize;
use crate::figures::draw::INK;
use crate::glyph::placement::length;
use crate::glyph::{GlyphInstance, GlyphLayer, GlyphSettings, SIZE_PER_SPACING};
use crate::raster::Framebuffer;
use crate::scene::Scene;

/// Low over the dune field, looking towards its far edge (the glyphs of
/// [`DUNES_GLYPHS`]).
const VIEW: &str = r#"
[image]
width = 420
height = 315

[camera]
eye = [0.0, -62.0, 12.0]
target = [0.0, 6.0, 0.0]
near = 1.0
far = 400.0
"#;

/// Every point of the lattice of the layer's reference spacing whose centre is in front
/// of the near plane and within the image, with the size that spacing gives.
fn one_spacing(scene: &Scene, layer: &GlyphLayer) -> GlyphLayer {
    let GlyphSettings {
        field: f, params, ..
    } = settings(scene);
    let s = layer.spacing;
    let [x0, y0, x1, y1] = f.rect();
    let u = &layer.uniforms;
    let m = u.proj * u.view;
    let length_scale = params.length_scale;
    let mut instances = Vec::new();
    let n = ((x1 - x0) / s) as u32;
    for j in 0..=n {
        for i in 0..=n {
            let (x, y) = (x0 + i as f32 * s, y0 + j as f32 * s);
            let c = m * Vec4::new(x, y, 0.0, 1.0);
            let seen = c.w > 0.0 && c.z >= -c.w && c.x.abs() <= c.w && c.y.abs() <= c.w;
            let [dx, dy] = f.sample_displacement(x, y);
            if y > y1 || x > x1 || !seen || !(dx.is_finite() && dy.is_finite()) {
                continue;
            }
            instances.push(GlyphInstance {
                center: Vec3::new(x, y, 0.0),
                dir_and_scale: Vec3::new(dx * length_scale, dy * length_scale, 0.0),
                color_value: length(dx, dy),
                certainty_value: 1.0,
                size: params.global_scale * s * SIZE_PER_SPACING,
            });
        }
    }
    GlyphLayer {
        instances,
        uniforms: layer.uniforms,
        spacing: s,
    }
}

/// The 5th percentile of each glyph centre's on-screen distance to its nearest
/// neighbour, in pixels.
fn nearest_p5(layer: &GlyphLayer) -> f32 {
    let u = &layer.uniforms;
    let m = u.proj * u.view;
    let px: Vec<[f32; 2]> = layer
        .instances
        .iter()
        .map(|g| {
            let c = m * g.center.extend(1.0);
            [
                (c.x / c.w * 0.5 + 0.5) * u.viewport[0],
                (c.y / c.w * 0.5 + 0.5) * u.viewport[1],
            ]
        })
        .collect();
    let mut d: Vec<f32> = px
        .iter()
        .enumerate()
        .map(|(i, a)| {
            px.iter()
                .enumerate()
                .filter(|&(j, _)| j != i)
                .map(|(_, b)| ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt())
                .fold(f32::INFINITY, f32::min)
        })
        .collect();
    d.sort_by(f32::total_cmp);
    d.get(d.len() / 20).copied().unwrap_or(f32::NAN)
}

/// Fig. 11: (a) one world spacing, (b) the local scale, with the glyph counts and the
/// 5th percentile of the neighbour distances against the goal.
pub(super) fn render() -> Result<Pixmap, CanvasSize> {
    let scene = parse_scene(
        &format!("{VIEW}{DUNES_GLYPHS}"),
        "<glyph figures: perspective>",
    );
    let (after_fb, after) = render_scene(&scene);
    let before = one_spacing(&scene, &after);
    let mut before_fb =
        Framebuffer::new(scene.image.width, scene.image.height, BACKGROUND).unwrap();
    crate::render::draw_glyphs(&mut before_fb, &before);
    let (w, h) = (scene.image.width as f32, scene.image.height as f32);
    let top = MARGIN + TEXT_LINE;
    let cw = MARGIN + 2.0 * (w + MARGIN);
    let ch = top + h + MARGIN + TEXT_LINE;
    let mut c = canvas(cw as u32, ch as u32)?;
    let goal = settings(&scene).params.goal_spacing;
    let panels = [
        (&before_fb, &before, "(a) one world spacing"),
        (&after_fb, &after, "(b) spacing from the local scale"),
    ];
    for (k, (fb, layer, title)) in panels.into_iter().enumerate() {
        let x = MARGIN + k as f32 * (w + MARGIN);
        framed(&mut c, fb, x, top);
        c.text(x, MARGIN, TEXT, title, INK);
        let note = format!(
            "{} glyphs, 5th pct. gap {:.2} goal",
            layer.instances.len(),
            nearest_p5(layer) / goal
        );
        c.text(x, top + h + 6.0, TEXT, &note, INK);
    }
    Ok(c.pixmap)
}
