//! Writing a [`Dem`] as a GeoTIFF that GDAL and the reader beside this module both
//! understand: one band of f32 samples, deflate-compressed, with the georeferencing
//! (ModelPixelScale, ModelTiepoint), the GeoKey directory naming the CRS by its EPSG
//! code, and GDAL's nodata tag.
//!
//! The CRS goes into the GeoKeys as an EPSG code where it is written `EPSG:N`: codes
//! 4000-4999 are the EPSG's geographic 2D systems (GTModelType geographic,
//! GeographicTypeGeoKey), every other code is taken as a projected system
//! (GTModelType projected, ProjectedCSTypeGeoKey). A CRS that is not an EPSG code (WKT
//! from a LAS header, say) has no GeoKey of its own; it is kept as the citation
//! (GTCitationGeoKey in GeoAsciiParamsTag), where GDAL shows it and where
//! [`Dem::read_geotiff`] finds it again. Rasters are always PixelIsArea: the tie point
//! names the grid's upper-left corner, as [`GeoTransform`] does.

use std::io::BufWriter;
use std::path::Path;

use tiff::encoder::colortype::Gray32Float;
use tiff::encoder::{Compression, DeflateLevel, TiffEncoder};
use tiff::tags::Tag;

use super::{
    Dem, DemError, GDAL_NODATA, GEO_ASCII, GEO_KEYS, GeoTransform, KEY_CITATION,
    KEY_GEOGRAPHIC_TYPE, KEY_PROJECTED_TYPE, KEY_RASTER_TYPE, PIXEL_SCALE, TIEPOINT,
};

/// GTModelTypeGeoKey and its values (GeoTIFF 1.0, section 6.3.1.1).
const KEY_MODEL_TYPE: u16 = 1024;
const MODEL_PROJECTED: u16 = 1;
const MODEL_GEOGRAPHIC: u16 = 2;
/// GTRasterTypeGeoKey's value for PixelIsArea.
const RASTER_PIXEL_IS_AREA: u16 = 1;

/// The GeoKey directory (header, then 4 shorts per key, sorted by key id as the
/// specification requires) and the ASCII parameters it points into.
pub(super) fn geo_keys(crs: Option<&str>) -> (Vec<u16>, Option<String>) {
    let epsg = crs
        .and_then(|c| c.strip_prefix("EPSG:"))
        .and_then(|n| n.trim().parse::<u16>().ok())
        .filter(|&n| (1024..32767).contains(&n));
    let mut keys: Vec<[u16; 4]> = vec![[KEY_RASTER_TYPE, 0, 1, RASTER_PIXEL_IS_AREA]];
    let mut ascii = None;
    match (epsg, crs) {
        (Some(code), _) if (4000..5000).contains(&code) => {
            keys.push([KEY_MODEL_TYPE, 0, 1, MODEL_GEOGRAPHIC]);
            keys.push([KEY_GEOGRAPHIC_TYPE, 0, 1, code]);
        }
        (Some(code), _) => {
            keys.push([KEY_MODEL_TYPE, 0, 1, MODEL_PROJECTED]);
            keys.push([KEY_PROJECTED_TYPE, 0, 1, code]);
        }
        (None, Some(text)) => {
            // GeoAsciiParams strings end with '|'; the text must not hold one itself.
            let text: String = text
                .chars()
                .map(|c| if c == '|' { '/' } else { c })
                .collect();
            let len = u16::try_from(text.len() + 1).unwrap_or(u16::MAX);
            keys.push([KEY_CITATION, GEO_ASCII, len, 0]);
            ascii = Some(format!("{text}|"));
        }
        (None, None) => {}
    }
    keys.sort_by_key(|k| k[0]);
    let mut dir = vec![1, 1, 0, keys.len() as u16];
    dir.extend(keys.into_iter().flatten());
    (dir, ascii)
}

/// GDAL_NODATA's text: the grid's nodata is NaN.
const NODATA: &str = "nan";

impl Dem {
    /// Writes the DEM as a GeoTIFF (see the module docs of `dem::geotiff`), through a
    /// temporary file beside `path` renamed into place, so a failure leaves no partial
    /// file under the name asked for.
    pub fn write_geotiff(&self, path: impl AsRef<Path>) -> Result<(), DemError> {
        let path = path.as_ref();
        super::write_atomically(path, |tmp| self.write_geotiff_to(tmp, path))
    }

    fn write_geotiff_to(&self, tmp: &Path, path: &Path) -> Result<(), DemError> {
        let io_err = |source| DemError::Io {
            path: path.into(),
            source,
        };
        let tiff_err = |source| DemError::TiffWrite {
            path: path.into(),
            source,
        };
        let file = std::fs::File::create(tmp).map_err(io_err)?;
        let mut out = BufWriter::new(file);
        let mut enc = TiffEncoder::new(&mut out)
            .map_err(tiff_err)?
            .with_compression(Compression::Deflate(DeflateLevel::Balanced));
        // Dem::new bounds the cell count by MAX_CELLS (2^28), so both sides fit u32.
        let (w, h) = (self.width as u32, self.height as u32);
        let mut image = enc.new_image::<Gray32Float>(w, h).map_err(tiff_err)?;
        let GeoTransform {
            left,
            top,
            cell_width,
            cell_height,
        } = self.geo;
        let (keys, ascii) = geo_keys(self.crs.as_deref());
        let dir = image.encoder();
        dir.write_tag(
            Tag::Unknown(PIXEL_SCALE),
            &[cell_width, cell_height, 0.0][..],
        )
        .map_err(tiff_err)?;
        dir.write_tag(Tag::Unknown(TIEPOINT), &[0.0, 0.0, 0.0, left, top, 0.0][..])
            .map_err(tiff_err)?;
        dir.write_tag(Tag::Unknown(GEO_KEYS), &keys[..])
            .map_err(tiff_err)?;
        if let Some(text) = &ascii {
            dir.write_tag(Tag::Unknown(GEO_ASCII), text.as_str())
                .map_err(tiff_err)?;
        }
        dir.write_tag(Tag::Unknown(GDAL_NODATA), NODATA)
            .map_err(tiff_err)?;
        image.write_data(&self.values).map_err(tiff_err)?;
        let file = out.into_inner().map_err(|e| io_err(e.into_error()))?;
        file.sync_all().map_err(io_err)
    }
}
