//! A minimal program: flat-coloured quad patches, tessellated and mapped bilinearly
//! through a view-projection matrix. It exists to exercise the pipeline (tests,
//! benchmarks, wireframe figures) with the least shading possible; its GLSL twin would
//! be four lines per stage.
//!
//! Patch layout: four vertices per patch, the corners at (u, v) = (0, 0), (1, 0),
//! (1, 1), (0, 1) in that order; the evaluation stage returns
//! `view_proj * bilinear(corners, u, v)`. Varyings: `[u, v, x, y, z]` (the domain
//! coordinate and the world position); the fragment stage writes the patch's colour and
//! id, looked up by `gl_PrimitiveID` in the program's patch list (in GLSL, a storage
//! buffer), so that flat attributes stay exact instead of being interpolated. Draw it
//! with `vertices = 4 * quads.len()` and one instance.

use glam::{Mat4, Vec3};

use super::{Fragment, FragmentOut, PatchControl, Program, TessLayout, Varyings};
use crate::tess::{Domain, Order, Spacing};

/// One quad patch of a [`FlatQuads`] draw.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlatQuad {
    /// World positions of the corners at (u, v) = (0, 0), (1, 0), (1, 1), (0, 1).
    pub corners: [Vec3; 4],
    /// Straight-alpha colour in [0, 1].
    pub color: [f32; 4],
    /// Object id the fragments write (0 is the background).
    pub id: u32,
    /// `gl_TessLevelOuter` of the patch.
    pub outer: [f32; 4],
    /// `gl_TessLevelInner` of the patch.
    pub inner: [f32; 2],
}

/// The flat-quad program; its uniforms and its patch buffer.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlatQuads<'a> {
    /// The patches, in submission order; patch `i` is vertices `4i..4i + 4`.
    pub quads: &'a [FlatQuad],
    /// World to clip space.
    pub view_proj: Mat4,
    /// `Quads` (triangles) or `Isolines` (lines of constant v, u along each).
    pub domain: Domain,
    /// The evaluation layout's spacing.
    pub spacing: Spacing,
    /// The evaluation layout's vertex order.
    pub order: Order,
    /// Whether the generator emits points instead of triangles or lines.
    pub point_mode: bool,
}

impl<'a> FlatQuads<'a> {
    /// Quads, equal spacing, counter-clockwise, triangles.
    #[must_use]
    pub fn new(quads: &'a [FlatQuad], view_proj: Mat4) -> FlatQuads<'a> {
        FlatQuads {
            quads,
            view_proj,
            domain: Domain::Quads,
            spacing: Spacing::Equal,
            order: Order::Ccw,
            point_mode: false,
        }
    }
}

/// A corner as the vertex stage passes it on, with its patch's levels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlatVertex {
    /// The corner, world space.
    pub position: Vec3,
    /// Its patch's outer levels, for the control stage.
    pub outer: [f32; 4],
    /// Its patch's inner levels, for the control stage.
    pub inner: [f32; 2],
}

impl Program for FlatQuads<'_> {
    type Input = ();
    type Vertex = FlatVertex;
    type Patch = ();

    fn patch_vertices(&self) -> usize {
        4
    }

    fn layout(&self) -> TessLayout {
        TessLayout {
            domain: self.domain,
            spacing: self.spacing,
            order: self.order,
            point_mode: self.point_mode,
        }
    }

    fn vertex(&self, _input: &(), _instance: u32, vertex: u32) -> FlatVertex {
        let quad = &self.quads[(vertex / 4) as usize];
        FlatVertex {
            position: quad.corners[(vertex % 4) as usize],
            outer: quad.outer,
            inner: quad.inner,
        }
    }

    fn control(&self, vertices: &[FlatVertex], _primitive_id: u32) -> PatchControl<()> {
        PatchControl {
            outer: vertices[0].outer,
            inner: vertices[0].inner,
            patch: (),
        }
    }

    fn evaluate(
        &self,
        vertices: &[FlatVertex],
        _patch: &(),
        tess_coord: [f32; 3],
    ) -> (glam::Vec4, Varyings) {
        let [u, v, _] = tess_coord;
        let c = [
            vertices[0].position,
            vertices[1].position,
            vertices[2].position,
            vertices[3].position,
        ];
        // Each corner's weight is exactly 0 on the edges away from it, so two patches
        // sharing an edge compute the same bits for its points (IEEE addition being
        // commutative): the grid stays watertight.
        let (iu, iv) = (1.0 - u, 1.0 - v);
        let p = c[0] * (iu * iv) + c[1] * (u * iv) + c[2] * (u * v) + c[3] * (iu * v);
        let mut out = [0.0; super::MAX_VARYINGS];
        out[..5].copy_from_slice(&[u, v, p.x, p.y, p.z]);
        (self.view_proj * p.extend(1.0), Varyings(out))
    }

    fn fragment(&self, _varyings: &Varyings, fragment: &Fragment) -> Option<FragmentOut> {
        let q = self.quads.get(fragment.primitive_id as usize)?;
        Some(FragmentOut {
            color: q.color,
            id: q.id,
        })
    }
}
