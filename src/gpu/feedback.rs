//! Transform feedback of one program's evaluation stage, batch by batch, into a buffer
//! that grows until a batch fits: what the glyph and surface stage captures share.
//!
//! A batch is drawn with its primitives counted twice (generated, and written to the
//! buffer). When the buffer held fewer than were generated, it is made large enough and
//! the batch drawn again: the batch's other outputs (the control stage's storage buffer)
//! are written again by the same patches with the same values, so a redraw leaves them
//! as they were.

use std::ops::Range;

use glow::HasContext;

use super::context::{GlContext, GpuError};
use super::objects::Objects;

/// The largest feedback buffer a capture makes.
pub const MAX_FEEDBACK_BYTES: usize = 1 << 30;

/// A batch whose triangles do not fit in [`MAX_FEEDBACK_BYTES`].
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct TooLarge {
    /// The batch.
    pub range: Range<usize>,
    /// Triangles the GL generated for it.
    pub triangles: usize,
}

/// Why a captured batch could not be read.
#[derive(Debug)]
pub enum FeedbackError {
    /// A GL failure.
    Gpu(GpuError),
    /// A batch too large for any buffer allowed.
    TooLarge(TooLarge),
}

impl From<GpuError> for FeedbackError {
    fn from(e: GpuError) -> Self {
        FeedbackError::Gpu(e)
    }
}

/// Draws every batch of `batches` with `draw` under transform feedback of triangles
/// with `stride` bytes per vertex, the rasterizer discarded, and returns the vertices'
/// bytes in draw order. `what` names the capture in GL errors.
///
/// # Safety
/// The context must be current, with the capture program, its inputs and its other
/// outputs bound; `draw` must issue one batch's draw call.
pub(super) unsafe fn capture_batches(
    ctx: &GlContext,
    objects: &mut Objects<'_>,
    batches: impl IntoIterator<Item = Range<usize>>,
    stride: usize,
    what: &str,
    mut draw: impl FnMut(&glow::Context, &Range<usize>),
) -> Result<Vec<u8>, FeedbackError> {
    let gl = ctx.gl();
    let feedback = objects.buffer()?;
    let generated = objects.query()?;
    let written = objects.query()?;
    let mut out = Vec::new();
    let mut capacity = 0usize;
    // SAFETY: as the caller promises; the buffers and queries are held by `objects`.
    unsafe {
        gl.enable(glow::RASTERIZER_DISCARD);
        gl.bind_transform_feedback(glow::TRANSFORM_FEEDBACK, None);
        for range in batches {
            loop {
                if capacity == 0 {
                    capacity = 1 << 20;
                    gl.bind_buffer(glow::TRANSFORM_FEEDBACK_BUFFER, Some(feedback));
                    gl.buffer_data_size(
                        glow::TRANSFORM_FEEDBACK_BUFFER,
                        capacity as i32,
                        glow::DYNAMIC_READ,
                    );
                }
                gl.bind_buffer_base(glow::TRANSFORM_FEEDBACK_BUFFER, 0, Some(feedback));
                gl.begin_query(glow::PRIMITIVES_GENERATED, generated);
                gl.begin_query(glow::TRANSFORM_FEEDBACK_PRIMITIVES_WRITTEN, written);
                gl.begin_transform_feedback(glow::TRIANGLES);
                draw(gl, &range);
                gl.end_transform_feedback();
                gl.end_query(glow::TRANSFORM_FEEDBACK_PRIMITIVES_WRITTEN);
                gl.end_query(glow::PRIMITIVES_GENERATED);
                let n_generated =
                    gl.get_query_parameter_u32(generated, glow::QUERY_RESULT) as usize;
                let n_written = gl.get_query_parameter_u32(written, glow::QUERY_RESULT) as usize;
                ctx.check_error(&format!("capturing a batch of {what}"))?;
                if n_written < n_generated {
                    let need = n_generated * 3 * stride;
                    if need > MAX_FEEDBACK_BYTES {
                        gl.disable(glow::RASTERIZER_DISCARD);
                        return Err(FeedbackError::TooLarge(TooLarge {
                            range,
                            triangles: n_generated,
                        }));
                    }
                    capacity = need.next_power_of_two().min(MAX_FEEDBACK_BYTES);
                    gl.bind_buffer(glow::TRANSFORM_FEEDBACK_BUFFER, Some(feedback));
                    gl.buffer_data_size(
                        glow::TRANSFORM_FEEDBACK_BUFFER,
                        capacity as i32,
                        glow::DYNAMIC_READ,
                    );
                    continue;
                }
                let start = out.len();
                out.resize(start + n_written * 3 * stride, 0);
                if n_written > 0 {
                    gl.bind_buffer(glow::COPY_READ_BUFFER, Some(feedback));
                    gl.get_buffer_sub_data(glow::COPY_READ_BUFFER, 0, &mut out[start..]);
                    gl.bind_buffer(glow::COPY_READ_BUFFER, None);
                }
                break;
            }
        }
        gl.disable(glow::RASTERIZER_DISCARD);
        gl.bind_buffer_base(glow::TRANSFORM_FEEDBACK_BUFFER, 0, None);
    }
    Ok(out)
}

/// The native-endian word at the start of `b`, as GL wrote it.
pub(super) fn word(b: &[u8]) -> u32 {
    u32::from_ne_bytes([b[0], b[1], b[2], b[3]])
}

/// The same word as the f32 it holds.
pub(super) fn word_f32(b: &[u8]) -> f32 {
    f32::from_bits(word(b))
}
