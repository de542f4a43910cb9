//! Glyph placement from the view (section 3.3.1, "Glyph spacing"): where the glyphs
//! stand, what they point along and what colour they carry. CPU-side preparation shared
//! by both paths (DESIGN.md): the oracle and `render_glyphs` draw the same
//! [`GlyphLayer`].
//!
//! Centres lie on a square world grid anchored at the field's corner `(x0, y0)`:
//! `(x0 + i*s, y0 + j*s)`. The world spacing `s` follows the goal spacing on screen,
//! measured with the view's scale `k` in pixels per world unit: the larger of the
//! on-screen lengths of the rectangle's two midlines, each over its world length (a
//! midline that reaches behind the camera is shortened about the centre until it does
//! not). Then, with `W` the rectangle's x extent:
//!
//! - `Default`: `s = goal / k`.
//! - `PowerOfTwo`: `s = W / n` with `n = 2^e` the power of two (e >= 0) whose spacing
//!   `k W / n` is closest to the goal. Zooming in by two doubles n, and
//!   `x0 + 2i * (s/2)` is bit-for-bit `x0 + i*s`: every glyph stays and one appears
//!   between each pair.
//! - `WholeFraction`: the same with any whole `n >= 1`.
//!
//! Only grid points whose glyph can reach the view are generated: the view frustum is
//! cut with the planes z = -h, 0, h (h the glyph's half-height) and the bounding box of
//! the cuts, grown by the glyph's reach, bounds the indices. A centre outside the field
//! rectangle, with a non-finite displacement, or with a NaN colour value (nodata in the
//! colour channel) is skipped.

use glam::{Mat4, Vec2, Vec3, Vec4};

use super::params::{ColorSource, GlyphParams, ParamError, RangeSpec, SpacingMode};
use super::program::{GlyphInstance, GlyphLayer, GlyphUniforms};
use crate::color::Range;
use crate::field::Field;

/// World size of one glyph unit per world unit of spacing, at global scale 1. The head
/// is 2 units wide (the unit circle), so at 1/4 it covers half the spacing and
/// neighbouring heads never touch.
pub const SIZE_PER_SPACING: f32 = 0.25;

/// More glyphs than this in one layer is an error rather than an allocation that may
/// not end: it takes a goal spacing far below a pixel, or a grazing view of a huge field.
pub const MAX_GLYPHS: usize = 1 << 22;

/// Why a glyph layer could not be placed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum PlacementError {
    /// A setting outside its domain.
    #[error(transparent)]
    Param(#[from] ParamError),
    /// The colour source names a channel the field lacks.
    #[error(
        "colour channel `{name}` is not in the field (it has dx, dy{})",
        extra.iter().map(|n| format!(", {n}")).collect::<String>()
    )]
    UnknownChannel {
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
    #[error("{count} glyphs in view (limit {MAX_GLYPHS}); raise goal_spacing")]
    TooManyGlyphs {
        /// Glyphs the view would hold.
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
    let color_channel = match &params.color_source {
        ColorSource::Length => None,
        ColorSource::Channel(name) => {
            Some(
                field
                    .channel(name)
                    .ok_or_else(|| PlacementError::UnknownChannel {
                        name: name.clone(),
                        extra: field.channels().iter().map(|(n, _)| n.clone()).collect(),
                    })?,
            )
        }
    };
    let range = match params.range {
        RangeSpec::Fixed { min, max } => Range { min, max },
        RangeSpec::Auto => match color_channel {
            Some(c) => Range::auto(c.iter().copied()),
            None => Range::auto(
                field
                    .dx()
                    .iter()
                    .zip(field.dy())
                    .map(|(&x, &y)| length(x, y)),
            ),
        }
        .unwrap_or(Range { min: 0.0, max: 1.0 }),
    };
    let view_proj = proj * view;
    let vp = Vec2::new(width as f32, height as f32);
    let spacing = pixels_per_unit(field, &view_proj, vp)
        .map(|k| world_spacing(field, params, k))
        .filter(|s| s.is_finite() && *s > 0.0);
    let size = spacing.map_or(0.0, |s| params.global_scale * s * SIZE_PER_SPACING);
    let uniforms = GlyphUniforms {
        view,
        proj,
        viewport: [vp.x, vp.y],
        lod_factor: params.lod_factor,
        size,
        max_length: params.max_length,
        range,
        color_map: params.color_map,
    };
    let mut layer = GlyphLayer {
        instances: Vec::new(),
        uniforms,
        spacing: spacing.unwrap_or(0.0),
    };
    let Some(s) = spacing else {
        return Ok(layer);
    };

    let [x0, y0, x1, y1] = field.rect();
    // Reach of a glyph from its centre: the tail (max_length units), the head (1 unit
    // ahead, 1 unit wide), rounded up.
    let reach = size * (params.max_length + 2.0);
    let Some([bx0, by0, bx1, by1]) = visible_box(&view_proj, size) else {
        return Ok(layer);
    };
    let imax = ((x1 - x0) / s).floor();
    let jmax = ((y1 - y0) / s).floor();
    let range_of = |lo: f32, hi: f32, origin: f32, max: f32| {
        let a = ((lo - reach - origin) / s).floor().max(0.0);
        let b = ((hi + reach - origin) / s).ceil().min(max);
        (a, b)
    };
    let (ia, ib) = range_of(bx0, bx1, x0, imax);
    let (ja, jb) = range_of(by0, by1, y0, jmax);
    if !(ia <= ib && ja <= jb) {
        return Ok(layer);
    }
    let count = (ib - ia + 1.0) as f64 * (jb - ja + 1.0) as f64;
    if count > MAX_GLYPHS as f64 {
        return Err(PlacementError::TooManyGlyphs {
            count: count as usize,
        });
    }
    for j in ja as u32..=jb as u32 {
        let y = y0 + j as f32 * s;
        for i in ia as u32..=ib as u32 {
            let x = x0 + i as f32 * s;
            let [dx, dy] = field.sample_displacement(x, y);
            if !(dx.is_finite() && dy.is_finite()) {
                continue;
            }
            let color_value = match color_channel {
                Some(c) => field.sample(c, x, y),
                None => length(dx, dy),
            };
            if color_value.is_nan() {
                continue;
            }
            layer.instances.push(GlyphInstance {
                center: Vec3::new(x, y, 0.0),
                dir_and_scale: scaled(dx, dy, params.length_scale),
                color_value,
            });
        }
    }
    Ok(layer)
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

/// (dx, dy) times the length scale. A product that overflows keeps its direction at a
/// magnitude the vertex stage can still normalise (its largest component f32::MAX / 2),
/// where `max_length` then clamps it.
fn scaled(dx: f32, dy: f32, scale: f32) -> Vec2 {
    let v = Vec2::new(dx * scale, dy * scale);
    if v.is_finite() {
        return v;
    }
    let m = dx.abs().max(dy.abs());
    Vec2::new(dx / m, dy / m) * (f32::MAX / 2.0)
}

/// Pixels per world unit at the field (see the module docs), or `None` when the field's
/// centre is not in front of the camera.
fn pixels_per_unit(field: &Field, view_proj: &Mat4, vp: Vec2) -> Option<f32> {
    let [x0, y0, x1, y1] = field.rect();
    let c = Vec2::new((x0 + x1) * 0.5, (y0 + y1) * 0.5);
    let half = [
        Vec2::new((x1 - x0) * 0.5, 0.0),
        Vec2::new(0.0, (y1 - y0) * 0.5),
    ];
    let mut best: Option<f32> = None;
    for h in half {
        let mut h = h;
        for _ in 0..32 {
            if let (Some(a), Some(b)) = (screen(view_proj, vp, c - h), screen(view_proj, vp, c + h))
            {
                let k = (b - a).length() / (2.0 * h.length());
                if k.is_finite() {
                    best = Some(best.map_or(k, |b: f32| b.max(k)));
                }
                break;
            }
            h *= 0.5;
        }
    }
    best.filter(|k| *k > 0.0)
}

/// Window position in pixels of world point (p, 0), if it is in front of the camera.
fn screen(view_proj: &Mat4, vp: Vec2, p: Vec2) -> Option<Vec2> {
    let c = *view_proj * Vec4::new(p.x, p.y, 0.0, 1.0);
    if c.w.is_nan() || c.w <= 1e-6 * c.z.abs().max(1e-6) {
        return None;
    }
    let ndc = Vec2::new(c.x / c.w, c.y / c.w);
    Some((ndc * 0.5 + 0.5) * vp)
}

fn world_spacing(field: &Field, params: &GlyphParams, k: f32) -> f32 {
    let [x0, _, x1, _] = field.rect();
    let w = x1 - x0;
    let goal = params.goal_spacing;
    // Intervals across W that would give exactly the goal.
    let ideal = (w * k / goal) as f64;
    let off = |n: f64| (w as f64 * k as f64 / n - goal as f64).abs();
    let n = match params.spacing_mode {
        SpacingMode::Default => return goal / k,
        SpacingMode::PowerOfTwo => {
            let e = ideal.max(1.0).log2().floor().min(40.0);
            let lo = 2f64.powi(e as i32);
            if off(lo * 2.0) < off(lo) {
                lo * 2.0
            } else {
                lo
            }
        }
        SpacingMode::WholeFraction => {
            let lo = ideal.floor().max(1.0);
            if off(lo + 1.0) < off(lo) {
                lo + 1.0
            } else {
                lo
            }
        }
    };
    w / n as f32
}

/// The world box where the view frustum cuts the slab |z| <= h (the planes z = -h, 0, h),
/// or `None` if it misses it.
fn visible_box(view_proj: &Mat4, h: f32) -> Option<[f32; 4]> {
    let inv = view_proj.inverse();
    if !inv.is_finite() {
        return None;
    }
    let corner = |i: usize| {
        let ndc = Vec4::new(
            if i & 1 == 0 { -1.0 } else { 1.0 },
            if i & 2 == 0 { -1.0 } else { 1.0 },
            if i & 4 == 0 { -1.0 } else { 1.0 },
            1.0,
        );
        let p = inv * ndc;
        p.truncate() / p.w
    };
    let c: Vec<Vec3> = (0..8).map(corner).collect();
    let edges = [
        (0, 1),
        (2, 3),
        (4, 5),
        (6, 7),
        (0, 2),
        (1, 3),
        (4, 6),
        (5, 7),
        (0, 4),
        (1, 5),
        (2, 6),
        (3, 7),
    ];
    let mut bb: Option<[f32; 4]> = None;
    let mut add = |p: Vec3| {
        if p.is_finite() {
            let b = bb.get_or_insert([p.x, p.y, p.x, p.y]);
            *b = [b[0].min(p.x), b[1].min(p.y), b[2].max(p.x), b[3].max(p.y)];
        }
    };
    for z in [-h, 0.0, h] {
        for &(a, b) in &edges {
            let (pa, pb) = (c[a], c[b]);
            let (da, db) = (pa.z - z, pb.z - z);
            if da == 0.0 {
                add(pa);
            }
            if (da < 0.0) != (db < 0.0) && db != 0.0 {
                let t = da / (da - db);
                add(pa + (pb - pa) * t);
            }
        }
    }
    // Corners inside the slab count too (a frustum entirely between the planes).
    for p in &c {
        if p.z.abs() <= h {
            add(*p);
        }
    }
    bb
}
