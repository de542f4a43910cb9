//! Figures of the LR B-spline surface program for `docs/surface.md`: the paper's Fig. 2
//! (section 3.2) on the golden lidar surface, and the chart of its speed against its
//! accuracy.
//!
//! Fig. 2 is three pictures from one oblique camera, each shaded by the CPU oracle
//! ([`crate::render::render`] with the surface layer prepared for that view):
//!
//! - `surface-fig2-elements.png`: the LR elements outlined in black;
//! - `surface-fig2-patches.png`: the render patches of the view outlined in green, a grid
//!   independent of the elements;
//! - `surface-fig2-triangles.png`: the triangles the program emits at an exaggerated
//!   tolerance ([`FIG2_COARSE_TOLERANCE_PX`]), as a wireframe over the surface they draw.
//!
//! Outlines are curves on the surface, not straight lines between corners: each element
//! side and each patch grid line is evaluated densely with the f64 [`Evaluator`] and
//! projected with the scene's camera. The wireframe is the triangles themselves, from
//! [`crate::surface::mesh::tessellate`], whose vertices are the evaluation stage's clip
//! positions. Both are drawn with the raster module's lines, pixel by pixel, where they
//! are not behind the shaded picture (`Overlay`), so hidden lines stay hidden.
//!
//! The surface comes into the binary with `include_str!` (as the demo's scene does), so
//! the figures need no file beside the binary and draw the same bytes wherever they run.
//!
//! One file per figure, and the pieces they share:
//!
//! - `fig2_elements`, `fig2_patches`, `fig2_triangles`: the three pictures of Fig. 2;
//!   `fig3_points`: the three of Fig. 3 (the surface, with every survey point, with only
//!   the points beyond a threshold);
//! - [`accuracy`]: the screen error of a drawn picture against the exact surface, which
//!   the speed-against-accuracy benchmark and the tests measure;
//! - [`tradeoff`]: that benchmark's tolerances, its CSV file and its table;
//! - [`tradeoff_chart`]: the charts drawn from the CSV files;
//! - this file: the scene, the surface and the overlay drawing.

pub mod accuracy;
mod fig2_elements;
mod fig2_patches;
mod fig2_triangles;
mod fig3_points;
pub mod tradeoff;
pub mod tradeoff_chart;

use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::{DMat4, DVec4, Mat4, Vec4};

use super::draw::{GREY, INK};
use super::glyphs::{MARGIN, TEXT, TEXT_LINE, canvas, paste};
use super::{CanvasSize, FigureError, Render, create_dir};
use crate::color::ColorMap;
use crate::color::RangeSpec;
use crate::layers::Layers;
use crate::lr::{Evaluator, LrSurface};
use crate::raster::{Framebuffer, Line};
use crate::render;
use crate::scene::Scene;
use crate::surface::settings::prepare_layer;
use crate::surface::{ColorBy, SurfaceBuffers, SurfaceLayer, SurfaceParams};

/// The golden lidar surface (a 1 m DEM of 400 x 400 m in Minnesota, heights about 380
/// to 410 m; `golden/manifest.txt` has the command that made it).
pub const LIDAR_LR: &str = include_str!("../../../golden/surfaces/lidar.lr");

/// The tolerance of the right picture: far above a pixel, so that the triangles are
/// large enough to see.
pub const FIG2_COARSE_TOLERANCE_PX: f32 = 24.0;

/// The tolerance of the shaded surface under the outlines: the program's default.
pub const FIG2_TOLERANCE_PX: f32 = 0.5;

/// The camera of Fig. 2: the lidar surface from the south-west, about 30 degrees above
/// the horizon, the whole surface in view.
const FIG2_SCENE: &str = r#"
[image]
width = 800
height = 600
background = [255, 255, 255, 255]

[camera]
eye = [-150.0, -170.0, 680.0]
target = [200.0, 200.0, 388.0]
fov_y = 44.0
near = 50.0
far = 2000.0
"#;

/// Writes Fig. 2's and Fig. 3's three pictures each into `dir` (created if missing) and returns the
/// written paths in a fixed order. The bytes are the same on every run.
///
/// # Panics
/// Only if the embedded surface or scene is invalid, which the tests exercise.
pub fn write_surface_figures(dir: &Path) -> Result<Vec<PathBuf>, FigureError> {
    create_dir(dir)?;
    let figures: [(&str, Render); 6] = [
        ("surface-fig2-elements.png", fig2_elements::render),
        ("surface-fig2-patches.png", fig2_patches::render),
        ("surface-fig2-triangles.png", fig2_triangles::render),
        ("surface-fig3-surface.png", fig3_points::surface),
        ("surface-fig3-points.png", fig3_points::all_points),
        ("surface-fig3-beyond.png", fig3_points::beyond),
    ];
    super::write_each(dir, &figures)
}

/// The lidar surface, its buffers and a scene with Fig. 2's camera.
struct Fig2 {
    surface: LrSurface,
    buffers: Arc<SurfaceBuffers>,
    scene: Scene,
}

/// Reads the embedded surface and scene.
///
/// # Panics
/// If either is invalid: they are compiled in, and the figures test reads them.
fn fig2() -> Fig2 {
    let surface = crate::lr::io::read(LIDAR_LR).expect("the embedded lidar surface reads");
    let buffers = Arc::new(SurfaceBuffers::new(&surface).expect("the lidar surface is drawable"));
    let scene = Scene::parse(FIG2_SCENE, Path::new("<surface figures: fig. 2>"))
        .expect("the built-in Fig. 2 scene parses");
    Fig2 {
        surface,
        buffers,
        scene,
    }
}

impl Fig2 {
    /// The surface layer for the figure's view at `tolerance_px`: grey by height over a
    /// range that keeps the greys light, so black and green lines read on every part.
    fn layer(&self, tolerance_px: f32) -> SurfaceLayer {
        let [lo, hi] = self.buffers.height_range;
        let params = SurfaceParams {
            tolerance_px,
            color_by: ColorBy::Height,
            color_map: ColorMap::Grey,
            range: RangeSpec::Fixed {
                min: lo - 2.0 * (hi - lo),
                max: hi + 0.2 * (hi - lo),
            },
            patches: None,
            overlay: Default::default(),
        };
        prepare_layer(&self.buffers, &params, &self.scene)
    }

    /// The oracle's picture of `layer`.
    fn render(&self, layer: &SurfaceLayer) -> Framebuffer {
        render::render(
            &self.scene,
            Layers {
                surface: Some(layer),
                ..Layers::default()
            },
        )
        .framebuffer
    }

    fn evaluator(&self) -> Evaluator {
        Evaluator::new(&self.surface).expect("the lidar surface's elements are current")
    }
}

/// Parameter steps per outline side: fine enough that a chord stays well under a pixel
/// on the figure (the surface is 400 m across on about 700 pixels).
const OUTLINE_STEP_FRACTION: f64 = 1.0 / 1024.0;

/// Lines drawn over a shaded picture, each pixel only where the line is not behind the
/// surface there. The test is done on the distance along the view direction (eye-space
/// depth), with a slack of a few pixels' footprint at that distance: a line on the exact
/// surface may lie a little behind the tessellated one (within the tolerance on screen,
/// more along a grazing ray), while a hidden line lies behind a whole hill.
struct Overlay {
    /// World to clip, in f64 for points evaluated in f64.
    view_proj: DMat4,
    /// Rows of the projection giving clip z and w from eye z: `[A, B, C, D]` with
    /// `z_clip = A z + B`, `w = C z + D`.
    depth_rows: [f64; 4],
    /// `2 / (P_yy H)`: the height of a pixel per unit of clip w.
    footprint_per_w: f64,
    /// Pixels.
    size: [f64; 2],
}

impl Overlay {
    fn new(proj: Mat4, view_proj: Mat4, size: [u32; 2]) -> Overlay {
        let d = |m: Mat4| DMat4::from_cols_array(&m.to_cols_array().map(f64::from));
        Overlay {
            view_proj: d(view_proj),
            depth_rows: [
                f64::from(proj.z_axis.z),
                f64::from(proj.w_axis.z),
                f64::from(proj.z_axis.w),
                f64::from(proj.w_axis.w),
            ],
            footprint_per_w: 2.0 / (f64::from(proj.y_axis.y) * f64::from(size[1])),
            size: [f64::from(size[0]), f64::from(size[1])],
        }
    }

    fn of_layer(layer: &SurfaceLayer) -> Overlay {
        let u = &layer.uniforms;
        Overlay::new(
            u.proj,
            u.view_proj,
            [u.viewport[0] as u32, u.viewport[1] as u32],
        )
    }

    /// Window position `(x, y, window depth)` of a clip-space point, as the pipeline's
    /// viewport transform computes it; `None` behind the eye.
    fn window(&self, c: DVec4) -> Option<[f64; 3]> {
        if c.w.is_nan() || c.w <= 0.0 {
            return None;
        }
        let (hx, hy) = (self.size[0] * 0.5, self.size[1] * 0.5);
        Some([
            c.x / c.w * hx + hx,
            c.y / c.w * hy + hy,
            c.z / c.w * 0.5 + 0.5,
        ])
    }

    fn world(&self, p: [f64; 3]) -> Option<[f64; 3]> {
        self.window(self.view_proj * DVec4::new(p[0], p[1], p[2], 1.0))
    }

    fn clip(&self, c: Vec4) -> Option<[f64; 3]> {
        self.window(c.as_dvec4())
    }

    /// The distance in front of the eye along the view direction (minus eye-space z)
    /// at window depth `d`, and the height of a pixel there in world units.
    fn depth_and_footprint(&self, d: f64) -> (f64, f64) {
        let [a, b, c, dd] = self.depth_rows;
        let ndc = 2.0 * d - 1.0;
        let z = (b - ndc * dd) / (ndc * c - a);
        (-z, self.footprint_per_w * (c * z + dd).abs())
    }

    /// Draws the polyline `points` (window positions) in `rgba`, where it is at most
    /// `slack_px` pixels' footprint behind the picture's depth; consecutive points
    /// should be close (window depth is interpolated linearly between them, exact for a straight segment).
    fn polyline(&self, fb: &mut Framebuffer, points: &[[f64; 3]], rgba: [f32; 4], slack_px: f64) {
        let rect = fb.rect();
        for w in points.windows(2) {
            let (a, b) = (w[0], w[1]);
            let Some(line) = Line::setup([a[0] as f32, a[1] as f32], [b[0] as f32, b[1] as f32])
            else {
                continue;
            };
            line.rasterize(rect, |x, y, t| {
                let i = fb.index(x, y);
                let d = f64::from(fb.depth()[i]);
                let visible = d >= 1.0 || {
                    // Window depth is affine along a projected segment; distance is not.
                    let d_line = a[2] + (b[2] - a[2]) * f64::from(t);
                    let z_line = self.depth_and_footprint(d_line).0;
                    let (z_fb, footprint) = self.depth_and_footprint(d);
                    z_line <= z_fb + slack_px * footprint
                };
                if visible {
                    fb.put_color(x, y, rgba, false);
                }
            });
        }
    }

    /// The curve of the height field through `eval` from `(u0, v0)` to `(u1, v1)`,
    /// sampled at most `step` apart in parameter, as window positions (points outside
    /// the domain or behind the eye are left out).
    fn curve(&self, eval: &Evaluator, a: [f64; 2], b: [f64; 2], step: f64) -> Vec<[f64; 3]> {
        let len = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt();
        let n = ((len / step).ceil() as usize).max(1);
        let mut out = [0.0f64; 1];
        (0..=n)
            .filter_map(|k| {
                let t = k as f64 / n as f64;
                let (u, v) = (a[0] + (b[0] - a[0]) * t, a[1] + (b[1] - a[1]) * t);
                eval.evaluate_into(u, v, 0, &mut out)
                    .then(|| self.world([u, v, out[0]]))
                    .flatten()
            })
            .collect()
    }
}

/// The outline step of a surface: a fixed fraction of its domain's larger side.
fn outline_step(domain: [f64; 4]) -> f64 {
    (domain[1] - domain[0]).max(domain[3] - domain[2]) * OUTLINE_STEP_FRACTION
}

/// One picture of Fig. 2 on the figure canvas: a title, a subtitle and the framebuffer.
fn panel(fb: &Framebuffer, title: &str, subtitle: &str) -> Result<tiny_skia::Pixmap, CanvasSize> {
    let (w, h) = (fb.width() as f32, fb.height() as f32);
    let top = MARGIN + 2.0 * TEXT_LINE + 4.0;
    let mut c = canvas((w + 2.0 * MARGIN) as u32, (top + h + MARGIN) as u32)?;
    c.text(MARGIN, MARGIN, TEXT, title, INK);
    c.text(MARGIN, MARGIN + TEXT_LINE, TEXT, subtitle, INK);
    paste(&mut c, fb, MARGIN, top);
    c.outline(
        &[
            (MARGIN, top),
            (MARGIN + w, top),
            (MARGIN + w, top + h),
            (MARGIN, top + h),
        ],
        GREY,
        1.0,
    );
    Ok(c.pixmap)
}
