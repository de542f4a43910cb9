//! The overlays' programs: the lines program, twin of
//! `src/gpu/shaders/overlay_lines.{vert,tesc,tese,frag}`, and the wireframe, the
//! surface program with the fragment stage of `src/gpu/shaders/surface_wire.frag`.
//!
//! The pipeline only runs tessellation programs, so one line segment is one patch of
//! two vertices (`glDrawArrays(GL_PATCHES, 0, 2 * segments)`):
//! - [`vertex`]: passes the segment end through, its patch as an f32 (exact below 2^24,
//!   which holds every grid of at most 4096 x 4096 patches);
//! - control: isolines levels [1, 1], one line of one segment;
//! - [`evaluate`]: the end at `u = 0` or `u = 1` (selected, not interpolated, so both
//!   ends keep their bits), through the view and the depth-biased projection;
//! - [`fragment`]: the overlay's colour and the patch's surface id. GLSL passes the
//!   patch `flat`; the CPU pipeline interpolates every varying, which for two equal
//!   values can be off by an ULP, so the twin rounds it back to the integer.

use glam::{Mat4, Vec3, Vec4};

use crate::pipeline::{
    Fragment, FragmentOut, MAX_VARYINGS, PatchControl, Program, TessLayout, Varyings,
};
use crate::stage_math::transform::mat_vec;
use crate::surface::program::{SURFACE_IDS, SurfaceProgram, SurfaceVertex};
use crate::tess::{Domain, Order, Spacing};

/// `layout(isolines, equal_spacing) in;` of `overlay_lines.tese`.
pub const LAYOUT: TessLayout = TessLayout {
    domain: Domain::Isolines,
    spacing: Spacing::Equal,
    order: Order::Ccw,
    point_mode: false,
};

/// `layout(vertices = 2) out;`: a segment per patch.
pub const PATCH_VERTICES: usize = 2;

/// One end of a segment, as uploaded: world position and the patch it lies on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LineVertex {
    /// World position, on the surface.
    pub position: Vec3,
    /// The patch of the grid the segment's middle lies on.
    pub patch: u32,
}

/// The vertex stage's outputs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LineStageVertex {
    /// World position.
    pub position: Vec3,
    /// The patch, as f32.
    pub patch: f32,
}

/// The uniforms of one lines draw.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinesUniforms {
    /// World to eye.
    pub view: Mat4,
    /// Eye to clip, depth-biased ([`super::depth_biased`]).
    pub proj: Mat4,
    /// Straight-alpha colour.
    pub color: [f32; 4],
}

/// `overlay_lines.vert`'s `main`.
#[must_use]
pub fn vertex(a: &LineVertex) -> LineStageVertex {
    LineStageVertex {
        position: a.position,
        patch: a.patch as f32,
    }
}

/// `overlay_lines.tesc`'s `main`: one line of one segment.
#[must_use]
pub fn control() -> PatchControl<()> {
    PatchControl {
        outer: [1.0, 1.0, 0.0, 0.0],
        inner: [0.0; 2],
        patch: (),
    }
}

/// `overlay_lines.tese`'s `main`: clip position and the patch.
#[must_use]
pub fn evaluate(
    v: &[LineStageVertex],
    tess_coord: [f32; 3],
    u: &LinesUniforms,
) -> (Vec4, Varyings) {
    let p = if tess_coord[0] < 0.5 { &v[0] } else { &v[1] };
    let eye = mat_vec(&u.view, p.position.extend(1.0));
    let clip = mat_vec(&u.proj, eye);
    let mut out = [0.0; MAX_VARYINGS];
    out[0] = p.patch;
    (clip, Varyings(out))
}

/// `overlay_lines.frag`'s `main`.
#[must_use]
pub fn fragment(v: &Varyings, u: &LinesUniforms) -> FragmentOut {
    FragmentOut {
        color: u.color,
        id: SURFACE_IDS + libm::roundf(v.0[0]) as u32,
    }
}

/// The lines program with its uniforms bound.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinesProgram {
    /// The bound uniforms.
    pub uniforms: LinesUniforms,
}

impl Program for LinesProgram {
    type Input = Vec<LineVertex>;
    type Vertex = LineStageVertex;
    type Patch = ();

    // Its fragment stage returns a colour for every fragment.
    const DISCARDS: bool = false;

    fn patch_vertices(&self) -> usize {
        PATCH_VERTICES
    }

    fn layout(&self) -> TessLayout {
        LAYOUT
    }

    fn vertex(&self, input: &Vec<LineVertex>, _instance: u32, v: u32) -> LineStageVertex {
        vertex(&input[v as usize])
    }

    fn control(&self, _vertices: &[LineStageVertex], _primitive_id: u32) -> PatchControl<()> {
        control()
    }

    fn evaluate(
        &self,
        vertices: &[LineStageVertex],
        _patch: &(),
        tess_coord: [f32; 3],
    ) -> (Vec4, Varyings) {
        evaluate(vertices, tess_coord, &self.uniforms)
    }

    fn fragment(&self, varyings: &Varyings, _fragment: &Fragment) -> Option<FragmentOut> {
        Some(fragment(varyings, &self.uniforms))
    }
}

/// `surface_wire.frag`'s `main`: one colour, the patch's surface id.
#[must_use]
pub fn wire_fragment(frag: &Fragment, color: [f32; 4]) -> FragmentOut {
    FragmentOut {
        color,
        id: SURFACE_IDS + frag.primitive_id,
    }
}

/// The surface program (its uniforms' projection depth-biased) with the wireframe's
/// fragment stage.
#[derive(Clone, Copy, Debug)]
pub struct WireProgram<'a> {
    /// Vertex, control and evaluation stages.
    pub surface: SurfaceProgram<'a>,
    /// The wireframe's colour.
    pub color: [f32; 4],
}

impl Program for WireProgram<'_> {
    type Input = ();
    type Vertex = SurfaceVertex;
    type Patch = ();

    // Its fragment stage returns a colour for every fragment.
    const DISCARDS: bool = false;

    fn patch_vertices(&self) -> usize {
        self.surface.patch_vertices()
    }

    fn layout(&self) -> TessLayout {
        self.surface.layout()
    }

    fn vertex(&self, input: &(), instance: u32, v: u32) -> SurfaceVertex {
        self.surface.vertex(input, instance, v)
    }

    fn control(&self, vertices: &[SurfaceVertex], primitive_id: u32) -> PatchControl<()> {
        self.surface.control(vertices, primitive_id)
    }

    fn evaluate(
        &self,
        vertices: &[SurfaceVertex],
        patch: &(),
        tess_coord: [f32; 3],
    ) -> (Vec4, Varyings) {
        self.surface.evaluate(vertices, patch, tess_coord)
    }

    fn fragment(&self, _varyings: &Varyings, fragment: &Fragment) -> Option<FragmentOut> {
        Some(wire_fragment(fragment, self.color))
    }
}
