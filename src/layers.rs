//! A scene's layers prepared for its view by their programs, as both paths take them:
//! the surface first, then the survey's points, then the glyphs. Preparation is CPU-side and shared (glyph
//! placement, the surface's buffers and patch grid), so the paths differ only in who
//! runs the stages.

use crate::field::Field;
use crate::glyph::{GlyphLayer, GlyphLayerError, GlyphSettings};
use crate::memo::Memo;
use crate::scene::Scene;
use crate::surface::points::{self, Measured, PointsError, PointsLayer};
use crate::surface::{self, LoadedSurface, SurfaceLayer, SurfaceLayerError, SurfaceSettings};

/// The prepared layers of one scene, borrowed: what [`crate::render::render`] and
/// `gpu::scene::render` draw.
#[derive(Clone, Copy, Debug, Default)]
pub struct Layers<'a> {
    /// The LR surface, drawn first.
    pub surface: Option<&'a SurfaceLayer>,
    /// The survey's points, drawn after the surface.
    pub points: Option<&'a PointsLayer>,
    /// The glyphs, drawn last.
    pub glyphs: Option<&'a GlyphLayer>,
}

impl<'a> Layers<'a> {
    /// Only a glyph layer.
    #[must_use]
    pub fn glyphs(glyphs: Option<&'a GlyphLayer>) -> Layers<'a> {
        Layers {
            glyphs,
            ..Layers::default()
        }
    }
}

/// The prepared layers of one scene, owned.
#[derive(Clone, Debug, Default)]
pub struct Prepared {
    /// The surface's settings (its file, the surface read, its buffers), if any.
    pub surface_settings: Option<SurfaceSettings>,
    /// The surface prepared for the view.
    pub surface: Option<SurfaceLayer>,
    /// The points against the surface.
    pub points: Option<PointsLayer>,
    /// The glyphs placed for the view.
    pub glyphs: Option<GlyphLayer>,
}

impl Prepared {
    /// Borrowed, for the paths.
    #[must_use]
    pub fn layers(&self) -> Layers<'_> {
        Layers {
            surface: self.surface.as_ref(),
            points: self.points.as_ref(),
            glyphs: self.glyphs.as_ref(),
        }
    }
}

/// Why a scene's layers could not be prepared.
#[derive(Debug, thiserror::Error)]
pub enum PrepareError {
    /// The `[surface]` table or its file.
    #[error(transparent)]
    Surface(#[from] SurfaceLayerError),
    /// The `[points]` table or its file.
    #[error(transparent)]
    Points(#[from] PointsError),
    /// A `[points]` table without a `[surface]` to measure the points against.
    #[error(
        "{path}: points: a [points] layer needs a [surface]: each point's error is its height minus the surface's"
    )]
    PointsWithoutSurface {
        /// The scene file.
        path: std::path::PathBuf,
    },
    /// The `[glyphs]` table or its placement.
    #[error(transparent)]
    Glyphs(#[from] GlyphLayerError),
}

/// What [`prepare_memo`] keeps between views of the same data.
#[derive(Debug, Default)]
pub struct SourceMemo {
    /// Surfaces and tile sets with their buffers.
    pub surfaces: Memo<LoadedSurface>,
    /// Glyph fields.
    pub fields: Memo<Field>,
    /// Survey points with their errors against a surface.
    pub points: Memo<Measured>,
}

/// Every layer of `scene`, prepared for its view.
pub fn prepare(scene: &Scene) -> Result<Prepared, PrepareError> {
    prepare_memo(scene, &SourceMemo::default())
}

/// [`prepare`], reading no file that `memo` holds: the same layers, for the cost of the
/// view alone where an earlier view read the data.
pub fn prepare_memo(scene: &Scene, memo: &SourceMemo) -> Result<Prepared, PrepareError> {
    let (surface_settings, surface) = match surface::prepare_memo(scene, &memo.surfaces)? {
        Some((s, l)) => (Some(s), Some(l)),
        None => (None, None),
    };
    let points = match (&surface_settings, &scene.points) {
        (Some(s), Some(_)) => {
            let key = crate::memo::key(&s.file, "");
            points::prepare_scene_memo(scene, (&s.surface, &key), &memo.points)?
        }
        (None, Some(_)) => {
            return Err(PrepareError::PointsWithoutSurface {
                path: scene.path.clone(),
            });
        }
        (_, None) => None,
    };
    let glyphs = scene
        .glyphs
        .as_ref()
        .map(|t| GlyphSettings::from_table_memo(t.clone(), &scene.path, &memo.fields)?.place(scene))
        .transpose()?;
    Ok(Prepared {
        surface_settings,
        surface,
        points,
        glyphs,
    })
}
