//! The glyph program's stages run by hand, outside [`pipeline::draw`]: the figures need
//! what the pipeline keeps to itself (each patch's levels, its generated points and
//! triangles) to draw wireframes and to measure the tessellation's error, and they
//! project points exactly as the pipeline's viewport transform does so that the
//! wireframes land on the shaded pixels.
//!
//! [`pipeline::draw`]: crate::pipeline::draw

use std::collections::BTreeSet;

use glam::{Vec3, Vec4};

use crate::glyph::evaluate::evaluate;
use crate::glyph::geometry::{CUBE, PATCHES_PER_GLYPH};
use crate::glyph::program::LAYOUT;
use crate::glyph::{GlyphInstance, GlyphPatch, GlyphUniforms, GlyphVertex, control, vertex};
use crate::pipeline::PatchControl;
use crate::stage_math::transform::mat_vec;
use crate::tess::{self, Mode, TessParams, Tessellation};

/// Window position (x, y in pixels, y up; z the window depth) of a clip-space point,
/// as the pipeline's viewport transform computes it; `None` behind the eye.
pub(in crate::figures) fn window(u: &GlyphUniforms, clip: Vec4) -> Option<Vec3> {
    if clip.w.is_nan() || clip.w <= 0.0 {
        return None;
    }
    let inv = 1.0 / clip.w;
    let (hx, hy) = (u.viewport[0] * 0.5, u.viewport[1] * 0.5);
    Some(Vec3::new(
        clip.x * inv * hx + hx,
        clip.y * inv * hy + hy,
        clip.z * inv * 0.5 + 0.5,
    ))
}

/// World point to window, through the layer's camera.
pub(in crate::figures) fn world_to_window(u: &GlyphUniforms, p: Vec3) -> Option<Vec3> {
    window(u, mat_vec(&u.proj, mat_vec(&u.view, p.extend(1.0))))
}

/// One patch of one glyph as the stages leave it: the vertex stage's outputs, the
/// control stage's levels and the primitive generator's points and triangles.
pub(in crate::figures) struct TessPatch {
    pub part: u32,
    pub verts: [GlyphVertex; 4],
    pub control: PatchControl<GlyphPatch>,
    pub tess: Tessellation,
}

/// Runs the vertex and control stages and the primitive generator on the 10 patches of
/// `inst` (instance number `index`), as [`pipeline::draw`](crate::pipeline::draw) does,
/// keeping the patches the control stage did not cull. `levels` replaces the control
/// stage's levels of every live patch (Fig. 7's untessellated steps).
pub(in crate::figures) fn tessellate_glyph(
    inst: &GlyphInstance,
    index: u32,
    u: &GlyphUniforms,
    levels: Option<([f32; 4], [f32; 2])>,
) -> Vec<TessPatch> {
    (0..PATCHES_PER_GLYPH)
        .filter_map(|part| {
            let verts: [GlyphVertex; 4] = std::array::from_fn(|k| {
                vertex::vertex(Vec3::from(CUBE[part as usize * 4 + k]), inst, u, index)
            });
            let mut c = control::control(&verts, part, u);
            if c.outer.iter().all(|&l| l <= 0.0) {
                return None;
            }
            if let Some((outer, inner)) = levels {
                c.outer = outer;
                c.inner = inner;
            }
            let tess = tess::tessellate(
                &TessParams {
                    domain: LAYOUT.domain,
                    spacing: LAYOUT.spacing,
                    order: LAYOUT.order,
                    point_mode: false,
                    outer: c.outer,
                    inner: c.inner,
                },
                Mode::D3d11,
            );
            Some(TessPatch {
                part,
                verts,
                control: c,
                tess,
            })
        })
        .collect()
}

/// The corners of a patch's cube face, in local coordinates.
pub(in crate::figures) fn corners(p: &TessPatch) -> [Vec3; 4] {
    p.verts.map(|v| v.local)
}

/// The distinct triangle edges of a patch, each end mapped through `pos` (a tess
/// coordinate to a window position); edges with an end behind the eye are left out.
pub(super) fn patch_edges(
    p: &TessPatch,
    pos: impl Fn([f32; 3]) -> Option<Vec3>,
) -> Vec<(Vec3, Vec3)> {
    let w: Vec<Option<Vec3>> = p.tess.coords.iter().map(|&c| pos(c)).collect();
    let mut set = BTreeSet::new();
    for t in p.tess.indices.chunks_exact(3) {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            set.insert((a.min(b), a.max(b)));
        }
    }
    set.into_iter()
        .filter_map(|(a, b)| Some((w[a as usize]?, w[b as usize]?)))
        .collect()
}

/// The real evaluation stage's window position at a tess coordinate.
pub(super) fn real_position(p: &TessPatch, u: &GlyphUniforms, c: [f32; 3]) -> Option<Vec3> {
    window(u, evaluate(&p.verts, &p.control.patch, c, u).0)
}
