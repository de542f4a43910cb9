//! A [`Dem`] as an OpenEXR file: one f32 channel `height`, rows top-down as the DEM
//! stores them (EXR's own order), and the georeferencing as custom header attributes,
//! so a DEM can go to tools that read EXR (and to the correlation) with nothing lost:
//!
//! | attribute | type | holds |
//! | --- | --- | --- |
//! | `dunetess.left`, `dunetess.top` | double | the grid's upper-left corner |
//! | `dunetess.cellWidth`, `dunetess.cellHeight` | double | the cell size |
//! | `dunetess.crs` | string | `EPSG:N` or WKT, only where known |
//!
//! Doubles, not floats: a UTM northing needs f64 to keep the centimetre. On reading,
//! the channel may also be called `Z` (or be the file's only channel), the name other
//! tools give a single height channel.

use std::path::Path;

use exr::meta::attribute::{AttributeValue, Text};
use exr::prelude::{
    AnyChannel, AnyChannels, FlatSamples, Image, WritableImage, read_first_flat_layer_from_file,
};

use super::{Dem, DemError, GeoTransform, GridError, MAX_CELLS};

/// The height channel's name.
pub(super) const CHANNEL: &str = "height";
const LEFT: &str = "dunetess.left";
const TOP: &str = "dunetess.top";
const CELL_WIDTH: &str = "dunetess.cellWidth";
const CELL_HEIGHT: &str = "dunetess.cellHeight";
const CRS: &str = "dunetess.crs";

impl Dem {
    /// Writes the DEM as an EXR file (see the module docs of `dem::openexr`), through a
    /// temporary file renamed into place.
    pub fn write_exr(&self, path: impl AsRef<Path>) -> Result<(), DemError> {
        let path = path.as_ref();
        let channel = AnyChannel::new(CHANNEL, FlatSamples::F32(self.values.clone()));
        let mut image = Image::from_channels(
            (self.width, self.height),
            AnyChannels::sort(vec![channel].into()),
        );
        let other = &mut image.layer_data.attributes.other;
        let g = self.geo;
        for (name, v) in [
            (LEFT, g.left),
            (TOP, g.top),
            (CELL_WIDTH, g.cell_width),
            (CELL_HEIGHT, g.cell_height),
        ] {
            other.insert(Text::new_or_panic(name), AttributeValue::F64(v));
        }
        if let Some(crs) = &self.crs {
            let text = Text::new_or_none(crs).ok_or_else(|| DemError::ExrAttribute {
                path: path.into(),
                name: CRS,
                expected: "a CRS of byte characters (ASCII or Latin-1) to write",
            })?;
            other.insert(Text::new_or_panic(CRS), AttributeValue::Text(text));
        }
        // One thread, so that equal DEMs are equal files (see field::exr).
        super::write_atomically(path, |tmp| {
            image
                .write()
                .non_parallel()
                .to_file(tmp)
                .map_err(|source| DemError::ExrWrite {
                    path: path.into(),
                    source,
                })
        })
    }

    /// Reads a DEM written by [`Dem::write_exr`] (or any EXR with one height channel
    /// and the attributes of the module docs of `dem::openexr`).
    pub fn read_exr(path: impl AsRef<Path>) -> Result<Dem, DemError> {
        let path = path.as_ref();
        if let Err(source) = std::fs::metadata(path) {
            return Err(DemError::Io {
                path: path.into(),
                source,
            });
        }
        // The header first: a file claiming a huge grid is refused before any decoding.
        let meta =
            exr::meta::MetaData::read_from_file(path, false).map_err(|source| DemError::Exr {
                path: path.into(),
                source,
            })?;
        if let Some(h) = meta.headers.first() {
            let (width, height) = (h.layer_size.0, h.layer_size.1);
            if width.checked_mul(height).is_none_or(|n| n > MAX_CELLS) {
                return Err(DemError::Grid {
                    path: path.into(),
                    source: GridError::TooLarge { width, height },
                });
            }
        }
        let image = read_first_flat_layer_from_file(path).map_err(|source| DemError::Exr {
            path: path.into(),
            source,
        })?;
        let layer = &image.layer_data;
        let (width, height) = (layer.size.0, layer.size.1);
        let list = &layer.channel_data.list;
        let names: Vec<String> = list.iter().map(|c| c.name.to_string()).collect();
        let pick = names
            .iter()
            .position(|n| n == CHANNEL)
            .or_else(|| names.iter().position(|n| n == "Z"))
            .or(if names.len() == 1 { Some(0) } else { None })
            .ok_or_else(|| DemError::ExrChannel {
                path: path.into(),
                found: names.clone(),
            })?;
        let values: Vec<f32> = list[pick].sample_data.values_as_f32().collect();
        let attr = |name: &'static str| {
            let key = Text::new_or_panic(name);
            layer
                .attributes
                .other
                .get(&key)
                .or_else(|| image.attributes.other.get(&key))
        };
        let number = |name: &'static str| match attr(name) {
            Some(AttributeValue::F64(v)) => Ok(*v),
            Some(AttributeValue::F32(v)) => Ok(f64::from(*v)),
            _ => Err(DemError::ExrAttribute {
                path: path.into(),
                name,
                expected: "a double attribute",
            }),
        };
        let geo = GeoTransform {
            left: number(LEFT)?,
            top: number(TOP)?,
            cell_width: number(CELL_WIDTH)?,
            cell_height: number(CELL_HEIGHT)?,
        };
        let crs = match attr(CRS) {
            None => None,
            Some(AttributeValue::Text(t)) => Some(t.to_string()),
            Some(_) => {
                return Err(DemError::ExrAttribute {
                    path: path.into(),
                    name: CRS,
                    expected: "a string attribute",
                });
            }
        };
        Dem::new(width, height, values, geo, crs).map_err(|source| DemError::Grid {
            path: path.into(),
            source,
        })
    }
}
