//! One glyph close up, the subject of Figs. 6-9: a camera on a single glyph whose size and
//! position are exact, its picture from the real program (or a variant), and its
//! wireframe depth-tested against that picture.

use glam::{Mat4, Vec3};

use super::BACKGROUND;
use super::stages::{patch_edges, real_position, tessellate_glyph};
use crate::color::{ColorMap, Range};
use crate::glyph::geometry::{VERTICES_PER_GLYPH, is_cap};
use crate::glyph::{GlyphInstance, GlyphLayer, GlyphUniforms};
use crate::pipeline::{self, Draw, Program, State};
use crate::raster::{Framebuffer, Line};

/// Draws segments given in window coordinates into `fb`, each pixel only where the
/// line is not behind the surface already drawn there (window depth plus `bias`),
/// blended by the colour's alpha.
pub(super) fn draw_wire(
    fb: &mut Framebuffer,
    segments: &[(Vec3, Vec3)],
    rgba: [f32; 4],
    bias: f32,
) {
    let rect = fb.rect();
    for &(a, b) in segments {
        let Some(line) = Line::setup([a.x, a.y], [b.x, b.y]) else {
            continue;
        };
        line.rasterize(rect, |x, y, t| {
            let z = a.z + (b.z - a.z) * t;
            let i = fb.index(x, y);
            if z <= fb.depth()[i] + bias {
                fb.put_color(x, y, rgba, true);
            }
        });
    }
}

/// A camera on a single glyph.
#[derive(Clone, Copy)]
pub(super) struct Shot {
    pub(super) eye: Vec3,
    pub(super) target: Vec3,
    pub(super) up: Vec3,
    pub(super) fov_deg: f32,
    pub(super) width: u32,
    pub(super) height: u32,
}

/// The glyph of the close-up figures: at the origin, pointing along +y, tail 1.5 head
/// heights long, one world unit per glyph unit.
fn close_up_glyph() -> GlyphInstance {
    GlyphInstance {
        center: Vec3::ZERO,
        dir_and_scale: Vec3::new(0.0, 1.5, 0.0),
        color_value: 0.55,
        certainty_value: 1.0,
        size: 1.0,
    }
}

/// A one-glyph layer seen through `shot`: the uniforms `place` would compute, written
/// out so that the glyph's size and position are exact.
pub(super) fn close_up_layer(shot: Shot, lod_factor: f32) -> GlyphLayer {
    let aspect = shot.width as f32 / shot.height as f32;
    GlyphLayer {
        instances: vec![close_up_glyph()],
        uniforms: GlyphUniforms {
            view: Mat4::look_at_rh(shot.eye, shot.target, shot.up),
            proj: Mat4::perspective_rh_gl(shot.fov_deg.to_radians(), aspect, 0.5, 40.0),
            viewport: [shot.width as f32, shot.height as f32],
            lod_factor,
            point_below: 0.0,
            max_length: 8.0,
            range: Range { min: 0.0, max: 1.0 },
            color_map: ColorMap::Viridis,
            uncertainty: None,
        },
        spacing: 4.0,
    }
}

/// Depth slack of the wireframes of close-ups (near 0.5, far 40, the glyph about 7
/// units away): roughly 0.05 world units.
pub(super) const CLOSE_UP_BIAS: f32 = 5e-4;

pub(super) fn render_program<P: Program<Input = Vec<GlyphInstance>>>(
    program: &P,
    layer: &GlyphLayer,
) -> (Framebuffer, pipeline::Stats) {
    let [w, h] = layer.uniforms.viewport;
    let mut fb = Framebuffer::new(w as u32, h as u32, BACKGROUND).unwrap();
    let stats = pipeline::draw(
        &mut fb,
        &State::default(),
        &Draw {
            program,
            input: &layer.instances,
            vertices: VERTICES_PER_GLYPH,
            instances: layer.instances.len() as u32,
        },
    );
    (fb, stats)
}

/// The real program's picture of a layer.
pub(super) fn render_real(layer: &GlyphLayer) -> (Framebuffer, pipeline::Stats) {
    render_program(&layer.program(), layer)
}

/// Line segments in window coordinates.
type Segments = Vec<(Vec3, Vec3)>;

/// The real wireframe of every glyph of a layer, split into cap and side edges.
pub(super) fn real_wire(layer: &GlyphLayer) -> (Segments, Segments) {
    let u = &layer.uniforms;
    let (mut caps, mut sides) = (Vec::new(), Vec::new());
    for (i, inst) in layer.instances.iter().enumerate() {
        for p in tessellate_glyph(inst, i as u32, u, None) {
            let e = patch_edges(&p, |c| real_position(&p, u, c));
            if is_cap(p.part) {
                &mut caps
            } else {
                &mut sides
            }
            .extend(e);
        }
    }
    (caps, sides)
}
