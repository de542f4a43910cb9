//! Tessellation control stage, the twin of `src/gpu/shaders/glyph.tesc` (section 3.3.2,
//! "Tessellation Control Shader", step 3 and Fig. 8).
//!
//! - Head or tail, cap or side, from `gl_PrimitiveID` modulo 10 (the paper's rule; the
//!   modulo makes it hold whether or not a GL restarts primitive ids per instance).
//! - Culling: a patch is dropped (all levels 0) when all its test points lie outside one
//!   and the same clip plane. The paper tests the patch's corners, but the cylinder
//!   bulges past the cube (radius 1 against a half-width of 1/2), so the test points are
//!   the four corners and the four corners with x and z doubled (the square that
//!   circumscribes the unit circle): their hull holds everything the evaluation stage
//!   can put there, the taper included. Testing against one plane at a time keeps a
//!   patch that straddles a frustum corner.
//! - Levels: Cantlay's method (2011) per edge: a sphere whose diameter is the edge's
//!   length, centred on the edge's midpoint, projected; its diameter in pixels over the
//!   LOD factor is the level, clamped to [1, 64]. The edges measured are those of the
//!   doubled square: each becomes a quarter circle of length π/2 ≈ 1.57 against the
//!   square's 2, so the tessellated segments stay within the LOD factor. The midpoint and
//!   length are symmetric in the edge's ends, so the two patches of a shared edge get the
//!   same level: no cracks.
//! - Sides are subdivided around the circumference only (outer levels of the u=0 and
//!   u=1 edges and `inner[1]` are 1); caps take Cantlay levels on all four edges and inner
//!   levels the maxima of the opposite edges, so the rings inside follow the rim.
//! - A sphere centre on or behind the eye plane has no screen size; such an edge takes
//!   the maximum level (the glyph is at the camera; clipping does the rest).
//! - A tail of length 0 is culled (the degenerate rule of [`super::vertex`]).
//! - **Points.** A glyph whose length on screen (from the tail's end to the tip,
//!   measured as Cantlay's sphere on that segment) is under `point_below` pixels is a
//!   point: the head's cap (part 0) alone is kept, at level 1 (two triangles), and the
//!   evaluation stage makes of it a diamond (a square turned by 45°) facing the camera
//!   at the glyph's midpoint. Its half-diagonal is 0.4 times the glyph's screen length
//!   (the area of an arrow whose tail is two head heights long) and never under one
//!   pixel, since every point of the plane lies within one pixel, in the sum of the
//!   axis distances, of a pixel centre: a far glyph still covers a pixel and keeps its
//!   colour and id. A diamond rather than an axis-aligned square, because an
//!   implementation may rasterize axis-aligned rectangles by a path of their own
//!   (llvmpipe does, and there assigns centres on the edges otherwise). The other nine
//!   patches are culled; a point whose midpoint lies outside the frustum is culled too.
//!   At a few pixels an arrow shows its colour more than its direction, and its ten
//!   patches at level 1 are twenty triangles for a handful of pixels.

use glam::{Vec3, Vec4};

use super::geometry::{PATCHES_PER_GLYPH, is_cap, is_head};
use super::program::{GlyphPatch, GlyphUniforms, GlyphVertex};
use super::transform::to_world;
use crate::pipeline::PatchControl;
use crate::stage_math::clip::outside_mask;
use crate::stage_math::transform::mat_vec;

/// The highest level written: GL's guaranteed `GL_MAX_TESS_GEN_LEVEL`.
pub const MAX_LEVEL: f32 = 64.0;

/// Cantlay's sphere-projection level for the world-space edge `a`-`b`.
#[must_use]
// GLSL's min(max(level, 1), 64) at the end; f32::clamp would pass a NaN through.
#[allow(clippy::manual_clamp)]
pub fn cantlay(a: Vec3, b: Vec3, u: &GlyphUniforms) -> f32 {
    let Some(px) = screen_px(a, b, u) else {
        return MAX_LEVEL;
    };
    let level = px / u.lod_factor;
    level.max(1.0).min(MAX_LEVEL)
}

/// The screen diameter in pixels of the sphere on the world-space segment `a`-`b`
/// (its midpoint the centre, its length the diameter), as Cantlay projects it; `None`
/// where the sphere's centre is on or behind the eye plane.
#[must_use]
pub fn screen_px(a: Vec3, b: Vec3, u: &GlyphUniforms) -> Option<f32> {
    let mid = (a + b) * 0.5;
    let e = b - a;
    let diameter = libm::sqrtf((e.x * e.x + e.y * e.y) + e.z * e.z);
    let v0 = mat_vec(&u.view, mid.extend(1.0));
    let v1 = Vec4::new(v0.x + diameter, v0.y, v0.z, v0.w);
    let c0 = mat_vec(&u.proj, v0);
    let c1 = mat_vec(&u.proj, v1);
    if !(c0.w > 0.0 && c1.w > 0.0) {
        return None;
    }
    let sx = (c1.x / c1.w - c0.x / c0.w) * (u.viewport[0] * 0.5);
    let sy = (c1.y / c1.w - c0.y / c0.w) * (u.viewport[1] * 0.5);
    Some(libm::sqrtf(sx * sx + sy * sy))
}

/// The glyph's two ends in the world: the tail's end and the head's tip.
#[must_use]
pub fn ends(g: &GlyphVertex) -> (Vec3, Vec3) {
    let tail = to_world(
        Vec3::new(0.0, -1.0, 0.0),
        false,
        g.length,
        g.size,
        g.dir,
        g.tilt,
        g.center,
    );
    let tip = to_world(
        Vec3::new(0.0, 1.0, 0.0),
        true,
        g.length,
        g.size,
        g.dir,
        g.tilt,
        g.center,
    );
    (tail, tip)
}

/// A glyph drawn as a point: where it is and how large.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Point {
    /// The half-diagonal of its diamond in normalised device coordinates (x, y): 0.4
    /// times the glyph's screen length, at least one pixel.
    pub half: [f32; 2],
    /// The glyph's midpoint in the world, the diamond's centre.
    pub mid: Vec3,
}

/// The point a glyph is drawn as; `None` for a glyph drawn whole (under `point_below`
/// only, and never one whose centre is at or behind the eye plane).
#[must_use]
pub fn point(g: &GlyphVertex, u: &GlyphUniforms) -> Option<Point> {
    if u.point_below > 0.0 {
        let (tail, tip) = ends(g);
        let px = screen_px(tail, tip, u)?;
        if px < u.point_below {
            let r = (px * 0.4).max(1.0);
            return Some(Point {
                half: [r * 2.0 / u.viewport[0], r * 2.0 / u.viewport[1]],
                mid: (tail + tip) * 0.5,
            });
        }
    }
    None
}

/// `glyph.tesc`'s `main` (invocation 0's share) for one patch.
#[must_use]
pub fn control(
    v: &[GlyphVertex],
    primitive_id: u32,
    u: &GlyphUniforms,
) -> PatchControl<GlyphPatch> {
    let part = primitive_id % PATCHES_PER_GLYPH;
    let head = is_head(part);
    let patch = GlyphPatch::whole(primitive_id);
    let culled = PatchControl {
        outer: [0.0; 4],
        inner: [0.0; 2],
        patch,
    };
    let g = &v[0];
    if let Some(p) = point(g, u) {
        let clip = mat_vec(&u.proj, mat_vec(&u.view, p.mid.extend(1.0)));
        if part != 0 || outside_mask(clip) != 0 {
            return culled;
        }
        return PatchControl {
            outer: [1.0; 4],
            inner: [1.0; 2],
            patch: GlyphPatch {
                primitive_id,
                point: p.half,
            },
        };
    }
    if !head && (g.length <= 0.0 || g.length.is_nan()) {
        return culled;
    }
    let world = |p: Vec3| to_world(p, head, g.length, g.size, g.dir, g.tilt, g.center);
    let mut inside = 63u32;
    let mut e = [Vec3::ZERO; 4];
    for k in 0..4 {
        let p = v[k].local;
        let w = world(p);
        e[k] = world(Vec3::new(p.x * 2.0, p.y, p.z * 2.0));
        for q in [w, e[k]] {
            let clip = mat_vec(&u.proj, mat_vec(&u.view, q.extend(1.0)));
            inside &= outside_mask(clip);
        }
    }
    if inside != 0 {
        return culled;
    }
    // Quad edges as GL numbers them: outer[0] u=0 (p0-p3), outer[1] v=0 (p0-p1),
    // outer[2] u=1 (p1-p2), outer[3] v=1 (p3-p2).
    let l1 = cantlay(e[0], e[1], u);
    let l3 = cantlay(e[3], e[2], u);
    if is_cap(part) {
        let l0 = cantlay(e[0], e[3], u);
        let l2 = cantlay(e[1], e[2], u);
        PatchControl {
            outer: [l0, l1, l2, l3],
            inner: [l1.max(l3), l0.max(l2)],
            patch,
        }
    } else {
        // The head's side faces meet at the apex: their v=1 edge collapses to a point
        // once tapered, so subdividing it only makes zero-area triangles.
        let top = if head { 1.0 } else { l3 };
        PatchControl {
            outer: [1.0, l1, 1.0, top],
            inner: [l1.max(top), 1.0],
            patch,
        }
    }
}
