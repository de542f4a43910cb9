//! Glyph placement from the view (section 3.3.1, "Glyph spacing"): where the glyphs
//! stand, how big they are, what they point along and what colour they carry. CPU-side
//! preparation shared by both paths (DESIGN.md): the oracle and `render_glyphs` draw the
//! same [`GlyphLayer`].
//!
//! One world spacing for the whole field cannot follow a perspective view: near the
//! camera a world cell covers many pixels, towards the horizon a fraction of one. So the
//! spacing follows the *local* on-screen scale, through nested lattices over the field:
//!
//! - Level `e` is the square lattice `(x0 + i·s_e, y0 + j·s_e)` anchored at the field's
//!   corner with `s_e = S0 · 2^-e` (`e` may be negative). Every point of level `e` is a
//!   point of level `e + 1`, and `x0 + 2i·(s/2)` is bit for bit `x0 + i·s`.
//! - A point's *own* spacing is that of the coarsest level it belongs to. The point is
//!   shown where its own spacing on screen, `k(p)·s`, exceeds [`SHOW_FRACTION`] × the
//!   goal; `k(p)` is the local scale in pixels per world unit at the point (below). Where
//!   `k` is constant this shows exactly the level whose spacing is closest to the goal
//!   (within `(2/3, 4/3]` goals), and where `k` changes each part of the field shows its
//!   own level: a quadtree of regions.
//! - The local scale: with `s1 >= s2` the singular values of the map from the field plane
//!   to pixels at `p`, `k = s2·sqrt(min(s1/s2, 4))`. It is their geometric mean where the
//!   view is not too oblique, and twice the compressed scale where it is: glyphs seen at
//!   a grazing angle keep at least half the goal along the compressed direction.
//! - The modes differ only in the base spacing `S0`: `PowerOfTwo`, `S0 = W` (the
//!   field's width; the lattices never move, so a glyph whose region keeps its level
//!   stays bit for bit); `WholeFraction`, `S0 = W/n` with `n` the whole number whose
//!   spacing at the reference point is closest to the goal (it snaps when `n` changes);
//!   `Default`, `S0 = goal / k_ref`, exactly the goal at the reference point (it swims).
//!   The reference point is where the ray through the image's centre meets the field
//!   plane, clamped into the field, else the field's centre.
//! - A glyph's size follows the spacing of the finest level shown at its centre (its
//!   region's level, `global_scale × s × SIZE_PER_SPACING`), so it rides on the instance
//!   ([`GlyphInstance::size`]). A coarse point among finer ones takes their size.
//!
//! Which glyphs are placed at all:
//! - only centres inside the field rectangle and in front of the near plane;
//! - only glyphs whose bounding box (the reach of the longest tail and the head, the
//!   head's height) meets the view frustum;
//! - no glyph whose head would be narrower than [`MIN_HEAD_PX`] on screen;
//! - none where dx, dy (or a named dz or z) is not finite (nodata) or the colour value
//!   or the certainty is NaN.
//!
//! With a `z` channel each glyph stands at its height and the scale is that of the
//! horizontal plane through it; the walk's boxes span the channel's range of heights,
//! and with `dz` a glyph's full reach up and down. The glyph box test is taken in the
//! glyph's tilted frame.
//!
//! The walk is a quadtree over the lattice cells: a cell is entered only if its box meets
//! the frustum and the largest local scale at the corners of its part in front of the
//! near plane, times [`PRUNE_MARGIN`], could show its finer points. The cells visited are
//! therefore a small multiple of the glyphs placed, whatever the field's size. Finer
//! levels than [`MAX_DEPTH`] below the root are not made (their indices would no longer
//! be exact in f32).
//!
//! The density: where `k` is locally constant a shown level has its on-screen spacing
//! above 2/3 of the goal along the scale `k`, and the anisotropy clamp keeps each glyph's
//! screen area above that of a square of side 2/3 goal; so the glyphs are at most
//! [`DENSITY_BOUND`] per `goal²` of visible field, borders included (tested).

use glam::{DMat4, DVec4, Mat4, Vec2, Vec3};

use super::params::{ColorSource, GlyphParams, ParamError, RangeSpec, SpacingMode};
use super::program::{Certainty, GlyphInstance, GlyphLayer, GlyphUniforms};
use crate::color::Range;
use crate::field::Field;

/// World size of one glyph unit per world unit of spacing, at global scale 1. The head
/// is 2 units wide (the unit circle), so at 1/4 it covers half the spacing and
/// neighbouring heads never touch.
pub const SIZE_PER_SPACING: f32 = 0.25;

/// More glyphs than this in one layer is an error rather than an allocation that may
/// not end: it takes a goal spacing far below a pixel.
pub const MAX_GLYPHS: usize = 1 << 22;

/// A lattice point is shown where its own spacing on screen exceeds this fraction of the
/// goal: where the scale is constant, the level shown is then the one closest to the goal.
pub const SHOW_FRACTION: f64 = 2.0 / 3.0;

/// No glyph is placed whose head (2 glyph units wide) is narrower than this many pixels
/// at the local scale.
pub const MIN_HEAD_PX: f64 = 1.0;

/// The ratio of the two singular values beyond which the local scale stops following the
/// stretched direction (see the module docs).
pub const MAX_ANISOTROPY: f64 = 4.0;

/// At most this many glyphs are placed per `goal_spacing²` of the field's visible screen
/// area (tested on random views; docs/glyphs.md).
pub const DENSITY_BOUND: f64 = 4.0;

/// The deepest level below the root lattice (whose spacing covers the whole field): its
/// indices stay below 2^24, so every centre is exact and nested levels agree to the bit.
pub const MAX_DEPTH: usize = 23;

/// A cell is entered if its largest corner scale, times this, could show its points.
/// The scale of a plane seen in perspective peaks at a corner of a convex region; the
/// margin covers the clamp and the few cells where it does not.
pub const PRUNE_MARGIN: f64 = 2.0;

/// Why a glyph layer could not be placed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum PlacementError {
    /// A setting outside its domain.
    #[error(transparent)]
    Param(#[from] ParamError),
    /// A setting names a channel the field lacks.
    #[error(
        "{role} channel `{name}` is not in the field (it has dx, dy{})",
        extra.iter().map(|n| format!(", {n}")).collect::<String>()
    )]
    UnknownChannel {
        /// What the channel was asked for: `colour`, `dz`, `z` or `uncertainty`.
        role: &'static str,
        /// The channel asked for.
        name: String,
        /// The field's channels beyond dx and dy, in its order.
        extra: Vec<String>,
    },
    /// A viewport without pixels.
    #[error("viewport {width}x{height}: both must be at least 1")]
    EmptyViewport {
        /// Width given.
        width: u32,
        /// Height given.
        height: u32,
    },
    /// More than [`MAX_GLYPHS`] glyphs would be in view.
    #[error("more than {count} glyphs in view (limit {MAX_GLYPHS}); raise goal_spacing")]
    TooManyGlyphs {
        /// Glyphs placed when the limit was hit.
        count: usize,
    },
}

/// The layer for `field` seen through `view` and `proj` on a `viewport` of pixels.
pub fn place(
    field: &Field,
    params: &GlyphParams,
    view: Mat4,
    proj: Mat4,
    viewport: [u32; 2],
) -> Result<GlyphLayer, PlacementError> {
    params.validate()?;
    let [width, height] = viewport;
    if width == 0 || height == 0 {
        return Err(PlacementError::EmptyViewport { width, height });
    }
    let channel = |role: &'static str, name: &String| {
        field
            .channel(name)
            .ok_or_else(|| PlacementError::UnknownChannel {
                role,
                name: name.clone(),
                extra: field.channels().iter().map(|(n, _)| n.clone()).collect(),
            })
    };
    let color_channel = match &params.color_source {
        ColorSource::Length => None,
        ColorSource::Channel(name) => Some(channel("colour", name)?),
    };
    let dz_channel = params.dz.as_ref().map(|n| channel("dz", n)).transpose()?;
    let z_channel = params.z.as_ref().map(|n| channel("z", n)).transpose()?;
    let certainty_channel = params
        .uncertainty
        .as_ref()
        .map(|u| channel("uncertainty", &u.channel))
        .transpose()?;
    let range = resolve_range(params.range, || match (color_channel, dz_channel) {
        (Some(c), _) => Range::auto(c.iter().copied()),
        (None, None) => Range::auto(
            field
                .dx()
                .iter()
                .zip(field.dy())
                .map(|(&x, &y)| length(x, y)),
        ),
        (None, Some(dz)) => Range::auto(
            field
                .dx()
                .iter()
                .zip(field.dy())
                .zip(dz)
                .map(|((&x, &y), &z)| length3(x, y, z)),
        ),
    });
    let uncertainty = params
        .uncertainty
        .as_ref()
        .zip(certainty_channel)
        .map(|(u, c)| Certainty {
            mode: u.mode,
            range: resolve_range(u.range, || Range::auto(c.iter().copied())),
        });
    // The heights the glyphs stand at: the walk's boxes and scales span them.
    let heights = match z_channel {
        Some(z) => {
            let r = Range::auto(z.iter().copied()).unwrap_or(Range { min: 0.0, max: 0.0 });
            [f64::from(r.min), f64::from(r.max)]
        }
        None => [0.0, 0.0],
    };
    let vp = Vec2::new(width as f32, height as f32);
    let max_length = params.effective_max_length();
    let uniforms = GlyphUniforms {
        view,
        proj,
        viewport: [vp.x, vp.y],
        lod_factor: params.lod_factor,
        point_below: params.point_below,
        max_length,
        range,
        color_map: params.color_map,
        uncertainty,
    };
    let screen = Screen::new(view, proj, vp);
    let [x0, y0, x1, y1] = field.rect();
    let goal = f64::from(params.goal_spacing);
    let k_ref = reference_scale(&screen, field.rect(), 0.5 * (heights[0] + heights[1]));
    let s0 = base_spacing(params, x1 - x0, k_ref);
    let levels = Levels::new(s0, (x1 - x0).max(y1 - y0), params, max_length);
    let spacing = k_ref.map_or(0.0, |k| levels.spacing_at(k, goal));
    let mut walk = Walk {
        field,
        screen: &screen,
        levels: &levels,
        rect: [x0, y0, x1, y1],
        show_px: goal * SHOW_FRACTION,
        length_scale: params.length_scale,
        max_length,
        color_channel,
        dz_channel,
        z_channel,
        certainty_channel,
        heights,
        instances: Vec::new(),
    };
    for (i, j) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
        walk.point(0, i, j)?;
    }
    for (i, j) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
        walk.cell(0, i, j)?;
    }
    Ok(GlyphLayer {
        instances: walk.instances,
        uniforms,
        spacing,
    })
}

/// The field plane seen through the camera: clip coordinates and the local scale, in f64
/// so that the decisions do not hinge on f32 rounding of the derivatives.
struct Screen {
    m: DMat4,
    half: [f64; 2],
}

impl Screen {
    fn new(view: Mat4, proj: Mat4, vp: Vec2) -> Screen {
        Screen {
            m: proj.as_dmat4() * view.as_dmat4(),
            half: [f64::from(vp.x) * 0.5, f64::from(vp.y) * 0.5],
        }
    }

    fn clip(&self, x: f64, y: f64, z: f64) -> DVec4 {
        self.m * DVec4::new(x, y, z, 1.0)
    }

    /// Whether (x, y, z) is on the visible side of the near plane (GL: z >= -w) with a
    /// positive w.
    fn in_front(&self, x: f64, y: f64, z: f64) -> bool {
        let c = self.clip(x, y, z);
        c.w > 0.0 && c.z + c.w >= 0.0
    }

    /// The local scale `k` at (x, y, z) of the horizontal plane through it, in pixels per
    /// world unit, or `None` where the point has no finite image (on or behind the eye
    /// plane).
    fn scale(&self, x: f64, y: f64, z: f64) -> Option<f64> {
        let c = self.clip(x, y, z);
        // NaN (a degenerate matrix) has no image either.
        if c.w.is_nan() || c.w <= 0.0 {
            return None;
        }
        let (cx, cy) = (self.m.x_axis, self.m.y_axis);
        let w2 = c.w * c.w;
        // d(pixel)/d(x) and d(pixel)/d(y) of pixel = half * (clip.xy / clip.w + 1).
        let a = self.half[0] * (cx.x * c.w - c.x * cx.w) / w2;
        let b = self.half[0] * (cy.x * c.w - c.x * cy.w) / w2;
        let d = self.half[1] * (cx.y * c.w - c.y * cx.w) / w2;
        let e = self.half[1] * (cy.y * c.w - c.y * cy.w) / w2;
        let sum = a * a + b * b + d * d + e * e;
        let det = (a * e - b * d).abs();
        let p = (sum + 2.0 * det).max(0.0).sqrt();
        let q = (sum - 2.0 * det).max(0.0).sqrt();
        let (s1, s2) = ((p + q) * 0.5, (p - q) * 0.5);
        let k = if s2 > 0.0 {
            s2 * (s1 / s2).min(MAX_ANISOTROPY).sqrt()
        } else {
            0.0
        };
        k.is_finite().then_some(k)
    }

    /// Whether the box `[x0, x1] × [y0, y1] × [z0, z1]` lies wholly outside one clip
    /// plane.
    fn box_outside(&self, b: [f64; 4], [z0, z1]: [f64; 2]) -> bool {
        let mut all = 63u32;
        for (x, y, z) in [
            (b[0], b[1], z0),
            (b[2], b[1], z0),
            (b[0], b[3], z0),
            (b[2], b[3], z0),
            (b[0], b[1], z1),
            (b[2], b[1], z1),
            (b[0], b[3], z1),
            (b[2], b[3], z1),
        ] {
            all &= outside_mask(self.clip(x, y, z));
        }
        all != 0
    }

    /// The largest local scale at the corners of the part of the rectangle at height `z`
    /// in front of the near plane: `None` if no part is, +inf where a corner has no
    /// finite image.
    fn max_scale(&self, r: [f64; 4], z: f64) -> Option<f64> {
        let near = |x: f64, y: f64| {
            let c = self.clip(x, y, z);
            c.z + c.w
        };
        let corners = [(r[0], r[1]), (r[2], r[1]), (r[2], r[3]), (r[0], r[3])];
        let mut best: Option<f64> = None;
        let mut add = |x: f64, y: f64| {
            let k = self.scale(x, y, z).unwrap_or(f64::INFINITY);
            best = Some(best.map_or(k, |b: f64| b.max(k)));
        };
        // Sutherland-Hodgman against one plane: keep the corners in front, add the
        // crossings of the edges that cross it.
        for n in 0..4 {
            let (ax, ay) = corners[n];
            let (bx, by) = corners[(n + 1) % 4];
            let (fa, fb) = (near(ax, ay), near(bx, by));
            if fa >= 0.0 {
                add(ax, ay);
            }
            if (fa >= 0.0) != (fb >= 0.0) {
                let t = fa / (fa - fb);
                add(ax + (bx - ax) * t, ay + (by - ay) * t);
            }
        }
        best
    }
}

/// The clip planes a clip-space point is outside of, one bit each.
fn outside_mask(c: DVec4) -> u32 {
    u32::from(c.x < -c.w)
        | u32::from(c.x > c.w) << 1
        | u32::from(c.y < -c.w) << 2
        | u32::from(c.y > c.w) << 3
        | u32::from(c.z < -c.w) << 4
        | u32::from(c.z > c.w) << 5
}

/// The local scale at the reference point (see the module docs), where the ray meets the
/// plane at height `z`, if it is in view.
fn reference_scale(screen: &Screen, rect: [f32; 4], z: f64) -> Option<f64> {
    let [x0, y0, x1, y1] = rect.map(f64::from);
    let inv = screen.m.inverse();
    let hit = if inv.is_finite() {
        let a = inv * DVec4::new(0.0, 0.0, -1.0, 1.0);
        let b = inv * DVec4::new(0.0, 0.0, 1.0, 1.0);
        let (a, b) = (a.truncate() / a.w, b.truncate() / b.w);
        let t = (a.z - z) / (a.z - b.z);
        let p = a + (b - a) * t;
        (t.is_finite() && (0.0..=1.0).contains(&t) && p.is_finite())
            .then(|| (p.x.clamp(x0, x1), p.y.clamp(y0, y1)))
    } else {
        None
    };
    let centre = ((x0 + x1) * 0.5, (y0 + y1) * 0.5);
    hit.into_iter()
        .chain([centre])
        .filter(|&(x, y)| screen.in_front(x, y, z))
        .find_map(|(x, y)| screen.scale(x, y, z).filter(|k| *k > 0.0))
}

/// `S0` of the spacing mode (module docs); power-of-two's where there is no reference.
fn base_spacing(params: &GlyphParams, w: f32, k_ref: Option<f64>) -> f32 {
    let goal = f64::from(params.goal_spacing);
    let Some(k) = k_ref else {
        return w;
    };
    let kw = k * f64::from(w);
    match params.spacing_mode {
        SpacingMode::PowerOfTwo => w,
        SpacingMode::Default => {
            let s = (goal / k) as f32;
            if s.is_finite() && s > 0.0 { s } else { w }
        }
        SpacingMode::WholeFraction => {
            let off = |n: f64| (kw / n - goal).abs();
            let lo = (kw / goal).floor().clamp(1.0, 1e12);
            let n = if off(lo + 1.0) < off(lo) {
                lo + 1.0
            } else {
                lo
            };
            let s = w / n as f32;
            if s.is_finite() && s > 0.0 { s } else { w }
        }
    }
}

/// The lattice levels from the root (depth 0, spacing at least the field's extent) down
/// [`MAX_DEPTH`] levels, with each level's glyph size and reach.
struct Levels {
    spacing: Vec<f32>,
    size: Vec<f32>,
    reach: Vec<f64>,
}

impl Levels {
    fn new(s0: f32, extent: f32, params: &GlyphParams, max_length: f32) -> Levels {
        // The coarsest level whose spacing still covers the extent: 2 x 2 root cells
        // then hold the whole field.
        let mut e = 0i32;
        while libm::ldexpf(s0, -e) < extent && e > -200 {
            e -= 1;
        }
        while libm::ldexpf(s0, -(e + 1)) >= extent && e < 200 {
            e += 1;
        }
        let spacing: Vec<f32> = (0..=MAX_DEPTH as i32)
            .map(|d| libm::ldexpf(s0, -(e + d)))
            .collect();
        let size: Vec<f32> = spacing
            .iter()
            .map(|s| params.global_scale * s * SIZE_PER_SPACING)
            .collect();
        // Reach of a glyph from its centre in any direction: the tail (at most
        // max_length units) or the head (1 unit ahead), and the head's half-width.
        let reach = size
            .iter()
            .map(|&z| f64::from(z) * (f64::from(max_length).max(1.0) + 1.0) * 1.01)
            .collect();
        Levels {
            spacing,
            size,
            reach,
        }
    }

    /// The spacing shown where the scale is `k`: the finest level whose spacing on screen
    /// exceeds the show fraction of the goal.
    fn spacing_at(&self, k: f64, goal: f64) -> f32 {
        let show = goal * SHOW_FRACTION;
        let mut s = self.spacing[0];
        for &t in &self.spacing {
            if k * f64::from(t) > show {
                s = t;
            }
        }
        s
    }
}

/// The quadtree walk over the lattice cells, collecting the glyphs.
struct Walk<'a> {
    field: &'a Field,
    screen: &'a Screen,
    levels: &'a Levels,
    rect: [f32; 4],
    show_px: f64,
    length_scale: f32,
    max_length: f32,
    color_channel: Option<&'a [f32]>,
    dz_channel: Option<&'a [f32]>,
    z_channel: Option<&'a [f32]>,
    certainty_channel: Option<&'a [f32]>,
    /// The lowest and highest height a glyph stands at.
    heights: [f64; 2],
    instances: Vec<GlyphInstance>,
}

impl Walk<'_> {
    /// The lattice point (i, j) of depth `d`, if it is shown (module docs). Each point is
    /// tried once, at the coarsest depth it belongs to.
    fn point(&mut self, d: usize, i: u32, j: u32) -> Result<(), PlacementError> {
        let [x0, y0, x1, y1] = self.rect;
        let s = self.levels.spacing[d];
        let x = x0 + i as f32 * s;
        let y = y0 + j as f32 * s;
        if x > x1 || y > y1 {
            return Ok(());
        }
        let z = match self.z_channel {
            Some(c) => self.field.sample(c, x, y),
            None => 0.0,
        };
        if z.is_nan() {
            return Ok(());
        }
        let (xd, yd, zd) = (f64::from(x), f64::from(y), f64::from(z));
        if !self.screen.in_front(xd, yd, zd) {
            return Ok(());
        }
        let Some(k) = self.screen.scale(xd, yd, zd) else {
            return Ok(());
        };
        if k * f64::from(s) <= self.show_px {
            return Ok(());
        }
        // The glyph takes the size of the finest level shown here, not of its own level:
        // a coarse point among finer ones is as dense as they are.
        let mut local = d;
        while local < MAX_DEPTH && k * f64::from(self.levels.spacing[local + 1]) > self.show_px {
            local += 1;
        }
        let size = self.levels.size[local];
        if 2.0 * f64::from(size) * k < MIN_HEAD_PX {
            return Ok(());
        }
        let [dx, dy] = self.field.sample_displacement(x, y);
        let dz = match self.dz_channel {
            Some(c) => self.field.sample(c, x, y),
            None => 0.0,
        };
        if !(dx.is_finite() && dy.is_finite() && dz.is_finite()) {
            return Ok(());
        }
        let dir_and_scale = scaled(dx, dy, dz, self.length_scale);
        if glyph_outside(
            self.screen,
            [xd, yd, zd],
            dir_and_scale,
            size,
            self.max_length,
        ) {
            return Ok(());
        }
        let color_value = match (self.color_channel, self.dz_channel) {
            (Some(c), _) => self.field.sample(c, x, y),
            (None, None) => length(dx, dy),
            (None, Some(_)) => length3(dx, dy, dz),
        };
        let certainty_value = match self.certainty_channel {
            Some(c) => self.field.sample(c, x, y),
            None => 1.0,
        };
        if color_value.is_nan() || certainty_value.is_nan() {
            return Ok(());
        }
        if self.instances.len() == MAX_GLYPHS {
            return Err(PlacementError::TooManyGlyphs { count: MAX_GLYPHS });
        }
        self.instances.push(GlyphInstance {
            center: Vec3::new(x, y, z),
            dir_and_scale,
            color_value,
            certainty_value,
            size,
        });
        Ok(())
    }

    /// The cell (ci, cj) of depth `d`: its finer points, then its four children.
    fn cell(&mut self, d: usize, ci: u32, cj: u32) -> Result<(), PlacementError> {
        if d >= MAX_DEPTH {
            return Ok(());
        }
        let [x0, y0, x1, y1] = self.rect;
        let s = self.levels.spacing[d];
        let (cx, cy) = (x0 + ci as f32 * s, y0 + cj as f32 * s);
        if cx > x1 || cy > y1 {
            return Ok(());
        }
        let b = [
            f64::from(cx),
            f64::from(cy),
            f64::from((cx + s).min(x1)),
            f64::from((cy + s).min(y1)),
        ];
        let r = self.levels.reach[d + 1];
        // A tilted glyph reaches as far up and down as along; a flat one a head's height.
        let h = if self.dz_channel.is_some() {
            r
        } else {
            f64::from(self.levels.size[d + 1])
        };
        let [zlo, zhi] = self.heights;
        if self
            .screen
            .box_outside([b[0] - r, b[1] - r, b[2] + r, b[3] + r], [zlo - h, zhi + h])
        {
            return Ok(());
        }
        let lo = self.screen.max_scale(b, zlo);
        let hi = if zhi > zlo {
            self.screen.max_scale(b, zhi)
        } else {
            None
        };
        let Some(kmax) = lo.into_iter().chain(hi).reduce(f64::max) else {
            return Ok(());
        };
        if kmax * f64::from(self.levels.spacing[d + 1]) * PRUNE_MARGIN <= self.show_px {
            return Ok(());
        }
        let (i, j) = (2 * ci, 2 * cj);
        for (a, c) in [(1, 0), (0, 1), (1, 1)] {
            self.point(d + 1, i + a, j + c)?;
        }
        for (a, c) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
            self.cell(d + 1, i + a, j + c)?;
        }
        Ok(())
    }
}

/// Whether the glyph's box lies wholly outside one clip plane: along its vector from
/// the tail's end to the head's tip, a head's width across and a head's height
/// above and below, in the glyph's own frame (tilted with dz), grown by 1% against
/// rounding. Its direction, tilt and length are the vertex stage's, in f64.
fn glyph_outside(screen: &Screen, c: [f64; 3], d: Vec3, size: f32, max_length: f32) -> bool {
    let (dx, dy, dz) = (f64::from(d.x), f64::from(d.y), f64::from(d.z));
    let m = dx.abs().max(dy.abs()).max(dz.abs());
    let (ux, uy, cos, sin, len) = if m > 0.0 {
        // Over the largest component first, so that a huge vector cannot overflow.
        let (ex, ey, ez) = (dx / m, dy / m, dz / m);
        let h = (ex * ex + ey * ey).sqrt();
        let n = (h * h + ez * ez).sqrt();
        let (ux, uy) = if h > 0.0 {
            (ex / h, ey / h)
        } else {
            (0.0, 1.0)
        };
        (ux, uy, h / n, ez / n, (m * n).min(f64::from(max_length)))
    } else {
        (0.0, 1.0, 1.0, 0.0, 0.0)
    };
    let z = f64::from(size) * 1.01;
    let (back, ahead) = (-len * z, z);
    let mut all = 63u32;
    for a in [back, ahead] {
        for b in [-z, z] {
            for h in [-z, z] {
                // a along the vector, b across it (horizontal), h along local z.
                let px = c[0] + ux * cos * a + uy * b - ux * sin * h;
                let py = c[1] + uy * cos * a - ux * b - uy * sin * h;
                let pz = c[2] + sin * a + cos * h;
                all &= outside_mask(screen.clip(px, py, pz));
            }
        }
    }
    all != 0
}

/// |(x, y)| without overflow: the vector is divided by its largest component first.
/// +inf only if the true length exceeds f32::MAX.
#[must_use]
pub fn length(x: f32, y: f32) -> f32 {
    let m = x.abs().max(y.abs());
    if m == 0.0 || !m.is_finite() {
        return m;
    }
    let (a, b) = (x / m, y / m);
    m * (a * a + b * b).sqrt()
}

/// |(x, y, z)| without overflow, as [`length`].
#[must_use]
pub fn length3(x: f32, y: f32, z: f32) -> f32 {
    let m = x.abs().max(y.abs()).max(z.abs());
    if m == 0.0 || !m.is_finite() {
        return m;
    }
    let (a, b, c) = (x / m, y / m, z / m);
    m * ((a * a + b * b) + c * c).sqrt()
}

/// A colour or certainty range as drawn: a fixed one as given, an `auto` one from
/// `auto`, or [0, 1] where the values have no finite one.
fn resolve_range(spec: RangeSpec, auto: impl FnOnce() -> Option<Range>) -> Range {
    match spec {
        RangeSpec::Fixed { min, max } => Range { min, max },
        RangeSpec::Auto => auto().unwrap_or(Range { min: 0.0, max: 1.0 }),
    }
}

/// (dx, dy, dz) times the length scale. A product that overflows keeps its direction at
/// a magnitude the vertex stage can still normalise (its largest component
/// f32::MAX / 2), where `max_length` then clamps it.
fn scaled(dx: f32, dy: f32, dz: f32, scale: f32) -> Vec3 {
    let v = Vec3::new(dx * scale, dy * scale, dz * scale);
    if v.is_finite() {
        return v;
    }
    let m = dx.abs().max(dy.abs()).max(dz.abs());
    Vec3::new(dx / m, dy / m, dz / m) * (f32::MAX / 2.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::glyph::geometry::{CUBE, PATCH_VERTICES, PATCHES_PER_GLYPH};
    use crate::glyph::program::{GlyphPatch, GlyphVertex};
    use crate::glyph::{evaluate, vertex};
    use crate::pipeline::point_inside;

    /// A small xorshift, so that the cases are the same on every run.
    struct Rng(u64);
    impl Rng {
        fn next(&mut self) -> f32 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            (self.0 >> 40) as f32 / (1u64 << 24) as f32
        }
        fn range(&mut self, lo: f32, hi: f32) -> f32 {
            lo + (hi - lo) * self.next()
        }
    }

    #[test]
    fn the_glyph_box_test_never_drops_a_glyph_with_a_vertex_in_view() {
        let view = Mat4::look_at_rh(Vec3::new(1.0, -9.0, 6.0), Vec3::ZERO, Vec3::Z);
        let proj = Mat4::perspective_rh_gl(50f32.to_radians(), 4.0 / 3.0, 0.5, 100.0);
        let vp = Vec2::new(640.0, 480.0);
        let screen = Screen::new(view, proj, vp);
        let mut rng = Rng(0x2545_f491_4f6c_dd1d);
        let (mut dropped, mut kept) = (0, 0);
        for _ in 0..4000 {
            let max_length = rng.range(0.5, 6.0);
            let uniforms = GlyphUniforms {
                view,
                proj,
                viewport: [vp.x, vp.y],
                lod_factor: 4.0,
                point_below: 0.0,
                max_length,
                range: Range { min: 0.0, max: 1.0 },
                color_map: crate::color::ColorMap::Viridis,
                uncertainty: None,
            };
            let inst = GlyphInstance {
                center: Vec3::new(
                    rng.range(-14.0, 14.0),
                    rng.range(-8.0, 14.0),
                    rng.range(-5.0, 5.0),
                ),
                dir_and_scale: Vec3::new(
                    rng.range(-4.0, 4.0),
                    rng.range(-4.0, 4.0),
                    rng.range(-4.0, 4.0),
                ),
                color_value: 0.5,
                certainty_value: 1.0,
                size: rng.range(0.05, 1.0),
            };
            let c = inst.center.as_dvec3().to_array();
            if !glyph_outside(&screen, c, inst.dir_and_scale, inst.size, max_length) {
                kept += 1;
                continue;
            }
            dropped += 1;
            for part in 0..PATCHES_PER_GLYPH {
                let vs: Vec<GlyphVertex> = (0..PATCH_VERTICES)
                    .map(|k| {
                        let local = Vec3::from(CUBE[part as usize * PATCH_VERTICES + k]);
                        vertex::vertex(local, &inst, &uniforms, 0)
                    })
                    .collect();
                let patch = GlyphPatch::whole(part);
                for a in 0..=8 {
                    for b in 0..=8 {
                        let t = [a as f32 / 8.0, b as f32 / 8.0, 0.0];
                        let (clip, _) = evaluate::evaluate(&vs, &patch, t, &uniforms);
                        assert!(
                            !point_inside(clip),
                            "{inst:?} was dropped but its patch {part} reaches {clip} at {t:?}"
                        );
                    }
                }
            }
        }
        // Both outcomes are exercised.
        assert!(
            dropped > 500 && kept > 500,
            "dropped {dropped}, kept {kept}"
        );
    }
}
