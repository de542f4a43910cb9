//! The surface's overlays (the paper's Fig. 2): element outlines, patch outlines and the
//! triangles' wireframe, drawn over the shaded surface by both paths after it.
//!
//! ```toml
//! [surface]
//! overlay = ["elements", "patches", "triangles"]   # any of the three; default none
//! ```
//!
//! - Element and patch outlines are curves on the surface, prepared here once per view
//!   as line segments between points the f32 evaluation twin
//!   ([`super::evaluate::surface_point`]) puts on the surface, and drawn by the lines
//!   program of [`stages`] (a patch of two vertices per segment) on both paths: only
//!   the camera transform and the rasterizer run on each path's own arithmetic.
//!   Element sides are the knot-cell sides where the element on one side differs from
//!   the other's (or the domain ends); patch outlines are the patch grid's edges.
//! - The wireframe is the surface program drawn a second time in
//!   [`crate::pipeline::PolygonMode::Line`] (`glPolygonMode(GL_FRONT_AND_BACK,
//!   GL_LINE)` on the GPU), so it shows the triangles each path tessellates itself,
//!   with a fragment stage of one colour ([`stages::wire_fragment`]).
//!
//! Sampling: a side piece is cut into as many equal chords as the screen-error bound of
//! [`super::bound`] asks at the surface's tolerance, from the second derivatives and the
//! box of the (at most two) elements it borders; a grid edge takes the level the edge
//! pass gives it, so a green line runs along the very chords the patches' outer rings are
//! made of. Either way a chord stays within `tolerance_px` of the curve on screen.
//!
//! Order: element outlines, patch outlines, then the wireframe. A later overlay's
//! fragment at the depth of an earlier one fails `GL_LESS`, so where a patch side is
//! also an element side it stays black, and the wireframe's outer edges, which are the
//! patch sides' very chords, leave them green.
//!
//! Depth: every overlay is drawn with the depth test `GL_LESS` against the surface
//! through the projection [`depth_biased`], whose clip `z` is moved towards the eye by
//! `bias * w`: NDC depth less `bias` everywhere, the picture's `x` and `y` unchanged. A
//! line on the surface lies at the surface's depth only up to the chord error and the
//! half pixel between a line's fragment and its centre, so `bias` is the NDC depth of
//! [`BIAS_FOOTPRINTS`] pixel footprints along the view ray at the surface's centre.
//! (`glPolygonOffset` would not do: it applies to polygons, not to lines, and its
//! unit is the implementation's.) Lines hidden by a hill stay hidden.
//!
//! Ids: an overlay fragment writes the surface id of the patch it lies on
//! ([`super::SURFACE_IDS`] plus the patch), so picking through a line still finds the
//! surface.

pub mod stages;

use glam::{Mat4, Vec3};

use super::bound::{edge_chords, level};
use super::buffers::{ElementBound, SurfaceBuffers, locate};
use super::evaluate::surface_point;
use super::grid::PatchGrid;
use super::program::{SurfaceBuffersRef, SurfaceUniforms};

pub use stages::{LineVertex, LinesProgram, WireProgram};

/// The overlays a scene asks for.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Overlays {
    /// The LR elements' sides, black.
    pub elements: bool,
    /// The render patches' sides, green.
    pub patches: bool,
    /// The triangles, as a wireframe.
    pub triangles: bool,
}

/// The entries `overlay` accepts, as the error message lists them.
pub const OVERLAY_NAMES: &str = "a list of \"elements\", \"patches\", \"triangles\"";

/// Why a value is not a list of overlays.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum OverlayError {
    /// Not an array.
    #[error("expected {OVERLAY_NAMES}")]
    NotAList,
    /// An entry that is not one of the names (shown as TOML).
    #[error("unknown entry {0}: expected {OVERLAY_NAMES}")]
    Unknown(String),
}

impl Overlays {
    /// The overlays named by `overlay`'s value (the caller names the key and the scene
    /// in its error).
    pub fn parse(value: &toml::Value) -> Result<Overlays, OverlayError> {
        let mut o = Overlays::default();
        for v in value.as_array().ok_or(OverlayError::NotAList)? {
            match v.as_str() {
                Some("elements") => o.elements = true,
                Some("patches") => o.patches = true,
                Some("triangles") => o.triangles = true,
                _ => return Err(OverlayError::Unknown(v.to_string())),
            }
        }
        Ok(o)
    }

    /// None asked for.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        !(self.elements || self.patches || self.triangles)
    }
}

/// Element outlines: black.
pub const ELEMENT_COLOR: [u8; 4] = [0, 0, 0, 255];
/// Patch outlines: the paper's green.
pub const PATCH_COLOR: [u8; 4] = [0, 153, 26, 255];
/// The wireframe: a dark blue-grey that reads on every colour map.
pub const TRIANGLE_COLOR: [u8; 4] = [16, 16, 48, 255];

/// How far the overlays are moved towards the eye, in pixel footprints along the view
/// ray at the surface's centre: above the half pixel a line's fragment may lie beside
/// the line on a slope seen at 45 degrees, and the chord error, with room.
pub const BIAS_FOOTPRINTS: f64 = 2.0;

/// Chords per element side piece at most: a piece is one knot cell long, so this is
/// far beyond what a pixel tolerance asks of any view the grid can draw.
pub const MAX_CHORDS: u32 = 256;

/// A colour given in 8 bits as the fragment stages write it: `k / 255` converts back
/// to `k` exactly on both paths.
#[must_use]
pub fn unorm(c: [u8; 4]) -> [f32; 4] {
    c.map(|k| f32::from(k) / 255.0)
}

/// One overlay of line segments: consecutive vertex pairs, one colour.
#[derive(Clone, Debug, PartialEq)]
pub struct OverlayLines {
    /// Straight-alpha colour in [0, 1].
    pub color: [f32; 4],
    /// Two per segment.
    pub vertices: Vec<LineVertex>,
}

/// A layer's overlays prepared for its view.
#[derive(Clone, Debug, PartialEq)]
pub struct SurfaceOverlay {
    /// The projection every overlay is drawn with ([`depth_biased`]).
    pub proj: Mat4,
    /// The NDC depth bias in it.
    pub bias: f32,
    /// The wireframe's colour, if it is drawn.
    pub triangles: Option<[f32; 4]>,
    /// Element outlines then patch outlines, in drawing order (before the wireframe).
    pub lines: Vec<OverlayLines>,
}

/// `proj` with clip `z` less `bias * w`: NDC depth moved by `-bias`, x and y untouched.
#[must_use]
pub fn depth_biased(proj: Mat4, bias: f32) -> Mat4 {
    let mut m = proj;
    for c in [&mut m.x_axis, &mut m.y_axis, &mut m.z_axis, &mut m.w_axis] {
        c.z -= bias * c.w;
    }
    m
}

/// The NDC depth of [`BIAS_FOOTPRINTS`] pixel footprints along the view ray at eye
/// distance `d`, for any projection whose clip `z` and `w` are affine in eye `z`.
///
/// With `N(d) = (-P22 d + P23) / (-P32 d + P33)` the NDC depth at distance `d`,
/// `N'(d) = (P32 P23 - P22 P33) / w²`, and a pixel is `2 w / (P11 H)` high there.
#[must_use]
pub fn depth_bias(proj: Mat4, height_px: f32, d: f64) -> f32 {
    let p = |c: glam::Vec4, r: usize| f64::from(c[r]);
    let (p22, p23) = (p(proj.z_axis, 2), p(proj.w_axis, 2));
    let (p32, p33) = (p(proj.z_axis, 3), p(proj.w_axis, 3));
    let p11 = p(proj.y_axis, 1);
    let w = (-p32 * d + p33).abs().max(f64::MIN_POSITIVE);
    let slope = (p32 * p23 - p22 * p33).abs() / (w * w);
    let footprint = 2.0 * w / (p11.abs() * f64::from(height_px));
    (BIAS_FOOTPRINTS * footprint * slope) as f32
}

/// The overlays of `b` drawn on `grid` with the uniforms `u` and the edge pass's
/// `edge_levels`; `None` where none is asked for.
#[must_use]
pub fn prepare(
    b: &SurfaceBuffers,
    grid: &PatchGrid,
    u: &SurfaceUniforms,
    edge_levels: &[f32],
    overlays: Overlays,
) -> Option<SurfaceOverlay> {
    if overlays.is_empty() {
        return None;
    }
    let all = b
        .bounds
        .iter()
        .fold(ElementBound::empty(), |acc, e| acc.union(e));
    let centre = glam::DVec3::from(all.lo).lerp(glam::DVec3::from(all.hi), 0.5);
    let view = glam::DMat4::from_cols_array(&u.view.to_cols_array().map(f64::from));
    let near = f64::from(u.w_near);
    let d = (-(view * centre.extend(1.0)).z).max(near);
    let bias = depth_bias(u.proj, u.viewport[1], d);
    let buf = SurfaceBuffersRef::new(b);
    let mut lines = Vec::new();
    if overlays.elements {
        lines.push(OverlayLines {
            color: unorm(ELEMENT_COLOR),
            vertices: element_lines(b, &buf, grid, u),
        });
    }
    if overlays.patches {
        lines.push(OverlayLines {
            color: unorm(PATCH_COLOR),
            vertices: patch_lines(&buf, grid, edge_levels),
        });
    }
    Some(SurfaceOverlay {
        proj: depth_biased(u.proj, bias),
        bias,
        triangles: overlays.triangles.then(|| unorm(TRIANGLE_COLOR)),
        lines,
    })
}

/// The patch of `grid` holding parameter `(u, v)` (the upper one on a grid line).
fn patch_at(grid: &PatchGrid, u: f32, v: f32) -> u32 {
    let (i, j) = (locate(&grid.gu, u), locate(&grid.gv, v));
    (i + grid.n[0] as usize * j) as u32
}

/// The segments of the curve from `a` to `b` in parameter space cut into `n` equal
/// chords, appended to `out`. The parameter that changes is `(1 - t) a + t b`, exact at
/// both ends, as the evaluation stage's; the one that does not keeps its bits (the
/// interpolation of two equal values need not return them).
fn curve(
    buf: &SurfaceBuffersRef<'_>,
    grid: &PatchGrid,
    a: [f32; 2],
    b: [f32; 2],
    n: u32,
    out: &mut Vec<LineVertex>,
) {
    let at = |k: u32| -> ([f32; 2], Vec3) {
        let t = k as f32 / n as f32;
        let mix = |x: f32, y: f32| if x == y { x } else { (1.0 - t) * x + t * y };
        let uv = [mix(a[0], b[0]), mix(a[1], b[1])];
        (uv, surface_point(buf, uv[0], uv[1]).0)
    };
    let mut prev = at(0);
    for k in 1..=n {
        let next = at(k);
        let mid = [0.5 * (prev.0[0] + next.0[0]), 0.5 * (prev.0[1] + next.0[1])];
        let patch = patch_at(grid, mid[0], mid[1]);
        out.push(LineVertex {
            position: prev.1,
            patch,
        });
        out.push(LineVertex {
            position: next.1,
            patch,
        });
        prev = next;
    }
}

/// Every edge of the patch grid, cut as the edge pass's level cuts it.
fn patch_lines(
    buf: &SurfaceBuffersRef<'_>,
    grid: &PatchGrid,
    edge_levels: &[f32],
) -> Vec<LineVertex> {
    let [nu, nv] = grid.n.map(|n| n as usize);
    let (gu, gv) = (&grid.gu, &grid.gv);
    let mut out = Vec::new();
    let chords = |e: usize| level(edge_levels[e]) as u32;
    for (j, &v) in gv.iter().enumerate() {
        for i in 0..nu {
            let e = i + nu * j;
            curve(buf, grid, [gu[i], v], [gu[i + 1], v], chords(e), &mut out);
        }
    }
    let along_u = nu * (nv + 1);
    for j in 0..nv {
        for (i, &u) in gu.iter().enumerate() {
            let e = along_u + i + (nu + 1) * j;
            curve(buf, grid, [u, gv[j]], [u, gv[j + 1]], chords(e), &mut out);
        }
    }
    out
}

/// Chords for a piece of parameter length `len` along a direction whose second
/// derivative the bounds' `second[k]` holds, between the elements `sides`.
fn side_chords(
    b: &SurfaceBuffers,
    sides: [Option<u32>; 2],
    k: usize,
    len: f32,
    u: &SurfaceUniforms,
) -> u32 {
    let e = sides
        .iter()
        .flatten()
        .fold(ElementBound::empty(), |acc, &e| {
            acc.union(&b.bounds[e as usize])
        });
    let v = |a: [f64; 3]| Vec3::new(a[0] as f32, a[1] as f32, a[2] as f32);
    let n = edge_chords(e.second[k] as f32, len, v(e.lo), v(e.hi), u);
    if n.is_nan() {
        return MAX_CHORDS;
    }
    (libm::ceilf(n).max(1.0) as u32).min(MAX_CHORDS)
}

/// Every element side, one knot cell at a time: the cell sides with different elements
/// (or the domain's end) on their two sides.
fn element_lines(
    b: &SurfaceBuffers,
    buf: &SurfaceBuffersRef<'_>,
    grid: &PatchGrid,
    u: &SurfaceUniforms,
) -> Vec<LineVertex> {
    let (ku, kv) = (&b.knots_u, &b.knots_v);
    let (cu, cv) = (ku.len() - 1, kv.len() - 1);
    let cell = |i: usize, j: usize| b.cells[i + cu * j];
    let mut out = Vec::new();
    // Along u, at v = kv[j]: the cells below and above.
    for (j, &v) in kv.iter().enumerate() {
        for i in 0..cu {
            let below = (j > 0).then(|| cell(i, j - 1));
            let above = (j < cv).then(|| cell(i, j));
            if below == above {
                continue;
            }
            let n = side_chords(b, [below, above], 0, ku[i + 1] - ku[i], u);
            curve(buf, grid, [ku[i], v], [ku[i + 1], v], n, &mut out);
        }
    }
    // Along v, at u = ku[i]: the cells left and right.
    for (i, &x) in ku.iter().enumerate() {
        for j in 0..cv {
            let left = (i > 0).then(|| cell(i - 1, j));
            let right = (i < cu).then(|| cell(i, j));
            if left == right {
                continue;
            }
            let n = side_chords(b, [left, right], 2, kv[j + 1] - kv[j], u);
            curve(buf, grid, [x, kv[j]], [x, kv[j + 1]], n, &mut out);
        }
    }
    out
}
