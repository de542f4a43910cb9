//! The dune field of Figs. 4, 5 and 10: one scene, placed and drawn by the real program,
//! so that the figures show the same glyphs.

use std::path::Path;

use super::BACKGROUND;
use crate::glyph::GlyphLayer;
use crate::raster::Framebuffer;
use crate::scene::Scene;

/// The dune field seen obliquely through an orthographic camera (its scale is the same
/// everywhere, so halving the view's height zooms in by exactly two).
const DUNES_VIEW: &str = r#"
[image]
width = 420
height = 315

[camera]
projection = "orthographic"
eye = [0.0, -60.0, 75.0]
target = [0.0, 3.0, 0.0]
height = 64.0
near = 1.0
far = 400.0
"#;

/// The dune field's glyph layer of the figures that show it; power-of-two spacing.
pub(super) const DUNES_GLYPHS: &str = r#"
[glyphs]
field = { analytic = "dunes", size = [96, 96], rect = [-48.0, -48.0, 48.0, 48.0] }
spacing_mode = "power_of_two"
goal_spacing = 22.0
length_scale = 2.5
lod_factor = 3.0
"#;

pub(super) fn dunes_scene() -> Scene {
    parse_scene(
        &format!("{DUNES_VIEW}{DUNES_GLYPHS}"),
        "<glyph figures: dunes>",
    )
}

/// A built-in figure scene from its text.
pub(super) fn parse_scene(text: &str, name: &str) -> Scene {
    Scene::parse(text, Path::new(name)).expect("the built-in figure scenes parse")
}

fn prepare(scene: &Scene) -> GlyphLayer {
    crate::glyph::prepare(scene)
        .expect("the built-in scenes place")
        .expect("the built-in scenes have a glyph layer")
}

/// The scene's glyph layer settings and field, loaded as the glyph program reads them.
pub(super) fn settings(scene: &Scene) -> crate::glyph::GlyphSettings {
    crate::glyph::GlyphSettings::from_scene(scene)
        .expect("the built-in scenes' glyphs load")
        .expect("the built-in scenes have a glyph layer")
}

/// The scene's glyph field.
pub(super) fn field(scene: &Scene) -> std::sync::Arc<crate::field::Field> {
    settings(scene).field
}

pub(super) fn render_scene(scene: &Scene) -> (Framebuffer, GlyphLayer) {
    let layer = prepare(scene);
    let mut fb = Framebuffer::new(scene.image.width, scene.image.height, BACKGROUND).unwrap();
    crate::render::draw_glyphs(&mut fb, &layer);
    (fb, layer)
}
