//! The surface program as the CPU pipeline runs it: the uniforms and buffers of one
//! draw (exactly what the GPU path uploads), the prepared layer, and the [`Program`]
//! impl calling the stage twins: [`vertex`] and [`control`] here, [`super::evaluate`],
//! [`super::shading`].
//!
//! One draw: `4 * patches` vertices, one instance, `GL_PATCH_VERTICES` 4. The vertex
//! stage reads its corner's parameter from the grid lines; the control stage reads its
//! four outer levels from the edge buffer the edge pass wrote ([`super::edge_pass`])
//! and computes its inner levels and culling from the patch's bounds.

use glam::{Mat4, Vec3, Vec4};

use super::bound::{box_culled, inner_rows, level};
use super::buffers::SurfaceBuffers;
use super::grid::PatchGrid;
use super::{evaluate, shading};
use crate::color::{ColorMap, Range};
use crate::lanes::Mask;
use crate::pipeline::{
    Draw, Fragment, FragmentLanes, FragmentOut, FragmentOutLanes, PatchControl, Program,
    TessLayout, VaryingLanes, Varyings,
};
use crate::tess::{Domain, Order, Spacing};

/// The ids a surface writes start here: `SURFACE_IDS + patch`. Glyph ids (instance + 1)
/// stay below 2^24, point ids are [`super::points`]' own range.
pub const SURFACE_IDS: u32 = 2 << 24;

/// `layout(quads, equal_spacing, ccw) in;` of `surface.tese`.
pub const LAYOUT: TessLayout = TessLayout {
    domain: Domain::Quads,
    spacing: Spacing::Equal,
    order: Order::Ccw,
    point_mode: false,
};

/// The uniforms of one surface draw. Everything derived from the camera is computed once
/// on the CPU and handed to both paths, so the twins start from the same bits.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceUniforms {
    /// World to eye.
    pub view: Mat4,
    /// Eye to clip.
    pub proj: Mat4,
    /// `proj * view`, for culling.
    pub view_proj: Mat4,
    /// Viewport width and height in pixels.
    pub viewport: [f32; 2],
    /// The row of `view_proj` that gives clip `w`.
    pub w_row: Vec4,
    /// The least clip `w` of anything visible: the near plane's (1 for orthographic).
    pub w_near: f32,
    /// The tolerance on screen in pixels over the gain `k_px` of [`super::bound`].
    pub tol_over_k: f32,
    /// Patches along u and v.
    pub grid: [u32; 2],
    /// Colour by the height gradient's length instead of the height.
    pub color_by_slope: bool,
    /// The colour range.
    pub range: Range,
    /// The colour map.
    pub color_map: ColorMap,
}

/// The buffers the stages read, borrowed: the view-independent surface buffers and this
/// view's grid lines and edge levels.
#[derive(Clone, Copy, Debug)]
pub struct SurfaceBuffersRef<'a> {
    /// Orders in u and v.
    pub order: [u32; 2],
    /// 1 or 3.
    pub dim: u32,
    /// Distinct knots in u.
    pub knots_u: &'a [f32],
    /// Distinct knots in v.
    pub knots_v: &'a [f32],
    /// Element per knot cell.
    pub cells: &'a [u32],
    /// Element frames.
    pub frames: &'a [[f32; 4]],
    /// Bezier coefficients.
    pub coefs: &'a [f32],
}

impl<'a> SurfaceBuffersRef<'a> {
    /// Borrows `b`.
    #[must_use]
    pub fn new(b: &'a SurfaceBuffers) -> Self {
        SurfaceBuffersRef {
            order: b.order,
            dim: b.dim,
            knots_u: &b.knots_u,
            knots_v: &b.knots_v,
            cells: &b.cells,
            frames: &b.frames,
            coefs: &b.coefs,
        }
    }
}

/// A surface layer ready to draw: the surface's buffers, the view's patch grid and the
/// uniforms. The edge levels are not part of it: each path computes them with its own
/// twin of the edge pass.
#[derive(Clone, Debug)]
pub struct SurfaceLayer {
    /// View-independent buffers.
    pub buffers: std::sync::Arc<SurfaceBuffers>,
    /// This view's patches and bounds.
    pub grid: PatchGrid,
    /// The draw's uniforms.
    pub uniforms: SurfaceUniforms,
    /// The outlines and the wireframe drawn over it, where the scene asks for them.
    pub overlay: Option<super::overlay::SurfaceOverlay>,
}

impl SurfaceLayer {
    /// Patches in the draw.
    #[must_use]
    pub fn num_patches(&self) -> usize {
        self.grid.patches.len()
    }

    /// An upper bound on the triangles the draw emits: per drawn patch (the CPU twins'
    /// levels, rounded up as equal spacing does) two per inner cell plus two per outer
    /// segment, which covers the generator's transition rings.
    #[must_use]
    pub fn triangle_bound(&self) -> u64 {
        use rayon::prelude::*;
        let levels = super::edge_pass::run(&self.grid.edges, &self.uniforms);
        (0..self.num_patches() as u32)
            .into_par_iter()
            .map(|k| {
                let c: Vec<SurfaceVertex> = (0..4)
                    .map(|v| vertex(4 * k + v, &self.grid, self.uniforms.grid))
                    .collect();
                let pc = control(&c, k, &self.grid, &levels, &self.uniforms);
                if pc.outer.iter().any(|&l| l <= 0.0) {
                    return 0;
                }
                let n = |l: f32| l.ceil() as u64;
                2 * n(pc.inner[0]) * n(pc.inner[1])
                    + 2 * pc.outer.iter().map(|&l| n(l)).sum::<u64>()
            })
            .sum()
    }

    /// The program bound to `edge_levels` (the edge pass's output).
    #[must_use]
    pub fn program<'a>(&'a self, edge_levels: &'a [f32]) -> SurfaceProgram<'a> {
        SurfaceProgram {
            uniforms: self.uniforms,
            buffers: SurfaceBuffersRef::new(&self.buffers),
            grid: &self.grid,
            edge_levels,
        }
    }

    /// The draw: `glDrawArrays(GL_PATCHES, 0, 4 * patches)`.
    #[must_use]
    pub fn draw<'a>(&self, program: &'a SurfaceProgram<'a>) -> Draw<'a, SurfaceProgram<'a>> {
        Draw {
            program,
            input: &(),
            vertices: 4 * self.num_patches() as u32,
            instances: 1,
        }
    }
}

/// The vertex stage's output: the corner's parameter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceVertex {
    /// `(u, v)`.
    pub uv: [f32; 2],
}

/// The surface program with its uniforms and buffers bound.
#[derive(Clone, Copy, Debug)]
pub struct SurfaceProgram<'a> {
    /// The uniforms.
    pub uniforms: SurfaceUniforms,
    /// The surface's buffers.
    pub buffers: SurfaceBuffersRef<'a>,
    /// The grid (lines and patch bounds).
    pub grid: &'a PatchGrid,
    /// One level per grid edge.
    pub edge_levels: &'a [f32],
}

/// `surface.vert`: corner `vertex % 4` of patch `vertex / 4`.
#[must_use]
#[inline]
pub fn vertex(vertex: u32, grid: &PatchGrid, n: [u32; 2]) -> SurfaceVertex {
    let k = vertex / 4;
    let c = vertex % 4;
    let (i, j) = (k % n[0], k / n[0]);
    let di = if c == 1 || c == 2 { 1 } else { 0 };
    let dj = if c >= 2 { 1 } else { 0 };
    SurfaceVertex {
        uv: [grid.gu[(i + di) as usize], grid.gv[(j + dj) as usize]],
    }
}

/// `surface.tesc`'s `main` for patch `primitive_id`: culled by its box, outer levels
/// from the edge buffer, inner levels from its bound and at least its parallel edges'.
#[must_use]
pub fn control(
    corners: &[SurfaceVertex],
    primitive_id: u32,
    grid: &PatchGrid,
    edge_levels: &[f32],
    u: &SurfaceUniforms,
) -> PatchControl<()> {
    let p = &grid.patches[primitive_id as usize];
    let (lo, hi) = (Vec3::from(p.lo), Vec3::from(p.hi));
    if box_culled(lo, hi, u) {
        return PatchControl {
            outer: [0.0; 4],
            inner: [0.0; 2],
            patch: (),
        };
    }
    let (i, j) = (primitive_id % u.grid[0], primitive_id / u.grid[0]);
    let e = PatchGrid::patch_edges(u.grid, i, j);
    let outer = e.map(|k| edge_levels[k as usize]);
    let wu = corners[1].uv[0] - corners[0].uv[0];
    let wv = corners[3].uv[1] - corners[0].uv[1];
    let [nu, nv] = inner_rows(Vec3::from(p.second), wu, wv, lo, hi, u);
    let iu = level(nu).max(outer[1]).max(outer[3]);
    let iv = level(nv).max(outer[0]).max(outer[2]);
    PatchControl {
        outer,
        inner: [iu, iv],
        patch: (),
    }
}

impl Program for SurfaceProgram<'_> {
    type Input = ();
    type Vertex = SurfaceVertex;
    type Patch = ();

    // Its fragment stage returns a colour for every fragment.
    const DISCARDS: bool = false;
    /// Eye position, normal and colour value ([`super::shading::fragment`]).
    const VARYINGS: usize = 7;

    fn patch_vertices(&self) -> usize {
        4
    }

    fn layout(&self) -> TessLayout {
        LAYOUT
    }

    fn vertex(&self, _input: &(), _instance: u32, v: u32) -> SurfaceVertex {
        vertex(v, self.grid, self.uniforms.grid)
    }

    fn control(&self, vertices: &[SurfaceVertex], primitive_id: u32) -> PatchControl<()> {
        control(
            vertices,
            primitive_id,
            self.grid,
            self.edge_levels,
            &self.uniforms,
        )
    }

    fn evaluate(
        &self,
        vertices: &[SurfaceVertex],
        _patch: &(),
        tess_coord: [f32; 3],
    ) -> (Vec4, Varyings) {
        evaluate::evaluate(vertices, tess_coord, &self.buffers, &self.uniforms)
    }

    #[inline(always)]
    fn fragment(&self, varyings: &Varyings, fragment: &Fragment) -> Option<FragmentOut> {
        Some(shading::fragment(varyings, fragment, &self.uniforms))
    }

    #[inline(always)]
    fn fragment_lanes(
        &self,
        varyings: &VaryingLanes,
        fragments: &FragmentLanes,
        active: Mask,
    ) -> FragmentOutLanes {
        shading::fragment_lanes(varyings, fragments, active, &self.uniforms)
    }
}
