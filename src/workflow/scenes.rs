//! The scene files of a pipeline's results, written beside the files they draw so that
//! `dunetess render`, `gpu` and `check` take them as they are.
//!
//! - `surface-K`: the fitted surface of epoch K in perspective from the south, coloured
//!   by height, with the survey points more than twice the tolerance off it drawn by
//!   their error (diverging colours, ± 2.5 times the threshold).
//! - `glyphs-K-L`: the displacement from epoch K to L seen from straight above: glyphs
//!   coloured by correlation, standing on the seabed of epoch K (the fit, coloured by
//!   depth in cividis, so the dunes read under the glyphs). A valid node's glyph is its
//!   full vector; an along-crest-unresolved node's is its across-crest component along
//!   its normal, drawn translucent (the `whole` channel, 1 or [`PARTIAL_CERTAINTY`],
//!   drives the glyphs' opacity): it says how far the crest moved, not where along it.
//!   Their field, `glyphs-K-L.exr`, is the displacement's with `z` (the DEM's height at
//!   each node, raised by [`glyph_lift`] so that no glyph sinks into the seabed) and
//!   `shown_east`, `shown_north`, `whole`. The PNG has the colour bar beside the scene.
//! - `rates`: for a time series, the migration rates the same way over epoch 1's
//!   seabed, coloured by speed (m/yr): the full rate, or translucent the across-crest
//!   rate alone.

use std::fmt::Write as _;

use super::WorkflowError;
use crate::field::{Dem, FieldChannels};
use crate::lr::LrSurface;
use crate::terrain::Georef;

/// Version of the surface scene's layout, part of its stage's key.
pub const SURFACE_VERSION: u32 = 1;
/// Version of the glyph scene's layout, part of its stage's key.
pub const GLYPHS_VERSION: u32 = 3;

/// Image width of every result scene, pixels.
pub const WIDTH: u32 = 960;

/// The height range of a DEM's valid cells, in the local frame of `georef`.
fn local_heights(dem: &Dem, georef: &Georef) -> [f64; 2] {
    let (lo, hi) = dem
        .values()
        .iter()
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
            (lo.min(f64::from(v)), hi.max(f64::from(v)))
        });
    if lo.is_finite() {
        [lo - georef.origin[2], hi - georef.origin[2]]
    } else {
        [0.0, 1.0]
    }
}

/// A TOML float (always with a decimal point or an exponent).
fn f(v: f64) -> String {
    format!("{v:?}")
}

/// The `surface-K` scene.
#[must_use]
pub fn surface_scene(
    k: usize,
    surface: &LrSurface,
    georef: &Georef,
    dem: &Dem,
    threshold: f64,
) -> String {
    let [u0, u1, v0, v1] = surface.domain();
    let [z0, z1] = local_heights(dem, georef);
    let (cx, cy, cz) = (0.5 * (u0 + u1), 0.5 * (v0 + v1), 0.5 * (z0 + z1));
    let d = (u1 - u0).max(v1 - v0);
    let [ox, oy, oz] = georef.origin;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# Epoch {k}: the fitted surface, and the survey points more than {threshold} m off it\n\
         # (written by dunetess pipeline)\n\n\
         [image]\nwidth = {WIDTH}\nheight = 600\n\n\
         [camera]\neye = [{}, {}, {}]\ntarget = [{}, {}, {}]\nfov_y = 40.0\nnear = {}\nfar = {}\n\n\
         [surface]\nlr = \"fit-{k}.lr\"\ntolerance_px = 0.5\ncolor_by = \"height\"\n\
         color_map = \"viridis\"\n\n\
         [points]\nfile = \"errors-{k}.xyz\"\norigin = [{}, {}, {}]\nsize_px = 3\n\
         threshold = {}\ncolor_map = \"coolwarm\"\nrange = {}",
        f(cx),
        f(cy - 0.95 * d),
        f(cz + 0.75 * d),
        f(cx),
        f(cy + 0.05 * d),
        f(cz),
        f(0.01 * d),
        f(4.0 * d),
        f(ox),
        f(oy),
        f(oz),
        f(threshold),
        f(2.5 * threshold),
    );
    s
}

/// The goal spacing of the glyph scenes, pixels.
const GLYPH_GOAL_PX: f64 = 28.0;

/// How far above the seabed the glyphs of a scene over `dem` stand: twice the largest head
/// radius the scene's spacing can give. Seen from straight above at `WIDTH` pixels over
/// the DEM's width, a power-of-two level is at most 4/3 of the goal on screen and a
/// glyph unit is a quarter of its spacing, so the head's radius is at most a third of
/// the goal, in metres; the glyph's lowest point then clears the seabed under its centre
/// by a radius.
#[must_use]
pub fn glyph_lift(dem: &Dem) -> f64 {
    let metres_per_px = dem.local_size()[0] / f64::from(WIDTH);
    2.0 * GLYPH_GOAL_PX / 3.0 * metres_per_px
}

/// The displacement's channels with a `z` channel added: at each node, epoch K's seabed
/// (`dem`, bilinear) in the local frame of `georef`, raised by `lift`; NaN where the DEM
/// has none, so no glyph stands there. The nodes cover `rect_world`, rows bottom-up.
#[must_use]
pub fn standing_field(
    channels: &FieldChannels,
    dem: &Dem,
    georef: &Georef,
    rect_world: [f64; 4],
    lift: f64,
) -> FieldChannels {
    let [x0, y0, x1, y1] = rect_world;
    let [ex0, ey0, _, _] = dem.extent();
    let (w, h) = (channels.width, channels.height);
    let (cw, ch) = ((x1 - x0) / w as f64, (y1 - y0) / h as f64);
    let mut z = Vec::with_capacity(w * h);
    for j in 0..h {
        for i in 0..w {
            let x = x0 + (i as f64 + 0.5) * cw;
            let y = y0 + (j as f64 + 0.5) * ch;
            let seabed = dem.sample_local(x - ex0, y - ey0);
            z.push((seabed - georef.origin[2] + lift) as f32);
        }
    }
    let mut out = channels.clone();
    out.channels
        .retain(|(n, _)| !["z", "shown_east", "shown_north", "whole"].contains(&n.as_str()));
    out.channels.push(("z".to_string(), z));
    let [e, n, whole] = shown(channels, ["east", "north"], ["normal", "normal_angle"]);
    out.channels.push(("shown_east".to_string(), e));
    out.channels.push(("shown_north".to_string(), n));
    out.channels.push(("whole".to_string(), whole));
    out
}

/// How much of a vector a partial glyph is drawn with, as its certainty: the
/// uncertainty channel of the glyph scenes runs from this (the across-crest component
/// alone) to 1 (the full vector).
pub const PARTIAL_CERTAINTY: f32 = 0.35;

/// The vector each node's glyph shows, `[east, north, whole]`: the full vector
/// (channels `full`) where it is finite, else the across-crest component along its
/// normal (channels `across`: the signed component and its angle in degrees from
/// east), with `whole` 1 for a full vector and [`PARTIAL_CERTAINTY`] for a component
/// alone; NaN where the node has neither.
fn shown(channels: &FieldChannels, full: [&str; 2], across: [&str; 2]) -> [Vec<f32>; 3] {
    let count = channels.width * channels.height;
    let get = |name: &str| {
        channels
            .channel(name)
            .map_or_else(|| vec![f32::NAN; count], <[f32]>::to_vec)
    };
    let (e, n) = (get(full[0]), get(full[1]));
    let (a, t) = (get(across[0]), get(across[1]));
    let mut out = [
        Vec::with_capacity(count),
        Vec::with_capacity(count),
        Vec::with_capacity(count),
    ];
    for i in 0..count {
        let (v, whole) = if e[i].is_finite() && n[i].is_finite() {
            ([e[i], n[i]], 1.0)
        } else if a[i].is_finite() && t[i].is_finite() {
            let r = f64::from(t[i]).to_radians();
            let a = f64::from(a[i]);
            (
                [(a * libm::cos(r)) as f32, (a * libm::sin(r)) as f32],
                PARTIAL_CERTAINTY,
            )
        } else {
            ([f32::NAN; 2], f32::NAN)
        };
        out[0].push(v[0]);
        out[1].push(v[1]);
        out[2].push(whole);
    }
    out
}

/// The rate map's field: `rate.exr`'s channels with `z` (the glyphs standing on the
/// seabed), `shown_east`/`shown_north`/`whole` as [`standing_field`] gives them (the
/// full rate, else the across-crest rate along its normal) and `speed` (m/yr), the
/// glyphs' colour.
pub fn rate_field(
    channels: &FieldChannels,
    dem: &Dem,
    georef: &Georef,
    rect_world: [f64; 4],
    lift: f64,
) -> FieldChannels {
    let mut out = standing_field(channels, dem, georef, rect_world, lift);
    let [e, n, whole] = shown(
        channels,
        ["rate_east", "rate_north"],
        ["rate_across", "rate_angle"],
    );
    let speed = e.iter().zip(&n).map(|(a, b)| a.hypot(*b)).collect();
    out.channels
        .retain(|(n, _)| !["shown_east", "shown_north", "whole"].contains(&n.as_str()));
    out.channels.push(("shown_east".to_string(), e));
    out.channels.push(("shown_north".to_string(), n));
    out.channels.push(("whole".to_string(), whole));
    out.channels.push(("speed".to_string(), speed));
    // The glyph layer reads a field as `dx` and `dy` first.
    let dx = out
        .channel("shown_east")
        .map(<[f32]>::to_vec)
        .unwrap_or_default();
    let dy = out
        .channel("shown_north")
        .map(<[f32]>::to_vec)
        .unwrap_or_default();
    out.channels.insert(0, ("dy".to_string(), dy));
    out.channels.insert(0, ("dx".to_string(), dx));
    out
}

/// The median length of the finite `(east, north)` vectors, metres (1 if none).
fn median_length(channels: &FieldChannels, names: [&str; 2]) -> f64 {
    let (Some(e), Some(n)) = (channels.channel(names[0]), channels.channel(names[1])) else {
        return 1.0;
    };
    let mut len: Vec<f64> = e
        .iter()
        .zip(n)
        .filter(|(a, b)| a.is_finite() && b.is_finite())
        .map(|(a, b)| f64::from(a.hypot(*b)))
        .collect();
    if len.is_empty() {
        return 1.0;
    }
    crate::numeric::percentile_of(&mut len, 0.5)
        .unwrap_or(1.0)
        .max(1e-3)
}

/// The scene of the displacement from epoch `k` to `l` (see the module docs).
pub fn glyph_scene(
    k: usize,
    l: usize,
    dem: &Dem,
    channels: &FieldChannels,
    georef: &Georef,
    rect_world: [f64; 4],
) -> Result<String, WorkflowError> {
    let look = GlyphLook {
        comment: format!(
            "The displacement from epoch {k} to {l}: glyphs coloured by correlation (the\n\
             # full vector, or translucent the across-crest component alone), standing on\n\
             # epoch {k}'s seabed (written by dunetess pipeline)"
        ),
        field: format!("glyphs-{k}-{l}.exr"),
        // Tails of about 2.5 head heights for the median vector.
        length_scale: 2.5 / median_length(channels, ["east", "north"]),
        color: "correlation".into(),
        color_map: "magma",
        range: "[0.5, 1.0]".into(),
    };
    Ok(glyph_scene_with(k, dem, georef, rect_world, &look))
}

/// The rate map's scene: `rates.exr` as glyphs coloured by speed (m/yr) over epoch 1's
/// seabed.
pub fn rate_scene(
    dem: &Dem,
    rates: &FieldChannels,
    georef: &Georef,
    rect_world: [f64; 4],
) -> String {
    let look = GlyphLook {
        comment: "The migration rates over the time series: glyphs coloured by speed (m/yr;\n\
             # the full rate, or translucent the across-crest rate alone), standing on\n\
             # epoch 1's seabed (written by dunetess pipeline)"
            .into(),
        field: RATE_FIELD.into(),
        length_scale: 2.5 / median_length(rates, ["shown_east", "shown_north"]),
        color: "speed".into(),
        color_map: "viridis",
        range: "\"auto\"".into(),
    };
    glyph_scene_with(1, dem, georef, rect_world, &look)
}

/// The field file of the rate map.
pub const RATE_FIELD: &str = "rates.exr";

/// What sets one glyph scene apart from another.
struct GlyphLook {
    comment: String,
    field: String,
    length_scale: f64,
    color: String,
    color_map: &'static str,
    range: String,
}

fn glyph_scene_with(
    k: usize,
    dem: &Dem,
    georef: &Georef,
    rect_world: [f64; 4],
    look: &GlyphLook,
) -> String {
    let [ox, oy, _] = georef.origin;
    let [x0, y0, x1, y1] = dem.extent();
    let (lx0, ly0, lx1, ly1) = (x0 - ox, y0 - oy, x1 - ox, y1 - oy);
    let (cx, cy) = (0.5 * (lx0 + lx1), 0.5 * (ly0 + ly1));
    let (w, h) = (lx1 - lx0, ly1 - ly0);
    let height_px = ((f64::from(WIDTH) * h / w).round() as u32).clamp(64, 4096);
    let [r0, r1, r2, r3] = rect_world;
    let rect = [r0 - ox, r1 - oy, r2 - ox, r3 - oy];
    let top = 0.25 * w;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# {}\n\n\
         [image]\nwidth = {WIDTH}\nheight = {height_px}\n\n\
         [camera]\nprojection = \"orthographic\"\neye = [{}, {}, {}]\ntarget = [{}, {}, 0.0]\n\
         up = [0.0, 1.0, 0.0]\nheight = {}\nnear = 1.0\nfar = {}\n\n\
         [surface]\nlr = \"fit-{k}.lr\"\ntolerance_px = 1.0\ncolor_by = \"height\"\n\
         color_map = \"cividis\"\n\n\
         [glyphs]\nfield = {{ exr = \"{}\", rect = [{}, {}, {}, {}], vector = [\"shown_east\", \"shown_north\"] }}\n\
         z = \"z\"\nspacing_mode = \"power_of_two\"\ngoal_spacing = {}\nlength_scale = {}\n\
         color_source = {{ channel = \"{}\" }}\ncolor_map = \"{}\"\nrange = {}\n\
         uncertainty = {{ channel = \"whole\", mode = \"opacity\", range = [0.0, 1.0] }}",
        look.comment,
        f(cx),
        f(cy),
        f(top),
        f(cx),
        f(cy),
        f(h),
        f(top + 2.0 * w),
        look.field,
        f(rect[0]),
        f(rect[1]),
        f(rect[2]),
        f(rect[3]),
        f(GLYPH_GOAL_PX),
        f(look.length_scale),
        look.color,
        look.color_map,
        look.range,
    );
    s
}
