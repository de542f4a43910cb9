//! The dune field of Figs. 4, 5 and 10: one scene, placed and drawn by the real program,
//! so that the figures show the same glyphs.

use std::path::Path;

use super::BACKGROUND;
use crate::glyph::GlyphLayer;
use crate::pipeline;
use crate::raster::Framebuffer;
use crate::scene::Scene;

/// The dune field seen obliquely through an orthographic camera (its scale is the same
/// everywhere, so halving the view's height zooms in by exactly two); power-of-two
/// spacing.
const DUNES_SCENE: &str = r#"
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

[glyphs]
field = { analytic = "dunes", size = [96, 96], rect = [-48.0, -48.0, 48.0, 48.0] }
spacing_mode = "power_of_two"
goal_spacing = 22.0
length_scale = 2.5
lod_factor = 3.0
"#;

pub(super) fn dunes_scene() -> Scene {
    Scene::parse(DUNES_SCENE, Path::new("<glyph figures: dunes>"))
        .expect("the built-in dunes scene parses")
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

/// The scene's glyph field, loaded as the glyph program reads it.
pub(super) fn field(scene: &Scene) -> crate::field::Field {
    crate::glyph::GlyphSettings::from_scene(scene)
        .expect("the built-in scenes' glyphs load")
        .expect("the built-in scenes have a glyph layer")
        .field
}

pub(super) fn render_scene(scene: &Scene) -> (Framebuffer, GlyphLayer) {
    let layer = prepare(scene);
    let mut fb = Framebuffer::new(scene.image.width, scene.image.height, BACKGROUND).unwrap();
    draw_layer(&mut fb, &layer);
    (fb, layer)
}

/// Draws a placed layer with its passes ([`GlyphLayer::states`]), as the oracle does.
pub(super) fn draw_layer(fb: &mut Framebuffer, layer: &GlyphLayer) {
    let program = layer.program();
    for state in layer.states() {
        pipeline::draw(fb, &state, &layer.draw(&program));
    }
}
