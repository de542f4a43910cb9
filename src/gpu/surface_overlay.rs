//! The GPU path of a surface's outlines ([`crate::surface::overlay`]): the GLSL twins of
//! the lines program (`shaders/overlay_lines.{vert,tesc,tese,frag}`), one patch of two
//! vertices per segment, drawing the very segments the CPU path draws into the bound
//! framebuffer, with the target's state (`GL_LESS` with depth writes, no blending).
//!
//! The segments go in draws of 32,000 (`SEGMENTS_PER_DRAW`), under the ~65k
//! tessellated vertices per draw past which llvmpipe slows down; the patch travels with
//! each vertex, so batching changes no id.

use glow::HasContext;

use super::context::{GlContext, GpuError};
use super::objects::Objects;
use super::shared::{TRANSFORM_GLSL, spliced};
use crate::surface::overlay::SurfaceOverlay;
use crate::surface::overlay::stages::PATCH_VERTICES;
use crate::surface::{SURFACE_IDS, SurfaceLayer};

/// Vertex stage source.
pub const VERTEX_SHADER: &str = include_str!("shaders/overlay_lines.vert");
/// Tessellation control stage source.
pub const CONTROL_SHADER: &str = include_str!("shaders/overlay_lines.tesc");
/// Tessellation evaluation stage source without the shared transform; see [`spliced`].
pub const EVALUATION_SHADER: &str = include_str!("shaders/overlay_lines.tese");
/// Fragment stage source.
pub const FRAGMENT_SHADER: &str = include_str!("shaders/overlay_lines.frag");

/// Segments per draw call: two tessellated vertices each.
const SEGMENTS_PER_DRAW: usize = 32_000;

/// Bytes of one vertex: position (3 floats), patch (a uint).
const VERTEX_BYTES: i32 = 16;

/// Compiles and links the lines program.
fn build_lines_program(ctx: &GlContext) -> Result<glow::Program, GpuError> {
    let evaluation = spliced(EVALUATION_SHADER, TRANSFORM_GLSL);
    let stages: [(u32, &'static str, &str); 4] = [
        (glow::VERTEX_SHADER, "overlay lines vertex", VERTEX_SHADER),
        (
            glow::TESS_CONTROL_SHADER,
            "overlay lines tessellation control",
            CONTROL_SHADER,
        ),
        (
            glow::TESS_EVALUATION_SHADER,
            "overlay lines tessellation evaluation",
            &evaluation,
        ),
        (
            glow::FRAGMENT_SHADER,
            "overlay lines fragment",
            FRAGMENT_SHADER,
        ),
    ];
    super::program::link(ctx, "overlay lines", &stages, &[])
}

/// Draws every set of outlines of `overlay` (the overlay of `layer`), in order, into the
/// framebuffer bound now; leaves no program or vertex array bound, and deletes every
/// object it made.
pub fn draw_lines(
    ctx: &GlContext,
    layer: &SurfaceLayer,
    overlay: &SurfaceOverlay,
) -> Result<(), GpuError> {
    if overlay.lines.is_empty() {
        return Ok(());
    }
    ctx.make_current()?;
    let gl = ctx.gl();
    let mut objects = Objects::new(gl);
    let program = objects.adopt_program(build_lines_program(ctx)?);
    // SAFETY: the context is current; every object made here is held by `objects`,
    // which deletes it on every path out; slices passed to GL outlive the calls.
    unsafe {
        gl.use_program(Some(program));
        let loc = |name: &str| gl.get_uniform_location(program, name);
        let view = layer.uniforms.view.to_cols_array();
        gl.uniform_matrix_4_f32_slice(loc("u_view").as_ref(), false, &view);
        let proj = overlay.proj.to_cols_array();
        gl.uniform_matrix_4_f32_slice(loc("u_proj").as_ref(), false, &proj);
        gl.uniform_1_u32(loc("u_first_id").as_ref(), SURFACE_IDS);
        gl.patch_parameter_i32(glow::PATCH_VERTICES, PATCH_VERTICES as i32);
        for lines in &overlay.lines {
            let vao = objects.vertex_array()?;
            gl.bind_vertex_array(Some(vao));
            let buffer = objects.buffer()?;
            let mut bytes = Vec::with_capacity(lines.vertices.len() * VERTEX_BYTES as usize);
            for v in &lines.vertices {
                for f in v.position.to_array() {
                    bytes.extend_from_slice(&f.to_ne_bytes());
                }
                bytes.extend_from_slice(&v.patch.to_ne_bytes());
            }
            if bytes.is_empty() {
                continue;
            }
            gl.bind_buffer(glow::ARRAY_BUFFER, Some(buffer));
            gl.buffer_data_u8_slice(glow::ARRAY_BUFFER, &bytes, glow::STATIC_DRAW);
            gl.enable_vertex_attrib_array(0);
            gl.vertex_attrib_pointer_f32(0, 3, glow::FLOAT, false, VERTEX_BYTES, 0);
            gl.enable_vertex_attrib_array(1);
            gl.vertex_attrib_pointer_i32(1, 1, glow::UNSIGNED_INT, VERTEX_BYTES, 12);
            gl.bind_buffer(glow::ARRAY_BUFFER, None);
            gl.uniform_4_f32_slice(loc("u_color").as_ref(), &lines.color);
            let segments = lines.vertices.len() / 2;
            let mut first = 0;
            while first < segments {
                let count = SEGMENTS_PER_DRAW.min(segments - first);
                gl.draw_arrays(glow::PATCHES, (2 * first) as i32, (2 * count) as i32);
                first += count;
            }
            ctx.check_error(&format!("drawing {segments} overlay segments"))?;
        }
        gl.use_program(None);
        gl.bind_vertex_array(None);
    }
    Ok(())
}
