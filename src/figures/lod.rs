//! The glyphs' LOD trade-off (issue 3, section 5), measured on a fixed scene: for each
//! LOD factor, the triangles the primitive generator emits per glyph and the geometric
//! error of the tessellated glyphs on screen; and the CSV file that carries these, with
//! the CPU oracle's frame time, from the benchmark to the chart in `docs/glyphs.md`.
//!
//! The measurement and the chart live apart because a frame time is a property of one
//! machine at one moment: `benches/glyph_lod.rs` takes it, once, and writes
//! [`CSV_NAME`] into `docs/`; [`super::chart`] draws from that file, so `dunetess
//! figures` never times anything and its bytes never drift. The columns the code alone
//! determines (glyphs, triangles, error) are in the CSV as well and a test compares them
//! with [`measure`]: a change to the tessellation that leaves the committed timings
//! describing other work fails until the benchmark is rerun.
//!
//! The error is measured, not estimated. Every side triangle of every glyph (as the
//! glyph figures' `tessellate_glyph` runs the real stages) is sampled on a barycentric
//! grid of step 1/8 (edges and interior); each sample of the flat triangle is compared
//! with the point of the exact surface at the same height and angle (the unit cylinder
//! for the tail, the cone `r = 1 - y` for the head), both projected to the window, and
//! the largest distance in pixels over the whole scene is the error. Caps are flat discs
//! in their own plane, so their points lie on the exact surface; the rim's sag shows up
//! on the side triangles that share it.
//!
//! # The CSV
//!
//! One header line, [`CSV_HEADER`], then one row per LOD factor, in the order of
//! [`LOD_FACTORS`]:
//!
//! | column | meaning |
//! | --- | --- |
//! | `lod_factor` | pixels per tessellated edge |
//! | `glyphs` | glyphs placed |
//! | `triangles` | triangles the primitive generator emitted, over all glyphs |
//! | `max_error_px` | largest screen distance to the exact surface, px (shortest f32 text that reads back to the same bits) |
//! | `frame_ms` | median wall-clock time of one CPU oracle frame (`render::cpu::render`), ms |
//! | `frames` | timed frames the median is taken over |
//! | `threads` | rayon threads the oracle ran on |

use std::fmt::Write as _;
use std::path::Path;

use glam::Vec3;
use rayon::prelude::*;

use super::glyphs::{corners, tessellate_glyph, world_to_window};
use crate::csv_rows::{self, CsvError, Row};
use crate::glyph::evaluate::{bilinear, surface};
use crate::glyph::geometry::{is_cap, is_head};
use crate::glyph::transform::to_world;
use crate::glyph::{self, GlyphLayerError};
use crate::glyph::{GlyphInstance, GlyphLayer, GlyphUniforms};
use crate::layers::Layers;
use crate::render;
use crate::scene::Scene;

/// The LOD factors measured, in pixels per tessellated edge.
pub const LOD_FACTORS: [f32; 7] = [0.5, 1.0, 2.0, 4.0, 8.0, 16.0, 32.0];

/// The scene of the measurement: 640x480, the dune field seen obliquely, a few hundred
/// glyphs.
pub const LOD_SCENE: &str = r#"
[image]
width = 640
height = 480

[camera]
eye = [0.0, -50.0, 42.0]
target = [0.0, 0.0, 0.0]
fov_y = 45.0
near = 1.0
far = 400.0

[glyphs]
field = { analytic = "dunes", size = [96, 96], rect = [-48.0, -48.0, 48.0, 48.0] }
spacing_mode = "default"
goal_spacing = 40.0
"#;

/// The file the benchmark writes into `docs/` and the chart is drawn from.
pub const CSV_NAME: &str = "glyph-lod-tradeoff.csv";

/// The CSV's header line (without its newline).
pub const CSV_HEADER: &str = "lod_factor,glyphs,triangles,max_error_px,frame_ms,frames,threads";

/// [`LOD_SCENE`], parsed.
///
/// # Panics
/// Only if the built-in scene text is invalid, which the tests exercise.
#[must_use]
pub fn lod_scene() -> Scene {
    Scene::parse(LOD_SCENE, Path::new("<lod trade-off scene>"))
        .expect("the built-in LOD scene parses")
}

/// `scene` with its glyph layer's LOD factor replaced by `lod` (unchanged if it has no
/// glyphs).
#[must_use]
pub fn at_lod(scene: &Scene, lod: f32) -> Scene {
    let mut s = scene.clone();
    if let Some(g) = s.glyphs.as_mut() {
        g.insert("lod_factor".into(), f64::from(lod).into());
    }
    s
}

/// What the code determines at one LOD factor: the same on every machine.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LodMeasurement {
    /// Pixels per tessellated edge.
    pub lod_factor: f32,
    /// Glyphs placed.
    pub glyphs: usize,
    /// Triangles emitted by the primitive generator, over all glyphs.
    pub triangles: u64,
    /// Largest screen distance between a tessellated glyph and its exact surface, px.
    pub max_error_px: f32,
}

impl LodMeasurement {
    /// Triangles per glyph placed (0 without glyphs).
    #[must_use]
    pub fn triangles_per_glyph(&self) -> f64 {
        if self.glyphs == 0 {
            0.0
        } else {
            self.triangles as f64 / self.glyphs as f64
        }
    }
}

/// One row of the CSV: the measurement and the benchmark's timing of it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LodRow {
    /// What the code determines at this LOD factor.
    pub measured: LodMeasurement,
    /// Median wall-clock time of one CPU oracle frame, ms.
    pub frame_ms: f64,
    /// Timed frames behind the median.
    pub frames: usize,
    /// Rayon threads the oracle ran on.
    pub threads: usize,
}

/// Measures `scene` at every LOD factor of [`LOD_FACTORS`] (the scene's own LOD factor is
/// replaced; a scene without glyphs gives rows of zeros). Nothing here is timed.
pub fn measure(scene: &Scene) -> Result<Vec<LodMeasurement>, GlyphLayerError> {
    LOD_FACTORS
        .iter()
        .map(|&lod| {
            let s = at_lod(scene, lod);
            let layer = glyph::prepare(&s)?;
            // The pipeline's own count, so that culled and discarded patches count as
            // the GPU would count them.
            let frame = render::render(&s, Layers::glyphs(layer.as_ref()));
            Ok(LodMeasurement {
                lod_factor: lod,
                glyphs: layer.as_ref().map_or(0, |l| l.instances.len()),
                triangles: frame.stats.triangles_in,
                max_error_px: layer.as_ref().map_or(0.0, max_screen_error),
            })
        })
        .collect()
}

/// The barycentric sample grid of step 1/8 over a triangle: corners, edges and interior.
fn samples() -> Vec<(f32, f32, f32)> {
    const N: u32 = 8;
    let mut s = Vec::new();
    for i in 0..=N {
        for j in 0..=N - i {
            let (a, b) = (i as f32 / N as f32, j as f32 / N as f32);
            s.push((a, b, 1.0 - a - b));
        }
    }
    s
}

/// The largest screen distance, in pixels, between a tessellated glyph of `layer` and
/// its exact surface (see the module docs). The maximum does not depend on the order
/// the glyphs are reduced in, so neither does the result on the thread count.
#[must_use]
pub fn max_screen_error(layer: &GlyphLayer) -> f32 {
    let grid = samples();
    layer
        .instances
        .par_iter()
        .enumerate()
        .map(|(i, inst)| glyph_error(inst, i as u32, &layer.uniforms, &grid))
        .reduce(|| 0.0, f32::max)
}

fn glyph_error(
    inst: &GlyphInstance,
    index: u32,
    u: &GlyphUniforms,
    grid: &[(f32, f32, f32)],
) -> f32 {
    let mut worst = 0.0f32;
    for p in tessellate_glyph(inst, index, u, None) {
        if is_cap(p.part) {
            continue;
        }
        let head = is_head(p.part);
        let c = corners(&p);
        let g = &p.verts[0];
        // The evaluation stage's local positions at the generated points.
        let local: Vec<Vec3> = p
            .tess
            .coords
            .iter()
            .map(|t| surface(bilinear(c, t[0], t[1]), t[0], t[1], false, head).0)
            .collect();
        let screen = |q: Vec3| {
            world_to_window(
                u,
                to_world(q, head, g.length, g.size, g.dir, g.tilt, g.center),
            )
        };
        for tri in p.tess.indices.chunks_exact(3) {
            let [a, b, d] = [0, 1, 2].map(|k| local[tri[k] as usize]);
            for &(wa, wb, wd) in grid {
                let s = a * wa + b * wb + d * wd;
                let r = (s.x * s.x + s.z * s.z).sqrt();
                if r.is_nan() || r <= 0.0 {
                    continue;
                }
                let radius = if head { 1.0 - s.y } else { 1.0 };
                let exact = Vec3::new(s.x / r * radius, s.y, s.z / r * radius);
                if let (Some(ps), Some(pe)) = (screen(s), screen(exact)) {
                    worst = worst.max(ps.truncate().distance(pe.truncate()));
                }
            }
        }
    }
    worst
}

/// The rows as the CSV file's text (see the module docs for the columns).
#[must_use]
pub fn to_csv(rows: &[LodRow]) -> String {
    let mut s = format!("{CSV_HEADER}\n");
    for r in rows {
        let m = &r.measured;
        // `{}` of an f32 is the shortest text that parses back to the same bits, which
        // is what lets a test compare the committed error with the code's exactly.
        let _ = writeln!(
            s,
            "{},{},{},{},{:.3},{},{}",
            m.lod_factor, m.glyphs, m.triangles, m.max_error_px, r.frame_ms, r.frames, r.threads
        );
    }
    s
}

/// A row of the CSV as the file holds it, before [`parse_csv`] groups it into a
/// [`LodRow`].
#[derive(serde::Deserialize)]
struct LodRecord {
    lod_factor: f32,
    glyphs: usize,
    triangles: u64,
    max_error_px: f32,
    frame_ms: f64,
    frames: usize,
    threads: usize,
}

impl Row for LodRecord {
    const HEADER: &'static str = CSV_HEADER;
}

/// Reads the CSV written by [`to_csv`], the file `path`; the error names the file, the
/// line and the cell.
pub fn parse_csv(path: &Path, text: &str) -> Result<Vec<LodRow>, CsvError> {
    csv_rows::parse(path, text, |r: LodRecord| {
        Ok(LodRow {
            measured: LodMeasurement {
                lod_factor: r.lod_factor,
                glyphs: r.glyphs,
                triangles: r.triangles,
                max_error_px: r.max_error_px,
            },
            frame_ms: r.frame_ms,
            frames: r.frames,
            threads: r.threads,
        })
    })
}

/// The rows as the markdown table of `docs/glyphs.md`.
#[must_use]
pub fn lod_table_markdown(rows: &[LodRow]) -> String {
    let mut s = String::from(
        "| LOD factor (px) | glyphs | triangles per glyph | max error (px) | CPU frame (ms) |\n\
         | ---: | ---: | ---: | ---: | ---: |\n",
    );
    for r in rows {
        let m = &r.measured;
        let _ = writeln!(
            s,
            "| {} | {} | {:.1} | {:.2} | {:.1} |",
            m.lod_factor,
            m.glyphs,
            m.triangles_per_glyph(),
            m.max_error_px,
            r.frame_ms
        );
    }
    s
}
