//! The scene files of a pipeline's results, written beside the files they draw so that
//! `dunetess render`, `gpu` and `check` take them as they are.
//!
//! - `surface-K`: the fitted surface of epoch K in perspective from the south, coloured
//!   by height, with the survey points more than twice the tolerance off it drawn by
//!   their error (diverging colours, ± 2.5 times the threshold).
//! - `glyphs-K-L`: the displacement from epoch K to L seen from straight above: glyphs
//!   of the `east`/`north` channels, coloured by correlation, standing on the seabed of
//!   epoch K (the fit, in grey by slope: the dunes' lee faces stand out). Their field,
//!   `glyphs-K-L.exr`, is the displacement's with a `z` channel: the DEM's height at
//!   each node, raised by [`glyph_lift`] so that no glyph sinks into the seabed.

use std::fmt::Write as _;

use super::WorkflowError;
use crate::field::{Dem, FieldChannels};
use crate::lr::LrSurface;
use crate::terrain::Georef;

/// Version of the surface scene's layout, part of its stage's key.
pub const SURFACE_VERSION: u32 = 1;
/// Version of the glyph scene's layout, part of its stage's key.
pub const GLYPHS_VERSION: u32 = 2;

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
    out.channels.retain(|(n, _)| n != "z");
    out.channels.push(("z".to_string(), z));
    out
}

/// The median length of the finite `(east, north)` vectors, metres (1 if none).
fn median_length(channels: &FieldChannels) -> f64 {
    let (Some(e), Some(n)) = (channels.channel("east"), channels.channel("north")) else {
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

/// The `glyphs-K-L` scene over `dem` (epoch K's), the field (`glyphs-K-L.exr`, from
/// [`standing_field`]) covering `rect_world`.
pub fn glyph_scene(
    k: usize,
    l: usize,
    dem: &Dem,
    channels: &FieldChannels,
    georef: &Georef,
    rect_world: [f64; 4],
) -> Result<String, WorkflowError> {
    let [ox, oy, _] = georef.origin;
    let [x0, y0, x1, y1] = dem.extent();
    let (lx0, ly0, lx1, ly1) = (x0 - ox, y0 - oy, x1 - ox, y1 - oy);
    let (cx, cy) = (0.5 * (lx0 + lx1), 0.5 * (ly0 + ly1));
    let (w, h) = (lx1 - lx0, ly1 - ly0);
    let height_px = ((f64::from(WIDTH) * h / w).round() as u32).clamp(64, 4096);
    let [r0, r1, r2, r3] = rect_world;
    let rect = [r0 - ox, r1 - oy, r2 - ox, r3 - oy];
    // Tails of about 2.5 head heights for the median vector.
    let length_scale = 2.5 / median_length(channels);
    let top = 0.25 * w;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# The displacement from epoch {k} to {l}: east/north glyphs coloured by correlation,\n\
         # standing on epoch {k}'s seabed (written by dunetess pipeline)\n\n\
         [image]\nwidth = {WIDTH}\nheight = {height_px}\n\n\
         [camera]\nprojection = \"orthographic\"\neye = [{}, {}, {}]\ntarget = [{}, {}, 0.0]\n\
         up = [0.0, 1.0, 0.0]\nheight = {}\nnear = 1.0\nfar = {}\n\n\
         [surface]\nlr = \"fit-{k}.lr\"\ntolerance_px = 1.0\ncolor_by = \"slope\"\n\
         color_map = \"grey\"\n\n\
         [glyphs]\nfield = {{ exr = \"glyphs-{k}-{l}.exr\", rect = [{}, {}, {}, {}], vector = [\"east\", \"north\"] }}\n\
         z = \"z\"\nspacing_mode = \"power_of_two\"\ngoal_spacing = {}\nlength_scale = {}\n\
         color_source = {{ channel = \"correlation\" }}\ncolor_map = \"magma\"\nrange = [0.5, 1.0]",
        f(cx),
        f(cy),
        f(top),
        f(cx),
        f(cy),
        f(h),
        f(top + 2.0 * w),
        f(rect[0]),
        f(rect[1]),
        f(rect[2]),
        f(rect[3]),
        f(GLYPH_GOAL_PX),
        f(length_scale),
    );
    Ok(s)
}
