//! The CPU path, the oracle: a scene's layers, already prepared by their programs
//! ([`crate::layers::prepare`]: the surface's patch grid and glyph placement for the
//! scene's view), drawn through
//! [`crate::pipeline::draw`] into a framebuffer.
//!
//! The GPU path ([`crate::gpu::scene`]) draws the same prepared layers; the two differ
//! only in who runs the stages, and [`crate::check`] puts them side by side.

use crate::glyph::GlyphLayer;
use crate::layers::Layers;
use crate::pipeline::{self, Draw, PolygonMode, State, Stats};
use crate::raster::Framebuffer;
use crate::scene::Scene;
use crate::surface::overlay::stages::LinesUniforms;
use crate::surface::overlay::{LinesProgram, WireProgram};
use crate::surface::{SurfaceLayer, edge_pass};

/// The oracle's picture of a scene.
pub struct CpuFrame {
    /// Colour, depth and ids.
    pub framebuffer: Framebuffer,
    /// What the pipeline did.
    pub stats: Stats,
}

/// Draws the scene's prepared layers: the surface (its edge pass, then its patches,
/// then its overlays), the points, then the glyphs.
///
/// # Panics
/// If the scene's image size is outside `1..=`[`crate::raster::MAX_IMAGE_SIDE`], which
/// [`Scene::parse`] refuses.
pub fn render(scene: &Scene, layers: Layers<'_>) -> CpuFrame {
    let mut framebuffer = Framebuffer::new(
        scene.image.width,
        scene.image.height,
        scene.image.background,
    )
    .expect("Scene::parse keeps the image size within the framebuffer's limits");
    let mut stats = Stats::default();
    if let Some(layer) = layers.surface {
        let levels = edge_pass::run(&layer.grid.edges, &layer.uniforms);
        let program = layer.program(&levels);
        stats += pipeline::draw(&mut framebuffer, &State::default(), &layer.draw(&program));
        stats += draw_overlay(&mut framebuffer, layer, &levels);
    }
    if let Some(layer) = layers.points {
        let program = layer.program();
        stats += pipeline::draw(&mut framebuffer, &layer.state(), &layer.draw(&program));
    }
    if let Some(layer) = layers.glyphs {
        stats += draw_glyphs(&mut framebuffer, layer);
    }
    CpuFrame { framebuffer, stats }
}

/// A placed glyph layer drawn into `fb` with each of its passes
/// ([`GlyphLayer::states`]).
pub fn draw_glyphs(fb: &mut Framebuffer, layer: &GlyphLayer) -> Stats {
    let program = layer.program();
    let mut stats = Stats::default();
    for state in layer.states() {
        stats += pipeline::draw(fb, &state, &layer.draw(&program));
    }
    stats
}

/// The surface's overlays over it: each set of outlines, then the wireframe (the
/// surface program again, in line mode, with the depth-biased projection).
fn draw_overlay(fb: &mut Framebuffer, layer: &SurfaceLayer, levels: &[f32]) -> Stats {
    let mut stats = Stats::default();
    let Some(o) = &layer.overlay else {
        return stats;
    };
    for lines in &o.lines {
        let program = LinesProgram {
            uniforms: LinesUniforms {
                view: layer.uniforms.view,
                proj: o.proj,
                color: lines.color,
            },
        };
        let draw = Draw {
            program: &program,
            input: &lines.vertices,
            vertices: lines.vertices.len() as u32,
            instances: 1,
        };
        stats += pipeline::draw(fb, &State::default(), &draw);
    }
    if let Some(color) = o.triangles {
        let mut surface = layer.program(levels);
        surface.uniforms.proj = o.proj;
        let wire = WireProgram { surface, color };
        let state = State {
            polygon_mode: PolygonMode::Line,
            ..State::default()
        };
        let draw = Draw {
            program: &wire,
            input: &(),
            vertices: 4 * layer.num_patches() as u32,
            instances: 1,
        };
        stats += pipeline::draw(fb, &state, &draw);
    }
    stats
}
