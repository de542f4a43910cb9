//! The GPU path of an LR surface layer: the GLSL twins of [`crate::surface`]'s stages
//! (`shaders/surface.{vert,tesc,tese,frag}` and the edge pass `surface_edges.comp`)
//! drawing the [`SurfaceLayer`] the CPU path draws, into the bound offscreen framebuffer
//! ([`super::target`]).
//!
//! One draw is two GL passes, as the CPU path's [`crate::render::render`] is:
//!
//! 1. the edge pass, a compute shader with one invocation per grid edge, writes the edge
//!    level buffer; `glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT)` makes it visible to
//! 2. the patches, `GL_PATCHES` with `GL_PATCH_VERTICES` 4, whose control stage reads
//!    its four outer levels from that buffer;
//! 3. where the layer has overlays ([`crate::surface::overlay`]), the outlines
//!    ([`super::surface_overlay`]), then the wireframe (the patches again, in line
//!    polygon mode, with [`WIRE_FRAGMENT_SHADER`]).
//!
//! The buffers are uploaded exactly as [`crate::surface::SurfaceBuffers`] and
//! [`crate::surface::PatchGrid`] hold them, as std430 shader storage buffers:
//!
//! | binding | block | contents | read by |
//! | --- | --- | --- | --- |
//! | 0 | `SurfaceFloats` | `knots_u`, `knots_v`, `coefs`, `gu`, `gv` back to back, offsets in uniforms | vertex, evaluation |
//! | 1 | `SurfaceCells` | `cells` (uint) | evaluation |
//! | 2 | `PatchBounds` | per patch `second`, `lo`, `hi` (9 floats) | control |
//! | 3 | `EdgeBounds` | per edge `m_len`, `lo`, `hi` (8 floats) | edge pass |
//! | 4 | `EdgeLevels` | one level per edge | written by the edge pass, read by control |
//! | 5 | `Levels` | the capture's six levels per patch | control, capture only |
//! | 6 | `SurfaceFrames` | `frames` (vec4) | evaluation |
//!
//! Packing the float arrays into one block keeps every stage within four blocks
//! (GL 4.5 guarantees none to the vertex and tessellation stages; llvmpipe offers 16);
//! the limits are queried and a stage that sees too few is a typed error.
//!
//! llvmpipe slows down about tenfold once one draw emits more than ~65k tessellated
//! vertices, so the patches go in batches (`glDrawArrays` with a first vertex), sized
//! from the CPU twins' levels. `gl_PrimitiveID` restarts at 0 in every draw: the batch's
//! first patch is a uniform that the control and evaluation stages add, and the
//! fragment stage's id comes from the evaluation stage as a flat varying. Batching
//! changes no pixel: draws are ordered.
//!
//! llvmpipe also restarts `gl_PrimitiveID` every 4,096 vertices of one draw (Mesa 22.3.6:
//! its tessellation runs the draw in chunks of that many vertices, four per patch), so in
//! a draw of more than 1,024 patches the later ones read the levels and ids of earlier
//! ones. A batch therefore holds at most [`PATCHES_PER_DRAW`] patches as well.

use std::ops::Range;

use glow::HasContext;

use super::context::{GlContext, GpuError};
use super::glyph::VERTICES_PER_DRAW;
use super::glyph_stages::UNWRITTEN_LEVEL;
use super::objects::Objects;
use super::shared::{CLIP_GLSL, COLORMAP_GLSL, PHONG_GLSL, TRANSFORM_GLSL, spliced};
use super::target::{GpuImage, Target};
use crate::surface::program::{SurfaceVertex, control, vertex};
use crate::surface::{SURFACE_IDS, SurfaceLayer, edge_pass};

/// Vertex stage source.
pub const VERTEX_SHADER: &str = include_str!("shaders/surface.vert");
/// Tessellation control stage source without the shared arithmetic; see [`spliced`].
pub const CONTROL_SHADER: &str = include_str!("shaders/surface.tesc");
/// Tessellation evaluation stage source without the shared arithmetic.
pub const EVALUATION_SHADER: &str = include_str!("shaders/surface.tese");
/// Fragment stage source without the colour map and the shading.
pub const FRAGMENT_SHADER: &str = include_str!("shaders/surface.frag");
/// The wireframe's fragment stage (the overlay `triangles`), replacing
/// [`FRAGMENT_SHADER`] on the surface program's second draw.
pub const WIRE_FRAGMENT_SHADER: &str = include_str!("shaders/surface_wire.frag");
/// The edge pass (compute) without the shared arithmetic.
pub const EDGE_PASS_SHADER: &str = include_str!("shaders/surface_edges.comp");
/// The level-of-detail bound the edge pass and the control stage share (the twin of
/// [`crate::surface::bound`]), spliced into both after [`TRANSFORM_GLSL`] and [`CLIP_GLSL`].
pub const BOUND_GLSL: &str = include_str!("shaders/surface_bound.glsl");

/// What the stage capture records of every tessellated vertex, interleaved in this
/// order: clip position (4), eye position (3), eye normal (3), colour value (1), the
/// parameter `(u, v)` (2), the tessellation coordinate (2) and the patch (a `uint`).
pub const FEEDBACK_VARYINGS: [&str; 7] = [
    "gl_Position",
    "e_eye",
    "e_normal",
    "e_color_t",
    "e_uv",
    "e_tess_coord",
    "e_patch",
];

pub(super) const BINDING_FLOATS: u32 = 0;
pub(super) const BINDING_CELLS: u32 = 1;
pub(super) const BINDING_PATCHES: u32 = 2;
pub(super) const BINDING_EDGES: u32 = 3;
pub(super) const BINDING_EDGE_LEVELS: u32 = 4;
pub(super) const BINDING_CAPTURED_LEVELS: u32 = 5;
pub(super) const BINDING_FRAMES: u32 = 6;

/// Invocations per work group of the edge pass (`local_size_x`).
const EDGE_GROUP: usize = 64;
/// The most work groups GL guarantees along one dispatch dimension.
const MAX_GROUPS: usize = 65_535;

/// The edge pass and the patch program, built. `capture`: the stage check's variant of
/// the patch program (`CAPTURE_STAGES`: the control stage records its levels, the
/// evaluation stage its tessellation coordinate, and [`FEEDBACK_VARYINGS`] are
/// recorded); its arithmetic is the same source.
pub(super) struct Programs {
    pub(super) edges: glow::Program,
    pub(super) patches: glow::Program,
}

/// Compiles and links both programs, after checking that every stage sees the storage
/// blocks it declares.
pub(super) fn build_programs(
    ctx: &GlContext,
    objects: &mut Objects<'_>,
    capture: bool,
) -> Result<Programs, GpuError> {
    check_limits(ctx, capture)?;
    let shared = format!("{TRANSFORM_GLSL}{CLIP_GLSL}{BOUND_GLSL}");
    let edge_source = spliced(EDGE_PASS_SHADER, &shared);
    let edges = objects.adopt_program(super::program::link(
        ctx,
        "surface edge pass",
        &[(glow::COMPUTE_SHADER, "surface edge pass", &edge_source)],
        &[],
    )?);
    let fragment = spliced(FRAGMENT_SHADER, &format!("{COLORMAP_GLSL}{PHONG_GLSL}"));
    let patches = link_patches(ctx, objects, capture, "surface", &fragment)?;
    Ok(Programs { edges, patches })
}

/// Links the patch program's vertex, control and evaluation stages with `fragment`.
fn link_patches(
    ctx: &GlContext,
    objects: &mut Objects<'_>,
    capture: bool,
    name: &'static str,
    fragment: &str,
) -> Result<glow::Program, GpuError> {
    let define = if capture {
        "#define CAPTURE_STAGES\n"
    } else {
        ""
    };
    let shared = format!("{TRANSFORM_GLSL}{CLIP_GLSL}{BOUND_GLSL}");
    let control = spliced(CONTROL_SHADER, &format!("{define}{shared}"));
    let evaluation = spliced(EVALUATION_SHADER, &format!("{define}{TRANSFORM_GLSL}"));
    let stages: [(u32, &'static str, &str); 4] = [
        (glow::VERTEX_SHADER, "surface vertex", VERTEX_SHADER),
        (
            glow::TESS_CONTROL_SHADER,
            "surface tessellation control",
            &control,
        ),
        (
            glow::TESS_EVALUATION_SHADER,
            "surface tessellation evaluation",
            &evaluation,
        ),
        (glow::FRAGMENT_SHADER, "surface fragment", fragment),
    ];
    let feedback: &[&str] = if capture { &FEEDBACK_VARYINGS } else { &[] };
    Ok(objects.adopt_program(super::program::link(ctx, name, &stages, feedback)?))
}

fn check_limits(ctx: &GlContext, capture: bool) -> Result<(), GpuError> {
    let gl = ctx.gl();
    let needs = [
        (
            "surface",
            "vertex",
            glow::MAX_VERTEX_SHADER_STORAGE_BLOCKS,
            1,
        ),
        (
            "surface",
            "tessellation control",
            glow::MAX_TESS_CONTROL_SHADER_STORAGE_BLOCKS,
            2 + i32::from(capture),
        ),
        (
            "surface",
            "tessellation evaluation",
            glow::MAX_TESS_EVALUATION_SHADER_STORAGE_BLOCKS,
            3,
        ),
        (
            "surface edge pass",
            "compute",
            glow::MAX_COMPUTE_SHADER_STORAGE_BLOCKS,
            2,
        ),
        (
            "surface",
            "every",
            glow::MAX_SHADER_STORAGE_BUFFER_BINDINGS,
            BINDING_FRAMES as i32 + 1,
        ),
    ];
    for (program, stage, limit, needed) in needs {
        // SAFETY: a plain query on the current context.
        let available = unsafe { gl.get_parameter_i32(limit) };
        if available < needed {
            return Err(GpuError::StorageBlocks {
                program,
                stage,
                needed,
                available,
                renderer: ctx.renderer().to_string(),
            });
        }
    }
    Ok(())
}

/// f32s as the GL reads them.
fn f32_bytes(values: impl IntoIterator<Item = f32>) -> Vec<u8> {
    values.into_iter().flat_map(f32::to_ne_bytes).collect()
}

/// Where each array sits in the `SurfaceFloats` block, in floats.
#[derive(Clone, Copy, Debug)]
pub(super) struct Offsets {
    knots_u: u32,
    knots_v: u32,
    coefs: u32,
    gu: u32,
    gv: u32,
}

/// The layer's buffers on the GL.
pub(super) struct Uploaded {
    /// The edge pass's output.
    pub(super) edge_levels: glow::Buffer,
    offsets: Offsets,
}

/// A new storage buffer holding `bytes` (at least 16, since a zero-sized store is legal
/// but some drivers dislike it), bound to `binding`.
///
/// # Safety
/// The context must be current.
unsafe fn storage(
    ctx: &GlContext,
    objects: &mut Objects<'_>,
    binding: u32,
    mut bytes: Vec<u8>,
    what: &'static str,
) -> Result<glow::Buffer, GpuError> {
    let gl = ctx.gl();
    // SAFETY: as the caller promises; the buffer is held by `objects`.
    unsafe {
        let max = gl.get_parameter_i64(glow::MAX_SHADER_STORAGE_BLOCK_SIZE);
        if bytes.len() as u64 > max.max(0) as u64 || bytes.len() > i32::MAX as usize {
            return Err(GpuError::StorageBlockSize {
                what,
                bytes: bytes.len(),
                max,
                renderer: ctx.renderer().to_string(),
            });
        }
        if bytes.len() < 16 {
            bytes.resize(16, 0);
        }
        let b = objects.buffer()?;
        gl.bind_buffer(glow::SHADER_STORAGE_BUFFER, Some(b));
        gl.buffer_data_u8_slice(glow::SHADER_STORAGE_BUFFER, &bytes, glow::STATIC_DRAW);
        gl.bind_buffer(glow::SHADER_STORAGE_BUFFER, None);
        gl.bind_buffer_base(glow::SHADER_STORAGE_BUFFER, binding, Some(b));
        Ok(b)
    }
}

/// `n` words of [`UNWRITTEN_LEVEL`]: a buffer a shader is to fill, so that an entry it
/// never wrote shows up as a NaN no level can be, not as a zero.
pub(super) fn unwritten(n: usize) -> Vec<u8> {
    (0..n).flat_map(|_| UNWRITTEN_LEVEL.to_ne_bytes()).collect()
}

/// Uploads `layer`'s buffers and binds them (see the module docs).
///
/// # Safety
/// The context must be current.
pub(super) unsafe fn upload(
    ctx: &GlContext,
    objects: &mut Objects<'_>,
    layer: &SurfaceLayer,
) -> Result<Uploaded, GpuError> {
    let b = &layer.buffers;
    let g = &layer.grid;
    let len = |v: &[f32]| v.len() as u32;
    let knots_u = 0;
    let knots_v = knots_u + len(&b.knots_u);
    let coefs = knots_v + len(&b.knots_v);
    let gu = coefs + len(&b.coefs);
    let gv = gu + len(&g.gu);
    let offsets = Offsets {
        knots_u,
        knots_v,
        coefs,
        gu,
        gv,
    };
    let floats = f32_bytes(
        b.knots_u
            .iter()
            .chain(&b.knots_v)
            .chain(&b.coefs)
            .chain(&g.gu)
            .chain(&g.gv)
            .copied(),
    );
    let cells: Vec<u8> = b.cells.iter().flat_map(|c| c.to_ne_bytes()).collect();
    let frames = f32_bytes(b.frames.iter().flatten().copied());
    let patches = f32_bytes(
        g.patches
            .iter()
            .flat_map(|p| p.second.into_iter().chain(p.lo).chain(p.hi)),
    );
    let edges = f32_bytes(
        g.edges
            .iter()
            .flat_map(|e| e.m_len.into_iter().chain(e.lo).chain(e.hi)),
    );
    // SAFETY: as the caller promises.
    unsafe {
        storage(ctx, objects, BINDING_FLOATS, floats, "the surface's floats")?;
        storage(ctx, objects, BINDING_CELLS, cells, "the surface's cells")?;
        storage(ctx, objects, BINDING_FRAMES, frames, "the element frames")?;
        storage(ctx, objects, BINDING_PATCHES, patches, "the patch bounds")?;
        storage(ctx, objects, BINDING_EDGES, edges, "the edge bounds")?;
        let edge_levels = storage(
            ctx,
            objects,
            BINDING_EDGE_LEVELS,
            unwritten(g.edges.len()),
            "the edge levels",
        )?;
        ctx.check_error("uploading the surface's buffers")?;
        Ok(Uploaded {
            edge_levels,
            offsets,
        })
    }
}

/// Sets every uniform either program declares (a location the program lacks is
/// ignored by GL) and makes `program` current.
///
/// # Safety
/// The context must be current.
unsafe fn set_uniforms(
    gl: &glow::Context,
    program: glow::Program,
    layer: &SurfaceLayer,
    offsets: Offsets,
) {
    let u = &layer.uniforms;
    let b = &layer.buffers;
    // SAFETY: as the caller promises; the program is an object of the context.
    unsafe {
        gl.use_program(Some(program));
        let loc = |name: &str| gl.get_uniform_location(program, name);
        gl.uniform_matrix_4_f32_slice(loc("u_view").as_ref(), false, &u.view.to_cols_array());
        gl.uniform_matrix_4_f32_slice(loc("u_proj").as_ref(), false, &u.proj.to_cols_array());
        gl.uniform_matrix_4_f32_slice(
            loc("u_view_proj").as_ref(),
            false,
            &u.view_proj.to_cols_array(),
        );
        gl.uniform_4_f32_slice(loc("u_w_row").as_ref(), &u.w_row.to_array());
        gl.uniform_1_f32(loc("u_w_near").as_ref(), u.w_near);
        gl.uniform_1_f32(loc("u_tol_over_k").as_ref(), u.tol_over_k);
        gl.uniform_2_u32(loc("u_grid").as_ref(), u.grid[0], u.grid[1]);
        gl.uniform_1_u32(loc("u_edges").as_ref(), layer.grid.edges.len() as u32);
        gl.uniform_1_u32(loc("u_gu").as_ref(), offsets.gu);
        gl.uniform_1_u32(loc("u_gv").as_ref(), offsets.gv);
        gl.uniform_2_u32(loc("u_order").as_ref(), b.order[0], b.order[1]);
        gl.uniform_1_u32(loc("u_dim").as_ref(), b.dim);
        gl.uniform_2_u32(
            loc("u_knots_u").as_ref(),
            offsets.knots_u,
            b.knots_u.len() as u32,
        );
        gl.uniform_2_u32(
            loc("u_knots_v").as_ref(),
            offsets.knots_v,
            b.knots_v.len() as u32,
        );
        gl.uniform_1_u32(loc("u_coefs").as_ref(), offsets.coefs);
        gl.uniform_1_i32(
            loc("u_color_by_slope").as_ref(),
            i32::from(u.color_by_slope),
        );
        gl.uniform_2_f32(loc("u_range").as_ref(), u.range.min, u.range.max);
        gl.uniform_3_f32_slice(
            loc("u_colormap").as_ref(),
            u.color_map.table().as_flattened(),
        );
        gl.uniform_1_u32(loc("u_first_id").as_ref(), SURFACE_IDS);
        gl.uniform_1_u32(loc("u_patch_base").as_ref(), 0);
    }
}

/// Runs the edge pass: every edge's level into the edge level buffer, then the barriers
/// that make it visible to the control stage and to a read-back.
///
/// # Safety
/// The context must be current and [`upload`] done.
pub(super) unsafe fn run_edge_pass(
    ctx: &GlContext,
    programs: &Programs,
    layer: &SurfaceLayer,
    uploaded: &Uploaded,
) -> Result<(), GpuError> {
    let gl = ctx.gl();
    let groups = layer.grid.edges.len().div_ceil(EDGE_GROUP);
    // SAFETY: as the caller promises.
    unsafe {
        set_uniforms(gl, programs.edges, layer, uploaded.offsets);
        if groups > 0 {
            let x = groups.min(MAX_GROUPS);
            let y = groups.div_ceil(x);
            gl.dispatch_compute(x as u32, y as u32, 1);
        }
        gl.memory_barrier(glow::SHADER_STORAGE_BARRIER_BIT | glow::BUFFER_UPDATE_BARRIER_BIT);
        gl.use_program(None);
    }
    ctx.check_error(&format!(
        "running the surface edge pass over {} edges",
        layer.grid.edges.len()
    ))
}

/// Makes the patch program current with its uniforms, an attribute-less vertex array
/// bound (the core profile draws nothing without one) and `GL_PATCH_VERTICES` 4.
///
/// # Safety
/// The context must be current and [`upload`] done.
pub(super) unsafe fn bind_patches(
    ctx: &GlContext,
    objects: &mut Objects<'_>,
    programs: &Programs,
    layer: &SurfaceLayer,
    uploaded: &Uploaded,
) -> Result<(), GpuError> {
    let gl = ctx.gl();
    // SAFETY: as the caller promises; the vertex array is held by `objects`.
    unsafe {
        let vao = objects.vertex_array()?;
        gl.bind_vertex_array(Some(vao));
        set_uniforms(gl, programs.patches, layer, uploaded.offsets);
        gl.patch_parameter_i32(glow::PATCH_VERTICES, 4);
    }
    ctx.check_error("binding the surface program and its uniforms")
}

/// Draws the patches `range` (the program bound by [`bind_patches`]).
///
/// # Safety
/// The context must be current and [`bind_patches`] done.
pub(super) unsafe fn draw_range(gl: &glow::Context, program: glow::Program, range: &Range<usize>) {
    // SAFETY: as the caller promises.
    unsafe {
        let base = gl.get_uniform_location(program, "u_patch_base");
        gl.uniform_1_u32(base.as_ref(), range.start as u32);
        gl.draw_arrays(
            glow::PATCHES,
            (4 * range.start) as i32,
            (4 * range.len()) as i32,
        );
    }
}

/// Tessellated vertices a patch with these levels emits at most (quads: the inner grid
/// `(inner0 + 1)(inner1 + 1)` plus the outer rings); none where GL culls it.
fn estimated_vertices(outer: [f32; 4], inner: [f32; 2]) -> usize {
    // `!(x > 0)` so that NaN culls too, as in the generator's own test.
    #[allow(clippy::neg_cmp_op_on_partial_ord)]
    if outer.iter().any(|&x| !(x > 0.0)) {
        return 0;
    }
    let [i0, i1] = inner.map(|l| l.max(1.0).ceil() as usize + 1);
    let ring: f32 = outer.iter().map(|l| l.ceil()).sum();
    i0 * i1 + ring as usize
}

/// The most patches of one draw: 4,096 patch vertices, past which llvmpipe numbers
/// `gl_PrimitiveID` from 0 again (see the module docs).
pub const PATCHES_PER_DRAW: usize = 1024;

/// The layer's patches cut into consecutive ranges of at most 65,000 estimated
/// tessellated vertices (at least one patch each) and at most [`PATCHES_PER_DRAW`]
/// patches, from the CPU twins' edge pass and control stage: the same levels the GPU
/// computes, so the estimate is close.
#[must_use]
pub fn batches(layer: &SurfaceLayer) -> Vec<Range<usize>> {
    let levels = edge_pass::run(&layer.grid.edges, &layer.uniforms);
    let n = layer.uniforms.grid;
    let patches = layer.num_patches();
    let mut out = Vec::new();
    let (mut start, mut verts) = (0, 0);
    for p in 0..patches {
        let corners: [SurfaceVertex; 4] =
            std::array::from_fn(|k| vertex((4 * p + k) as u32, &layer.grid, n));
        let c = control(&corners, p as u32, &layer.grid, &levels, &layer.uniforms);
        let v = estimated_vertices(c.outer, c.inner);
        if p > start && (verts + v > VERTICES_PER_DRAW || p - start == PATCHES_PER_DRAW) {
            out.push(start..p);
            (start, verts) = (p, 0);
        }
        verts += v;
    }
    if start < patches {
        out.push(start..patches);
    }
    out
}

/// Draws `layer` into the bound framebuffer, with the draw state [`Target::bind`] sets:
/// the edge pass, then the patches in [`batches`].
///
/// # Errors
/// A shader that does not build, a GL without the storage blocks the program reads,
/// buffers too large for one block, or a GL failure.
pub fn draw_surface(ctx: &GlContext, layer: &SurfaceLayer) -> Result<(), GpuError> {
    ctx.make_current()?;
    ctx.check_error("before drawing a surface (left by earlier GL work)")?;
    let gl = ctx.gl();
    let mut objects = Objects::new(gl);
    let programs = build_programs(ctx, &mut objects, false)?;
    // SAFETY: the context is current; every object made here is held by `objects`,
    // which deletes it on every path out; slices passed to GL outlive the calls.
    unsafe {
        let uploaded = upload(ctx, &mut objects, layer)?;
        run_edge_pass(ctx, &programs, layer, &uploaded)?;
        bind_patches(ctx, &mut objects, &programs, layer, &uploaded)?;
        let ranges = batches(layer);
        for range in &ranges {
            draw_range(gl, programs.patches, range);
        }
        ctx.check_error(&format!("drawing {} surface patches", layer.num_patches()))?;
        gl.use_program(None);
        gl.bind_vertex_array(None);
        if let Some(o) = &layer.overlay {
            super::surface_overlay::draw_lines(ctx, layer, o)?;
            if let Some(color) = o.triangles {
                bind_patches(ctx, &mut objects, &programs, layer, &uploaded)?;
                draw_wire(ctx, &mut objects, layer, &uploaded, &ranges, color)?;
                gl.use_program(None);
                gl.bind_vertex_array(None);
            }
        }
    }
    Ok(())
}

/// The wireframe: the patches drawn again, in `ranges`, with the wire fragment stage,
/// the overlay's depth-biased projection and `glPolygonMode(GL_FRONT_AND_BACK,
/// GL_LINE)`, which is restored to `GL_FILL` after.
///
/// # Safety
/// The context must be current and [`bind_patches`] done.
unsafe fn draw_wire(
    ctx: &GlContext,
    objects: &mut Objects<'_>,
    layer: &SurfaceLayer,
    uploaded: &Uploaded,
    ranges: &[Range<usize>],
    color: [f32; 4],
) -> Result<(), GpuError> {
    let gl = ctx.gl();
    let wire = link_patches(
        ctx,
        objects,
        false,
        "surface wireframe",
        WIRE_FRAGMENT_SHADER,
    )?;
    let proj = layer
        .overlay
        .as_ref()
        .map_or(layer.uniforms.proj, |o| o.proj);
    // SAFETY: as the caller promises; the program is held by `objects`.
    unsafe {
        set_uniforms(gl, wire, layer, uploaded.offsets);
        let loc = |name: &str| gl.get_uniform_location(wire, name);
        gl.uniform_matrix_4_f32_slice(loc("u_proj").as_ref(), false, &proj.to_cols_array());
        gl.uniform_4_f32_slice(loc("u_color").as_ref(), &color);
        gl.polygon_mode(glow::FRONT_AND_BACK, glow::LINE);
        for range in ranges {
            draw_range(gl, wire, range);
        }
        gl.polygon_mode(glow::FRONT_AND_BACK, glow::FILL);
    }
    ctx.check_error("drawing the surface's wireframe")
}

/// Draws `layer` alone on a `width x height` framebuffer cleared to `background` and
/// reads back colour, depth and ids.
///
/// # Errors
/// As [`draw_surface`].
pub fn render_surface(
    ctx: &GlContext,
    width: u32,
    height: u32,
    background: [u8; 4],
    layer: &SurfaceLayer,
) -> Result<GpuImage, GpuError> {
    let target = Target::new(ctx, width, height, background)?;
    draw_surface(ctx, layer)?;
    target.read_back()
}
