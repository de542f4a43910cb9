//! The GPU path of a points layer: the GLSL twins of [`crate::surface::points`]'s
//! stages (`shaders/points.{vert,tesc,tese,frag}`), one patch of one vertex per point.
//!
//! It draws exactly the [`PointsLayer`] the CPU path draws (preparation is shared), with
//! the CPU's fixed-function state ([`PointsLayer::state`]): depth test `GL_LESS` with
//! depth writes, blending (`GL_SRC_ALPHA`, `GL_ONE_MINUS_SRC_ALPHA`) only when the
//! opacity is below 1, no face culling, the point size (the pipeline's
//! `State::point_size`) written to `gl_PointSize` by the evaluation stage from a uniform
//! with `GL_PROGRAM_POINT_SIZE` on (glow has no `glPointSize`), the viewport the layer
//! was prepared for, and the points in layer order.
//!
//! - [`draw_points`] draws into whatever framebuffer is bound, so that a scene can
//!   compose its layers in one framebuffer (surface, then points, then glyphs). The
//!   framebuffer must be the layer's viewport size, with RGBA8 colour at attachment 0
//!   and an R32UI id attachment at 1, both in `glDrawBuffers`, and a depth attachment.
//! - [`render_points`] is that draw on a fresh offscreen framebuffer, cleared and read
//!   back as a [`GpuImage`], the counterpart of `render_glyphs`.
//!
//! Each tessellated patch emits two vertices (the second is clipped), so draws go in
//! batches of `POINTS_PER_DRAW` points to stay under the ~65k vertices per draw past
//! which llvmpipe slows down; `gl_VertexID` counts from each batch's `first`, so the
//! ids do not change.

use glow::HasContext;

use super::context::{GlContext, GpuError};
use super::objects::Objects;
use super::shared::{CLIP_GLSL, COLORMAP_GLSL, TRANSFORM_GLSL, spliced};
use super::target::{GpuImage, Target, apply_state};
use crate::surface::points::PointsLayer;
use crate::surface::points::stages::PATCH_VERTICES;

/// Vertex stage source without the colour map's `range_normalize`; see [`spliced`].
pub const VERTEX_SHADER: &str = include_str!("shaders/points.vert");
/// Tessellation control stage source.
pub const CONTROL_SHADER: &str = include_str!("shaders/points.tesc");
/// Tessellation evaluation stage source.
pub const EVALUATION_SHADER: &str = include_str!("shaders/points.tese");
/// Fragment stage source without the colour map.
pub const FRAGMENT_SHADER: &str = include_str!("shaders/points.frag");

/// Points per draw call: two tessellated vertices each, under 65k per draw.
const POINTS_PER_DRAW: usize = 32_000;

/// Bytes of one point's attributes: position (3 floats), error (1).
const POINT_BYTES: i32 = 16;

/// Compiles and links the points program (colour map spliced into the vertex and
/// fragment stages).
pub fn build_points_program(ctx: &GlContext) -> Result<glow::Program, GpuError> {
    let vertex = spliced(VERTEX_SHADER, COLORMAP_GLSL);
    let fragment = spliced(FRAGMENT_SHADER, COLORMAP_GLSL);
    let evaluation = spliced(EVALUATION_SHADER, &format!("{TRANSFORM_GLSL}{CLIP_GLSL}"));
    let stages: [(u32, &'static str, &str); 4] = [
        (glow::VERTEX_SHADER, "points vertex", &vertex),
        (
            glow::TESS_CONTROL_SHADER,
            "points tessellation control",
            CONTROL_SHADER,
        ),
        (
            glow::TESS_EVALUATION_SHADER,
            "points tessellation evaluation",
            &evaluation,
        ),
        (glow::FRAGMENT_SHADER, "points fragment", &fragment),
    ];
    super::program::link(ctx, "points", &stages, &[])
}

/// Uploads the layer's points into a vertex array and its uniforms onto `program`,
/// which is made current.
///
/// # Safety
/// The context must be current.
unsafe fn bind_points(
    ctx: &GlContext,
    objects: &mut Objects<'_>,
    program: glow::Program,
    layer: &PointsLayer,
) -> Result<(), GpuError> {
    let gl = ctx.gl();
    let u = &layer.uniforms;
    // SAFETY: the caller made the context current; every object made here is held by
    // `objects`, which deletes it; buffers passed to GL outlive the calls.
    unsafe {
        let vao = objects.vertex_array()?;
        gl.bind_vertex_array(Some(vao));
        let buffer = objects.buffer()?;
        let mut bytes = Vec::with_capacity(layer.points.len() * POINT_BYTES as usize);
        for p in &layer.points {
            for f in [p.position.x, p.position.y, p.position.z, p.error] {
                bytes.extend_from_slice(&f.to_ne_bytes());
            }
        }
        // A zero-sized store is legal but some drivers dislike it; one point's worth is
        // never read when no point is drawn.
        if bytes.is_empty() {
            bytes.resize(POINT_BYTES as usize, 0);
        }
        gl.bind_buffer(glow::ARRAY_BUFFER, Some(buffer));
        gl.buffer_data_u8_slice(glow::ARRAY_BUFFER, &bytes, glow::STATIC_DRAW);
        gl.enable_vertex_attrib_array(0);
        gl.vertex_attrib_pointer_f32(0, 3, glow::FLOAT, false, POINT_BYTES, 0);
        gl.enable_vertex_attrib_array(1);
        gl.vertex_attrib_pointer_f32(1, 1, glow::FLOAT, false, POINT_BYTES, 12);
        gl.bind_buffer(glow::ARRAY_BUFFER, None);

        gl.use_program(Some(program));
        let loc = |name: &str| gl.get_uniform_location(program, name);
        gl.uniform_matrix_4_f32_slice(loc("u_view").as_ref(), false, &u.view.to_cols_array());
        gl.uniform_matrix_4_f32_slice(loc("u_proj").as_ref(), false, &u.proj.to_cols_array());
        gl.uniform_2_f32(loc("u_range").as_ref(), u.range.min, u.range.max);
        gl.uniform_1_f32(loc("u_threshold").as_ref(), u.threshold);
        gl.uniform_1_f32(loc("u_opacity").as_ref(), u.opacity);
        gl.uniform_1_f32(loc("u_size_px").as_ref(), layer.state().point_size);
        gl.uniform_3_f32_slice(
            loc("u_colormap").as_ref(),
            u.color_map.table().as_flattened(),
        );
        gl.patch_parameter_i32(glow::PATCH_VERTICES, PATCH_VERTICES as i32);
    }
    ctx.check_error("binding the points layer and its uniforms")
}

/// Draws `layer` into the framebuffer bound now (see the module docs for what it must
/// hold), with the layer's state. It leaves blending and `GL_PROGRAM_POINT_SIZE` off,
/// the depth test on, and no program or vertex array bound; every object it made is
/// deleted.
pub fn draw_points(ctx: &GlContext, layer: &PointsLayer) -> Result<(), GpuError> {
    ctx.make_current()?;
    ctx.check_error("before drawing points (left by earlier GL work)")?;
    let gl = ctx.gl();
    let mut objects = Objects::new(gl);
    let program = objects.adopt_program(build_points_program(ctx)?);
    let state = layer.state();
    let [w, h] = layer.uniforms.viewport;
    // SAFETY: the context is current; every object made here is held by `objects`,
    // which deletes it on every path out.
    unsafe {
        bind_points(ctx, &mut objects, program, layer)?;
        gl.viewport(0, 0, w as i32, h as i32);
        gl.disable(glow::SCISSOR_TEST);
        gl.disable(glow::RASTERIZER_DISCARD);
        apply_state(gl, &state);
        gl.enable(glow::PROGRAM_POINT_SIZE);
        let n = layer.points.len();
        let mut first = 0;
        while first < n {
            let count = POINTS_PER_DRAW.min(n - first);
            gl.draw_arrays(glow::PATCHES, first as i32, count as i32);
            first += count;
        }
        let drawn = ctx.check_error(&format!("drawing {n} points"));
        gl.disable(glow::BLEND);
        gl.disable(glow::PROGRAM_POINT_SIZE);
        gl.use_program(None);
        gl.bind_vertex_array(None);
        drawn
    }
}

/// Draws `layer` on a framebuffer of its viewport's size cleared to `background`, and
/// reads back colour, depth and ids.
pub fn render_points(
    ctx: &GlContext,
    background: [u8; 4],
    layer: &PointsLayer,
) -> Result<GpuImage, GpuError> {
    let [w, h] = layer.uniforms.viewport.map(|v| v as u32);
    let target = Target::new(ctx, w, h, background)?;
    draw_points(ctx, layer)?;
    target.read_back()
}
