//! Digital elevation models: one height per cell of a north-up grid, with the
//! georeferencing and coordinate reference system of the GeoTIFF it came from.
//!
//! The terrain workflow's inputs and outputs are DEMs, and the built-in test surfaces
//! are fitted to a real one, so the project needs to read the format lidar DEMs are
//! published in. Only what a single-band elevation raster uses is read: the samples (as
//! the `tiff` crate decodes them, strips or tiles, any of its compressions), the model's
//! pixel scale and tie point (or a transformation matrix without rotation), GDAL's
//! nodata tag and the EPSG code in the GeoKey directory (or a WKT citation, as the
//! writer stores a CRS without a code).
//!
//! DEMs are written too, as the terrain workflow's `grid` step makes them: GeoTIFF
//! (`dem::geotiff`, f32, deflate, readable by GDAL) and EXR (`dem::openexr`, f32 with
//! the georeferencing as attributes). [`Dem::read`] and [`Dem::write`] choose the
//! format by the file's extension, so the correlation reads either.
//!
//! ```text
//!   top = y of the grid's upper edge          row 0 is the northernmost row, as stored
//!   +------+------+------+ -                  cell (col, row) covers
//!   | 0,0  | 1,0  | 2,0  | | cell_height        x in [left + col*cw, left + (col+1)*cw]
//!   +------+------+------+ -                    y in [top - (row+1)*ch, top - row*ch]
//!   | 0,1  | 1,1  | 2,1  |                    its value sits at the cell centre
//!   +------+------+------+
//!   left                   cw = cell_width
//! ```
//!
//! Conventions:
//! - Storage is row-major with row 0 at the top (north), the order of the file. This is
//!   the opposite of [`super::Field`], whose row 0 is at the bottom: a DEM keeps the
//!   file's order so that row and column indices match what GIS tools report.
//! - NaN is nodata. Cells equal to the file's GDAL_NODATA value become NaN on reading, as
//!   do NaN samples of float files.
//! - Local coordinates (used by [`Dem::sample_local`]) are measured in the file's units
//!   from the lower-left corner of the grid's extent: x east, y north. They keep the
//!   numbers small (a UTM easting has its unit in the seventh digit), which suits knot
//!   vectors and f32 rendering.
//! - Heights are f32: every sample format is converted once on reading (integers wider
//!   than 24 bits lose their low bits, which no elevation survey resolves anyway).

use std::path::{Path, PathBuf};

mod geotiff;
mod openexr;

use tiff::decoder::{Decoder, DecodingResult, Limits, ifd::Value};
use tiff::tags::Tag;

use crate::numeric::tap;

/// Most cells a DEM may have (2^28, 1 GiB of f32), checked before decoding so that a
/// header claiming a huge grid costs nothing.
pub const MAX_CELLS: usize = 1 << 28;

const PIXEL_SCALE: u16 = 33550;
const TIEPOINT: u16 = 33922;
const TRANSFORMATION: u16 = 34264;
const GEO_KEYS: u16 = 34735;
const GDAL_NODATA: u16 = 42113;
/// GeoAsciiParamsTag: the strings GeoKeys point into.
const GEO_ASCII: u16 = 34737;
/// GeoKeys (GeoTIFF 1.0 spec, section 6.2).
const KEY_RASTER_TYPE: u16 = 1025;
const KEY_CITATION: u16 = 1026;
const KEY_GEOGRAPHIC_TYPE: u16 = 2048;
const KEY_PROJECTED_TYPE: u16 = 3072;
/// GTRasterTypeGeoKey's value for PixelIsPoint: tie points name cell centres.
const RASTER_PIXEL_IS_POINT: u16 = 2;
/// The GeoKey value for "user-defined": no EPSG code.
const USER_DEFINED: u16 = 32767;

/// Where the grid lies: the world position of its upper-left corner and the size of a
/// cell, in the file's units (metres for a projected CRS, degrees for a geographic one).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GeoTransform {
    /// x of the grid's left (west) edge.
    pub left: f64,
    /// y of the grid's top (north) edge.
    pub top: f64,
    /// Width of a cell in x, positive.
    pub cell_width: f64,
    /// Height of a cell in y, positive (rows run south).
    pub cell_height: f64,
}

/// Why [`Dem::new`] refused its arguments.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum GridError {
    /// A grid without cells.
    #[error("DEM size {width}x{height}: both must be at least 1")]
    Empty {
        /// Columns.
        width: usize,
        /// Rows.
        height: usize,
    },
    /// More than [`MAX_CELLS`] cells.
    #[error("DEM size {width}x{height}: at most {MAX_CELLS} cells are supported")]
    TooLarge {
        /// Columns.
        width: usize,
        /// Rows.
        height: usize,
    },
    /// Not one value per cell.
    #[error("{got} values; a {width}x{height} DEM needs {}", width * height)]
    ValueCount {
        /// Columns.
        width: usize,
        /// Rows.
        height: usize,
        /// Values given.
        got: usize,
    },
    /// A corner that is not finite or a cell size that is not finite and positive.
    #[error("georeferencing {0:?}: expected a finite corner and finite positive cell sizes")]
    Transform(GeoTransform),
}

/// Why a GeoTIFF could not be read as a DEM; every variant names the file.
#[derive(Debug, thiserror::Error)]
pub enum DemError {
    /// The file could not be read.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The file system's error.
        source: std::io::Error,
    },
    /// The TIFF decoder refused the file (not a TIFF, corrupt, or a compression or
    /// layout it does not support).
    #[error("{}: cannot decode TIFF: {source}", path.display())]
    Tiff {
        /// The file.
        path: PathBuf,
        /// The decoder's error.
        source: tiff::TiffError,
    },
    /// Not one band of grey samples.
    #[error("{}: expected a single-band (grey) raster, found {found:?}", path.display())]
    Bands {
        /// The file.
        path: PathBuf,
        /// The colour type the decoder reports.
        found: tiff::ColorType,
    },
    /// A georeferencing tag the reader needs is absent.
    #[error(
        "{}: no {tag} (tag {code}); expected ModelPixelScaleTag (33550) with \
         ModelTiepointTag (33922), or ModelTransformationTag (34264)",
        path.display()
    )]
    MissingTag {
        /// The file.
        path: PathBuf,
        /// The tag's name.
        tag: &'static str,
        /// Its number.
        code: u16,
    },
    /// A tag that is present but unusable.
    #[error("{}: {tag} (tag {code}): expected {expected}", path.display())]
    BadTag {
        /// The file.
        path: PathBuf,
        /// The tag's name.
        tag: &'static str,
        /// Its number.
        code: u16,
        /// What the tag should hold.
        expected: &'static str,
    },
    /// The decoded image does not fit the grid it declares, or the grid is unusable.
    #[error("{}: {source}", path.display())]
    Grid {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        source: GridError,
    },
    /// A DEM file name whose extension names no format [`Dem::read`] knows.
    #[error("{}: unknown DEM extension `{ext}`; expected .tif, .tiff or .exr", path.display())]
    Extension {
        /// The file.
        path: PathBuf,
        /// The extension found (empty for none).
        ext: String,
    },
    /// The TIFF encoder failed.
    #[error("{}: cannot write GeoTIFF: {source}", path.display())]
    TiffWrite {
        /// The file asked for.
        path: PathBuf,
        /// The encoder's error.
        source: tiff::TiffError,
    },
    /// The EXR decoder refused the file.
    #[error("{}: cannot read EXR: {source}", path.display())]
    Exr {
        /// The file.
        path: PathBuf,
        /// The decoder's error.
        source: exr::error::Error,
    },
    /// The EXR encoder failed.
    #[error("{}: cannot write EXR: {source}", path.display())]
    ExrWrite {
        /// The file asked for.
        path: PathBuf,
        /// The encoder's error.
        source: exr::error::Error,
    },
    /// An EXR file without a height channel.
    #[error(
        "{}: no height channel: expected `height`, `Z` or a single channel, found {}",
        path.display(),
        found.join(", ")
    )]
    ExrChannel {
        /// The file.
        path: PathBuf,
        /// The channels the file has.
        found: Vec<String>,
    },
    /// An EXR attribute the DEM needs is absent or of the wrong type.
    #[error("{}: EXR attribute `{name}`: expected {expected}", path.display())]
    ExrAttribute {
        /// The file.
        path: PathBuf,
        /// The attribute.
        name: &'static str,
        /// What it should be.
        expected: &'static str,
    },
}

/// Writes a DEM file through [`crate::atomic_file`], a failed rename reported on `path`.
fn write_atomically(
    path: &Path,
    write: impl FnOnce(&Path) -> Result<(), DemError>,
) -> Result<(), DemError> {
    crate::atomic_file::write_with(path, write, |source| DemError::Io {
        path: path.into(),
        source,
    })
}

/// The DEM file formats, by extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DemFormat {
    /// `.tif`, `.tiff`: a single-band GeoTIFF.
    GeoTiff,
    /// `.exr`: OpenEXR with the attributes of [`Dem::write_exr`].
    Exr,
}

impl DemFormat {
    /// The format of `path` by its extension (any case); the error names the extension.
    pub fn of(path: &Path) -> Result<DemFormat, DemError> {
        let ext = path
            .extension()
            .map(|e| e.to_string_lossy().into_owned())
            .unwrap_or_default();
        match ext.to_ascii_lowercase().as_str() {
            "tif" | "tiff" => Ok(DemFormat::GeoTiff),
            "exr" => Ok(DemFormat::Exr),
            _ => Err(DemError::Extension {
                path: path.into(),
                ext,
            }),
        }
    }
}

/// A north-up grid of heights. See the module docs for the layout.
#[derive(Clone, Debug, PartialEq)]
pub struct Dem {
    width: usize,
    height: usize,
    values: Vec<f32>,
    geo: GeoTransform,
    crs: Option<String>,
}

impl Dem {
    /// A DEM of `width x height` cells, `values` row-major with row 0 at the top, NaN
    /// for nodata; `crs` names the reference system (such as `"EPSG:26915"`) if known.
    pub fn new(
        width: usize,
        height: usize,
        values: Vec<f32>,
        geo: GeoTransform,
        crs: Option<String>,
    ) -> Result<Dem, GridError> {
        if width == 0 || height == 0 {
            return Err(GridError::Empty { width, height });
        }
        match width.checked_mul(height) {
            Some(n) if n <= MAX_CELLS => {
                if values.len() != n {
                    return Err(GridError::ValueCount {
                        width,
                        height,
                        got: values.len(),
                    });
                }
            }
            _ => return Err(GridError::TooLarge { width, height }),
        }
        let ok = geo.left.is_finite()
            && geo.top.is_finite()
            && geo.cell_width.is_finite()
            && geo.cell_height.is_finite()
            && geo.cell_width > 0.0
            && geo.cell_height > 0.0;
        if !ok {
            return Err(GridError::Transform(geo));
        }
        Ok(Dem {
            width,
            height,
            values,
            geo,
            crs,
        })
    }

    /// Columns of cells.
    #[must_use]
    pub fn width(&self) -> usize {
        self.width
    }

    /// Rows of cells.
    #[must_use]
    pub fn height(&self) -> usize {
        self.height
    }

    /// The heights, row-major, row 0 at the top; NaN is nodata.
    #[must_use]
    pub fn values(&self) -> &[f32] {
        &self.values
    }

    /// The height of cell `(col, row)` (row 0 at the top), `None` outside the grid.
    #[must_use]
    pub fn value(&self, col: usize, row: usize) -> Option<f32> {
        (col < self.width && row < self.height).then(|| self.values[row * self.width + col])
    }

    /// The georeferencing.
    #[must_use]
    pub fn geo(&self) -> GeoTransform {
        self.geo
    }

    /// The coordinate reference system, such as `"EPSG:26915"`, if the file named one.
    #[must_use]
    pub fn crs(&self) -> Option<&str> {
        self.crs.as_deref()
    }

    /// The world position of cell `(col, row)`'s centre (row 0 at the top).
    #[must_use]
    pub fn cell_centre(&self, col: usize, row: usize) -> [f64; 2] {
        let g = self.geo;
        [
            g.left + (col as f64 + 0.5) * g.cell_width,
            g.top - (row as f64 + 0.5) * g.cell_height,
        ]
    }

    /// The world rectangle the grid covers, `[x0, y0, x1, y1]` (lower-left, upper-right).
    #[must_use]
    pub fn extent(&self) -> [f64; 4] {
        let g = self.geo;
        [
            g.left,
            g.top - self.height as f64 * g.cell_height,
            g.left + self.width as f64 * g.cell_width,
            g.top,
        ]
    }

    /// The size of the extent in local coordinates, `[width * cell_width,
    /// height * cell_height]`: the local rectangle is `[0, w] x [0, h]`.
    #[must_use]
    pub fn local_size(&self) -> [f64; 2] {
        [
            self.width as f64 * self.geo.cell_width,
            self.height as f64 * self.geo.cell_height,
        ]
    }

    /// The local position (see the module docs) of cell `(col, row)`'s centre.
    #[must_use]
    pub fn local_cell_centre(&self, col: usize, row: usize) -> [f64; 2] {
        [
            (col as f64 + 0.5) * self.geo.cell_width,
            (self.height as f64 - row as f64 - 0.5) * self.geo.cell_height,
        ]
    }

    /// Number of nodata cells.
    #[must_use]
    pub fn nodata_count(&self) -> usize {
        self.values.iter().filter(|v| v.is_nan()).count()
    }

    /// The least and greatest finite height, `(inf, -inf)` where every cell is nodata.
    #[must_use]
    pub fn finite_range(&self) -> (f32, f32) {
        self.values
            .iter()
            .filter(|v| v.is_finite())
            .fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), &v| {
                (lo.min(v), hi.max(v))
            })
    }

    /// Bilinear sample at local `(x, y)` between the four nearest cell centres. The
    /// border rule is [`super::Field::sample`]'s: in the outer half cell between the hull
    /// of the centres and the extent's edge the position is clamped onto the hull;
    /// outside the extent (or for a NaN coordinate) the sample is NaN, and so it is when
    /// any of the four taps is nodata, even one with weight zero.
    #[must_use]
    pub fn sample_local(&self, x: f64, y: f64) -> f64 {
        let [w, h] = self.local_size();
        if !(x >= 0.0 && x <= w && y >= 0.0 && y <= h) {
            return f64::NAN;
        }
        // Continuous cell coordinates: column from the west, row from the north.
        let cx = x / self.geo.cell_width - 0.5;
        let ry = (h - y) / self.geo.cell_height - 0.5;
        let (i, fx) = tap(cx, self.width);
        let (j, fy) = tap(ry, self.height);
        let i1 = (i + 1).min(self.width - 1);
        let j1 = (j + 1).min(self.height - 1);
        let at = |i: usize, j: usize| f64::from(self.values[j * self.width + i]);
        let (v00, v10, v01, v11) = (at(i, j), at(i1, j), at(i, j1), at(i1, j1));
        if v00.is_nan() || v10.is_nan() || v01.is_nan() || v11.is_nan() {
            return f64::NAN;
        }
        let (gx, gy) = (1.0 - fx, 1.0 - fy);
        (v00 * gx + v10 * fx) * gy + (v01 * gx + v11 * fx) * fy
    }

    /// Reads a DEM, GeoTIFF or EXR by the file's extension ([`DemFormat::of`]).
    pub fn read(path: impl AsRef<Path>) -> Result<Dem, DemError> {
        let path = path.as_ref();
        match DemFormat::of(path)? {
            DemFormat::GeoTiff => Dem::read_geotiff(path),
            DemFormat::Exr => Dem::read_exr(path),
        }
    }

    /// Writes the DEM as GeoTIFF or EXR by the file's extension ([`DemFormat::of`]);
    /// nothing is written for an unknown one.
    pub fn write(&self, path: impl AsRef<Path>) -> Result<(), DemError> {
        let path = path.as_ref();
        match DemFormat::of(path)? {
            DemFormat::GeoTiff => self.write_geotiff(path),
            DemFormat::Exr => self.write_exr(path),
        }
    }

    /// Reads a single-band GeoTIFF. See the module docs for what is read.
    pub fn read_geotiff(path: impl AsRef<Path>) -> Result<Dem, DemError> {
        let path = path.as_ref();
        let bytes = std::fs::read(path).map_err(|source| DemError::Io {
            path: path.into(),
            source,
        })?;
        Dem::from_geotiff_bytes(&bytes, path)
    }

    /// [`Dem::read_geotiff`] on the bytes of a file; `path` is only used to name the
    /// file in errors.
    pub fn from_geotiff_bytes(bytes: &[u8], path: &Path) -> Result<Dem, DemError> {
        let tiff_err = |source| DemError::Tiff {
            path: path.into(),
            source,
        };
        let mut d = Decoder::new(std::io::Cursor::new(bytes))
            .map_err(tiff_err)?
            .with_limits(Limits::default());
        let (w, h) = d.dimensions().map_err(tiff_err)?;
        let (width, height) = (w as usize, h as usize);
        let grid_err = |source| DemError::Grid {
            path: path.into(),
            source,
        };
        if width.checked_mul(height).is_none_or(|n| n > MAX_CELLS) {
            return Err(grid_err(GridError::TooLarge { width, height }));
        }
        let colour = d.colortype().map_err(tiff_err)?;
        if !matches!(colour, tiff::ColorType::Gray(_)) {
            return Err(DemError::Bands {
                path: path.into(),
                found: colour,
            });
        }

        let keys = read_geo_keys(&mut d, path)?;
        let geo = read_transform(&mut d, path, keys.pixel_is_point)?;
        let nodata = read_nodata(&mut d, path)?;
        let image = d.read_image().map_err(tiff_err)?;
        let values = to_heights(image, nodata);
        Dem::new(width, height, values, geo, keys.crs).map_err(grid_err)
    }
}

/// A tag's numbers, whatever numeric type the file stored them as.
fn numbers(v: Value) -> Option<Vec<f64>> {
    fn one(v: &Value) -> Option<f64> {
        Some(match *v {
            Value::Byte(x) => f64::from(x),
            Value::Short(x) => f64::from(x),
            Value::SignedByte(x) => f64::from(x),
            Value::SignedShort(x) => f64::from(x),
            Value::Signed(x) => f64::from(x),
            Value::SignedBig(x) => x as f64,
            Value::Unsigned(x) => f64::from(x),
            Value::UnsignedBig(x) => x as f64,
            Value::Float(x) => f64::from(x),
            Value::Double(x) => x,
            _ => return None,
        })
    }
    match v {
        Value::List(items) => items.iter().map(one).collect(),
        v => one(&v).map(|x| vec![x]),
    }
}

/// A tag's value, `None` when absent; the decoder's errors (a tag pointing past the end,
/// say) are reported as such.
fn find<R: std::io::Read + std::io::Seek>(
    d: &mut Decoder<R>,
    path: &Path,
    code: u16,
) -> Result<Option<Value>, DemError> {
    d.find_tag(Tag::Unknown(code))
        .map_err(|source| DemError::Tiff {
            path: path.into(),
            source,
        })
}

struct GeoKeys {
    crs: Option<String>,
    pixel_is_point: bool,
}

/// The CRS (ProjectedCSTypeGeoKey, else GeographicTypeGeoKey, as `EPSG:n`) and the
/// raster type from the GeoKey directory. A file without one has no known CRS.
fn read_geo_keys<R: std::io::Read + std::io::Seek>(
    d: &mut Decoder<R>,
    path: &Path,
) -> Result<GeoKeys, DemError> {
    let mut keys = GeoKeys {
        crs: None,
        pixel_is_point: false,
    };
    let Some(v) = find(d, path, GEO_KEYS)? else {
        return Ok(keys);
    };
    let bad = || DemError::BadTag {
        path: path.into(),
        tag: "GeoKeyDirectoryTag",
        code: GEO_KEYS,
        expected: "a header of 4 shorts and 4 shorts per key, as many keys as the header says",
    };
    let dir: Vec<u16> = numbers(v)
        .ok_or_else(bad)?
        .into_iter()
        .map(|x| u16::try_from(x as i64).ok())
        .collect::<Option<_>>()
        .ok_or_else(bad)?;
    if dir.len() < 4 {
        return Err(bad());
    }
    let n = usize::from(dir[3]);
    let entries = dir.get(4..4 + 4 * n).ok_or_else(bad)?;
    let (mut projected, mut geographic, mut citation) = (None, None, None);
    for e in entries.chunks_exact(4) {
        // Location 0: the value is the key's fourth short itself. Of the keys stored in
        // other tags only the citation is read, for a CRS written as WKT.
        let (id, location, value) = (e[0], e[1], e[3]);
        if id == KEY_CITATION && location == GEO_ASCII {
            citation = Some((usize::from(e[2]), usize::from(value)));
        }
        if location != 0 {
            continue;
        }
        match id {
            KEY_PROJECTED_TYPE => projected = Some(value),
            KEY_GEOGRAPHIC_TYPE => geographic = Some(value),
            KEY_RASTER_TYPE => keys.pixel_is_point = value == RASTER_PIXEL_IS_POINT,
            _ => {}
        }
    }
    // A projected system names its geographic base too; the projected one is what the
    // coordinates are in.
    keys.crs = projected
        .or(geographic)
        .filter(|&c| c != 0 && c != USER_DEFINED)
        .map(|c| format!("EPSG:{c}"))
        .or(match citation {
            Some((count, offset)) => read_wkt_citation(d, path, count, offset)?,
            None => None,
        });
    Ok(keys)
}

/// The GTCitationGeoKey's text where it is a WKT definition (as
/// [`Dem::write_geotiff`] writes a CRS without an EPSG code); a plain name, as other
/// writers put there, is no CRS the project can use.
fn read_wkt_citation<R: std::io::Read + std::io::Seek>(
    d: &mut Decoder<R>,
    path: &Path,
    count: usize,
    offset: usize,
) -> Result<Option<String>, DemError> {
    let Some(Value::Ascii(all)) = find(d, path, GEO_ASCII)? else {
        return Ok(None);
    };
    let text = all
        .get(offset..offset.saturating_add(count))
        .unwrap_or("")
        .trim_end_matches(['|', '\0']);
    let wkt = [
        "PROJCS[",
        "GEOGCS[",
        "PROJCRS[",
        "GEOGCRS[",
        "COMPD_CS[",
        "COMPOUNDCRS[",
    ]
    .iter()
    .any(|p| text.starts_with(p));
    Ok(wkt.then(|| text.to_string()))
}

/// The grid's position from the pixel scale and the first tie point, or else from a
/// transformation matrix without rotation.
fn read_transform<R: std::io::Read + std::io::Seek>(
    d: &mut Decoder<R>,
    path: &Path,
    pixel_is_point: bool,
) -> Result<GeoTransform, DemError> {
    let bad = |tag, code, expected| DemError::BadTag {
        path: path.into(),
        tag,
        code,
        expected,
    };
    let scale = find(d, path, PIXEL_SCALE)?;
    let tie = find(d, path, TIEPOINT)?;
    let geo = match (scale, tie) {
        (Some(scale), Some(tie)) => {
            let s = numbers(scale)
                .filter(|s| s.len() >= 2)
                .ok_or_else(|| bad("ModelPixelScaleTag", PIXEL_SCALE, "at least 2 numbers"))?;
            let t = numbers(tie).filter(|t| t.len() >= 6).ok_or_else(|| {
                bad(
                    "ModelTiepointTag",
                    TIEPOINT,
                    "at least one tie point of 6 numbers",
                )
            })?;
            // Tie point (i, j, k) -> (x, y, z): raster position (i, j) is at (x, y).
            GeoTransform {
                left: t[3] - t[0] * s[0],
                top: t[4] + t[1] * s[1],
                cell_width: s[0],
                cell_height: s[1],
            }
        }
        (scale, _) => {
            let Some(m) = find(d, path, TRANSFORMATION)? else {
                let (tag, code) = if scale.is_none() {
                    ("ModelPixelScaleTag", PIXEL_SCALE)
                } else {
                    ("ModelTiepointTag", TIEPOINT)
                };
                return Err(DemError::MissingTag {
                    path: path.into(),
                    tag,
                    code,
                });
            };
            let m = numbers(m)
                .filter(|m| m.len() == 16 && m[1] == 0.0 && m[4] == 0.0)
                .ok_or_else(|| {
                    bad(
                        "ModelTransformationTag",
                        TRANSFORMATION,
                        "16 numbers without rotation terms",
                    )
                })?;
            GeoTransform {
                left: m[3],
                top: m[7],
                cell_width: m[0],
                cell_height: -m[5],
            }
        }
    };
    // With PixelIsPoint the raster position (0, 0) is the first cell's centre, half a
    // cell inside the grid's corner (GeoTIFF 1.0 spec, section 2.5.2.2).
    let geo = if pixel_is_point {
        GeoTransform {
            left: geo.left - 0.5 * geo.cell_width,
            top: geo.top + 0.5 * geo.cell_height,
            ..geo
        }
    } else {
        geo
    };
    if !(geo.cell_width > 0.0 && geo.cell_height > 0.0) {
        return Err(bad(
            "ModelPixelScaleTag",
            PIXEL_SCALE,
            "positive cell sizes of a north-up grid",
        ));
    }
    Ok(geo)
}

/// GDAL's nodata value (an ASCII number; "nan" is allowed), if the file has one.
fn read_nodata<R: std::io::Read + std::io::Seek>(
    d: &mut Decoder<R>,
    path: &Path,
) -> Result<Option<f64>, DemError> {
    let Some(v) = find(d, path, GDAL_NODATA)? else {
        return Ok(None);
    };
    let text = match v {
        Value::Ascii(s) => s,
        _ => String::new(),
    };
    text.trim_matches(|c: char| c == '\0' || c.is_whitespace())
        .parse::<f64>()
        .map(Some)
        .map_err(|_| DemError::BadTag {
            path: path.into(),
            tag: "GDAL_NODATA",
            code: GDAL_NODATA,
            expected: "a number in ASCII",
        })
}

/// The samples as f32 heights, nodata as NaN.
fn to_heights(image: DecodingResult, nodata: Option<f64>) -> Vec<f32> {
    let nd = nodata.unwrap_or(f64::NAN);
    // GDAL writes the nodata of a float raster with more digits than f32 holds; a sample
    // is nodata when it equals the value exactly or its rounding to f32.
    let nd32 = nd as f32;
    let float = |v: f32| {
        if v.is_nan() || f64::from(v) == nd || v == nd32 {
            f32::NAN
        } else {
            v
        }
    };
    fn ints<T: Copy>(v: Vec<T>, nd: f64, to: impl Fn(T) -> f64) -> Vec<f32> {
        v.into_iter()
            .map(|x| {
                let x = to(x);
                if x == nd { f32::NAN } else { x as f32 }
            })
            .collect()
    }
    match image {
        DecodingResult::F32(v) => v.into_iter().map(float).collect(),
        DecodingResult::F64(v) => v
            .into_iter()
            .map(|x| if x == nd { f32::NAN } else { float(x as f32) })
            .collect(),
        DecodingResult::F16(v) => v.into_iter().map(|x| float(x.to_f32())).collect(),
        DecodingResult::U8(v) => ints(v, nd, f64::from),
        DecodingResult::U16(v) => ints(v, nd, f64::from),
        DecodingResult::U32(v) => ints(v, nd, f64::from),
        DecodingResult::U64(v) => ints(v, nd, |x| x as f64),
        DecodingResult::I8(v) => ints(v, nd, f64::from),
        DecodingResult::I16(v) => ints(v, nd, f64::from),
        DecodingResult::I32(v) => ints(v, nd, f64::from),
        DecodingResult::I64(v) => ints(v, nd, |x| x as f64),
    }
}
