//! The stage sequence of GL, on the CPU: vertex -> tess control -> primitive generator
//! ([`crate::tess`]) -> tess eval -> clip -> raster ([`crate::raster`]) -> fragment.
//!
//! A [`Program`] is the Rust twin of one GLSL program: each method mirrors one shader
//! stage with the same name and the same f32 arithmetic in the same order (the mirror
//! rule of DESIGN.md). The pipeline owns everything fixed-function: invoking the stages
//! in GL's order, the primitive generator, clipping in homogeneous space, the viewport
//! transform and rasterization. Programs know nothing of tiles or threads.
//!
//! Conventions (as GL's defaults): clip space is right-handed OpenGL clip space, NDC z in
//! [-1, 1] maps to window depth `z * 0.5 + 0.5`; window y points up, so row 0 of the
//! framebuffer is the bottom row (images are flipped when written); counter-clockwise
//! triangles in window space are front-facing.
//!
//! Running a program: [`draw`] takes a [`Framebuffer`](crate::raster::Framebuffer), the
//! fixed-function [`State`] and a [`Draw`], runs every instance's patches through the
//! stages and returns [`Stats`]. Its viewport is the whole framebuffer. Per patch:
//! `vertex` for each of its `patch_vertices` vertices (`gl_VertexID` counts from 0 in
//! every instance), `control` once, the primitive generator in
//! [`Mode::D3d11`](crate::tess::Mode) with the program's [`TessLayout`], `evaluate` once
//! per generated point in generation order, then primitives in emission order. The
//! fragment stage sees varyings interpolated perspective-correctly (constant over a
//! point) and `gl_PrimitiveID` = the patch's index within its instance. Fragment
//! calls follow an early depth test, which yields GL's results since a fragment stage
//! has no side effects on the framebuffer. Geometry runs in parallel per run of patches and
//! fragments per band of [`BAND`] rows; the output bytes do not depend on the thread
//! count. [`flat`] is the smallest program, for tests, benchmarks and wireframes.

mod clip;
mod draw;
pub mod flat;
mod geometry;
mod lanes;

use glam::Vec4;

pub use clip::{ClipPlanes, ClipVertex, MAX_CLIPPED, point_inside};
pub use draw::{BAND, BATCH_PATCHES, Stats, draw};

use crate::lanes::{F32s, LANES, Mask};
use crate::raster::FillRule;
use crate::tess::{Domain, Order, Spacing};

/// How many f32 varyings the evaluation stage can hand to the fragment stage.
pub const MAX_VARYINGS: usize = 12;

/// The evaluation stage's outputs that are interpolated (perspective-correct) for the
/// fragment stage, as GLSL `out` variables flattened into floats.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Varyings(pub [f32; MAX_VARYINGS]);

/// The tessellation evaluation shader's layout qualifiers.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TessLayout {
    /// `quads`, `triangles` or `isolines`: which primitive generator runs.
    pub domain: Domain,
    /// How fractional levels are spaced.
    pub spacing: Spacing,
    /// The winding of the triangles emitted.
    pub order: Order,
    /// `point_mode`: emit each generated point once instead of primitives.
    pub point_mode: bool,
}

/// What the tessellation control stage produces for one patch: the levels, and
/// per-patch outputs (`patch out` variables) for the evaluation stage.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PatchControl<P> {
    /// `gl_TessLevelOuter`.
    pub outer: [f32; 4],
    /// `gl_TessLevelInner`.
    pub inner: [f32; 2],
    /// The `patch out` values, as the evaluation stage reads them.
    pub patch: P,
}

/// What the fragment stage sees of its fragment (`gl_FragCoord`, `gl_FrontFacing`,
/// `gl_PrimitiveID`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fragment {
    /// Pixel column.
    pub x: u32,
    /// Pixel row, row 0 at the bottom.
    pub y: u32,
    /// `gl_FragCoord`: pixel centre, window depth, 1/w.
    pub frag_coord: Vec4,
    /// `gl_FrontFacing`: counter-clockwise in window space (points and lines are
    /// front-facing).
    pub front_facing: bool,
    /// `gl_PrimitiveID`: the patch's index within its instance.
    pub primitive_id: u32,
}

/// The varyings of [`LANES`] fragments, slot by slot: lane `k` of slot `j` is slot `j`
/// of fragment `k`.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct VaryingLanes(pub [F32s; MAX_VARYINGS]);

impl VaryingLanes {
    /// Lane `k`'s varyings.
    #[inline(always)]
    #[must_use]
    pub fn lane(&self, k: usize) -> Varyings {
        let mut out = [0.0; MAX_VARYINGS];
        for (o, s) in out.iter_mut().zip(&self.0) {
            *o = s.0[k];
        }
        Varyings(out)
    }
}

/// What the fragment stage sees of [`LANES`] fragments, lane by lane (they may come from
/// different primitives: see [`crate::pipeline`]'s lane queue).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct FragmentLanes {
    /// Pixel columns.
    pub x: [u32; LANES],
    /// Pixel rows, row 0 at the bottom.
    pub y: [u32; LANES],
    /// `gl_FragCoord.z`.
    pub z: F32s,
    /// `gl_FragCoord.w`.
    pub inv_w: F32s,
    /// `gl_FrontFacing`.
    pub front_facing: Mask,
    /// `gl_PrimitiveID`.
    pub primitive_id: [u32; LANES],
}

impl FragmentLanes {
    /// Lane `k`'s fragment.
    #[inline(always)]
    #[must_use]
    pub fn lane(&self, k: usize) -> Fragment {
        let (x, y) = (self.x[k], self.y[k]);
        Fragment {
            x,
            y,
            frag_coord: Vec4::new(x as f32 + 0.5, y as f32 + 0.5, self.z.0[k], self.inv_w.0[k]),
            front_facing: self.front_facing.0[k],
            primitive_id: self.primitive_id[k],
        }
    }
}

/// The fragment stage's outputs: straight-alpha RGBA in [0, 1] and an object id written
/// to the id buffer (0 is the background).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FragmentOut {
    /// Straight-alpha RGBA in [0, 1], before blending and conversion to 8 bits.
    pub color: [f32; 4],
    /// The id written to the id buffer.
    pub id: u32,
}

/// The fragment stage's outputs for [`LANES`] fragments, channel by channel.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct FragmentOutLanes {
    /// Straight-alpha R, G, B and A of every lane.
    pub color: [F32s; 4],
    /// The id of every lane.
    pub id: [u32; LANES],
    /// The lanes that produced a fragment (not discarded, and asked for).
    pub kept: Mask,
}

impl FragmentOutLanes {
    /// Lane `k`'s output, `None` where it has none.
    #[inline(always)]
    #[must_use]
    pub fn lane(&self, k: usize) -> Option<FragmentOut> {
        self.kept.0[k].then(|| FragmentOut {
            color: [
                self.color[0].0[k],
                self.color[1].0[k],
                self.color[2].0[k],
                self.color[3].0[k],
            ],
            id: self.id[k],
        })
    }

    /// Sets lane `k` to `out`.
    #[inline(always)]
    pub fn set(&mut self, k: usize, out: FragmentOut) {
        for (c, v) in self.color.iter_mut().zip(out.color) {
            c.0[k] = v;
        }
        self.id[k] = out.id;
        self.kept.0[k] = true;
    }
}

/// The Rust twin of a GLSL program with tessellation stages.
pub trait Program: Sync {
    /// What one draw reads: vertex buffers and per-instance attributes.
    type Input: Sync;
    /// The vertex stage's outputs for one patch vertex.
    type Vertex: Copy + Send + Sync;
    /// The control stage's per-patch outputs.
    type Patch: Copy + Send + Sync;
    /// The varyings the fragment stage reads: slots `0..VARYINGS` are interpolated, the
    /// rest reach it as 0. A program with few saves interpolating the others at every
    /// fragment.
    const VARYINGS: usize = MAX_VARYINGS;
    /// Whether the fragment stage may discard (return `None`). A program that never does
    /// has its fragments' depth written at the depth test and its fragment stage run
    /// [`LANES`] fragments at a time from a queue ([`Program::fragment_lanes`]); one that
    /// may runs one fragment at a time.
    const DISCARDS: bool = true;

    /// `glPatchParameteri(GL_PATCH_VERTICES, n)`.
    fn patch_vertices(&self) -> usize;
    /// The evaluation stage's layout.
    fn layout(&self) -> TessLayout;
    /// Vertex stage: `vertex` is `gl_VertexID` within the draw, `instance` is
    /// `gl_InstanceID`.
    fn vertex(&self, input: &Self::Input, instance: u32, vertex: u32) -> Self::Vertex;
    /// Tessellation control stage for one patch (the GLSL stage's invocations folded
    /// into one call: they only differ in which output vertex they pass through).
    /// `primitive_id` is `gl_PrimitiveID`: the patch index within its instance.
    fn control(&self, vertices: &[Self::Vertex], primitive_id: u32) -> PatchControl<Self::Patch>;
    /// Tessellation evaluation stage: `gl_Position` and the varyings at `tess_coord`.
    fn evaluate(
        &self,
        vertices: &[Self::Vertex],
        patch: &Self::Patch,
        tess_coord: [f32; 3],
    ) -> (Vec4, Varyings);
    /// Fragment stage; `None` discards the fragment.
    fn fragment(&self, varyings: &Varyings, fragment: &Fragment) -> Option<FragmentOut>;

    /// The fragment stage of the lanes set in `active` ([`crate::lanes`]): lane `k`'s
    /// output must be, bit for bit, what [`Program::fragment`] returns for lane `k`
    /// (`tests/lanes.rs` draws every golden both ways). The default calls
    /// [`Program::fragment`] lane by lane; a program overrides it with its fragment stage
    /// written over [`F32s`].
    #[inline(always)]
    fn fragment_lanes(
        &self,
        varyings: &VaryingLanes,
        fragments: &FragmentLanes,
        active: Mask,
    ) -> FragmentOutLanes {
        let mut out = FragmentOutLanes::default();
        for k in 0..LANES {
            if active.0[k]
                && let Some(o) = self.fragment(&varyings.lane(k), &fragments.lane(k))
            {
                out.set(k, o);
            }
        }
        out
    }
}

/// One instanced draw of patches: `glDrawArraysInstanced(GL_PATCHES, 0, vertices,
/// instances)`.
#[derive(Clone, Copy, Debug)]
pub struct Draw<'a, P: Program> {
    /// The program with its uniforms bound.
    pub program: &'a P,
    /// What the vertex stage reads.
    pub input: &'a P::Input,
    /// Vertices per instance (a multiple of `patch_vertices`).
    pub vertices: u32,
    /// How many instances (`gl_InstanceID` 0 to `instances - 1`).
    pub instances: u32,
}

/// Fixed-function state of a draw.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct State {
    /// The depth test (`GL_DEPTH_TEST`), with [`State::depth_func`].
    pub depth_test: bool,
    /// `glDepthFunc`: which fragments pass the depth test.
    pub depth_func: DepthFunc,
    /// `glDepthMask`: whether a passing fragment writes its depth (only with the test
    /// on, as in GL).
    pub depth_write: bool,
    /// `glColorMask` on every channel of every draw buffer: whether a passing fragment
    /// writes its colour and its id. Off, a draw lays down depth alone (a depth pre-pass).
    pub color_write: bool,
    /// `glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA)` on colour; alpha likewise.
    pub blend: bool,
    /// Discard back-facing triangles.
    pub cull_back: bool,
    /// `gl_PointSize` of every point of a point-mode draw, in pixels (clamped to
    /// [1, 2048]).
    pub point_size: f32,
    /// Which edges own the pixel centres on them; see [`crate::raster::triangle`].
    pub fill_rule: FillRule,
    /// `glPolygonMode(GL_FRONT_AND_BACK, ...)`: how triangles are rasterized.
    pub polygon_mode: PolygonMode,
}

/// `glDepthFunc`'s two functions that the programs use.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum DepthFunc {
    /// `GL_LESS`: nearer than what the pixel holds.
    #[default]
    Less,
    /// `GL_LEQUAL`: nearer or at the same depth, so that a second pass of the same
    /// geometry over its own pre-pass reaches exactly the front-most fragments.
    LessEqual,
}

/// `glPolygonMode`'s two modes that the programs use.
///
/// In [`PolygonMode::Line`] a triangle that survives clipping and face culling is drawn
/// as its three edges, `(v0, v1)`, `(v1, v2)`, `(v2, v0)` in its emission order, each a
/// line of [`crate::raster::line`] with the line rules (depth and varyings interpolated
/// along the line, GL 4.6 section 14.6.4). The edges of a triangle of zero area after
/// snapping are drawn too: GL decides a polygon's mode before it rasterizes its area.
/// The pieces of a triangle cut by the near or far plane are drawn as the fan the
/// clipper makes, diagonals included (GL draws the clipped polygon's outline): the
/// guard band keeps the side planes from cutting anything.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum PolygonMode {
    /// `GL_FILL`: the triangle's area.
    #[default]
    Fill,
    /// `GL_LINE`: the triangle's edges.
    Line,
}

impl Default for State {
    fn default() -> State {
        State {
            depth_test: true,
            depth_func: DepthFunc::Less,
            depth_write: true,
            color_write: true,
            blend: false,
            cull_back: false,
            point_size: 1.0,
            fill_rule: FillRule::TopLeft,
            polygon_mode: PolygonMode::Fill,
        }
    }
}
