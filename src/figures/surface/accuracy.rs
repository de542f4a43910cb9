//! How far a drawn surface is from the exact one, on screen, measured pixel by pixel:
//! what the speed-against-accuracy benchmark reports for each tolerance, and what tests
//! hold the program to.
//!
//! The tolerance promises that every drawn point lies within `tolerance_px` pixels of
//! the surface on screen. So the measure starts from what was drawn: at each pixel the
//! surface covers, the point drawn there (the pixel centre at its rendered depth) is
//! compared with the point of the exact surface nearest to it, both projected
//! ([`RayCaster::screen_error`], in f64 with the f64 evaluator: nothing shared with the
//! program but the surface). Pixels within a pixel of the background are left out,
//! because there the rasterizer's coverage, not the tessellation, decides what a pixel
//! shows; so are pixels on the image's border and those whose nearest point falls
//! outside the domain. Unlike `tests/surface_program.rs`, which takes the pixels the
//! exact surface covers from a ray cast, the pixels here are those the drawn picture
//! covers: the measure then needs no ray cast, which at 1920 x 1080 would cost far more
//! than the frame.

use rayon::prelude::*;

use crate::lr::{BezierError, Evaluator, LrSurface};
use crate::raster::Framebuffer;
use crate::scene::Scene;
use crate::surface::SURFACE_IDS;
use crate::surface::grid::MAX_PATCHES;
use crate::surface::raycast::RayCaster;

/// The screen error over one picture.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ScreenError {
    /// Pixels measured.
    pub pixels: usize,
    /// The largest error, pixels.
    pub max_px: f64,
    /// The 99th percentile (nearest rank, [`crate::numeric::percentile`]), pixels.
    pub p99_px: f64,
}

/// Whether `id` is one a surface patch writes.
fn is_surface(id: u32) -> bool {
    (SURFACE_IDS..SURFACE_IDS + MAX_PATCHES as u32).contains(&id)
}

/// The pixels of `fb` that show the surface and whose eight neighbours all do too.
#[must_use]
pub fn interior(fb: &Framebuffer) -> Vec<bool> {
    let (w, h) = (fb.width() as usize, fb.height() as usize);
    let ids = fb.ids();
    (0..w * h)
        .map(|k| {
            let (x, y) = (k % w, k / w);
            x > 0
                && y > 0
                && x + 1 < w
                && y + 1 < h
                && (y - 1..=y + 1).all(|b| (x - 1..=x + 1).all(|a| is_surface(ids[a + w * b])))
        })
        .collect()
}

/// The screen error, in pixels, of every measured pixel of `fb` (the picture of the
/// height field `surface`, evaluated by `eval`, through `scene`'s camera), in pixel
/// order. The same on every run and for any thread count.
#[must_use]
pub fn screen_errors(
    surface: &LrSurface,
    eval: &Evaluator,
    scene: &Scene,
    fb: &Framebuffer,
) -> Vec<f64> {
    let (w, h) = (scene.image.width, scene.image.height);
    let view_proj = scene.camera.projection(scene.aspect()) * scene.camera.view();
    let rc = RayCaster::new(surface, eval, view_proj, [w, h]);
    let inside = interior(fb);
    let depth = fb.depth();
    (0..(w * h) as usize)
        .into_par_iter()
        .filter_map(|k| {
            if !inside[k] {
                return None;
            }
            let (x, y) = ((k as u32 % w) as f64 + 0.5, (k as u32 / w) as f64 + 0.5);
            rc.screen_error(x, y, f64::from(depth[k]))
        })
        .collect()
}

/// The largest and the 99th-percentile error of `errors`; `None` without any.
#[must_use]
pub fn summarize(mut errors: Vec<f64>) -> Option<ScreenError> {
    errors.sort_by(f64::total_cmp);
    let max_px = *errors.last()?;
    let p99_px = crate::numeric::percentile(&errors, 0.99)?;
    Some(ScreenError {
        pixels: errors.len(),
        max_px,
        p99_px,
    })
}

/// [`screen_errors`] of `fb`, summarized; `Ok(None)` where no pixel could be measured.
///
/// # Errors
/// Where `surface` has an element whose support is stale (the evaluator would hold
/// wrong coefficients there).
pub fn measure(
    surface: &LrSurface,
    scene: &Scene,
    fb: &Framebuffer,
) -> Result<Option<ScreenError>, BezierError> {
    let eval = Evaluator::new(surface)?;
    Ok(summarize(screen_errors(surface, &eval, scene, fb)))
}
