//! What the GL implementation's tessellation primitive generator emits, captured by
//! transform feedback, so that it can be compared bit for bit with
//! [`crate::tess::tessellate`].
//!
//! The shaders do nothing but route the levels in and `gl_TessCoord` out: a vertex
//! shader with no inputs, a control shader that copies the levels from uniforms
//! unchanged (NaN and negative values included, since discarding and clamping are part
//! of what is under test), and an evaluation shader whose layout carries the domain,
//! spacing, order and point mode and which writes `gl_TessCoord` to the one captured
//! varying. The rasterizer is discarded; nothing but the feedback buffer is written.
//!
//! Each patch is its own draw: one draw's output past ~65k vertices makes llvmpipe about
//! ten times slower, and one draw per patch is also what attributes the output to its
//! patch. Consecutive patches with the same program share one transform feedback pass
//! (a `GL_TRANSFORM_FEEDBACK_PRIMITIVES_WRITTEN` query per draw tells where each ends),
//! so a batch costs one synchronisation, not one per patch.

use std::collections::HashMap;

use glow::HasContext;

use super::context::{GlContext, GpuError};
use super::program::{bind_one_pixel_target, created, link};
use crate::tess::{Domain, Order, Spacing, TessParams};

/// The TES layout qualifiers: one program each.
type ProgramKey = (Domain, Spacing, Order, bool);

/// Bytes of one captured vertex: `vec3 tess_coord`.
const VERTEX_BYTES: usize = 12;
/// Quads at level 64 with fractional spacing emit under 10k triangles (360 kB); this holds
/// a few dozen such patches per pass and grows if one patch ever needs more.
const INITIAL_CAPACITY: usize = 8 << 20;
/// Far above any patch a 64-level generator can emit; reaching it means the capture is
/// broken, not that the patch is big.
const MAX_CAPACITY: usize = 512 << 20;
/// Patches per transform feedback pass: bounds the query pool and the readback.
const MAX_BATCH: usize = 256;

const VERTEX_SHADER: &str = "#version 450 core
void main() {
    gl_Position = vec4(0.0);
}
";

const CONTROL_SHADER: &str = "#version 450 core
layout(vertices = 1) out;
uniform float u_outer[4];
uniform float u_inner[2];
void main() {
    gl_TessLevelOuter[0] = u_outer[0];
    gl_TessLevelOuter[1] = u_outer[1];
    gl_TessLevelOuter[2] = u_outer[2];
    gl_TessLevelOuter[3] = u_outer[3];
    gl_TessLevelInner[0] = u_inner[0];
    gl_TessLevelInner[1] = u_inner[1];
    gl_out[gl_InvocationID].gl_Position = vec4(0.0);
}
";

// Never runs (rasterizer discard); present because some drivers reject a program that
// has a vertex pipeline but no fragment stage.
const FRAGMENT_SHADER: &str = "#version 450 core
out vec4 colour;
void main() {
    colour = vec4(0.0);
}
";

/// The evaluation shader for one configuration.
pub fn evaluation_shader(
    domain: Domain,
    spacing: Spacing,
    order: Order,
    point_mode: bool,
) -> String {
    let domain = match domain {
        Domain::Quads => "quads",
        Domain::Triangles => "triangles",
        Domain::Isolines => "isolines",
    };
    let spacing = match spacing {
        Spacing::Equal => "equal_spacing",
        Spacing::FractionalEven => "fractional_even_spacing",
        Spacing::FractionalOdd => "fractional_odd_spacing",
    };
    let order = match order {
        Order::Cw => "cw",
        Order::Ccw => "ccw",
    };
    let point_mode = if point_mode { ", point_mode" } else { "" };
    format!(
        "#version 450 core
layout({domain}, {spacing}, {order}{point_mode}) in;
out vec3 tess_coord;
void main() {{
    tess_coord = gl_TessCoord;
    gl_Position = vec4(0.0);
}}
"
    )
}

struct Program {
    program: glow::Program,
    outer: glow::UniformLocation,
    inner: glow::UniformLocation,
}

/// Captures tessellation output on a [`GlContext`]. Programs are built on first use of
/// each configuration and kept.
pub struct TessCapture<'a> {
    ctx: &'a GlContext,
    programs: HashMap<ProgramKey, Program>,
    vao: glow::VertexArray,
    fbo: glow::Framebuffer,
    rbo: glow::Renderbuffer,
    buffer: glow::Buffer,
    capacity: usize,
    queries: Vec<glow::Query>,
    readback: Vec<u8>,
}

impl<'a> TessCapture<'a> {
    /// Makes the objects every capture uses: an empty vertex array (core profile draws
    /// need one bound), a 1x1 framebuffer (a surfaceless context has no default one, and
    /// a draw without a complete framebuffer fails even with the rasterizer discarded),
    /// and the feedback buffer.
    pub fn new(ctx: &'a GlContext) -> Result<TessCapture<'a>, GpuError> {
        ctx.make_current()?;
        ctx.check_error("before creating the capture objects (left by earlier GL work)")?;
        let gl = ctx.gl();
        // SAFETY: the context is current; every object made here is deleted in Drop.
        unsafe {
            let vao = created("vertex array", gl.create_vertex_array())?;
            let rbo = created("renderbuffer", gl.create_renderbuffer())?;
            let fbo = created("framebuffer", gl.create_framebuffer())?;
            let buffer = created("buffer", gl.create_buffer())?;
            // Built before any fallible step below so that Drop frees what exists.
            let mut cap = TessCapture {
                ctx,
                programs: HashMap::new(),
                vao,
                fbo,
                rbo,
                buffer,
                capacity: 0,
                queries: Vec::new(),
                readback: Vec::new(),
            };
            bind_one_pixel_target(gl, fbo, rbo)?;
            cap.resize_buffer(INITIAL_CAPACITY)?;
            ctx.check_error("setting up the capture objects")?;
            Ok(cap)
        }
    }

    /// The context this capture draws on.
    pub fn context(&self) -> &GlContext {
        self.ctx
    }

    /// One patch's primitives in emission order, each as its vertices' `gl_TessCoord`
    /// exactly as transform feedback recorded them. A discarded patch gives no primitives.
    pub fn capture(&mut self, params: &TessParams) -> Result<Vec<Vec<[f32; 3]>>, GpuError> {
        let mut out = self.capture_many(std::slice::from_ref(params))?;
        Ok(out.pop().unwrap_or_default())
    }

    /// [`TessCapture::capture`] for many patches, one draw each, in order.
    pub fn capture_many(
        &mut self,
        params: &[TessParams],
    ) -> Result<Vec<Vec<Vec<[f32; 3]>>>, GpuError> {
        self.ctx.make_current()?;
        self.ctx
            .check_error("before capture (left by earlier GL work)")?;
        let mut out = Vec::with_capacity(params.len());
        let mut start = 0;
        while start < params.len() {
            let key = key_of(&params[start]);
            let stride = params[start].primitive_kind().arity() * VERTEX_BYTES;
            let max_level = self.ctx.max_tess_gen_level();
            // Patches drawn after the buffer fills are drawn for nothing and redrawn in the
            // next pass, so a pass takes only what its upper bounds say will fit.
            let mut room = self
                .capacity
                .saturating_sub(crate::tess::primitive_bound(&params[start], max_level) * stride);
            let mut end = start + 1;
            while end < params.len() && end - start < MAX_BATCH && key_of(&params[end]) == key {
                let need = crate::tess::primitive_bound(&params[end], max_level) * stride;
                if need > room {
                    break;
                }
                room -= need;
                end += 1;
            }
            let done = self.run_pass(key, &params[start..end], &mut out)?;
            if done == 0 {
                // The first patch alone may have filled the buffer: retry it with more room.
                let bigger = self.capacity * 2;
                if bigger > MAX_CAPACITY {
                    return Err(GpuError::FeedbackFull {
                        capacity: self.capacity,
                        patch: params[start],
                    });
                }
                self.resize_buffer(bigger)?;
            }
            start += done;
        }
        Ok(out)
    }

    /// One transform feedback pass over patches sharing a program. Returns how many
    /// patches were captured in full (a prefix of `batch`); the rest are retried.
    fn run_pass(
        &mut self,
        key: ProgramKey,
        batch: &[TessParams],
        out: &mut Vec<Vec<Vec<[f32; 3]>>>,
    ) -> Result<usize, GpuError> {
        let kind = batch[0].primitive_kind();
        let arity = kind.arity();
        let stride = arity * VERTEX_BYTES;
        let mode = match arity {
            3 => glow::TRIANGLES,
            2 => glow::LINES,
            _ => glow::POINTS,
        };
        self.ensure_program(key)?;
        self.ensure_queries(batch.len())?;
        let ctx = self.ctx;
        let gl = ctx.gl();
        let prog = &self.programs[&key];
        // SAFETY: the context is current (capture_many) and every object used is ours.
        let counts: Vec<usize> = unsafe {
            // State is set on every pass: other code may share the context.
            gl.use_program(Some(prog.program));
            gl.bind_vertex_array(Some(self.vao));
            gl.bind_framebuffer(glow::FRAMEBUFFER, Some(self.fbo));
            gl.enable(glow::RASTERIZER_DISCARD);
            gl.patch_parameter_i32(glow::PATCH_VERTICES, 1);
            gl.bind_transform_feedback(glow::TRANSFORM_FEEDBACK, None);
            gl.bind_buffer_base(glow::TRANSFORM_FEEDBACK_BUFFER, 0, Some(self.buffer));
            gl.begin_transform_feedback(mode);
            for (p, &q) in batch.iter().zip(&self.queries) {
                gl.uniform_1_f32_slice(Some(&prog.outer), &p.outer);
                gl.uniform_1_f32_slice(Some(&prog.inner), &p.inner);
                gl.begin_query(glow::TRANSFORM_FEEDBACK_PRIMITIVES_WRITTEN, q);
                gl.draw_arrays(glow::PATCHES, 0, 1);
                gl.end_query(glow::TRANSFORM_FEEDBACK_PRIMITIVES_WRITTEN);
            }
            gl.end_transform_feedback();
            gl.disable(glow::RASTERIZER_DISCARD);
            let counts = self.queries[..batch.len()]
                .iter()
                .map(|&q| gl.get_query_parameter_u32(q, glow::QUERY_RESULT) as usize)
                .collect();
            ctx.check_error(&format!(
                "drawing {} patch(es) of {:?}",
                batch.len(),
                batch[0]
            ))?;
            counts
        };

        // Transform feedback stops writing at the first primitive that does not fit, and
        // the written count then stops too. So the first patch after which less than one
        // primitive's room is left may have been cut short; everything before it is whole.
        let mut done = 0;
        let mut used = 0usize;
        for &n in &counts {
            let after = used + n * stride;
            if after > self.capacity {
                return Err(GpuError::FeedbackCount {
                    written: after,
                    capacity: self.capacity,
                });
            }
            if self.capacity - after < stride {
                break;
            }
            used = after;
            done += 1;
        }

        self.readback.resize(used, 0);
        if used > 0 {
            // SAFETY: as above; `used` bytes lie within the buffer.
            unsafe {
                gl.bind_buffer(glow::COPY_READ_BUFFER, Some(self.buffer));
                gl.get_buffer_sub_data(glow::COPY_READ_BUFFER, 0, &mut self.readback);
                gl.bind_buffer(glow::COPY_READ_BUFFER, None);
            }
            ctx.check_error("reading back the feedback buffer")?;
        }
        let mut at = 0;
        for &n in &counts[..done] {
            let bytes = &self.readback[at..at + n * stride];
            at += n * stride;
            out.push(
                bytes
                    .chunks_exact(stride)
                    .map(|prim| prim.chunks_exact(VERTEX_BYTES).map(vertex).collect())
                    .collect(),
            );
        }
        Ok(done)
    }

    fn ensure_queries(&mut self, n: usize) -> Result<(), GpuError> {
        let gl = self.ctx.gl();
        while self.queries.len() < n {
            // SAFETY: the context is current.
            let q = created("query", unsafe { gl.create_query() })?;
            self.queries.push(q);
        }
        Ok(())
    }

    /// Replaces the capture buffer by one of `bytes` (it still grows when a pass needs
    /// more): lets a test start from a buffer too small for one patch.
    pub fn resize_buffer(&mut self, bytes: usize) -> Result<(), GpuError> {
        let gl = self.ctx.gl();
        // SAFETY: the context is current; the buffer is ours.
        unsafe {
            gl.bind_buffer(glow::TRANSFORM_FEEDBACK_BUFFER, Some(self.buffer));
            gl.buffer_data_size(
                glow::TRANSFORM_FEEDBACK_BUFFER,
                bytes as i32,
                glow::STREAM_READ,
            );
            gl.bind_buffer(glow::TRANSFORM_FEEDBACK_BUFFER, None);
        }
        self.ctx
            .check_error(&format!("allocating a {bytes} byte feedback buffer"))?;
        self.capacity = bytes;
        Ok(())
    }

    fn ensure_program(&mut self, key: ProgramKey) -> Result<(), GpuError> {
        if self.programs.contains_key(&key) {
            return Ok(());
        }
        let (domain, spacing, order, point_mode) = key;
        let name = format!(
            "tess capture {domain} {spacing} {order}{}",
            if point_mode { " point_mode" } else { "" }
        );
        let tes = evaluation_shader(domain, spacing, order, point_mode);
        let program = link(
            self.ctx,
            &name,
            &[
                (glow::VERTEX_SHADER, "vertex", VERTEX_SHADER),
                (
                    glow::TESS_CONTROL_SHADER,
                    "tessellation control",
                    CONTROL_SHADER,
                ),
                (
                    glow::TESS_EVALUATION_SHADER,
                    "tessellation evaluation",
                    &tes,
                ),
                (glow::FRAGMENT_SHADER, "fragment", FRAGMENT_SHADER),
            ],
            &["tess_coord"],
        )?;
        let gl = self.ctx.gl();
        // SAFETY: the context is current and the program linked.
        let (outer, inner) = unsafe {
            (
                gl.get_uniform_location(program, "u_outer"),
                gl.get_uniform_location(program, "u_inner"),
            )
        };
        let (Some(outer), Some(inner)) = (outer, inner) else {
            // SAFETY: as above.
            unsafe { gl.delete_program(program) };
            return Err(GpuError::InactiveUniform {
                program: name,
                uniform: if outer.is_none() {
                    "u_outer"
                } else {
                    "u_inner"
                },
            });
        };
        self.programs.insert(
            key,
            Program {
                program,
                outer,
                inner,
            },
        );
        self.ctx
            .check_error(&format!("building program '{}'", key_name(key)))
    }
}

impl Drop for TessCapture<'_> {
    fn drop(&mut self) {
        if self.ctx.make_current().is_err() {
            return;
        }
        let gl = self.ctx.gl();
        // SAFETY: the context is current; these objects are ours and no longer used.
        unsafe {
            for p in self.programs.values() {
                gl.delete_program(p.program);
            }
            for &q in &self.queries {
                gl.delete_query(q);
            }
            gl.delete_buffer(self.buffer);
            gl.delete_framebuffer(self.fbo);
            gl.delete_renderbuffer(self.rbo);
            gl.delete_vertex_array(self.vao);
        }
    }
}

fn key_of(p: &TessParams) -> ProgramKey {
    (p.domain, p.spacing, p.order, p.point_mode)
}

fn key_name((d, s, o, pm): ProgramKey) -> String {
    format!("{d} {s} {o}{}", if pm { " point_mode" } else { "" })
}

fn vertex(b: &[u8]) -> [f32; 3] {
    let f = |i: usize| f32::from_ne_bytes([b[i], b[i + 1], b[i + 2], b[i + 3]]);
    [f(0), f(4), f(8)]
}
