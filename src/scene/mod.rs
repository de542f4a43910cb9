//! The scene file: the single input of both render paths.
//!
//! A scene holds only what a picture needs: the image size and background, a camera, the
//! layers drawn, and the tolerances `dunetess check` holds the GPU path to. Unset fields
//! take documented defaults; unknown fields are an error naming the field.
//!
//! ```toml
//! [image]
//! width = 640
//! height = 480
//! background = [255, 255, 255, 255]
//!
//! [camera]                    # see camera::Camera for every field and its default
//! eye = [0, -12, 14]
//! target = [0, 0, 0]
//!
//! [glyphs]                    # the displacement glyph layer (glyph::GlyphParams)
//! field = { analytic = "vortex", size = [48, 48], rect = [-8, -8, 8, 8] }
//! spacing_mode = "power_of_two"
//! goal_spacing = 32
//!
//! [check]                     # how `dunetess check` holds the GPU path to the oracle
//! threshold = 2
//! [check.tolerance]           # CheckTolerance: stage bounds, then compare::Tolerance
//! level_mismatch_max = 0
//! flip_mean_max = 0.02
//! ```

pub mod camera;

use std::path::{Path, PathBuf};

use serde::Deserialize;

pub use camera::{Camera, CameraError, Projection};

use crate::compare::Tolerance;
use crate::raster::MAX_IMAGE_SIDE;

/// `[image]`.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ImageSettings {
    /// Width in pixels, 1 to [`MAX_IMAGE_SIDE`]; default 640.
    pub width: u32,
    /// Height in pixels, 1 to [`MAX_IMAGE_SIDE`]; default 480.
    pub height: u32,
    /// RGBA8, straight alpha.
    pub background: [u8; 4],
}

impl Default for ImageSettings {
    fn default() -> ImageSettings {
        ImageSettings {
            width: 640,
            height: 480,
            background: [255, 255, 255, 255],
        }
    }
}

/// `[check]`: how `dunetess check` and the tests hold the GPU path to the oracle on this
/// scene. Each scene's file says, beside its numbers, which implementation bounds them.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CheckSettings {
    /// Per-channel difference (out of 255) under which two pixels count as matching in
    /// the threshold and position-tolerant comparisons.
    pub threshold: u8,
    /// The bounds (`[check.tolerance]`); unset bounds are not checked.
    pub tolerance: CheckTolerance,
}

impl Default for CheckSettings {
    fn default() -> CheckSettings {
        CheckSettings {
            threshold: 1,
            tolerance: CheckTolerance::default(),
        }
    }
}

/// `[check.tolerance]`: bounds on the stage outputs, which come first, and on the images,
/// which then bound only rasterization and shading. One table, as a scene's author reads
/// it; the image keys are [`Tolerance`]'s.
#[derive(Clone, Copy, Debug, Default, PartialEq, Deserialize)]
#[serde(try_from = "toml::Table")]
pub struct CheckTolerance {
    /// Bounds on what the program's stages emit.
    pub stages: StageTolerance,
    /// Bounds on the pictures.
    pub images: Tolerance,
}

/// Bounds on the stage-by-stage comparison of the GPU path with the CPU twins.
#[derive(Clone, Copy, Debug, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct StageTolerance {
    /// Largest accepted count of patches whose control-stage levels (or culling) differ
    /// in any bit.
    pub level_mismatch_max: Option<usize>,
    /// Largest accepted difference, in ULPs, of any component of a clip-space position
    /// the evaluation stage emits.
    pub position_ulp_max: Option<u32>,
    /// The same for the eye-space normal.
    pub normal_ulp_max: Option<u32>,
    /// The same for the colour value.
    pub color_ulp_max: Option<u32>,
    /// Largest accepted count of pixels whose ids differ between the two paths.
    pub id_mismatch_max: Option<usize>,
}

impl StageTolerance {
    /// The keys of `[check.tolerance]` that bound stages rather than images.
    pub const KEYS: [&'static str; 5] = [
        "level_mismatch_max",
        "position_ulp_max",
        "normal_ulp_max",
        "color_ulp_max",
        "id_mismatch_max",
    ];
}

impl TryFrom<toml::Table> for CheckTolerance {
    type Error = toml::de::Error;

    fn try_from(mut table: toml::Table) -> Result<CheckTolerance, toml::de::Error> {
        let stages: toml::Table = StageTolerance::KEYS
            .iter()
            .filter_map(|&k| table.remove(k).map(|v| (k.to_string(), v)))
            .collect();
        Ok(CheckTolerance {
            stages: stages.try_into()?,
            images: table.try_into()?,
        })
    }
}

/// A parsed, validated scene file: what both paths draw.
#[derive(Clone, Debug)]
pub struct Scene {
    /// The file it came from: named in errors, and the base of its relative paths.
    pub path: PathBuf,
    /// `[image]`.
    pub image: ImageSettings,
    /// `[camera]`, validated.
    pub camera: Camera,
    /// The `[glyphs]` table as written; the glyph program interprets it
    /// (`glyph::GlyphSettings`).
    pub glyphs: Option<toml::Table>,
    /// The `[surface]` table as written; the surface program interprets it
    /// (`surface::SurfaceSettings`).
    pub surface: Option<toml::Table>,
    /// The `[points]` table as written: the survey's points drawn against the surface
    /// (`surface::points`).
    pub points: Option<toml::Table>,
    /// `[check]`.
    pub check: CheckSettings,
}

/// What is wrong with a scene file, naming the file and, where the parser knows them,
/// the line and field.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    /// The file could not be read.
    #[error("{path}: {source}")]
    Io {
        /// The scene file.
        path: PathBuf,
        /// The file system's error.
        source: std::io::Error,
    },
    /// The file is not TOML or has an unknown or mistyped key (the parser's error names
    /// the line).
    #[error("{path}: {source}")]
    Parse {
        /// The scene file.
        path: PathBuf,
        /// The parser's error, with line and key.
        source: toml::de::Error,
    },
    /// `[camera]` is invalid.
    #[error("{path}: {source}")]
    Camera {
        /// The scene file.
        path: PathBuf,
        /// What is wrong.
        source: CameraError,
    },
    /// The image size is outside `1..=MAX_IMAGE_SIDE`.
    #[error("{path}: image: width and height must be 1..={MAX_IMAGE_SIDE}, got {width}x{height}")]
    ImageSize {
        /// The scene file.
        path: PathBuf,
        /// Width given.
        width: u32,
        /// Height given.
        height: u32,
    },
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SceneFile {
    #[serde(default)]
    image: ImageSettings,
    #[serde(default)]
    camera: Camera,
    glyphs: Option<toml::Table>,
    surface: Option<toml::Table>,
    points: Option<toml::Table>,
    #[serde(default)]
    check: CheckSettings,
}

impl Scene {
    /// Reads and parses the scene file at `path`.
    pub fn load(path: &Path) -> Result<Scene, SceneError> {
        let text = std::fs::read_to_string(path).map_err(|source| SceneError::Io {
            path: path.into(),
            source,
        })?;
        Scene::parse(&text, path)
    }

    /// Parses scene text; `path` names the file in errors and anchors relative paths.
    pub fn parse(text: &str, path: &Path) -> Result<Scene, SceneError> {
        let file: SceneFile = toml::from_str(text).map_err(|source| SceneError::Parse {
            path: path.into(),
            source,
        })?;
        let image = file.image;
        if image.width == 0
            || image.height == 0
            || image.width > MAX_IMAGE_SIDE
            || image.height > MAX_IMAGE_SIDE
        {
            return Err(SceneError::ImageSize {
                path: path.into(),
                width: image.width,
                height: image.height,
            });
        }
        file.camera
            .validate()
            .map_err(|source| SceneError::Camera {
                path: path.into(),
                source,
            })?;
        Ok(Scene {
            path: path.into(),
            image,
            camera: file.camera,
            glyphs: file.glyphs,
            surface: file.surface,
            points: file.points,
            check: file.check,
        })
    }

    /// Width over height: the projection's aspect ratio.
    pub fn aspect(&self) -> f32 {
        self.image.width as f32 / self.image.height as f32
    }
}
