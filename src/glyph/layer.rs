//! The scene file's `[glyphs]` table, interpreted: where the field comes from, the field
//! itself, and the glyph settings; then the layer placed for the scene's view.
//!
//! The scene keeps the table as data (DESIGN.md: `scene` knows nothing of the programs
//! that draw its layers); this is the one place that reads it, so both paths see the
//! same settings and every error names the scene file.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use serde::Deserialize;

use super::{GlyphLayer, GlyphParams, PlacementError, place};
use crate::field::exr::{ExrFieldFileError, read_field_vector};
use crate::field::{Field, FieldError};
use crate::memo::{self, Memo};
use crate::scene::Scene;

/// Where a glyph layer's displacement field comes from.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, untagged)]
pub enum FieldSource {
    /// A named analytic field (see [`Field::analytic`]), sampled on a grid.
    Analytic {
        /// The field's name.
        analytic: String,
        /// Columns and rows.
        size: [usize; 2],
        /// x0, y0, x1, y1 in world units.
        rect: [f32; 4],
    },
    /// An EXR file with channels `dx`, `dy` and optional others, relative to the scene
    /// file, covering `rect` (x0, y0, x1, y1 in world units).
    Exr {
        /// The file, relative to the scene file.
        exr: PathBuf,
        /// x0, y0, x1, y1 in world units.
        rect: [f32; 4],
        /// The two channels that make the vector, such as `["east", "north"]` of a
        /// correlation's output; default `["dx", "dy"]`.
        #[serde(default)]
        vector: Option<[String; 2]>,
    },
}

/// The glyph layer of a scene: its field and its settings, before placement.
#[derive(Clone, Debug)]
pub struct GlyphSettings {
    /// What the scene named as the field.
    pub source: FieldSource,
    /// The field, loaded or generated (shared with the memo that kept it).
    pub field: Arc<Field>,
    /// Every other key of `[glyphs]`.
    pub params: GlyphParams,
}

/// What is wrong with a scene's `[glyphs]` table, or with placing it.
#[derive(Debug, thiserror::Error)]
pub enum GlyphLayerError {
    /// No `field` key.
    #[error(
        "{path}: glyphs: missing 'field' (e.g. field = {{ analytic = \"vortex\", size = [48, 48], rect = [-8, -8, 8, 8] }})"
    )]
    MissingField {
        /// The scene file.
        path: PathBuf,
    },
    /// `field` is neither form.
    #[error(
        "{path}: glyphs: field: {source} (expected {{ analytic, size, rect }} or {{ exr, rect }})"
    )]
    FieldSyntax {
        /// The scene file.
        path: PathBuf,
        /// What the parser said.
        source: toml::de::Error,
    },
    /// A setting is unknown or of the wrong type.
    #[error("{path}: glyphs: {source}")]
    Settings {
        /// The scene file.
        path: PathBuf,
        /// What the parser said.
        source: toml::de::Error,
    },
    /// The analytic field could not be made.
    #[error("{path}: glyphs: field: {source}")]
    Analytic {
        /// The scene file.
        path: PathBuf,
        /// Why.
        source: FieldError,
    },
    /// The EXR field could not be read.
    #[error("{path}: glyphs: field: {source}")]
    Exr {
        /// The scene file.
        path: PathBuf,
        /// Why.
        source: ExrFieldFileError,
    },
    /// The layer could not be placed for the scene's view.
    #[error("{path}: glyphs: {source}")]
    Placement {
        /// The scene file.
        path: PathBuf,
        /// Why.
        source: PlacementError,
    },
}

impl GlyphSettings {
    /// The scene's glyph layer, or `None` where it has no `[glyphs]` table.
    pub fn from_scene(scene: &Scene) -> Result<Option<GlyphSettings>, GlyphLayerError> {
        scene
            .glyphs
            .as_ref()
            .map(|table| GlyphSettings::from_table(table.clone(), &scene.path))
            .transpose()
    }

    /// Interprets a `[glyphs]` table; `path` names the scene file in errors and anchors
    /// the relative path of an EXR field.
    pub fn from_table(table: toml::Table, path: &Path) -> Result<GlyphSettings, GlyphLayerError> {
        GlyphSettings::from_table_memo(table, path, &Memo::default())
    }

    /// [`GlyphSettings::from_table`], taking the field from `memo` where an earlier view
    /// read or made the same one.
    pub fn from_table_memo(
        mut table: toml::Table,
        path: &Path,
        memo: &Memo<Field>,
    ) -> Result<GlyphSettings, GlyphLayerError> {
        let path_buf = || path.to_path_buf();
        let source_value = table
            .remove("field")
            .ok_or_else(|| GlyphLayerError::MissingField { path: path_buf() })?;
        let source: FieldSource =
            source_value
                .try_into()
                .map_err(|source| GlyphLayerError::FieldSyntax {
                    path: path_buf(),
                    source,
                })?;
        let params: GlyphParams =
            toml::Value::Table(table)
                .try_into()
                .map_err(|source| GlyphLayerError::Settings {
                    path: path_buf(),
                    source,
                })?;
        let base = path.parent().unwrap_or(Path::new("."));
        let key = match &source {
            FieldSource::Analytic { .. } => format!("analytic\u{0}{source:?}"),
            FieldSource::Exr { exr, .. } => memo::key(&base.join(exr), &format!("{source:?}")),
        };
        let field = memo.get_or_try(key, || match &source {
            FieldSource::Analytic {
                analytic,
                size,
                rect,
            } => Field::analytic(analytic, size[0], size[1], *rect).map_err(|source| {
                GlyphLayerError::Analytic {
                    path: path_buf(),
                    source,
                }
            }),
            FieldSource::Exr { exr, rect, vector } => {
                read_field_vector(&base.join(exr), *rect, vector.as_ref()).map_err(|source| {
                    GlyphLayerError::Exr {
                        path: path_buf(),
                        source,
                    }
                })
            }
        })?;
        Ok(GlyphSettings {
            source,
            field,
            params,
        })
    }

    /// The layer placed for `scene`'s camera and image size.
    pub fn place(&self, scene: &Scene) -> Result<GlyphLayer, GlyphLayerError> {
        place(
            &self.field,
            &self.params,
            scene.camera.view(),
            scene.camera.projection(scene.aspect()),
            [scene.image.width, scene.image.height],
        )
        .map_err(|source| GlyphLayerError::Placement {
            path: scene.path.clone(),
            source,
        })
    }
}

/// The scene's glyph layer placed for its view: what both paths draw, or `None` where
/// the scene has no glyphs.
pub fn prepare(scene: &Scene) -> Result<Option<GlyphLayer>, GlyphLayerError> {
    GlyphSettings::from_scene(scene)?
        .map(|s| s.place(scene))
        .transpose()
}
