//! The scene file's `[surface]` table, interpreted, and the layer prepared for the
//! scene's view: the one place that reads the table, so both paths see the same settings
//! and every error names the scene file.
//!
//! ```toml
//! [surface]
//! lr = "dunes.lr"          # the LR B-spline surface, relative to the scene file
//! # or: tiles = "tiles/stitched"   (a folder of .lr tiles in one frame, or a list of
//! # files), drawn as one surface: the union of the tiles (`LrSurface::union`)
//! tolerance_px = 0.5       # every triangle within this many pixels of the surface
//! color_by = "height"      # or "slope" (the height gradient's length)
//! color_map = "viridis"
//! range = "auto"           # or [min, max]: the control points' height range by default
//! patches = [16, 12]       # the base patch grid; default: about 2 x 2 knot cells each
//! overlay = ["elements", "patches", "triangles"]   # drawn over it; default none
//! ```

use std::path::{Path, PathBuf};
use std::sync::Arc;

use serde::Deserialize;

use super::buffers::{BufferError, SurfaceBuffers};
use super::grid::{MAX_PATCHES_PER_SIDE, PatchGrid};
use super::overlay::{self, OVERLAY_NAMES, Overlays};
use super::program::{SurfaceLayer, SurfaceUniforms};
use crate::color::RangeSpec;
use crate::color::{ColorMap, Range};
use crate::lr::LrSurface;
use crate::memo::{self, Memo};
use crate::scene::{Projection, Scene};

/// What the colour map shows.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ColorBy {
    /// The height (z).
    #[default]
    Height,
    /// The length of the height gradient (rise over run), for height fields.
    Slope,
}

/// Every setting of `[surface]` but the file.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SurfaceParams {
    /// The largest distance on screen, in pixels, between a drawn triangle and the
    /// surface. Default 0.5 (a pixel-accurate picture).
    pub tolerance_px: f32,
    /// Default [`ColorBy::Height`].
    pub color_by: ColorBy,
    /// Default viridis.
    pub color_map: ColorMap,
    /// Default auto: the control points' height range (or the slopes' 0 to 1).
    pub range: RangeSpec,
    /// The base patch grid before the view's subdivision. Default: about two knot cells
    /// per patch in each direction, at most 256.
    pub patches: Option<[u32; 2]>,
    /// The outlines and the wireframe drawn over the surface ([`super::overlay`]).
    /// Default none. Read by [`SurfaceSettings::from_table`] itself, so that an unknown
    /// entry's error names the key and what it accepts.
    #[serde(skip)]
    pub overlay: Overlays,
}

impl Default for SurfaceParams {
    fn default() -> SurfaceParams {
        SurfaceParams {
            tolerance_px: 0.5,
            color_by: ColorBy::Height,
            color_map: ColorMap::Viridis,
            range: RangeSpec::Auto,
            patches: None,
            overlay: Overlays::default(),
        }
    }
}

/// A scene's surface: the file, the surface and its buffers, and the settings.
#[derive(Clone, Debug)]
pub struct SurfaceSettings {
    /// The `.lr` file, resolved against the scene's directory (the folder or the first
    /// file of a tile set).
    pub file: PathBuf,
    /// The surface as read (a tile set's union).
    pub surface: Arc<LrSurface>,
    /// A tile set's tiles: each file's stem and domain, in the order read.
    pub tiles: Vec<(String, [f64; 4])>,
    /// Its buffers.
    pub buffers: Arc<SurfaceBuffers>,
    /// The other keys.
    pub params: SurfaceParams,
}

/// What is wrong with a scene's `[surface]` table or its file.
#[derive(Debug, thiserror::Error)]
pub enum SurfaceLayerError {
    /// No `lr` key (nor `tiles`).
    #[error(
        "{path}: surface: missing 'lr' (the LR B-spline file, e.g. lr = \"dunes.lr\", or \
         tiles = \"tiles/stitched\")"
    )]
    MissingFile {
        /// The scene file.
        path: PathBuf,
    },
    /// A setting is unknown or of the wrong type.
    #[error("{path}: surface: {source}")]
    Settings {
        /// The scene file.
        path: PathBuf,
        /// What the parser said.
        source: toml::de::Error,
    },
    /// A setting out of its domain.
    #[error("{path}: surface: {field} = {value}: {expected}")]
    Domain {
        /// The scene file.
        path: PathBuf,
        /// The key.
        field: &'static str,
        /// The value given.
        value: String,
        /// What it must be.
        expected: &'static str,
    },
    /// The surface file could not be read.
    #[error("{path}: surface: {file}: {source}")]
    Io {
        /// The scene file.
        path: PathBuf,
        /// The `.lr` file.
        file: PathBuf,
        /// The system's error.
        source: std::io::Error,
    },
    /// The surface file is not a valid `.lr` surface.
    #[error("{path}: surface: {file}: {source}")]
    Read {
        /// The scene file.
        path: PathBuf,
        /// The `.lr` file.
        file: PathBuf,
        /// Where and what.
        source: crate::lr::io::ReadError,
    },
    /// The view at this tolerance needs more triangles than a draw may hold.
    #[error(
        "{path}: surface: tolerance_px = {tolerance_px} needs up to {triangles} triangles in this view, more than {MAX_TRIANGLES}; raise tolerance_px"
    )]
    TooManyTriangles {
        /// The scene file.
        path: PathBuf,
        /// The bound on the triangles the draw would emit.
        triangles: u64,
        /// The tolerance asked for.
        tolerance_px: f32,
    },
    /// The surface cannot be drawn.
    #[error("{path}: surface: {file}: {source}")]
    Buffers {
        /// The scene file.
        path: PathBuf,
        /// The `.lr` file.
        file: PathBuf,
        /// Why.
        source: BufferError,
    },
}

impl SurfaceSettings {
    /// The scene's surface, or `None` where it has no `[surface]` table.
    pub fn from_scene(scene: &Scene) -> Result<Option<SurfaceSettings>, SurfaceLayerError> {
        scene
            .surface
            .as_ref()
            .map(|t| SurfaceSettings::from_table(t.clone(), &scene.path))
            .transpose()
    }

    /// Interprets a `[surface]` table; `path` names the scene file in errors and anchors
    /// the relative path of the surface file.
    pub fn from_table(
        table: toml::Table,
        path: &Path,
    ) -> Result<SurfaceSettings, SurfaceLayerError> {
        SurfaceSettings::from_table_memo(table, path, &Memo::default())
    }

    /// [`SurfaceSettings::from_table`], taking the surface and its buffers from `memo`
    /// where an earlier view read the same file.
    pub fn from_table_memo(
        mut table: toml::Table,
        path: &Path,
        memo: &Memo<LoadedSurface>,
    ) -> Result<SurfaceSettings, SurfaceLayerError> {
        let path_buf = || path.to_path_buf();
        let source = match (table.remove("lr"), table.remove("tiles")) {
            (Some(toml::Value::String(s)), None) => Source::One(s),
            (None, Some(toml::Value::String(s))) => Source::Folder(s),
            (None, Some(toml::Value::Array(a)))
                if !a.is_empty() && a.iter().all(toml::Value::is_str) =>
            {
                Source::List(
                    a.iter()
                        .filter_map(|v| v.as_str().map(str::to_string))
                        .collect(),
                )
            }
            (Some(_), Some(_)) => {
                return Err(SurfaceLayerError::Domain {
                    path: path_buf(),
                    field: "tiles",
                    value: "given with lr".into(),
                    expected: "either lr or tiles, not both",
                });
            }
            (Some(other), None) => {
                return Err(SurfaceLayerError::Domain {
                    path: path_buf(),
                    field: "lr",
                    value: other.to_string(),
                    expected: "a file name",
                });
            }
            (None, Some(other)) => {
                return Err(SurfaceLayerError::Domain {
                    path: path_buf(),
                    field: "tiles",
                    value: other.to_string(),
                    expected: "a folder of .lr files or a list of .lr files",
                });
            }
            (None, None) => return Err(SurfaceLayerError::MissingFile { path: path_buf() }),
        };
        let overlay = match table.remove("overlay") {
            Some(v) => Overlays::parse(&v).map_err(|_| SurfaceLayerError::Domain {
                path: path_buf(),
                field: "overlay",
                value: v.to_string(),
                expected: OVERLAY_NAMES,
            })?,
            None => Overlays::default(),
        };
        let mut params: SurfaceParams =
            toml::Value::Table(table)
                .try_into()
                .map_err(|source| SurfaceLayerError::Settings {
                    path: path_buf(),
                    source,
                })?;
        params.overlay = overlay;
        if !(params.tolerance_px.is_finite() && params.tolerance_px > 0.0) {
            return Err(SurfaceLayerError::Domain {
                path: path_buf(),
                field: "tolerance_px",
                value: params.tolerance_px.to_string(),
                expected: "a finite number of pixels above 0",
            });
        }
        if let Some(p) = params.patches
            && p.iter().any(|&n| n == 0 || n > MAX_PATCHES_PER_SIDE)
        {
            return Err(SurfaceLayerError::Domain {
                path: path_buf(),
                field: "patches",
                value: format!("{p:?}"),
                expected: "two counts from 1 to 4096",
            });
        }
        let base = path.parent().unwrap_or(Path::new("."));
        let loaded = memo.get_or_try(source.memo_key(base), || {
            let (file, surface, tiles) = read_source(&source, base, path)?;
            let buffers =
                SurfaceBuffers::new(&surface).map_err(|source| SurfaceLayerError::Buffers {
                    path: path_buf(),
                    file: file.clone(),
                    source,
                })?;
            Ok(LoadedSurface {
                file,
                surface: Arc::new(surface),
                tiles,
                buffers: Arc::new(buffers),
            })
        })?;
        Ok(SurfaceSettings {
            file: loaded.file.clone(),
            surface: Arc::clone(&loaded.surface),
            tiles: loaded.tiles.clone(),
            buffers: Arc::clone(&loaded.buffers),
            params,
        })
    }

    /// The layer prepared for `scene`'s camera and image size.
    #[must_use]
    pub fn prepare(&self, scene: &Scene) -> SurfaceLayer {
        prepare_layer(&self.buffers, &self.params, scene)
    }
}

/// A surface as read from its file or tile set, with its buffers: what
/// [`SurfaceSettings::from_table_memo`] keeps between views.
#[derive(Debug)]
pub struct LoadedSurface {
    /// As [`SurfaceSettings::file`].
    pub file: PathBuf,
    /// The surface (a tile set's union).
    pub surface: Arc<LrSurface>,
    /// As [`SurfaceSettings::tiles`].
    pub tiles: Vec<(String, [f64; 4])>,
    /// Its buffers.
    pub buffers: Arc<SurfaceBuffers>,
}

/// Where a scene's surface comes from.
enum Source {
    /// `lr = "file.lr"`.
    One(String),
    /// `tiles = "folder"`: every `.lr` file in it.
    Folder(String),
    /// `tiles = ["a.lr", "b.lr"]`.
    List(Vec<String>),
}

impl Source {
    /// The memo key of this source read against `base`.
    fn memo_key(&self, base: &Path) -> String {
        match self {
            Source::One(f) => memo::key(&base.join(f), "lr"),
            Source::Folder(d) => memo::key(&base.join(d), "tiles"),
            Source::List(l) => memo::key(&base.join(&l[0]), &l.join("\u{0}")),
        }
    }
}

type Read = (PathBuf, LrSurface, Vec<(String, [f64; 4])>);

/// Reads the surface of `source` (relative to `base`); `scene` names the scene file in
/// errors.
fn read_source(source: &Source, base: &Path, scene: &Path) -> Result<Read, SurfaceLayerError> {
    let read_one = |file: &Path| -> Result<LrSurface, SurfaceLayerError> {
        let text = std::fs::read_to_string(file).map_err(|source| SurfaceLayerError::Io {
            path: scene.to_path_buf(),
            file: file.to_path_buf(),
            source,
        })?;
        crate::lr::io::read(&text).map_err(|source| SurfaceLayerError::Read {
            path: scene.to_path_buf(),
            file: file.to_path_buf(),
            source,
        })
    };
    let files: Vec<PathBuf> = match source {
        Source::One(f) => {
            let file = base.join(f);
            let s = read_one(&file)?;
            return Ok((file, s, Vec::new()));
        }
        Source::List(list) => list.iter().map(|f| base.join(f)).collect(),
        Source::Folder(d) => {
            let dir = base.join(d);
            let entries = std::fs::read_dir(&dir).map_err(|source| SurfaceLayerError::Io {
                path: scene.to_path_buf(),
                file: dir.clone(),
                source,
            })?;
            let mut files: Vec<PathBuf> = entries
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.extension().is_some_and(|x| x == "lr"))
                .collect();
            // Sorted, so the union is the same whatever order the folder lists.
            files.sort();
            files
        }
    };
    let mut parts = Vec::with_capacity(files.len());
    let mut tiles = Vec::with_capacity(files.len());
    for f in &files {
        let s = read_one(f)?;
        let name = f
            .file_stem()
            .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
        tiles.push((name, s.domain()));
        parts.push(s);
    }
    let union = LrSurface::union(&parts).ok_or_else(|| SurfaceLayerError::Domain {
        path: scene.to_path_buf(),
        field: "tiles",
        value: format!("{} tile(s)", parts.len()),
        expected: "tiles of one order and dimension in one frame that cover a rectangle \
                   without gap or overlap (a stitched tile set)",
    })?;
    let file = match source {
        Source::Folder(d) => base.join(d),
        _ => files[0].clone(),
    };
    Ok((file, union, tiles))
}

/// The default base grid: about two knot cells per patch each way.
#[must_use]
pub fn default_patches(b: &SurfaceBuffers) -> [u32; 2] {
    let f = |k: usize| (((k - 1) as u32).div_ceil(2)).clamp(1, 256);
    [f(b.knots_u.len()), f(b.knots_v.len())]
}

/// The uniforms of `scene`'s view for a surface drawn with `params`, on a grid of `n`
/// patches (before its subdivision for the view).
#[must_use]
pub fn uniforms(
    b: &SurfaceBuffers,
    params: &SurfaceParams,
    scene: &Scene,
    n: [u32; 2],
) -> SurfaceUniforms {
    let view = scene.camera.view();
    let proj = scene.camera.projection(scene.aspect());
    let view_proj = proj * view;
    let row = |k: usize| -> [f64; 4] {
        [
            view_proj.x_axis[k] as f64,
            view_proj.y_axis[k] as f64,
            view_proj.z_axis[k] as f64,
            view_proj.w_axis[k] as f64,
        ]
    };
    let len3 = |r: [f64; 4]| (r[0] * r[0] + r[1] * r[1] + r[2] * r[2]).sqrt();
    let (rx, ry, rw) = (row(0), row(1), row(3));
    let (w, h) = (scene.image.width as f64, scene.image.height as f64);
    let kx = 0.5 * w * (len3(rx) + len3(rw));
    let ky = 0.5 * h * (len3(ry) + len3(rw));
    let k_px = (kx * kx + ky * ky).sqrt();
    let w_near = match scene.camera.projection {
        Projection::Perspective => scene.camera.near,
        Projection::Orthographic => 1.0,
    };
    let range = match params.range {
        RangeSpec::Fixed { min, max } => Range { min, max },
        RangeSpec::Auto => match params.color_by {
            ColorBy::Height => Range {
                min: b.height_range[0],
                max: b.height_range[1],
            },
            ColorBy::Slope => Range { min: 0.0, max: 1.0 },
        },
    };
    SurfaceUniforms {
        view,
        proj,
        view_proj,
        viewport: [scene.image.width as f32, scene.image.height as f32],
        w_row: glam::Vec4::new(rw[0] as f32, rw[1] as f32, rw[2] as f32, rw[3] as f32),
        w_near,
        tol_over_k: (params.tolerance_px as f64 / k_px) as f32,
        grid: n,
        color_by_slope: params.color_by == ColorBy::Slope,
        range,
        color_map: params.color_map,
    }
}

/// The layer of `b` drawn with `params` for `scene`'s view: the uniforms and the patch
/// grid subdivided for the view.
#[must_use]
pub fn prepare_layer(
    b: &Arc<SurfaceBuffers>,
    params: &SurfaceParams,
    scene: &Scene,
) -> SurfaceLayer {
    let base = params.patches.unwrap_or_else(|| default_patches(b));
    let mut u = uniforms(b, params, scene, base);
    let grid = PatchGrid::for_view(b, base, &u);
    u.grid = grid.n;
    let overlay = (!params.overlay.is_empty()).then(|| {
        let levels = super::edge_pass::run(&grid.edges, &u);
        overlay::prepare(b, &grid, &u, &levels, params.overlay)
    });
    SurfaceLayer {
        buffers: Arc::clone(b),
        grid,
        uniforms: u,
        overlay: overlay.flatten(),
    }
}

/// The scene's surface layer prepared for its view, with the settings it came from, or
/// `None` where the scene has no surface.
///
/// # Errors
/// As [`SurfaceSettings::from_scene`], and [`SurfaceLayerError::TooManyTriangles`] where
/// the view at the scene's tolerance would emit more than [`MAX_TRIANGLES`] triangles:
/// both paths hold a draw's geometry at once, so such a frame would exhaust memory
/// rather than draw.
pub fn prepare(
    scene: &Scene,
) -> Result<Option<(SurfaceSettings, SurfaceLayer)>, SurfaceLayerError> {
    prepare_memo(scene, &Memo::default())
}

/// [`prepare`], taking the surface from `memo` where an earlier view read it.
pub fn prepare_memo(
    scene: &Scene,
    memo: &Memo<LoadedSurface>,
) -> Result<Option<(SurfaceSettings, SurfaceLayer)>, SurfaceLayerError> {
    let Some(table) = &scene.surface else {
        return Ok(None);
    };
    let s = SurfaceSettings::from_table_memo(table.clone(), &scene.path, memo)?;
    let layer = s.prepare(scene);
    let triangles = layer.triangle_bound();
    if triangles > MAX_TRIANGLES {
        return Err(SurfaceLayerError::TooManyTriangles {
            path: scene.path.clone(),
            triangles,
            tolerance_px: s.params.tolerance_px,
        });
    }
    Ok(Some((s, layer)))
}

/// The most triangles a surface draw may emit (about 1.7 GB of pipeline geometry).
pub const MAX_TRIANGLES: u64 = 1 << 24;
