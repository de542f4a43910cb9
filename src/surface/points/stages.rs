//! The points program's four stages, the Rust twins of
//! `src/gpu/shaders/points.{vert,tesc,tese,frag}`, and its [`Program`] impl.
//!
//! The pipeline only runs tessellation programs, so one point is one patch of one
//! vertex (`patch_vertices` = 1, `glDrawArrays(GL_PATCHES, 0, n)`):
//! - [`vertex`]: passes the point through, normalises its error for the colour map
//!   ([`Range::normalize`](crate::color::Range::normalize)'s arithmetic) and turns
//!   `gl_VertexID` (the point's index in the layer) into an f32, exact below 2^24.
//! - [`control`]: outer levels [1, 1] for a point with |error| >= threshold, [0, 0]
//!   (the patch is culled) for the others; a NaN error is culled too.
//! - The primitive generator: isolines in point mode with levels [1, 1] make one line
//!   of one segment and emit its two ends, u = 0 and u = 1 (see `crate::tess`).
//! - [`evaluate`]: the point at u = 0 goes to clip space through the camera; the one at
//!   u = 1 is sent to [`OUTSIDE`], beyond the far plane, so clipping drops it on both
//!   paths (a point is kept or dropped whole, by its vertex). A point whose centre is
//!   outside the view volume is sent there too: GL's clipper drops it, but GL on Vulkan
//!   (zink, Mesa 22.3) draws the part of a wide point's square that reaches into the
//!   viewport, so the stage decides rather than the clipper.
//! - [`fragment`]: the colour map at the normalised error, alpha = opacity, and the id
//!   `POINT_ID_BASE + index + 1`.
//!
//! Every varying is `flat` in GLSL: a point's fragments all take its vertex's values
//! there, as they do in the CPU pipeline, so no interpolation can move them.

use glam::{Vec3, Vec4};

use super::{POINT_ID_BASE, PointAttributes, PointsUniforms};
use crate::pipeline::{
    Fragment, FragmentOut, MAX_VARYINGS, PatchControl, Program, TessLayout, Varyings,
};
use crate::stage_math::clip::outside_mask;
use crate::tess::{Domain, Order, Spacing};

/// Where the evaluation stage puts the second point a patch generates: z = 2w, beyond
/// the far plane, which every GL clips (depth clipping has no guard band).
pub const OUTSIDE: Vec4 = Vec4::new(0.0, 0.0, 2.0, 1.0);

/// `layout(isolines, equal_spacing, point_mode) in;` of `points.tese` (the order is
/// not used by isolines).
pub const LAYOUT: TessLayout = TessLayout {
    domain: Domain::Isolines,
    spacing: Spacing::Equal,
    order: Order::Ccw,
    point_mode: true,
};

/// `layout(vertices = 1) out;`: one vertex per patch.
pub const PATCH_VERTICES: usize = 1;

/// The vertex stage's outputs (GLSL `v_*`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PointVertex {
    /// World position.
    pub position: Vec3,
    /// Height minus the surface's height there.
    pub error: f32,
    /// The error normalised by the colour range.
    pub color_t: f32,
    /// `gl_VertexID` as f32: the point's index in the layer.
    pub index: f32,
}

/// `m * v` in the order `mat_vec` in `points.tese` spells out: the glyphs' twin, shared.
pub use crate::stage_math::transform::mat_vec;

/// `points.vert`'s `main` for the point `index` of the layer.
#[must_use]
pub fn vertex(a: &PointAttributes, index: u32, u: &PointsUniforms) -> PointVertex {
    PointVertex {
        position: a.position,
        error: a.error,
        color_t: u.range.normalize(a.error),
        index: index as f32,
    }
}

/// `points.tesc`'s `main`: the levels of one point's patch (isolines: `outer[0]` is the
/// line density, `outer[1]` the detail; the rest are not read).
#[must_use]
pub fn control(v: &[PointVertex], u: &PointsUniforms) -> PatchControl<()> {
    let level = if v[0].error.abs() >= u.threshold {
        1.0
    } else {
        0.0
    };
    PatchControl {
        outer: [level, level, 0.0, 0.0],
        inner: [0.0; 2],
        patch: (),
    }
}

/// `points.tese`'s `main` at one generated point: clip position and the varyings
/// (normalised error, index).
#[must_use]
pub fn evaluate(v: &[PointVertex], tess_coord: [f32; 3], u: &PointsUniforms) -> (Vec4, Varyings) {
    let p = &v[0];
    let position = if tess_coord[0] < 0.5 {
        let eye = mat_vec(&u.view, p.position.extend(1.0));
        let clip = mat_vec(&u.proj, eye);
        // GL drops a point whose centre is outside the view volume; the GLSL twin does
        // it in the stage, because zink does not, so both paths do.
        if outside_mask(clip) == 0 {
            clip
        } else {
            OUTSIDE
        }
    } else {
        OUTSIDE
    };
    let mut out = [0.0; MAX_VARYINGS];
    out[0] = p.color_t;
    out[1] = p.index;
    (position, Varyings(out))
}

/// `points.frag`'s `main`.
#[must_use]
pub fn fragment(v: &Varyings, u: &PointsUniforms) -> FragmentOut {
    let [t, index, ..] = v.0;
    let c = u.color_map.sample(t);
    FragmentOut {
        color: [c[0], c[1], c[2], u.opacity],
        // Exact: the index is an integer below 2^24 carried unchanged.
        id: POINT_ID_BASE + index as u32 + 1,
    }
}

/// The points program (`src/gpu/shaders/points.*`'s twin) with its uniforms bound.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PointsProgram {
    /// The bound uniforms.
    pub uniforms: PointsUniforms,
}

impl Program for PointsProgram {
    type Input = Vec<PointAttributes>;
    type Vertex = PointVertex;
    type Patch = ();

    // Its fragment stage returns a colour for every fragment.
    const DISCARDS: bool = false;

    fn patch_vertices(&self) -> usize {
        PATCH_VERTICES
    }

    fn layout(&self) -> TessLayout {
        LAYOUT
    }

    fn vertex(&self, input: &Vec<PointAttributes>, _instance: u32, vertex: u32) -> PointVertex {
        self::vertex(&input[vertex as usize], vertex, &self.uniforms)
    }

    fn control(&self, vertices: &[PointVertex], _primitive_id: u32) -> PatchControl<()> {
        self::control(vertices, &self.uniforms)
    }

    fn evaluate(
        &self,
        vertices: &[PointVertex],
        _patch: &(),
        tess_coord: [f32; 3],
    ) -> (Vec4, Varyings) {
        self::evaluate(vertices, tess_coord, &self.uniforms)
    }

    fn fragment(&self, varyings: &Varyings, _fragment: &Fragment) -> Option<FragmentOut> {
        Some(self::fragment(varyings, &self.uniforms))
    }
}
