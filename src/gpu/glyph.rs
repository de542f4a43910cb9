//! The GPU path of a glyph layer: the GLSL twins of [`crate::glyph`]'s stages
//! (`shaders/glyph.{vert,tesc,tese,frag}`) drawn instanced into an offscreen framebuffer,
//! read back for comparison with the oracle.
//!
//! It draws exactly the [`GlyphLayer`] the CPU path draws (placement is shared CPU-side
//! preparation), with the same fixed-function state: RGBA8 colour, a 32-bit unsigned id
//! attachment (instance index + 1, from an instance attribute so that it is right under
//! batched draws with a base instance), 32-bit float depth,
//! `GL_LESS` with depth writes, no blending, no face culling, `GL_PATCH_VERTICES` 4, 40
//! vertices (10 patches) per instance, instances in submission order.
//!
//! llvmpipe slows down about tenfold once one draw's tessellated output passes ~65k
//! vertices, so the instances go in batches (`glDrawArraysInstancedBaseInstance`) sized
//! with the CPU control twin's levels: the same levels the GPU computes, give or take a
//! rounding, so the estimate is close. Batching changes no pixel: draws are ordered and
//! `gl_PrimitiveID % 10` does not depend on where a batch starts.

use glow::HasContext;

use super::context::{GlContext, GpuError};
use super::program::created;
use crate::glyph::control::control;
use crate::glyph::geometry::{CUBE, PATCH_VERTICES, PATCHES_PER_GLYPH, VERTICES_PER_GLYPH};
use crate::glyph::vertex::vertex;
use crate::glyph::{GlyphLayer, GlyphVertex};

/// Vertex stage source.
pub const VERTEX_SHADER: &str = include_str!("shaders/glyph.vert");
/// Tessellation control stage source without the shared arithmetic; see [`spliced`].
pub const CONTROL_SHADER: &str = include_str!("shaders/glyph.tesc");
/// Tessellation evaluation stage source without the shared arithmetic.
pub const EVALUATION_SHADER: &str = include_str!("shaders/glyph.tese");
/// Fragment stage source without the colour map.
pub const FRAGMENT_SHADER: &str = include_str!("shaders/glyph.frag");
/// The colour-map snippet spliced into the fragment stage.
pub const COLORMAP_GLSL: &str = include_str!("shaders/colormap.glsl");
/// The arithmetic the control and evaluation stages share (the twin of
/// [`crate::glyph::transform`]), spliced into both.
pub const TRANSFORM_GLSL: &str = include_str!("shaders/glyph_transform.glsl");

/// Tessellated vertices one draw may emit before llvmpipe slows down.
const VERTICES_PER_DRAW: usize = 65_000;

/// Bytes of one instance's attributes: centre (3), dir_and_scale (2), colour value (1).
const INSTANCE_BYTES: i32 = 24;

/// `stage` with `snippet` inserted after its `#version` line: GLSL has no include, and
/// a helper written once cannot drift between the stages that use it.
#[must_use]
pub fn spliced(stage: &str, snippet: &str) -> String {
    let (version, body) = stage.split_once('\n').unwrap_or((stage, ""));
    format!("{version}\n{snippet}\n{body}")
}

/// A read-back picture: row 0 is the bottom row, as GL stores it.
#[derive(Clone, Debug, PartialEq)]
pub struct GpuImage {
    /// Pixels per row.
    pub width: u32,
    /// Rows.
    pub height: u32,
    /// RGBA8 per pixel, row-major from the bottom.
    pub color: Vec<[u8; 4]>,
    /// Window depth in [0, 1] per pixel (1 where nothing was drawn).
    pub depth: Vec<f32>,
    /// The id drawn at each pixel, 0 where none was: a glyph's instance index + 1, a
    /// point's `POINT_ID_BASE` + index + 1 (`crate::surface::points`).
    pub ids: Vec<u32>,
}

/// GL objects of one render, deleted on every path out.
pub(super) struct Objects<'a> {
    gl: &'a glow::Context,
    program: Option<glow::Program>,
    vao: Option<glow::VertexArray>,
    buffers: Vec<glow::Buffer>,
    renderbuffers: Vec<glow::Renderbuffer>,
    fbo: Option<glow::Framebuffer>,
    pub(super) queries: Vec<glow::Query>,
}

impl Drop for Objects<'_> {
    fn drop(&mut self) {
        // SAFETY: every object was created on this context, which is current.
        unsafe {
            if let Some(p) = self.program {
                self.gl.delete_program(p);
            }
            if let Some(v) = self.vao {
                self.gl.delete_vertex_array(v);
            }
            for &b in &self.buffers {
                self.gl.delete_buffer(b);
            }
            if let Some(f) = self.fbo {
                self.gl.bind_framebuffer(glow::FRAMEBUFFER, None);
                self.gl.delete_framebuffer(f);
            }
            for &r in &self.renderbuffers {
                self.gl.delete_renderbuffer(r);
            }
            for &q in &self.queries {
                self.gl.delete_query(q);
            }
        }
    }
}

impl<'a> Objects<'a> {
    pub(super) fn new(gl: &'a glow::Context) -> Objects<'a> {
        Objects {
            gl,
            program: None,
            vao: None,
            buffers: Vec::new(),
            renderbuffers: Vec::new(),
            fbo: None,
            queries: Vec::new(),
        }
    }

    pub(super) fn set_program(&mut self, program: glow::Program) {
        self.program = Some(program);
    }

    pub(super) fn set_framebuffer(&mut self, fbo: glow::Framebuffer) {
        self.fbo = Some(fbo);
    }

    pub(super) fn set_vertex_array(&mut self, vao: glow::VertexArray) {
        self.vao = Some(vao);
    }

    /// A new renderbuffer, deleted with the others.
    pub(super) fn renderbuffer(&mut self) -> Result<glow::Renderbuffer, GpuError> {
        // SAFETY: the context is current (every caller made it so).
        let r = created("renderbuffer", unsafe { self.gl.create_renderbuffer() })?;
        self.renderbuffers.push(r);
        Ok(r)
    }

    /// A new buffer, deleted with the others.
    pub(super) fn buffer(&mut self) -> Result<glow::Buffer, GpuError> {
        // SAFETY: the context is current (every caller made it so).
        let b = created("buffer", unsafe { self.gl.create_buffer() })?;
        self.buffers.push(b);
        Ok(b)
    }
}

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
    let fragment = spliced(FRAGMENT_SHADER, COLORMAP_GLSL);
    let control = spliced(CONTROL_SHADER, &format!("{define}{TRANSFORM_GLSL}"));
    let evaluation = spliced(EVALUATION_SHADER, &format!("{define}{TRANSFORM_GLSL}"));
    let stages: [(u32, &'static str, &str); 4] = [
        (glow::VERTEX_SHADER, "glyph vertex", VERTEX_SHADER),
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
/// clip position (4), eye position (3), eye normal (3), colour value (1), the
/// tessellation coordinate (2) and the patch (`instance * 10 + part`, a `uint`).
pub const FEEDBACK_VARYINGS: [&str; 6] = [
    "gl_Position",
    "e_eye",
    "e_normal",
    "e_color_t",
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
        let vao = created("vertex array", gl.create_vertex_array())?;
        objects.vao = Some(vao);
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
                g.color_value,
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
        for (loc, size, offset) in [(1u32, 3i32, 0i32), (2, 2, 12), (3, 1, 20)] {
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
        gl.uniform_1_f32(loc("u_size").as_ref(), u.size);
        gl.uniform_1_f32(loc("u_max_length").as_ref(), u.max_length);
        gl.uniform_2_f32(loc("u_range").as_ref(), u.range.min, u.range.max);
        gl.uniform_3_f32_slice(
            loc("u_colormap").as_ref(),
            u.color_map.table().as_flattened(),
        );
        gl.patch_parameter_i32(glow::PATCH_VERTICES, PATCH_VERTICES as i32);
    }
    ctx.check_error("binding the glyph layer and its uniforms")
}

/// Draws `layer` on a `width x height` framebuffer cleared to `background` and reads
/// back colour, depth and ids.
pub fn render_glyphs(
    ctx: &GlContext,
    width: u32,
    height: u32,
    background: [u8; 4],
    layer: &GlyphLayer,
) -> Result<GpuImage, GpuError> {
    ctx.make_current()?;
    ctx.check_error("before rendering glyphs (left by earlier GL work)")?;
    let gl = ctx.gl();
    let mut objects = Objects::new(gl);
    let program = build_glyph_program(ctx, false)?;
    objects.program = Some(program);

    // SAFETY: the context is current; every object made here is held by `objects`,
    // which deletes it on every path out; buffers passed to GL outlive the calls.
    unsafe {
        bind_offscreen_target(gl, &mut objects, width, height)?;

        bind_layer(ctx, &mut objects, program, layer)?;

        gl.viewport(0, 0, width as i32, height as i32);
        gl.disable(glow::BLEND);
        gl.disable(glow::CULL_FACE);
        gl.disable(glow::SCISSOR_TEST);
        gl.disable(glow::RASTERIZER_DISCARD);
        gl.enable(glow::DEPTH_TEST);
        gl.depth_func(glow::LESS);
        gl.depth_mask(true);
        gl.color_mask(true, true, true, true);
        clear_target(gl, background);

        for range in batches(layer) {
            gl.draw_arrays_instanced_base_instance(
                glow::PATCHES,
                0,
                VERTICES_PER_GLYPH as i32,
                range.len() as i32,
                range.start as u32,
            );
        }
        ctx.check_error(&format!("drawing {} glyphs", layer.instances.len()))?;
        gl.use_program(None);
        gl.bind_vertex_array(None);
        read_back(ctx, width, height, "glyph")
    }
}

/// Makes a `width x height` framebuffer (RGBA8 colour at attachment 0, R32UI ids at 1,
/// 32-bit float depth), held by `objects`, binds it and draws to both colour
/// attachments.
///
/// # Safety
/// The context must be current.
pub(super) unsafe fn bind_offscreen_target(
    gl: &glow::Context,
    objects: &mut Objects<'_>,
    width: u32,
    height: u32,
) -> Result<(), GpuError> {
    // SAFETY: as the caller promises; every object made here is held by `objects`.
    unsafe {
        let fbo = created("framebuffer", gl.create_framebuffer())?;
        objects.fbo = Some(fbo);
        gl.bind_framebuffer(glow::FRAMEBUFFER, Some(fbo));
        for (format, attachment) in [
            (glow::RGBA8, glow::COLOR_ATTACHMENT0),
            (glow::R32UI, glow::COLOR_ATTACHMENT1),
            (glow::DEPTH_COMPONENT32F, glow::DEPTH_ATTACHMENT),
        ] {
            let rb = objects.renderbuffer()?;
            gl.bind_renderbuffer(glow::RENDERBUFFER, Some(rb));
            gl.renderbuffer_storage(glow::RENDERBUFFER, format, width as i32, height as i32);
            gl.framebuffer_renderbuffer(
                glow::FRAMEBUFFER,
                attachment,
                glow::RENDERBUFFER,
                Some(rb),
            );
        }
        gl.draw_buffers(&[glow::COLOR_ATTACHMENT0, glow::COLOR_ATTACHMENT1]);
        let status = gl.check_framebuffer_status(glow::FRAMEBUFFER);
        if status != glow::FRAMEBUFFER_COMPLETE {
            return Err(GpuError::Framebuffer(status));
        }
    }
    Ok(())
}

/// Clears the bound target of [`bind_offscreen_target`]: colour to `background`, ids to
/// 0, depth to 1.
///
/// # Safety
/// The context must be current, with such a target bound.
pub(super) unsafe fn clear_target(gl: &glow::Context, background: [u8; 4]) {
    let bg = background.map(|c| f32::from(c) / 255.0);
    // SAFETY: as the caller promises.
    unsafe {
        gl.clear_buffer_f32_slice(glow::COLOR, 0, &bg);
        gl.clear_buffer_u32_slice(glow::COLOR, 1, &[0; 4]);
        gl.clear_buffer_f32_slice(glow::DEPTH, 0, &[1.0]);
    }
}

/// Reads colour, ids and depth of the bound target of [`bind_offscreen_target`];
/// `what` names the draw in errors.
///
/// # Safety
/// The context must be current, with such a target of this size bound.
pub(super) unsafe fn read_back(
    ctx: &GlContext,
    width: u32,
    height: u32,
    what: &str,
) -> Result<GpuImage, GpuError> {
    let gl = ctx.gl();
    let n = width as usize * height as usize;
    let mut color = vec![0u8; n * 4];
    let mut depth_bytes = vec![0u8; n * 4];
    let mut id_bytes = vec![0u8; n * 4];
    // SAFETY: as the caller promises; the slices hold width * height pixels.
    unsafe {
        gl.pixel_store_i32(glow::PACK_ALIGNMENT, 1);
        gl.read_buffer(glow::COLOR_ATTACHMENT0);
        gl.read_pixels(
            0,
            0,
            width as i32,
            height as i32,
            glow::RGBA,
            glow::UNSIGNED_BYTE,
            glow::PixelPackData::Slice(Some(&mut color)),
        );
        gl.read_buffer(glow::COLOR_ATTACHMENT1);
        gl.read_pixels(
            0,
            0,
            width as i32,
            height as i32,
            glow::RED_INTEGER,
            glow::UNSIGNED_INT,
            glow::PixelPackData::Slice(Some(&mut id_bytes)),
        );
        gl.read_pixels(
            0,
            0,
            width as i32,
            height as i32,
            glow::DEPTH_COMPONENT,
            glow::FLOAT,
            glow::PixelPackData::Slice(Some(&mut depth_bytes)),
        );
    }
    ctx.check_error(&format!("reading back the {what} framebuffer"))?;
    let words = |b: &[u8]| -> [u8; 4] { [b[0], b[1], b[2], b[3]] };
    Ok(GpuImage {
        width,
        height,
        color: color.chunks_exact(4).map(words).collect(),
        depth: depth_bytes
            .chunks_exact(4)
            .map(|b| f32::from_ne_bytes(words(b)))
            .collect(),
        ids: id_bytes
            .chunks_exact(4)
            .map(|b| u32::from_ne_bytes(words(b)))
            .collect(),
    })
}
