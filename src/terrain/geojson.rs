//! An [`Extent`] as GeoJSON: what `dunetess trim` writes and `dunetess grid --trim`
//! reads, and what GIS tools show over a DEM.
//!
//! Written: a FeatureCollection with one Feature whose geometry is a MultiPolygon,
//! coordinates absolute, each number printed in the shortest form that reads back to
//! the same f64 (so a read-back extent is the same extent bit for bit). The CRS goes
//! twice: as the collection's `crs` member in the named form of the 2008 GeoJSON
//! specification (`urn:ogc:def:crs:EPSG::N`, which GDAL and QGIS still read; RFC 7946
//! dropped the member but tells readers to ignore what they do not know), for an EPSG
//! code only, and as the feature's `crs` property, any CRS (WKT too). `max_edge` is a
//! property where known.
//!
//! Read: a FeatureCollection (the union of its features), a Feature, or a bare Polygon
//! or MultiPolygon geometry; features with a `null` geometry are skipped. Rings must be
//! closed (first position repeated at the end) and hold at least 4 positions; extra
//! position members (heights) are ignored; rings of either winding are accepted (RFC
//! 7946 asks readers not to reject them). The CRS is the `crs` property, else the
//! `crs` member. Every error names the file and the JSON path of the offending value
//! (`$.features[0].geometry.coordinates[2][0][5]`).
//!
//! The `geojson` crate holds the model, writes it and decodes each feature or geometry;
//! this module adds what an extent needs on top (polygons only, closed rings, the CRS in
//! either form) and the paths: the crate's decoder says what is wrong but not where, so
//! the collection is walked feature by feature, and a coordinates array the crate refuses
//! is searched for its first value that is not a number.

use std::path::{Path, PathBuf};

use geojson::{
    Feature, FeatureCollection, Geometry, GeometryValue, JsonObject, JsonValue, Position,
};
use serde_json::json;

use super::trim::{Extent, ExtentError, Polygon, Ring};

/// The named-CRS prefix for EPSG codes.
const URN: &str = "urn:ogc:def:crs:EPSG::";

/// Why a GeoJSON extent could not be read or written; every variant names the file.
#[derive(Debug, thiserror::Error)]
pub enum GeoJsonError {
    /// The file could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The file system's error.
        source: std::io::Error,
    },
    /// Not JSON.
    #[error("{}:{line}:{column}: not JSON: {message}", path.display())]
    Json {
        /// The file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// The parser's message.
        message: String,
    },
    /// JSON that is not the GeoJSON expected.
    #[error("{}: {at}: expected {expected}", path.display())]
    Shape {
        /// The file.
        path: PathBuf,
        /// The JSON path of the value.
        at: String,
        /// What should be there.
        expected: &'static str,
    },
    /// JSON the `geojson` crate does not decode as a feature or geometry.
    #[error("{}: {at}: not a GeoJSON feature or geometry: {source}", path.display())]
    Decode {
        /// The file.
        path: PathBuf,
        /// The JSON path of the feature or geometry.
        at: String,
        /// The decoder's error.
        source: serde_json::Error,
    },
    /// No polygon in the file.
    #[error("{}: no Polygon or MultiPolygon geometry: the extent would be empty", path.display())]
    Empty {
        /// The file.
        path: PathBuf,
    },
    /// Polygons that do not make an extent (a ring enclosing no area).
    #[error("{}: {source}", path.display())]
    Extent {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        source: ExtentError,
    },
}

/// The EPSG code of a CRS written `EPSG:N`.
fn epsg(crs: &str) -> Option<u32> {
    crs.strip_prefix("EPSG:")?.trim().parse().ok()
}

/// A ring as GeoJSON positions: the first one repeated at the end.
fn closed_ring(ring: &Ring) -> Vec<Position> {
    ring.iter()
        .chain(ring.first())
        .map(|&p| Position::from(p))
        .collect()
}

impl Extent {
    /// The extent as GeoJSON text (see the module docs of `terrain::geojson`).
    #[must_use]
    pub fn to_geojson(&self) -> String {
        let polygons = self
            .polygons()
            .iter()
            .map(|p| {
                std::iter::once(&p.outer)
                    .chain(&p.holes)
                    .map(closed_ring)
                    .collect()
            })
            .collect();
        let mut properties = JsonObject::new();
        if let Some(crs) = self.crs() {
            properties.insert("crs".into(), json!(crs));
        }
        if let Some(m) = self.max_edge() {
            properties.insert("max_edge".into(), json!(m));
        }
        let feature = Feature {
            geometry: Some(Geometry::new(GeometryValue::MultiPolygon {
                coordinates: polygons,
            })),
            properties: Some(properties),
            ..Feature::default()
        };
        let crs_member = self.crs().and_then(epsg).map(|code| {
            let name = json!({"type": "name", "properties": {"name": format!("{URN}{code}")}});
            JsonObject::from_iter([("crs".to_string(), name)])
        });
        let collection = FeatureCollection {
            bbox: None,
            features: vec![feature],
            foreign_members: crs_member,
        };
        // Serialising plain numbers and strings into a String cannot fail.
        let mut text = serde_json::to_string_pretty(&collection).unwrap_or_default();
        text.push('\n');
        text
    }

    /// Writes [`Extent::to_geojson`] to `path` through a temporary file renamed into
    /// place.
    pub fn write_geojson(&self, path: &Path) -> Result<(), GeoJsonError> {
        crate::atomic_file::write(path, self.to_geojson().as_bytes()).map_err(|source| {
            GeoJsonError::Io {
                path: path.into(),
                source,
            }
        })
    }

    /// Reads a GeoJSON extent file (see the module docs of `terrain::geojson`).
    pub fn read_geojson(path: &Path) -> Result<Extent, GeoJsonError> {
        let text = std::fs::read_to_string(path).map_err(|source| GeoJsonError::Io {
            path: path.into(),
            source,
        })?;
        Extent::from_geojson(&text, path)
    }

    /// [`Extent::read_geojson`] on text; `path` only names the file in errors.
    pub fn from_geojson(text: &str, path: &Path) -> Result<Extent, GeoJsonError> {
        let root: JsonValue = serde_json::from_str(text).map_err(|e| GeoJsonError::Json {
            path: path.into(),
            line: e.line(),
            column: e.column(),
            message: e.to_string(),
        })?;
        let r = Reader { path };
        let obj = root.as_object().ok_or_else(|| r.shape("$", "an object"))?;
        let kind = obj
            .get("type")
            .ok_or_else(|| r.shape("$.type", "a member here (it is missing)"))?
            .as_str()
            .ok_or_else(|| r.shape("$.type", "a string"))?;
        let mut extent = Parts::default();
        match kind {
            "FeatureCollection" => {
                let features = obj
                    .get("features")
                    .and_then(JsonValue::as_array)
                    .ok_or_else(|| r.shape("$.features", "an array of features"))?;
                for (i, f) in features.iter().enumerate() {
                    let at = format!("$.features[{i}]");
                    r.feature(&r.decode::<Feature>(f, &at)?, &at, &mut extent)?;
                }
            }
            "Feature" => r.feature(&r.decode::<Feature>(&root, "$")?, "$", &mut extent)?,
            _ => r.geometry(&r.decode::<Geometry>(&root, "$")?, "$", &mut extent)?,
        }
        if extent.crs.is_none()
            && let Some(member) = obj.get("crs")
        {
            extent.crs = r.crs_member(member)?;
        }
        if extent.polygons.is_empty() {
            return Err(GeoJsonError::Empty { path: path.into() });
        }
        Extent::new(extent.polygons, extent.crs, extent.max_edge).map_err(|source| {
            GeoJsonError::Extent {
                path: path.into(),
                source,
            }
        })
    }
}

/// What the features read so far add up to.
#[derive(Default)]
struct Parts {
    polygons: Vec<Polygon>,
    crs: Option<String>,
    max_edge: Option<f64>,
}

/// The checks on the decoded features, naming the file in their errors.
struct Reader<'a> {
    path: &'a Path,
}

impl Reader<'_> {
    fn shape(&self, at: &str, expected: &'static str) -> GeoJsonError {
        GeoJsonError::Shape {
            path: self.path.into(),
            at: at.to_string(),
            expected,
        }
    }

    /// The crate's decoding of `v` (found at `at`); a refusal names the first value
    /// in the coordinates that is not a number where there is one, else `at`.
    fn decode<T: serde::de::DeserializeOwned>(
        &self,
        v: &JsonValue,
        at: &str,
    ) -> Result<T, GeoJsonError> {
        T::deserialize(v).map_err(|source| {
            let coordinates = v.get("geometry").unwrap_or(v).get("coordinates");
            let prefix = if v.get("geometry").is_some() {
                format!("{at}.geometry.coordinates")
            } else {
                format!("{at}.coordinates")
            };
            match coordinates.and_then(|c| first_non_number(c, &prefix)) {
                Some(leaf) => self.shape(&leaf, "a number (positions are arrays of numbers)"),
                None => GeoJsonError::Decode {
                    path: self.path.into(),
                    at: at.to_string(),
                    source,
                },
            }
        })
    }

    fn feature(&self, f: &Feature, at: &str, parts: &mut Parts) -> Result<(), GeoJsonError> {
        if let Some(props) = &f.properties {
            let pat = format!("{at}.properties");
            if let Some(c) = props.get("crs") {
                let c = c
                    .as_str()
                    .ok_or_else(|| self.shape(&format!("{pat}.crs"), "a string"))?;
                parts.crs.get_or_insert_with(|| c.to_string());
            }
            if let Some(m) = props.get("max_edge") {
                let m = m
                    .as_f64()
                    .ok_or_else(|| self.shape(&format!("{pat}.max_edge"), "a number"))?;
                parts.max_edge.get_or_insert(m);
            }
        }
        match &f.geometry {
            None => Ok(()),
            Some(g) => self.geometry(g, &format!("{at}.geometry"), parts),
        }
    }

    fn geometry(&self, g: &Geometry, at: &str, parts: &mut Parts) -> Result<(), GeoJsonError> {
        let cat = format!("{at}.coordinates");
        match &g.value {
            GeometryValue::Polygon { coordinates } => {
                parts.polygons.push(self.polygon(coordinates, &cat)?);
            }
            GeometryValue::MultiPolygon { coordinates } => {
                for (i, p) in coordinates.iter().enumerate() {
                    parts
                        .polygons
                        .push(self.polygon(p, &format!("{cat}[{i}]"))?);
                }
            }
            _ => {
                return Err(self.shape(
                    &format!("{at}.type"),
                    "\"Polygon\" or \"MultiPolygon\" (or a Feature or FeatureCollection of them)",
                ));
            }
        }
        Ok(())
    }

    fn polygon(&self, rings: &[Vec<Position>], at: &str) -> Result<Polygon, GeoJsonError> {
        if rings.is_empty() {
            return Err(self.shape(at, "at least one ring (the outer one)"));
        }
        let mut out = rings
            .iter()
            .enumerate()
            .map(|(i, r)| self.ring(r, &format!("{at}[{i}]")))
            .collect::<Result<Vec<Ring>, _>>()?;
        let outer = out.remove(0);
        Ok(Polygon { outer, holes: out })
    }

    fn ring(&self, positions: &[Position], at: &str) -> Result<Ring, GeoJsonError> {
        if positions.len() < 4 {
            return Err(self.shape(at, "a ring of at least 4 positions"));
        }
        let mut ring = positions
            .iter()
            .enumerate()
            .map(|(i, p)| match p.as_slice() {
                [x, y, ..] => Ok([*x, *y]),
                _ => Err(self.shape(
                    &format!("{at}[{i}]"),
                    "a position [x, y] of at least two numbers",
                )),
            })
            .collect::<Result<Ring, GeoJsonError>>()?;
        if ring.first() != ring.last() {
            let last = format!("{at}[{}]", positions.len() - 1);
            return Err(self.shape(&last, "the ring's first position again (a closed ring)"));
        }
        ring.pop();
        Ok(ring)
    }

    /// The CRS of a named `crs` member, `None` for other forms (linked CRSs).
    fn crs_member(&self, member: &JsonValue) -> Result<Option<String>, GeoJsonError> {
        let Some(obj) = member.as_object() else {
            return Ok(None);
        };
        if obj.get("type").and_then(JsonValue::as_str) != Some("name") {
            return Ok(None);
        }
        let name = obj
            .get("properties")
            .and_then(|p| p.get("name"))
            .and_then(JsonValue::as_str)
            .ok_or_else(|| self.shape("$.crs.properties.name", "a string naming the CRS"))?;
        let code = name
            .strip_prefix(URN)
            .or_else(|| name.strip_prefix("urn:ogc:def:crs:EPSG:"))
            .or_else(|| name.strip_prefix("EPSG:"))
            .and_then(|n| n.trim_start_matches(':').parse::<u32>().ok());
        Ok(Some(match code {
            Some(code) => format!("EPSG:{code}"),
            None => name.to_string(),
        }))
    }
}

/// The JSON path of the first value under `v` (at `at`) that is neither an array nor a
/// number, in document order.
fn first_non_number(v: &JsonValue, at: &str) -> Option<String> {
    match v {
        JsonValue::Number(_) => None,
        JsonValue::Array(items) => items
            .iter()
            .enumerate()
            .find_map(|(i, item)| first_non_number(item, &format!("{at}[{i}]"))),
        _ => Some(at.to_string()),
    }
}
