//! What the GL implementation's glyph stages emit, recorded for the stage-by-stage check
//! ([`crate::check::stages`]): the program's capture variant (`CAPTURE_STAGES`, the same
//! source with recording added) drawn with the rasterizer discarded.
//!
//! - Control stage: every patch's four outer and two inner levels, as the primitive
//!   generator receives them, written by invocation 0 into a storage buffer at
//!   `(instance * 10 + part) * 6`. The buffer starts filled with a NaN pattern no level
//!   can have, so a patch the GL never ran shows up as a mismatch, not as a zero.
//! - Evaluation stage: every vertex of every triangle by transform feedback, in emission
//!   order, with its tessellation coordinate and patch, so that the CPU twin can be
//!   evaluated at exactly the point the GL's primitive generator chose: the evaluation
//!   check does not depend on the generator agreeing (that is `dunetess tess check`).
//!
//! The draws are the render's batches. Transform feedback stops at the first primitive
//! that does not fit; a batch whose generated count exceeds its written count is redrawn
//! into a larger buffer.

use glow::HasContext;

use super::context::{GlContext, GpuError};
use super::feedback::{FeedbackError, MAX_FEEDBACK_BYTES, capture_batches, word, word_f32};
use super::glyph::{batches, bind_layer, build_glyph_program};
use super::objects::Objects;
use super::program::bind_one_pixel_target;
use crate::glyph::GlyphLayer;
use crate::glyph::geometry::{PATCHES_PER_GLYPH, VERTICES_PER_GLYPH};

/// Levels per patch in the storage buffer: outer 0-3, inner 0-1.
pub const LEVELS_PER_PATCH: usize = 6;
/// 32-bit words per captured vertex (see [`super::glyph::FEEDBACK_VARYINGS`]).
const VERTEX_WORDS: usize = 15;
/// The storage buffer's initial word: a NaN whose payload no shader arithmetic makes.
pub const UNWRITTEN_LEVEL: u32 = 0x7fc0_dead;

/// One vertex as the evaluation stage emitted it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CapturedVertex {
    /// `gl_Position`.
    pub position: [f32; 4],
    /// `e_eye`: eye-space position.
    pub eye: [f32; 3],
    /// `e_normal`: eye-space normal.
    pub normal: [f32; 3],
    /// `e_color_t`: the normalised colour value.
    pub color_t: f32,
    /// `e_certainty`: the normalised certainty.
    pub certainty: f32,
    /// `gl_TessCoord.xy`.
    pub tess_coord: [f32; 2],
    /// `instance * 10 + part`.
    pub patch: u32,
}

/// Everything the control and evaluation stages emitted for one layer.
#[derive(Clone, Debug, PartialEq)]
pub struct StageCapture {
    /// Per patch (`instance * 10 + part`): outer 0-3, inner 0-1, as written.
    pub levels: Vec<[f32; LEVELS_PER_PATCH]>,
    /// Every triangle's three vertices, in emission order.
    pub vertices: Vec<CapturedVertex>,
}

/// Why a capture could not be made.
#[derive(Debug, thiserror::Error)]
pub enum StageCaptureError {
    /// The GL failed.
    #[error(transparent)]
    Gl(#[from] GpuError),
    /// The layer has more patches than a 32-bit patch index holds.
    #[error("{instances} glyphs are too many to capture (at most {max})")]
    TooManyInstances {
        /// Glyphs in the layer.
        instances: usize,
        /// The most a capture takes.
        max: usize,
    },
    /// One batch's triangles would need a feedback buffer larger than allowed.
    #[error(
        "glyphs {start}..{end} generate {triangles} triangles, more than a {max_bytes}-byte feedback buffer holds"
    )]
    FeedbackTooLarge {
        /// The batch's first instance.
        start: usize,
        /// One past its last.
        end: usize,
        /// Triangles the GL generated.
        triangles: usize,
        /// The largest buffer allowed.
        max_bytes: usize,
    },
}

/// Runs the capture variant of the glyph program over `layer` and reads back what its
/// control and evaluation stages emitted.
pub fn capture_glyph_stages(
    ctx: &GlContext,
    layer: &GlyphLayer,
) -> Result<StageCapture, StageCaptureError> {
    let max = (u32::MAX / PATCHES_PER_GLYPH) as usize / LEVELS_PER_PATCH;
    if layer.instances.len() > max {
        return Err(StageCaptureError::TooManyInstances {
            instances: layer.instances.len(),
            max,
        });
    }
    ctx.make_current()?;
    ctx.check_error("before capturing glyph stages (left by earlier GL work)")?;
    let gl = ctx.gl();
    let mut objects = Objects::new(gl);
    let program = objects.adopt_program(build_glyph_program(ctx, true)?);
    let patches = layer.instances.len() * PATCHES_PER_GLYPH as usize;
    let mut level_bytes = vec![0u8; patches.max(1) * LEVELS_PER_PATCH * 4];
    let stride = VERTEX_WORDS * 4;
    let mut vertices = Vec::new();

    // SAFETY: the context is current; every object made here is held by `objects`,
    // which deletes it on every path out; slices passed to GL outlive the calls.
    unsafe {
        let fbo = objects.framebuffer()?;
        let rb = objects.renderbuffer()?;
        bind_one_pixel_target(gl, fbo, rb)?;
        bind_layer(ctx, &mut objects, program, layer)?;

        let levels = objects.buffer()?;
        let unwritten: Vec<u8> = (0..level_bytes.len() / 4)
            .flat_map(|_| UNWRITTEN_LEVEL.to_ne_bytes())
            .collect();
        gl.bind_buffer(glow::SHADER_STORAGE_BUFFER, Some(levels));
        gl.buffer_data_u8_slice(glow::SHADER_STORAGE_BUFFER, &unwritten, glow::DYNAMIC_READ);
        gl.bind_buffer_base(glow::SHADER_STORAGE_BUFFER, 0, Some(levels));

        let bytes = capture_batches(
            ctx,
            &mut objects,
            batches(layer),
            stride,
            "glyph stages",
            |gl, range| {
                gl.draw_arrays_instanced_base_instance(
                    glow::PATCHES,
                    0,
                    VERTICES_PER_GLYPH as i32,
                    range.len() as i32,
                    range.start as u32,
                );
            },
        )
        .map_err(|e| match e {
            FeedbackError::Gpu(e) => StageCaptureError::from(e),
            FeedbackError::TooLarge(t) => StageCaptureError::FeedbackTooLarge {
                start: t.range.start,
                end: t.range.end,
                triangles: t.triangles,
                max_bytes: MAX_FEEDBACK_BYTES,
            },
        })?;
        vertices.extend(bytes.chunks_exact(stride).map(decode));
        gl.memory_barrier(glow::BUFFER_UPDATE_BARRIER_BIT);
        gl.bind_buffer(glow::SHADER_STORAGE_BUFFER, Some(levels));
        gl.get_buffer_sub_data(glow::SHADER_STORAGE_BUFFER, 0, &mut level_bytes);
        gl.bind_buffer(glow::SHADER_STORAGE_BUFFER, None);
        gl.bind_buffer_base(glow::SHADER_STORAGE_BUFFER, 0, None);
        gl.bind_buffer_base(glow::TRANSFORM_FEEDBACK_BUFFER, 0, None);
        ctx.check_error("reading back the captured glyph stages")?;
        gl.use_program(None);
        gl.bind_vertex_array(None);
    }
    let levels = level_bytes
        .chunks_exact(LEVELS_PER_PATCH * 4)
        .take(patches)
        .map(|p| std::array::from_fn(|k| word_f32(&p[k * 4..])))
        .collect();
    Ok(StageCapture { levels, vertices })
}

fn decode(v: &[u8]) -> CapturedVertex {
    let f = |k: usize| word_f32(&v[k * 4..]);
    CapturedVertex {
        position: [f(0), f(1), f(2), f(3)],
        eye: [f(4), f(5), f(6)],
        normal: [f(7), f(8), f(9)],
        color_t: f(10),
        certainty: f(11),
        tess_coord: [f(12), f(13)],
        patch: word(&v[14 * 4..]),
    }
}
