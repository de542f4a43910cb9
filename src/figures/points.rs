//! What drawing short glyphs as points costs and saves (`point_below`, the point rule of
//! [`crate::glyph::control`]), measured on a dense overview and drawn beside the LOD
//! chart in `docs/glyphs.md` as `glyphs-point-tradeoff.png`.
//!
//! At each glyph spacing of [`GOAL_SPACINGS`] the scene [`POINT_SCENE`] is drawn by the
//! oracle with the default `point_below` (3 px) and whole (`point_below = 0`), and the
//! two are compared: the triangles the
//! primitive generator emits, the glyphs made points, the glyphs that reach the image at
//! all (their id in at least one pixel), and how far the colour a glyph shows moves: the
//! mean over its pixels (by id) against the same glyph's mean in the whole drawing, over
//! the glyphs both drawings show. At a pixel or two a glyph is a coloured dot either way,
//! so that is what a reader can compare; pixels are counted too (those whose colour
//! differs at all), though at this size nearly every one differs, the dot having moved
//! or changed its shape. Nothing is timed, so the chart is the same bytes on every
//! machine; `dunetess bench` gives the frame times (docs/performance.md).

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use glam::Vec3;

use super::chart::{Series, plot, three_panels};
use super::draw::{ACCENT, GREY, INK};
use super::glyphs::{MARGIN, TEXT, TEXT_LINE};
use super::{FigureError, write_png};
use crate::glyph::control::point;
use crate::glyph::geometry::CUBE;
use crate::glyph::vertex::vertex;
use crate::glyph::{self, GlyphLayer, GlyphLayerError, GlyphParams};
use crate::layers::Layers;
use crate::raster::Framebuffer;
use crate::render;
use crate::scene::Scene;

/// The chart's file name.
pub const CHART_NAME: &str = "glyphs-point-tradeoff.png";

/// The goal spacings measured, px between glyph centres: from 3 px, where every glyph of
/// the scene is a point, to 16 px, where none is.
pub const GOAL_SPACINGS: [f32; 6] = [3.0, 4.0, 6.0, 8.0, 12.0, 16.0];

/// The measurement's scene: `benches/scenes/glyphs-10k.toml`'s view at a quarter of its
/// pixels; the goal spacing is replaced by each of [`GOAL_SPACINGS`].
pub const POINT_SCENE: &str = r#"
[image]
width = 960
height = 540

[camera]
eye = [0.0, -34.0, 58.0]
target = [0.0, 2.0, 0.0]
fov_y = 50.0

[glyphs]
field = { analytic = "dunes", size = [256, 256], rect = [-40.0, -40.0, 40.0, 40.0] }
spacing_mode = "default"
goal_spacing = 2.5
color_source = { channel = "correlation" }
range = [0.2, 1.0]
"#;

/// [`POINT_SCENE`], parsed.
///
/// # Panics
/// Only if the built-in scene text is invalid, which the tests exercise.
#[must_use]
pub fn point_scene() -> Scene {
    Scene::parse(POINT_SCENE, Path::new("<point trade-off scene>"))
        .expect("the built-in point scene parses")
}

/// One drawing of the scene at one spacing and threshold.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PointRow {
    /// The goal spacing, px.
    pub goal_spacing: f32,
    /// The threshold, px (0: every glyph whole).
    pub point_below: f32,
    /// Glyphs placed.
    pub glyphs: usize,
    /// Of those, the glyphs drawn as points.
    pub points: usize,
    /// Triangles the primitive generator emitted.
    pub triangles: u64,
    /// Pixels a glyph covers here or in the whole drawing.
    pub covered: usize,
    /// Of those, the pixels whose colour differs from the whole drawing.
    pub changed: usize,
    /// Glyphs whose id is in at least one pixel.
    pub visible: usize,
    /// Glyphs visible here and in the whole drawing.
    pub compared: usize,
    /// Over those, the mean of the largest channel difference (0-255) between a glyph's
    /// mean colour here and in the whole drawing.
    pub color_error: f64,
}

impl PointRow {
    /// Triangles per glyph placed.
    #[must_use]
    pub fn triangles_per_glyph(&self) -> f64 {
        self.triangles as f64 / self.glyphs.max(1) as f64
    }

    /// Changed pixels as a percentage of the covered ones.
    #[must_use]
    pub fn changed_percent(&self) -> f64 {
        100.0 * self.changed as f64 / self.covered.max(1) as f64
    }

    /// Visible glyphs as a percentage of those placed.
    #[must_use]
    pub fn visible_percent(&self) -> f64 {
        100.0 * self.visible as f64 / self.glyphs.max(1) as f64
    }
}

fn with(scene: &Scene, goal_spacing: f32, point_below: f32) -> Scene {
    let mut s = scene.clone();
    if let Some(g) = s.glyphs.as_mut() {
        g.insert("goal_spacing".into(), f64::from(goal_spacing).into());
        g.insert("point_below".into(), f64::from(point_below).into());
    }
    s
}

/// Glyphs of `layer` its control stage makes points.
fn points_of(layer: &GlyphLayer) -> usize {
    let u = &layer.uniforms;
    layer
        .instances
        .iter()
        .enumerate()
        .filter(|&(i, inst)| point(&vertex(Vec3::from(CUBE[0]), inst, u, i as u32), u).is_some())
        .count()
}

fn draw(scene: &Scene) -> Result<(Option<GlyphLayer>, render::CpuFrame), GlyphLayerError> {
    let layer = glyph::prepare(scene)?;
    let frame = render::render(scene, Layers::glyphs(layer.as_ref()));
    Ok((layer, frame))
}

fn row(
    goal_spacing: f32,
    point_below: f32,
    layer: Option<&GlyphLayer>,
    frame: &render::CpuFrame,
    whole: &Framebuffer,
) -> PointRow {
    let fb = &frame.framebuffer;
    let (mut covered, mut changed) = (0, 0);
    for ((c, id), (wc, wid)) in fb
        .color()
        .iter()
        .zip(fb.ids())
        .zip(whole.color().iter().zip(whole.ids()))
    {
        if *id != 0 || *wid != 0 {
            covered += 1;
            changed += usize::from(c != wc);
        }
    }
    let visible: BTreeSet<u32> = fb.ids().iter().copied().filter(|&i| i != 0).collect();
    let (here, there) = (mean_colors(fb), mean_colors(whole));
    let diffs: Vec<f64> = here
        .iter()
        .filter_map(|(id, c)| {
            let w = there.get(id)?;
            Some((0..3).map(|k| (c[k] - w[k]).abs()).fold(0.0, f64::max))
        })
        .collect();
    PointRow {
        goal_spacing,
        point_below,
        glyphs: layer.map_or(0, |l| l.instances.len()),
        points: layer.map_or(0, points_of),
        triangles: frame.stats.triangles_in,
        covered,
        changed,
        visible: visible.len(),
        compared: diffs.len(),
        color_error: diffs.iter().sum::<f64>() / diffs.len().max(1) as f64,
    }
}

/// Each visible glyph's mean colour (RGB, 0-255), by id.
fn mean_colors(fb: &Framebuffer) -> BTreeMap<u32, [f64; 3]> {
    let mut sums: BTreeMap<u32, ([f64; 3], f64)> = BTreeMap::new();
    for (c, &id) in fb.color().iter().zip(fb.ids()) {
        if id != 0 {
            let e = sums.entry(id).or_insert(([0.0; 3], 0.0));
            for (sum, &v) in e.0.iter_mut().zip(c) {
                *sum += f64::from(v);
            }
            e.1 += 1.0;
        }
    }
    sums.into_iter()
        .map(|(id, (s, n))| (id, [s[0] / n, s[1] / n, s[2] / n]))
        .collect()
}

/// At each spacing of [`GOAL_SPACINGS`], the whole drawing's row and the row at the
/// default `point_below`.
pub fn measure(scene: &Scene) -> Result<Vec<(PointRow, PointRow)>, GlyphLayerError> {
    let point_below = GlyphParams::default().point_below;
    GOAL_SPACINGS
        .iter()
        .map(|&g| {
            let (layer, whole) = draw(&with(scene, g, 0.0))?;
            let w = row(g, 0.0, layer.as_ref(), &whole, &whole.framebuffer);
            let (layer, frame) = draw(&with(scene, g, point_below))?;
            let p = row(g, point_below, layer.as_ref(), &frame, &whole.framebuffer);
            Ok((w, p))
        })
        .collect()
}

/// Measures [`POINT_SCENE`] and draws the chart into `dir`.
pub fn write_point_tradeoff(dir: &Path) -> Result<PathBuf, FigureError> {
    let rows = measure(&point_scene()).map_err(|source| FigureError::Glyphs {
        path: dir.join(CHART_NAME),
        source: Box::new(source),
    })?;
    write_point_chart(dir, &rows)
}

/// Draws `rows` (whole, points) as [`CHART_NAME`] in `dir`: triangles per glyph, the
/// colour moved and the glyphs visible against the goal spacing, the whole drawing's
/// values in grey.
pub fn write_point_chart(
    dir: &Path,
    rows: &[(PointRow, PointRow)],
) -> Result<PathBuf, FigureError> {
    super::create_dir(dir)?;
    let (mut c, layout) = three_panels(dir, CHART_NAME, 3.0)?;
    let xs: Vec<f32> = rows.iter().map(|r| r.0.goal_spacing).collect();
    type Value = fn(&PointRow) -> f64;
    let panels: [(&str, Value); 3] = [
        ("triangles per glyph", PointRow::triangles_per_glyph),
        ("colour moved (mean, of 255)", |r| r.color_error),
        ("glyphs with a pixel (percent)", PointRow::visible_percent),
    ];
    let point_below = rows.first().map_or(0.0, |r| r.1.point_below);
    let heading =
        format!("glyphs shorter than {point_below} px as points (orange) or whole (grey): 960x540");
    c.text(MARGIN, MARGIN, TEXT, &heading, INK);
    for (k, (title, value)) in panels.iter().enumerate() {
        let area = layout.area(k);
        c.text(area.x, layout.top - 2.0 * TEXT_LINE + 4.0, TEXT, title, INK);
        let ys: Vec<f64> = rows.iter().map(|r| value(&r.1)).collect();
        let base: Vec<f64> = rows.iter().map(|r| value(&r.0)).collect();
        plot(
            &mut c,
            area,
            &xs,
            &[
                Series {
                    ys: &base,
                    color: GREY,
                },
                Series {
                    ys: &ys,
                    color: ACCENT,
                },
            ],
            false,
            "goal spacing (px, log scale)",
            false,
        );
    }
    write_png(&c.pixmap, dir, CHART_NAME)
}
