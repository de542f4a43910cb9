//! What the GL implementation's surface stages emit, recorded for the stage-by-stage
//! check ([`crate::check::surface_stages`]), as [`super::glyph_stages`] does for glyphs:
//! the program's capture variant (`CAPTURE_STAGES`, the same source with recording
//! added) drawn with the rasterizer discarded.
//!
//! - Edge pass: the edge level buffer read back after the compute pass, as the control
//!   stage then reads it.
//! - Control stage: every patch's four outer and two inner levels, as the primitive
//!   generator receives them, written by invocation 0 into a storage buffer at
//!   `patch * 6`. Both buffers start filled with a NaN pattern no level can have
//!   ([`UNWRITTEN_LEVEL`]), so an entry the GL never wrote shows up as a mismatch.
//! - Evaluation stage: every vertex of every triangle by transform feedback, in emission
//!   order, with its tessellation coordinate and patch, so that the CPU twin can be
//!   evaluated at exactly the point the GL's primitive generator chose.
//!
//! The draws are the render's batches. Transform feedback stops at the first primitive
//! that does not fit; a batch whose generated count exceeds its written count is redrawn
//! into a larger buffer.

use glow::HasContext;

use super::context::{GlContext, GpuError};
use super::feedback::{FeedbackError, MAX_FEEDBACK_BYTES, capture_batches, word, word_f32};
pub use super::glyph_stages::{LEVELS_PER_PATCH, UNWRITTEN_LEVEL};
use super::objects::Objects;
use super::program::bind_one_pixel_target;
use super::surface::{
    BINDING_CAPTURED_LEVELS, batches, bind_patches, build_programs, draw_range, run_edge_pass,
    unwritten, upload,
};
use crate::surface::SurfaceLayer;

/// 32-bit words per captured vertex (see [`super::surface::FEEDBACK_VARYINGS`]).
const VERTEX_WORDS: usize = 16;

/// One vertex as the evaluation stage emitted it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CapturedSurfaceVertex {
    /// `gl_Position`.
    pub position: [f32; 4],
    /// `e_eye`: eye-space position.
    pub eye: [f32; 3],
    /// `e_normal`: eye-space normal (not normalised).
    pub normal: [f32; 3],
    /// `e_color_t`: the normalised colour value.
    pub color_t: f32,
    /// `e_uv`: the surface parameter.
    pub uv: [f32; 2],
    /// `gl_TessCoord.xy`.
    pub tess_coord: [f32; 2],
    /// The patch in the whole layer.
    pub patch: u32,
}

/// Everything the edge pass, the control and the evaluation stages emitted for one
/// surface layer.
#[derive(Clone, Debug, PartialEq)]
pub struct SurfaceStages {
    /// One level per grid edge, as the edge pass wrote it.
    pub edge_levels: Vec<f32>,
    /// Per patch: outer 0-3, inner 0-1, as written.
    pub levels: Vec<[f32; LEVELS_PER_PATCH]>,
    /// Every triangle's three vertices, in emission order.
    pub vertices: Vec<CapturedSurfaceVertex>,
}

/// Why a surface capture could not be made.
#[derive(Debug, thiserror::Error)]
pub enum SurfaceCaptureError {
    /// The GL failed.
    #[error(transparent)]
    Gl(#[from] GpuError),
    /// One batch's triangles would need a feedback buffer larger than allowed.
    #[error(
        "surface patches {start}..{end} generate {triangles} triangles, more than a {max_bytes}-byte feedback buffer holds"
    )]
    FeedbackTooLarge {
        /// The batch's first patch.
        start: usize,
        /// One past its last.
        end: usize,
        /// Triangles the GL generated.
        triangles: usize,
        /// The largest buffer allowed.
        max_bytes: usize,
    },
}

/// Runs the edge pass and the capture variant of the surface program over `layer` and
/// reads back what each stage emitted.
///
/// # Errors
/// A GL failure, or a batch whose output does not fit the largest feedback buffer.
pub fn capture_surface_stages(
    ctx: &GlContext,
    layer: &SurfaceLayer,
) -> Result<SurfaceStages, SurfaceCaptureError> {
    ctx.make_current()?;
    ctx.check_error("before capturing surface stages (left by earlier GL work)")?;
    let gl = ctx.gl();
    let mut objects = Objects::new(gl);
    let programs = build_programs(ctx, &mut objects, true)?;
    let patches = layer.num_patches();
    let mut edge_bytes = vec![0u8; layer.grid.edges.len() * 4];
    let mut level_bytes = vec![0u8; patches * LEVELS_PER_PATCH * 4];
    let stride = VERTEX_WORDS * 4;
    let mut vertices = Vec::new();

    // SAFETY: the context is current; every object made here is held by `objects`,
    // which deletes it on every path out; slices passed to GL outlive the calls.
    unsafe {
        let fbo = objects.framebuffer()?;
        let rb = objects.renderbuffer()?;
        bind_one_pixel_target(gl, fbo, rb)?;
        let uploaded = upload(ctx, &mut objects, layer)?;
        run_edge_pass(ctx, &programs, layer, &uploaded)?;
        if !edge_bytes.is_empty() {
            gl.bind_buffer(glow::SHADER_STORAGE_BUFFER, Some(uploaded.edge_levels));
            gl.get_buffer_sub_data(glow::SHADER_STORAGE_BUFFER, 0, &mut edge_bytes);
            gl.bind_buffer(glow::SHADER_STORAGE_BUFFER, None);
        }
        ctx.check_error("reading back the surface edge levels")?;

        let levels = objects.buffer()?;
        let mut initial = unwritten(patches * LEVELS_PER_PATCH);
        initial.resize(initial.len().max(16), 0);
        gl.bind_buffer(glow::SHADER_STORAGE_BUFFER, Some(levels));
        gl.buffer_data_u8_slice(glow::SHADER_STORAGE_BUFFER, &initial, glow::DYNAMIC_READ);
        gl.bind_buffer(glow::SHADER_STORAGE_BUFFER, None);
        gl.bind_buffer_base(
            glow::SHADER_STORAGE_BUFFER,
            BINDING_CAPTURED_LEVELS,
            Some(levels),
        );

        bind_patches(ctx, &mut objects, &programs, layer, &uploaded)?;
        let bytes = capture_batches(
            ctx,
            &mut objects,
            batches(layer),
            stride,
            "surface stages",
            |gl, range| {
                draw_range(gl, programs.patches, range);
            },
        )
        .map_err(|e| match e {
            FeedbackError::Gpu(e) => SurfaceCaptureError::from(e),
            FeedbackError::TooLarge(t) => SurfaceCaptureError::FeedbackTooLarge {
                start: t.range.start,
                end: t.range.end,
                triangles: t.triangles,
                max_bytes: MAX_FEEDBACK_BYTES,
            },
        })?;
        vertices.extend(bytes.chunks_exact(stride).map(decode));
        gl.memory_barrier(glow::BUFFER_UPDATE_BARRIER_BIT);
        if !level_bytes.is_empty() {
            gl.bind_buffer(glow::SHADER_STORAGE_BUFFER, Some(levels));
            gl.get_buffer_sub_data(glow::SHADER_STORAGE_BUFFER, 0, &mut level_bytes);
            gl.bind_buffer(glow::SHADER_STORAGE_BUFFER, None);
        }
        gl.bind_buffer_base(glow::SHADER_STORAGE_BUFFER, BINDING_CAPTURED_LEVELS, None);
        gl.bind_buffer_base(glow::TRANSFORM_FEEDBACK_BUFFER, 0, None);
        ctx.check_error("reading back the captured surface stages")?;
        gl.use_program(None);
        gl.bind_vertex_array(None);
    }
    let edge_levels = edge_bytes.chunks_exact(4).map(word_f32).collect();
    let levels = level_bytes
        .chunks_exact(LEVELS_PER_PATCH * 4)
        .map(|p| std::array::from_fn(|k| word_f32(&p[k * 4..])))
        .collect();
    Ok(SurfaceStages {
        edge_levels,
        levels,
        vertices,
    })
}

fn decode(v: &[u8]) -> CapturedSurfaceVertex {
    let f = |k: usize| word_f32(&v[k * 4..]);
    CapturedSurfaceVertex {
        position: [f(0), f(1), f(2), f(3)],
        eye: [f(4), f(5), f(6)],
        normal: [f(7), f(8), f(9)],
        color_t: f(10),
        uv: [f(11), f(12)],
        tess_coord: [f(13), f(14)],
        patch: word(&v[15 * 4..]),
    }
}
