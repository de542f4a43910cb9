//! The GPU path of a glyph layer: the GLSL twins of [`crate::glyph`]'s stages
//! (`shaders/glyph.{vert,tesc,tese,frag}`) drawn instanced into an offscreen framebuffer
//! ([`super::target`]), read back for comparison with the oracle.
//!
//! It draws exactly the [`GlyphLayer`] the CPU path draws (placement is shared CPU-side
//! preparation), with the same fixed-function state: RGBA8 colour, a 32-bit unsigned id
//! attachment (instance index + 1, from an instance attribute so that it is right under
//! batched draws with a base instance), 32-bit float depth,
//! `GL_LESS` with depth writes, no blending, no face culling, `GL_PATCH_VERTICES` 4, 40
//! vertices (10 patches) per instance, instances in submission order; a layer with
//! opacity takes the two passes of [`GlyphLayer::states`] (depth alone, then blended
//! over it with `GL_LEQUAL`).
//!
//! llvmpipe slows down about tenfold once one draw's tessellated output passes ~65k
//! vertices, so the instances go in batches (`glDrawArraysInstancedBaseInstance`) sized
//! with the CPU control twin's levels: the same levels the GPU computes, give or take a
//! rounding, so the estimate is close. Batching changes no pixel: draws are ordered and
//! `gl_PrimitiveID % 10` does not depend on where a batch starts.

use glow::HasContext;

use super::context::{GlContext, GpuError};
use super::objects::Objects;
use super::shared::{CLIP_GLSL, COLORMAP_GLSL, PHONG_GLSL, TRANSFORM_GLSL, spliced};
pub use super::target::GpuImage;
use super::target::{Target, apply_state};
use crate::color::Range;
use crate::glyph::control::control;
use crate::glyph::geometry::{CUBE, PATCH_VERTICES, PATCHES_PER_GLYPH, VERTICES_PER_GLYPH};
use crate::glyph::program::Certainty;
use crate::glyph::vertex::vertex;
use crate::glyph::{GlyphLayer, GlyphVertex};
use crate::pipeline::State;

/// Vertex stage source.
pub const VERTEX_SHADER: &str = include_str!("shaders/glyph.vert");
/// Tessellation control stage source without the shared arithmetic; see [`spliced`].
pub const CONTROL_SHADER: &str = include_str!("shaders/glyph.tesc");
/// Tessellation evaluation stage source without the shared arithmetic.
pub const EVALUATION_SHADER: &str = include_str!("shaders/glyph.tese");
/// Fragment stage source without the colour map and the shading.
pub const FRAGMENT_SHADER: &str = include_str!("shaders/glyph.frag");
/// The glyph's own placement arithmetic, which the control and evaluation stages share
/// (the twin of [`crate::glyph::transform`]), spliced into both after
/// [`TRANSFORM_GLSL`].
pub const GLYPH_TRANSFORM_GLSL: &str = include_str!("shaders/glyph_transform.glsl");

/// Tessellated vertices one draw may emit before llvmpipe slows down.
pub(super) const VERTICES_PER_DRAW: usize = 65_000;

/// Bytes of one instance's attributes: centre (3), dir_and_scale (3), colour value (1),
/// size (1), certainty value (1).
const INSTANCE_BYTES: i32 = 36;

/// Compiles and links the glyph program. `capture`: the stage check's variant, which
/// also records the control stage's levels in a storage buffer and the evaluation
/// stage's outputs by transform feedback ([`FEEDBACK_VARYINGS`]); its arithmetic is the
/// same source.
pub fn build_glyph_program(ctx: &GlContext, capture: bool) -> Result<glow::Program, GpuError> {
    let define = if capture {
        "#define CAPTURE_STAGES\n"
    } else {
        ""
    };
    let vertex = spliced(VERTEX_SHADER, COLORMAP_GLSL);
    let fragment = spliced(FRAGMENT_SHADER, &format!("{COLORMAP_GLSL}{PHONG_GLSL}"));
    let control = spliced(
        CONTROL_SHADER,
        &format!("{define}{TRANSFORM_GLSL}{CLIP_GLSL}{GLYPH_TRANSFORM_GLSL}"),
    );
    let evaluation = spliced(
        EVALUATION_SHADER,
        &format!("{define}{TRANSFORM_GLSL}{GLYPH_TRANSFORM_GLSL}"),
    );
    let stages: [(u32, &'static str, &str); 4] = [
        (glow::VERTEX_SHADER, "glyph vertex", &vertex),
        (
            glow::TESS_CONTROL_SHADER,
            "glyph tessellation control",
            &control,
        ),
        (
            glow::TESS_EVALUATION_SHADER,
            "glyph tessellation evaluation",
            &evaluation,
        ),
        (glow::FRAGMENT_SHADER, "glyph fragment", &fragment),
    ];
    let feedback: &[&str] = if capture { &FEEDBACK_VARYINGS } else { &[] };
    super::program::link(ctx, "glyph", &stages, feedback)
}

/// What the stage check records of every tessellated vertex, interleaved in this order:
/// clip position (4), eye position (3), eye normal (3), colour value (1), certainty (1),
/// the tessellation coordinate (2) and the patch (`instance * 10 + part`, a `uint`).
pub const FEEDBACK_VARYINGS: [&str; 7] = [
    "gl_Position",
    "e_eye",
    "e_normal",
    "e_color_t",
    "e_certainty",
    "e_tess_coord",
    "e_patch",
];

/// Tessellated vertices one instance will emit, from the CPU control twin's levels
/// (quads: `(inner0 + 1)(inner1 + 1)` plus the outer rings, bounded above).
fn estimated_vertices(layer: &GlyphLayer, instance: usize) -> usize {
    let inst = &layer.instances[instance];
    let mut total = 0;
    for p in 0..PATCHES_PER_GLYPH as usize {
        let vs: Vec<GlyphVertex> = (0..PATCH_VERTICES)
            .map(|k| {
                let local = glam::Vec3::from(CUBE[p * PATCH_VERTICES + k]);
                vertex(local, inst, &layer.uniforms, instance as u32)
            })
            .collect();
        let c = control(&vs, p as u32, &layer.uniforms);
        if c.outer[0] <= 0.0 {
            continue;
        }
        let [i0, i1] = c.inner.map(|l| l.ceil() as usize + 1);
        let ring: f32 = c.outer.iter().sum();
        total += i0 * i1 + ring.ceil() as usize;
    }
    total
}

/// The layer's instances cut into consecutive ranges of at most 65,000 estimated vertices
/// (`VERTICES_PER_DRAW`; at least one instance each), drawn one range per draw call.
pub fn batches(layer: &GlyphLayer) -> Vec<std::ops::Range<usize>> {
    let mut out = Vec::new();
    let mut start = 0;
    while start < layer.instances.len() {
        let mut end = start;
        let mut verts = 0;
        while end < layer.instances.len() {
            let v = estimated_vertices(layer, end);
            if end > start && verts + v > VERTICES_PER_DRAW {
                break;
            }
            verts += v;
            end += 1;
        }
        out.push(start..end);
        start = end;
    }
    out
}

/// Binds a vertex array holding the cube (per vertex) and the layer's instances (per
/// instance, with each instance's index for `a_instance`), and the layer's uniforms on
/// `program`, which is made current.
///
/// # Safety
/// The context must be current.
pub(super) unsafe fn bind_layer(
    ctx: &GlContext,
    objects: &mut Objects<'_>,
    program: glow::Program,
    layer: &GlyphLayer,
) -> Result<(), GpuError> {
    let gl = ctx.gl();
    let u = &layer.uniforms;
    // SAFETY: the caller made the context current; every object made here is held by
    // `objects`, which deletes it; buffers passed to GL outlive the calls.
    unsafe {
        let vao = objects.vertex_array()?;
        gl.bind_vertex_array(Some(vao));
        let cube = objects.buffer()?;
        let cube_bytes: Vec<u8> = CUBE
            .as_flattened()
            .iter()
            .flat_map(|f| f.to_ne_bytes())
            .collect();
        gl.bind_buffer(glow::ARRAY_BUFFER, Some(cube));
        gl.buffer_data_u8_slice(glow::ARRAY_BUFFER, &cube_bytes, glow::STATIC_DRAW);
        gl.enable_vertex_attrib_array(0);
        gl.vertex_attrib_pointer_f32(0, 3, glow::FLOAT, false, 12, 0);
        gl.vertex_attrib_divisor(0, 0);

        let inst = objects.buffer()?;
        let mut inst_bytes = Vec::with_capacity(layer.instances.len() * INSTANCE_BYTES as usize);
        for g in &layer.instances {
            for f in [
                g.center.x,
                g.center.y,
                g.center.z,
                g.dir_and_scale.x,
                g.dir_and_scale.y,
                g.dir_and_scale.z,
                g.color_value,
                g.size,
                g.certainty_value,
            ] {
                inst_bytes.extend_from_slice(&f.to_ne_bytes());
            }
        }
        let mut index_bytes: Vec<u8> = (0..layer.instances.len() as u32)
            .flat_map(u32::to_ne_bytes)
            .collect();
        // A zero-sized store is legal but some drivers dislike it; one instance's worth
        // is never read when no instance is drawn.
        if inst_bytes.is_empty() {
            inst_bytes.resize(INSTANCE_BYTES as usize, 0);
            index_bytes.resize(4, 0);
        }
        gl.bind_buffer(glow::ARRAY_BUFFER, Some(inst));
        gl.buffer_data_u8_slice(glow::ARRAY_BUFFER, &inst_bytes, glow::STATIC_DRAW);
        for (loc, size, offset) in [
            (1u32, 3i32, 0i32),
            (2, 3, 12),
            (3, 1, 24),
            (5, 1, 28),
            (6, 1, 32),
        ] {
            gl.enable_vertex_attrib_array(loc);
            gl.vertex_attrib_pointer_f32(loc, size, glow::FLOAT, false, INSTANCE_BYTES, offset);
            gl.vertex_attrib_divisor(loc, 1);
        }
        let index = objects.buffer()?;
        gl.bind_buffer(glow::ARRAY_BUFFER, Some(index));
        gl.buffer_data_u8_slice(glow::ARRAY_BUFFER, &index_bytes, glow::STATIC_DRAW);
        gl.enable_vertex_attrib_array(4);
        gl.vertex_attrib_pointer_i32(4, 1, glow::UNSIGNED_INT, 4, 0);
        gl.vertex_attrib_divisor(4, 1);
        gl.bind_buffer(glow::ARRAY_BUFFER, None);

        gl.use_program(Some(program));
        let loc = |name: &str| gl.get_uniform_location(program, name);
        gl.uniform_matrix_4_f32_slice(loc("u_view").as_ref(), false, &u.view.to_cols_array());
        gl.uniform_matrix_4_f32_slice(loc("u_proj").as_ref(), false, &u.proj.to_cols_array());
        gl.uniform_2_f32(loc("u_viewport").as_ref(), u.viewport[0], u.viewport[1]);
        gl.uniform_1_f32(loc("u_lod_factor").as_ref(), u.lod_factor);
        gl.uniform_1_f32(loc("u_point_below").as_ref(), u.point_below);
        gl.uniform_1_f32(loc("u_max_length").as_ref(), u.max_length);
        gl.uniform_2_f32(loc("u_range").as_ref(), u.range.min, u.range.max);
        gl.uniform_1_i32(
            loc("u_uncertainty_mode").as_ref(),
            Certainty::mode_code(u.uncertainty),
        );
        let r = u
            .uncertainty
            .map_or(Range { min: 0.0, max: 1.0 }, |c| c.range);
        gl.uniform_2_f32(loc("u_uncertainty_range").as_ref(), r.min, r.max);
        gl.uniform_3_f32_slice(
            loc("u_colormap").as_ref(),
            u.color_map.table().as_flattened(),
        );
        gl.patch_parameter_i32(glow::PATCH_VERTICES, PATCH_VERTICES as i32);
    }
    ctx.check_error("binding the glyph layer and its uniforms")
}

/// Draws `layer` into the bound framebuffer, with the draw state [`Target::bind`] sets
/// (a scene's layers go one after the other into one [`Target`]).
///
/// # Errors
/// A shader that does not build, or a GL failure.
pub fn draw_glyphs(ctx: &GlContext, layer: &GlyphLayer) -> Result<(), GpuError> {
    ctx.make_current()?;
    ctx.check_error("before drawing glyphs (left by earlier GL work)")?;
    let gl = ctx.gl();
    let mut objects = Objects::new(gl);
    let program = objects.adopt_program(build_glyph_program(ctx, false)?);
    // SAFETY: the context is current; every object made here is held by `objects`,
    // which deletes it on every path out.
    unsafe {
        bind_layer(ctx, &mut objects, program, layer)?;
        let ranges = batches(layer);
        // The passes of GlyphLayer::states, each over every batch, as the CPU path
        // draws them.
        for state in layer.states() {
            apply_state(gl, &state);
            for range in &ranges {
                gl.draw_arrays_instanced_base_instance(
                    glow::PATCHES,
                    0,
                    VERTICES_PER_GLYPH as i32,
                    range.len() as i32,
                    range.start as u32,
                );
            }
        }
        apply_state(gl, &State::default());
        ctx.check_error(&format!("drawing {} glyphs", layer.instances.len()))?;
        gl.use_program(None);
        gl.bind_vertex_array(None);
    }
    Ok(())
}

/// Draws `layer` on a `width x height` framebuffer cleared to `background` and reads
/// back colour, depth and ids.
///
/// # Errors
/// A shader that does not build, or a GL failure.
pub fn render_glyphs(
    ctx: &GlContext,
    width: u32,
    height: u32,
    background: [u8; 4],
    layer: &GlyphLayer,
) -> Result<GpuImage, GpuError> {
    let target = Target::new(ctx, width, height, background)?;
    draw_glyphs(ctx, layer)?;
    target.read_back()
}
