//! The points layer (the paper's Fig. 3): the survey's points drawn against the LR
//! surface fitted to them, each coloured by its error, its height minus the surface's
//! height at its (x, y). It shows where the fit follows the data and where it does not.
//!
//! ```text
//!  [points] table + scene file ──PointsSettings──> read_points (terrain)
//!        + LrSurface + camera ──prepare──> PointsLayer { points, uniforms }
//!                                            │                       │
//!              CPU: pipeline::Draw(PointsProgram)   GPU: gpu::points::draw_points
//! ```
//!
//! The scene keeps `[points]` as data; this module is the one place that reads it, so
//! both paths see the same settings (the mirror rule), and its errors name the scene:
//!
//! ```toml
//! [points]
//! file = "survey.laz"       # XYZ (.xyz/.txt/.csv) or LAS/LAZ, relative to the scene file
//! origin = [0, 0, 0]        # subtracted from the file's coordinates: the surface's frame
//! classes = [2, 9]          # keep only these ASPRS classes (LAS/LAZ); default all
//! size_px = 3               # GL point size in pixels, 1 to 64
//! threshold = 0.0           # draw only points with |error| >= threshold; 0 draws all
//! color_map = "coolwarm"    # default: the diverging map, 0 at its middle
//! range = "auto"            # ± the largest |error|; or 0.5 (± 0.5), or [min, max]
//! opacity = 1.0             # below 1: blended, drawn in file order (see below)
//! ```
//!
//! Preparation, shared by both paths ([`prepare`], [`prepare_cloud`]):
//! - Frames: the surface is a height field (dimension 1) whose parameters (u, v) are
//!   world (x, y). A point's world coordinates are its file coordinates minus `origin`,
//!   computed in f64 as `(cloud origin - origin) + relative` (the cloud's own local frame,
//!   [`crate::terrain::cloud`]), so a survey in UTM coordinates is placed on a surface
//!   fitted in a local frame by naming that frame's origin.
//! - Errors: the surface evaluated in f64 at the world (x, y) by
//!   [`crate::lr::Evaluator`]; error = z - height in f64, then rounded to f32 with the
//!   world position. Points outside the surface's domain are dropped and counted
//!   ([`PointsLayer::dropped`]); if none is left the layer is an error, which is what a
//!   wrong `origin` gives.
//! - The automatic range is symmetric, ± the largest |error| of the points kept (all of
//!   them, not only those above the threshold, so the colours do not change with it).
//!
//! Drawing: one point per patch ([`stages`]), depth test `GL_LESS` with depth writes on
//! both paths. With `opacity` < 1 blending is on (src-alpha, one-minus-src-alpha) and
//! the points are drawn in the file's order: a point drawn later blends over an earlier
//! one in front of which it lies, and one behind an earlier point fails the depth test,
//! so the picture depends on that order, which both paths keep.
//!
//! Ids: the layer's `i`-th point writes `POINT_ID_BASE + i + 1` to the id buffer.
//! Glyph ids are instance + 1 below 2^24, so the two never collide; a picked id maps back
//! through [`PointsLayer::point_of_id`] and [`PointsLayer::source_index`].

pub mod stages;

use std::path::{Path, PathBuf};

use glam::{Mat4, Vec3};
use serde::Deserialize;

pub use stages::{PointVertex, PointsProgram};

use crate::color::{ColorMap, Range};
use crate::lr::{BezierError, Evaluator, LrSurface};
use crate::memo::{self, Memo};
use crate::pipeline::{Draw, State};
use crate::terrain::{CloudError, PointCloud, read_points};

/// The first id of the points layer: its point `i` writes `POINT_ID_BASE + i + 1`.
/// Glyph ids stay below it.
pub const POINT_ID_BASE: u32 = 1 << 24;

/// The most points one layer draws: indices travel to the fragment stage as f32, exact
/// below 2^24, and ids stay below 2^25.
pub const MAX_POINTS: usize = 1 << 24;

/// The largest `size_px`: GL implementations may cap point sizes well below the CPU's
/// 2048, and 64 is within what Mesa and the desktop drivers allow.
pub const MAX_SIZE_PX: f32 = 64.0;

/// The colour range of the layer's errors.
#[derive(Clone, Copy, Debug, Default, PartialEq, Deserialize)]
#[serde(try_from = "RangeRepr")]
pub enum PointsRange {
    /// ± the largest |error| of the points in the surface's domain.
    #[default]
    Auto,
    /// ± the given half-width (finite, >= 0).
    Symmetric(f32),
    /// `[min, max]` (finite, min <= max).
    Fixed {
        /// The error drawn with the colour map's first entry.
        min: f32,
        /// The error drawn with its last entry.
        max: f32,
    },
}

/// The spellings a scene may use for a [`PointsRange`].
#[derive(Deserialize)]
#[serde(untagged)]
enum RangeRepr {
    Name(String),
    Half(f32),
    Pair([f32; 2]),
    Table { min: f32, max: f32 },
}

/// Why a scene's `range` is not a [`PointsRange`].
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum PointsRangeError {
    /// A name other than `auto`.
    #[error("range `{0}`: expected \"auto\", a half-width or [min, max]")]
    UnknownName(String),
    /// A half-width that is negative or not finite.
    #[error("range {0}: expected a finite half-width >= 0")]
    Half(f32),
    /// Bounds that are not finite, or out of order.
    #[error("range [{min}, {max}]: expected finite min <= max")]
    Bounds {
        /// The lower bound given.
        min: f32,
        /// The upper bound given.
        max: f32,
    },
}

impl TryFrom<RangeRepr> for PointsRange {
    type Error = PointsRangeError;

    fn try_from(r: RangeRepr) -> Result<PointsRange, PointsRangeError> {
        match r {
            RangeRepr::Name(n) if n == "auto" => Ok(PointsRange::Auto),
            RangeRepr::Name(n) => Err(PointsRangeError::UnknownName(n)),
            RangeRepr::Half(h) if h.is_finite() && h >= 0.0 => Ok(PointsRange::Symmetric(h)),
            RangeRepr::Half(h) => Err(PointsRangeError::Half(h)),
            RangeRepr::Pair([min, max]) | RangeRepr::Table { min, max } => {
                if min.is_finite() && max.is_finite() && min <= max {
                    Ok(PointsRange::Fixed { min, max })
                } else {
                    Err(PointsRangeError::Bounds { min, max })
                }
            }
        }
    }
}

/// Every setting of the points layer: the scene's `[points]` table verbatim (unknown
/// keys are an error naming them). `file` has no default; every other key's default is
/// on its field.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PointsSettings {
    /// The point file, relative to the scene file's directory.
    pub file: PathBuf,
    /// Subtracted from the file's coordinates to give world coordinates. Default
    /// [0, 0, 0].
    pub origin: [f64; 3],
    /// Keep only these ASPRS classes; default all points.
    pub classes: Option<Vec<u8>>,
    /// Point size in pixels (`gl_PointSize`), 1 to [`MAX_SIZE_PX`]. Default 3.
    pub size_px: f32,
    /// Draw only the points with |error| >= threshold (finite, >= 0). Default 0: all.
    pub threshold: f32,
    /// Default [`ColorMap::Coolwarm`], a diverging map.
    pub color_map: ColorMap,
    /// Default [`PointsRange::Auto`].
    pub range: PointsRange,
    /// Alpha of every point, in [0, 1]; below 1 the layer is blended. Default 1.
    pub opacity: f32,
}

impl Default for PointsSettings {
    fn default() -> PointsSettings {
        PointsSettings {
            file: PathBuf::new(),
            origin: [0.0; 3],
            classes: None,
            size_px: 3.0,
            threshold: 0.0,
            color_map: ColorMap::Coolwarm,
            range: PointsRange::Auto,
            opacity: 1.0,
        }
    }
}

/// A setting outside its domain.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("points setting `{field}` = {value}: expected {expected}")]
pub struct PointsValueError {
    /// The scene-file key.
    pub field: &'static str,
    /// The value given, as written by `{:?}`.
    pub value: String,
    /// What it must be.
    pub expected: &'static str,
}

impl PointsSettings {
    /// Checks every number's domain.
    pub fn validate(&self) -> Result<(), PointsValueError> {
        let bad = |field, value: String, expected| {
            Err(PointsValueError {
                field,
                value,
                expected,
            })
        };
        if !(self.size_px >= 1.0 && self.size_px <= MAX_SIZE_PX) {
            return bad("size_px", self.size_px.to_string(), "a number from 1 to 64");
        }
        if !(self.threshold.is_finite() && self.threshold >= 0.0) {
            return bad(
                "threshold",
                self.threshold.to_string(),
                "a finite number >= 0",
            );
        }
        if !(self.opacity >= 0.0 && self.opacity <= 1.0) {
            return bad("opacity", self.opacity.to_string(), "a number from 0 to 1");
        }
        if !self.origin.iter().all(|c| c.is_finite()) {
            return bad(
                "origin",
                format!("{:?}", self.origin),
                "three finite numbers",
            );
        }
        Ok(())
    }
}

/// What is wrong with the points of a layer, given its settings and the surface.
#[derive(Debug, thiserror::Error)]
pub enum PointsLayerError {
    /// The surface is not a height field.
    #[error("the surface has dimension {dim}; the points layer needs a height field (dimension 1)")]
    NotHeightField {
        /// The surface's dimension.
        dim: usize,
    },
    /// The surface cannot be evaluated.
    #[error("the surface cannot be evaluated: {0}")]
    Surface(#[from] BezierError),
    /// No point lies in the surface's domain.
    #[error(
        "none of the {points} points lies in the surface's domain x {x0}..{x1}, y {y0}..{y1} \
         (their file coordinates minus origin {origin:?}; is `origin` the surface's frame?)",
        x0 = domain[0], x1 = domain[1], y0 = domain[2], y1 = domain[3]
    )]
    OutsideDomain {
        /// The points read.
        points: usize,
        /// The surface's domain, x0, x1, y0, y1.
        domain: [f64; 4],
        /// The origin subtracted.
        origin: [f64; 3],
    },
    /// More points than one layer draws.
    #[error("{points} points in the surface's domain, more than the {MAX_POINTS} one layer draws")]
    TooMany {
        /// The points in the domain.
        points: usize,
    },
}

/// What is wrong with a scene's `[points]` table or with preparing its layer; every
/// variant names the scene file.
#[derive(Debug, thiserror::Error)]
pub enum PointsError {
    /// No `file` key.
    #[error("{scene}: points: missing 'file' (e.g. file = \"survey.laz\")")]
    MissingFile {
        /// The scene file.
        scene: PathBuf,
    },
    /// A key is unknown or of the wrong type.
    #[error("{scene}: points: {source}")]
    Settings {
        /// The scene file.
        scene: PathBuf,
        /// What the parser said.
        source: toml::de::Error,
    },
    /// A value is outside its domain.
    #[error("{scene}: points: {source}")]
    Value {
        /// The scene file.
        scene: PathBuf,
        /// Which value.
        source: PointsValueError,
    },
    /// The point file could not be read (the error names it).
    #[error("{scene}: points: {source}")]
    Cloud {
        /// The scene file.
        scene: PathBuf,
        /// Why.
        source: CloudError,
    },
    /// The points and the surface do not make a layer.
    #[error("{scene}: points: {source}")]
    Layer {
        /// The scene file.
        scene: PathBuf,
        /// Why.
        source: PointsLayerError,
    },
}

/// One point as the vertex stage reads it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PointAttributes {
    /// World position (file coordinates minus the origin), rounded to f32.
    pub position: Vec3,
    /// Height minus the surface's height at (x, y), computed in f64, rounded to f32.
    pub error: f32,
}

/// The uniforms of one draw.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PointsUniforms {
    /// World to eye space.
    pub view: Mat4,
    /// Eye to GL clip space.
    pub proj: Mat4,
    /// Viewport width and height in pixels.
    pub viewport: [f32; 2],
    /// Point size in pixels: `State::point_size` on the CPU, `gl_PointSize` on GL.
    pub size_px: f32,
    /// The colour map the normalised error samples.
    pub color_map: ColorMap,
    /// The errors mapped onto the colour map.
    pub range: Range,
    /// Alpha of every point; below 1 the draw blends.
    pub opacity: f32,
    /// Points with |error| below it are culled.
    pub threshold: f32,
}

/// A points layer ready to draw: what the GPU path uploads and what
/// [`PointsLayer::program`], [`PointsLayer::state`] and [`PointsLayer::draw`] hand to the
/// CPU pipeline.
#[derive(Clone, Debug, PartialEq)]
pub struct PointsLayer {
    /// The points in the surface's domain, in file order (ids follow it).
    pub points: Vec<PointAttributes>,
    /// For each point of the layer, its index in the cloud read (after the class
    /// filter).
    pub source_index: Vec<u32>,
    /// Points of the cloud outside the surface's domain, left out.
    pub dropped: usize,
    /// The draw's uniforms.
    pub uniforms: PointsUniforms,
}

impl PointsLayer {
    /// The program with this layer's uniforms bound.
    #[must_use]
    pub fn program(&self) -> PointsProgram {
        PointsProgram {
            uniforms: self.uniforms,
        }
    }

    /// The fixed-function state both paths draw with: depth test `GL_LESS` with writes,
    /// blending only with opacity below 1, no culling, the point size.
    #[must_use]
    pub fn state(&self) -> State {
        State {
            depth_test: true,
            blend: self.uniforms.opacity < 1.0,
            cull_back: false,
            point_size: self.uniforms.size_px,
            ..State::default()
        }
    }

    /// The draw: one patch of one vertex per point, `glDrawArrays(GL_PATCHES, 0, n)`.
    #[must_use]
    pub fn draw<'a>(&'a self, program: &'a PointsProgram) -> Draw<'a, PointsProgram> {
        Draw {
            program,
            input: &self.points,
            vertices: self.points.len() as u32,
            instances: 1,
        }
    }

    /// Whether point `i` passes the threshold (the control stage's test), or `None` past
    /// the end.
    #[must_use]
    pub fn shown(&self, i: usize) -> Option<bool> {
        let p = self.points.get(i)?;
        let v = stages::vertex(p, i as u32, &self.uniforms);
        Some(stages::control(&[v], &self.uniforms).outer[0] > 0.0)
    }

    /// The layer index of the point that wrote `id`, or `None` for an id that is not one
    /// of this layer's.
    #[must_use]
    pub fn point_of_id(&self, id: u32) -> Option<usize> {
        let i = id.checked_sub(POINT_ID_BASE + 1)? as usize;
        (i < self.points.len()).then_some(i)
    }
}

/// The camera a layer is prepared for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PointsView {
    /// World to eye space.
    pub view: Mat4,
    /// Eye to GL clip space.
    pub proj: Mat4,
    /// Viewport width and height in pixels.
    pub viewport: [u32; 2],
}

impl PointsSettings {
    /// Interprets a `[points]` table; `scene` names the scene file in errors.
    pub fn from_table(table: &toml::Table, scene: &Path) -> Result<PointsSettings, PointsError> {
        let settings: PointsSettings =
            toml::Value::Table(table.clone())
                .try_into()
                .map_err(|source| PointsError::Settings {
                    scene: scene.to_path_buf(),
                    source,
                })?;
        if settings.file.as_os_str().is_empty() {
            return Err(PointsError::MissingFile {
                scene: scene.to_path_buf(),
            });
        }
        settings.validate().map_err(|source| PointsError::Value {
            scene: scene.to_path_buf(),
            source,
        })?;
        Ok(settings)
    }

    /// The point file's path: `file` relative to the scene file's directory.
    #[must_use]
    pub fn resolved_file(&self, scene: &Path) -> PathBuf {
        scene.parent().unwrap_or(Path::new(".")).join(&self.file)
    }
}

/// The points layer of a `[points]` table: the settings read, the file (relative to the
/// scene file `scene`'s directory) read, every point's error against `surface`, and the
/// uniforms for `view`. Errors name the scene file.
pub fn prepare(
    table: &toml::Table,
    scene: &Path,
    surface: &LrSurface,
    view: &PointsView,
) -> Result<PointsLayer, PointsError> {
    prepare_memo(table, scene, (surface, ""), view, &Memo::default())
}

/// [`prepare`], taking the points and their errors from `memo` where an earlier view
/// measured the same file against the same surface; `surface.1` names the surface in
/// the memo's key (its file's [`memo::key`]).
pub fn prepare_memo(
    table: &toml::Table,
    scene: &Path,
    surface: (&LrSurface, &str),
    view: &PointsView,
    memo: &Memo<Measured>,
) -> Result<PointsLayer, PointsError> {
    let settings = PointsSettings::from_table(table, scene)?;
    let file = settings.resolved_file(scene);
    let extra = format!(
        "{:?}\u{0}{:?}\u{0}{}",
        settings.classes, settings.origin, surface.1
    );
    let measured = memo.get_or_try(memo::key(&file, &extra), || {
        let cloud = read_points(&file, settings.classes.as_deref()).map_err(|source| {
            PointsError::Cloud {
                scene: scene.to_path_buf(),
                source,
            }
        })?;
        measure(&settings, &cloud, surface.0).map_err(|source| PointsError::Layer {
            scene: scene.to_path_buf(),
            source,
        })
    })?;
    Ok(styled(&settings, &measured, view))
}

/// The points of a cloud that lie over the surface, with their errors: the part of a
/// layer that depends on the data only, not on the view or the colours.
#[derive(Clone, Debug)]
pub struct Measured {
    /// As [`PointsLayer::points`].
    pub points: Vec<PointAttributes>,
    /// As [`PointsLayer::source_index`].
    pub source_index: Vec<u32>,
    /// As [`PointsLayer::dropped`].
    pub dropped: usize,
}

/// The layer of a cloud already read (`settings.file` and `settings.classes` are not
/// looked at: the cloud is taken as it is).
pub fn prepare_cloud(
    settings: &PointsSettings,
    cloud: &PointCloud,
    surface: &LrSurface,
    view: &PointsView,
) -> Result<PointsLayer, PointsLayerError> {
    Ok(styled(settings, &measure(settings, cloud, surface)?, view))
}

/// Every point of `cloud` over `surface`, in `settings.origin`'s frame, with its error.
fn measure(
    settings: &PointsSettings,
    cloud: &PointCloud,
    surface: &LrSurface,
) -> Result<Measured, PointsLayerError> {
    if surface.dim() != 1 {
        return Err(PointsLayerError::NotHeightField { dim: surface.dim() });
    }
    let eval = Evaluator::new(surface)?;
    let o = cloud.origin();
    let f = settings.origin;
    let shift = [o[0] - f[0], o[1] - f[1], o[2] - f[2]];
    let mut points = Vec::new();
    let mut source_index = Vec::new();
    let mut dropped = 0;
    let mut height = [0.0f64];
    for (i, r) in cloud.relative().iter().enumerate() {
        let w = [shift[0] + r[0], shift[1] + r[1], shift[2] + r[2]];
        if !eval.evaluate_into(w[0], w[1], 0, &mut height) {
            dropped += 1;
            continue;
        }
        points.push(PointAttributes {
            position: Vec3::new(w[0] as f32, w[1] as f32, w[2] as f32),
            error: (w[2] - height[0]) as f32,
        });
        source_index.push(i as u32);
    }
    if points.is_empty() {
        return Err(PointsLayerError::OutsideDomain {
            points: cloud.len(),
            domain: surface.domain(),
            origin: settings.origin,
        });
    }
    if points.len() > MAX_POINTS {
        return Err(PointsLayerError::TooMany {
            points: points.len(),
        });
    }
    Ok(Measured {
        points,
        source_index,
        dropped,
    })
}

/// The layer of measured points, coloured and sized by `settings`, for `view`.
fn styled(settings: &PointsSettings, m: &Measured, view: &PointsView) -> PointsLayer {
    let range = match settings.range {
        PointsRange::Auto => {
            let m = m
                .points
                .iter()
                .map(|p| p.error.abs())
                .filter(|e| e.is_finite())
                .fold(0.0f32, f32::max);
            Range { min: -m, max: m }
        }
        PointsRange::Symmetric(h) => Range { min: -h, max: h },
        PointsRange::Fixed { min, max } => Range { min, max },
    };
    PointsLayer {
        points: m.points.clone(),
        source_index: m.source_index.clone(),
        dropped: m.dropped,
        uniforms: PointsUniforms {
            view: view.view,
            proj: view.proj,
            viewport: view.viewport.map(|v| v as f32),
            size_px: settings.size_px,
            color_map: settings.color_map,
            range,
            opacity: settings.opacity,
            threshold: settings.threshold,
        },
    }
}

/// The scene's points layer against `surface`, for the scene's camera and image size,
/// or `None` where the scene has no `[points]` table.
pub fn prepare_scene(
    scene: &crate::scene::Scene,
    surface: &LrSurface,
) -> Result<Option<PointsLayer>, PointsError> {
    prepare_scene_memo(scene, (surface, ""), &Memo::default())
}

/// [`prepare_scene`] through a memo, as [`prepare_memo`].
pub fn prepare_scene_memo(
    scene: &crate::scene::Scene,
    surface: (&LrSurface, &str),
    memo: &Memo<Measured>,
) -> Result<Option<PointsLayer>, PointsError> {
    let Some(table) = &scene.points else {
        return Ok(None);
    };
    let view = PointsView {
        view: scene.camera.view(),
        proj: scene.camera.projection(scene.aspect()),
        viewport: [scene.image.width, scene.image.height],
    };
    prepare_memo(table, &scene.path, surface, &view, memo).map(Some)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn settings(text: &str) -> Result<PointsSettings, PointsError> {
        let table: toml::Table = toml::from_str(text).unwrap();
        PointsSettings::from_table(&table, Path::new("s.toml"))
    }

    #[test]
    fn defaults_and_every_key() {
        let s = settings("file = \"a.xyz\"").unwrap();
        assert_eq!(
            s,
            PointsSettings {
                file: "a.xyz".into(),
                ..PointsSettings::default()
            }
        );
        let s = settings(
            "file = \"a.laz\"\norigin = [1, 2.5, 3]\nclasses = [2, 9]\nsize_px = 5\n\
             threshold = 0.25\ncolor_map = \"grey\"\nrange = 0.5\nopacity = 0.5",
        )
        .unwrap();
        assert_eq!(s.origin, [1.0, 2.5, 3.0]);
        assert_eq!(s.classes, Some(vec![2, 9]));
        assert_eq!(s.range, PointsRange::Symmetric(0.5));
        assert_eq!(s.color_map, ColorMap::Grey);
        assert_eq!(
            s.resolved_file(Path::new("dir/s.toml")),
            PathBuf::from("dir/a.laz")
        );
        assert_eq!(
            settings("file = \"a\"\nrange = [-1, 2]").unwrap().range,
            PointsRange::Fixed {
                min: -1.0,
                max: 2.0
            }
        );
        assert_eq!(
            settings("file = \"a\"\nrange = \"auto\"").unwrap().range,
            PointsRange::Auto
        );
    }

    #[test]
    fn point_ids_map_back() {
        let layer = PointsLayer {
            points: vec![
                PointAttributes {
                    position: Vec3::ZERO,
                    error: 0.0
                };
                2
            ],
            source_index: vec![0, 1],
            dropped: 0,
            uniforms: PointsUniforms {
                view: Mat4::IDENTITY,
                proj: Mat4::IDENTITY,
                viewport: [1.0; 2],
                size_px: 1.0,
                color_map: ColorMap::Coolwarm,
                range: Range {
                    min: -1.0,
                    max: 1.0,
                },
                opacity: 1.0,
                threshold: 0.0,
            },
        };
        assert_eq!(layer.point_of_id(POINT_ID_BASE + 1), Some(0));
        assert_eq!(layer.point_of_id(POINT_ID_BASE + 2), Some(1));
        assert_eq!(layer.point_of_id(POINT_ID_BASE + 3), None);
        assert_eq!(layer.point_of_id(5), None);
        assert_eq!(layer.shown(1), Some(true));
        assert_eq!(layer.shown(2), None);
    }
}
