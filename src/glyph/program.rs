//! The glyph program as the CPU pipeline runs it: the per-draw input (instances and
//! uniforms, exactly what the GPU path uploads) and the [`Program`] impl that calls the
//! four stage twins ([`super::vertex`], [`super::control`], [`super::evaluate`],
//! [`super::shading`]).

use glam::{Mat4, Vec2, Vec3, Vec4};

use super::geometry::{CUBE, PATCH_VERTICES, VERTICES_PER_GLYPH};
use super::params::UncertaintyMode;
use super::{control, evaluate, shading, vertex};
use crate::color::{ColorMap, Range};
use crate::lanes::Mask;
use crate::pipeline::{
    DepthFunc, Draw, Fragment, FragmentLanes, FragmentOut, FragmentOutLanes, PatchControl, Program,
    State, TessLayout, VaryingLanes, Varyings,
};
use crate::tess::{Domain, Order, Spacing};

/// One glyph's per-instance attributes, as the paper's vertex shader takes them
/// (section 3.3.2, "Vertex Shader").
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GlyphInstance {
    /// Where the glyph stands: the sample point, at the height of the `z` channel (0
    /// without one).
    pub center: Vec3,
    /// (dx, dy, dz) times the length scale (dz is 0 without a `dz` channel): its
    /// direction orients the glyph, its length (in glyph units) is the tail's.
    pub dir_and_scale: Vec3,
    /// The scalar mapped to colour (normalised by [`GlyphUniforms::range`]).
    pub color_value: f32,
    /// The scalar the certainty is read from (normalised by
    /// [`GlyphUniforms::uncertainty`]'s range); unused without one.
    pub certainty_value: f32,
    /// World size of one glyph unit: global scale × the world spacing of its region ×
    /// [`super::SIZE_PER_SPACING`] (placement gives each region its own spacing).
    pub size: f32,
}

/// The uniforms of one draw: the camera, the scales and the colour range.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GlyphUniforms {
    /// World to eye space (the camera's look-at).
    pub view: Mat4,
    /// Eye to GL clip space.
    pub proj: Mat4,
    /// Viewport width and height in pixels.
    pub viewport: [f32; 2],
    /// Pixels per tessellated edge ([`super::GlyphParams::lod_factor`]).
    pub lod_factor: f32,
    /// Glyphs shorter than this on screen, in pixels, are points
    /// ([`super::GlyphParams::point_below`]; `u_point_below`).
    pub point_below: f32,
    /// The longest tail in glyph units ([`super::GlyphParams::max_length`]).
    pub max_length: f32,
    /// The colour range.
    pub range: Range,
    /// The colour map the normalised value samples.
    pub color_map: ColorMap,
    /// What the certainty drives, if anything (`u_uncertainty_mode`,
    /// `u_uncertainty_range`).
    pub uncertainty: Option<Certainty>,
}

/// The certainty mapping of a draw: the mode and the range that normalises
/// [`GlyphInstance::certainty_value`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Certainty {
    /// Opacity or saturation.
    pub mode: UncertaintyMode,
    /// Least certain at `min`, most at `max`.
    pub range: Range,
}

impl Certainty {
    /// `u_uncertainty_mode`: 0 without a mapping, 1 opacity, 2 saturation.
    #[must_use]
    pub fn mode_code(c: Option<Certainty>) -> i32 {
        match c.map(|c| c.mode) {
            None => 0,
            Some(UncertaintyMode::Opacity) => 1,
            Some(UncertaintyMode::Saturation) => 2,
        }
    }
}

/// One glyph layer ready to draw: the instances and the uniforms, exactly what the GPU
/// path's `render_glyphs` uploads and what [`GlyphLayer::program`] and
/// [`GlyphLayer::draw`] hand to the CPU pipeline.
#[derive(Clone, Debug, PartialEq)]
pub struct GlyphLayer {
    /// One instance per glyph, in draw order (the ids follow it).
    pub instances: Vec<GlyphInstance>,
    /// The draw's uniforms.
    pub uniforms: GlyphUniforms,
    /// The world distance between neighbouring glyph centres at the reference point (the
    /// field point at the image's centre; see [`super::placement`]), 0 where there is
    /// none in view. Other regions have their own spacing, on each instance's size.
    pub spacing: f32,
}

impl GlyphLayer {
    /// The program with this layer's uniforms bound (`glUseProgram` + `glUniform*`).
    #[must_use]
    pub fn program(&self) -> GlyphProgram {
        GlyphProgram {
            uniforms: self.uniforms,
        }
    }

    /// The fixed-function state of each pass, in order; both paths draw the layer once
    /// per entry.
    ///
    /// Every pass culls back faces: the glyph is closed and its outside is front-facing
    /// (counter-clockwise, [`super::geometry`]), so a back face is hidden behind a front
    /// face of the same glyph and needs neither rasterizing nor shading.
    ///
    /// Opaque glyphs are one pass with the default state otherwise. With opacity, the layer is
    /// drawn twice: first depth alone (no colour, no ids), then with blending, the depth
    /// test `GL_LEQUAL` and no depth writes. The second pass's fragments are the same as
    /// the first's, so only the front-most surface of each pixel passes and it is
    /// blended once over what lay behind the glyphs: no glyph's hidden faces show
    /// through, and the picture does not depend on the order of the glyphs (a tie in
    /// depth between two glyphs blends both, in instance order).
    #[must_use]
    pub fn states(&self) -> Vec<State> {
        let opacity = matches!(
            self.uniforms.uncertainty,
            Some(Certainty {
                mode: UncertaintyMode::Opacity,
                ..
            })
        );
        let solid = State {
            cull_back: true,
            ..State::default()
        };
        if !opacity {
            return vec![solid];
        }
        vec![
            State {
                color_write: false,
                ..solid
            },
            State {
                depth_func: DepthFunc::LessEqual,
                depth_write: false,
                blend: true,
                ..solid
            },
        ]
    }

    /// The instanced draw of this layer: 40 vertices (10 patches) per instance,
    /// `glDrawArraysInstanced(GL_PATCHES, 0, 40, n)`.
    #[must_use]
    pub fn draw<'a>(&'a self, program: &'a GlyphProgram) -> Draw<'a, GlyphProgram> {
        Draw {
            program,
            input: &self.instances,
            vertices: VERTICES_PER_GLYPH,
            instances: self.instances.len() as u32,
        }
    }
}

/// The vertex stage's outputs (GLSL `v_*`). The instance's values ride along with every
/// vertex because the later stages have no instance attributes of their own.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GlyphVertex {
    /// The cube vertex, untransformed: the control and evaluation stages work in local
    /// coordinates (section 3.3.2, "Tessellation Control Shader").
    pub local: Vec3,
    /// The instance's centre, world space.
    pub center: Vec3,
    /// Unit direction of the glyph's +y projected on the x-y world plane (+y for a
    /// vertical or zero vector).
    pub dir: Vec2,
    /// The cosine and sine of the glyph's elevation above the x-y plane: (1, 0) flat.
    pub tilt: Vec2,
    /// Tail length in glyph units, clamped to `max_length`; 0 for a zero vector.
    pub length: f32,
    /// The normalised colour value.
    pub color_t: f32,
    /// The normalised certainty in [0, 1]; 1 without an uncertainty mapping.
    pub certainty: f32,
    /// The instance's glyph size (world units per glyph unit).
    pub size: f32,
    /// `gl_InstanceID + 1` as f32 (exact below 2^24), the id the fragment writes.
    pub id: f32,
}

/// The control stage's per-patch output: the evaluation stage's `gl_PrimitiveID` and
/// the `patch out` that says whether the glyph is a point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GlyphPatch {
    /// `gl_PrimitiveID`: the patch's index in the draw; modulo
    /// [`super::geometry::PATCHES_PER_GLYPH`] it says which part of the glyph the patch is.
    pub primitive_id: u32,
    /// `p_point`: for a glyph drawn as a point, the half-diagonal of its diamond in
    /// normalised device coordinates, x and y; (0, 0) for a glyph drawn whole.
    pub point: [f32; 2],
}

impl GlyphPatch {
    /// The patch `primitive_id` of a glyph drawn whole.
    #[must_use]
    pub fn whole(primitive_id: u32) -> GlyphPatch {
        GlyphPatch {
            primitive_id,
            point: [0.0; 2],
        }
    }
}

/// The arrow glyph program (`src/gpu/shaders/glyph.*`'s twin) with its uniforms bound:
/// as in GL, uniforms belong to the program, attributes to the draw.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GlyphProgram {
    /// The bound uniforms.
    pub uniforms: GlyphUniforms,
}

/// `layout(quads, equal_spacing, ccw) in;` of `glyph.tese`.
pub const LAYOUT: TessLayout = TessLayout {
    domain: Domain::Quads,
    spacing: Spacing::Equal,
    order: Order::Ccw,
    point_mode: false,
};

impl Program for GlyphProgram {
    type Input = Vec<GlyphInstance>;
    type Vertex = GlyphVertex;
    type Patch = GlyphPatch;

    // Its fragment stage returns a colour for every fragment.
    const DISCARDS: bool = false;
    /// Eye position, normal, colour value, id and certainty ([`shading::fragment`]).
    const VARYINGS: usize = 9;

    fn patch_vertices(&self) -> usize {
        PATCH_VERTICES
    }

    fn layout(&self) -> TessLayout {
        LAYOUT
    }

    fn vertex(&self, input: &Vec<GlyphInstance>, instance: u32, vertex: u32) -> GlyphVertex {
        let local = CUBE[(vertex % VERTICES_PER_GLYPH) as usize];
        vertex::vertex(
            Vec3::from(local),
            &input[instance as usize],
            &self.uniforms,
            instance,
        )
    }

    fn control(&self, vertices: &[GlyphVertex], primitive_id: u32) -> PatchControl<GlyphPatch> {
        control::control(vertices, primitive_id, &self.uniforms)
    }

    fn evaluate(
        &self,
        vertices: &[GlyphVertex],
        patch: &GlyphPatch,
        tess_coord: [f32; 3],
    ) -> (Vec4, Varyings) {
        evaluate::evaluate(vertices, patch, tess_coord, &self.uniforms)
    }

    #[inline(always)]
    fn fragment(&self, varyings: &Varyings, fragment: &Fragment) -> Option<FragmentOut> {
        Some(shading::fragment(varyings, fragment, &self.uniforms))
    }

    #[inline(always)]
    fn fragment_lanes(
        &self,
        varyings: &VaryingLanes,
        _fragments: &FragmentLanes,
        active: Mask,
    ) -> FragmentOutLanes {
        shading::fragment_lanes(varyings, active, &self.uniforms)
    }
}
