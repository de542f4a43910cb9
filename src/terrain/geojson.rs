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

use std::path::{Path, PathBuf};

use serde_json::{Map, Value, json};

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

fn ring_json(ring: &Ring) -> Value {
    // GeoJSON rings repeat their first position at the end.
    let closed = ring.iter().chain(ring.first());
    Value::Array(closed.map(|p| json!([p[0], p[1]])).collect())
}

impl Extent {
    /// The extent as GeoJSON text (see the module docs of `terrain::geojson`).
    #[must_use]
    pub fn to_geojson(&self) -> String {
        let coordinates: Vec<Value> = self
            .polygons()
            .iter()
            .map(|p| {
                let rings = std::iter::once(&p.outer).chain(&p.holes);
                Value::Array(rings.map(ring_json).collect())
            })
            .collect();
        let mut properties = Map::new();
        if let Some(crs) = self.crs() {
            properties.insert("crs".into(), json!(crs));
        }
        if let Some(m) = self.max_edge() {
            properties.insert("max_edge".into(), json!(m));
        }
        let mut root = Map::new();
        root.insert("type".into(), json!("FeatureCollection"));
        if let Some(code) = self.crs().and_then(epsg) {
            root.insert(
                "crs".into(),
                json!({"type": "name", "properties": {"name": format!("{URN}{code}")}}),
            );
        }
        root.insert(
            "features".into(),
            json!([{
                "type": "Feature",
                "properties": properties,
                "geometry": {"type": "MultiPolygon", "coordinates": coordinates},
            }]),
        );
        let mut text = serde_json::to_string_pretty(&Value::Object(root))
            .unwrap_or_else(|_| String::from("{}"));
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
        let root: Value = serde_json::from_str(text).map_err(|e| GeoJsonError::Json {
            path: path.into(),
            line: e.line(),
            column: e.column(),
            message: e.to_string(),
        })?;
        let r = Reader { path };
        let mut polygons = Vec::new();
        let mut crs = None;
        let mut max_edge = None;
        let obj = r.object(&root, "$")?;
        match r.type_of(obj, "$")? {
            "FeatureCollection" => {
                let features = r.array(r.member(obj, "features", "$")?, "$.features")?;
                for (i, f) in features.iter().enumerate() {
                    let at = format!("$.features[{i}]");
                    r.feature(f, &at, &mut polygons, &mut crs, &mut max_edge)?;
                }
            }
            "Feature" => r.feature(&root, "$", &mut polygons, &mut crs, &mut max_edge)?,
            _ => r.geometry(obj, "$", &mut polygons)?,
        }
        if crs.is_none()
            && let Some(member) = obj.get("crs")
        {
            crs = r.crs_member(member)?;
        }
        if polygons.is_empty() {
            return Err(GeoJsonError::Empty { path: path.into() });
        }
        Extent::new(polygons, crs, max_edge).map_err(|source| GeoJsonError::Extent {
            path: path.into(),
            source,
        })
    }
}

/// The walk over the JSON tree, naming the file in its errors.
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

    fn object<'v>(&self, v: &'v Value, at: &str) -> Result<&'v Map<String, Value>, GeoJsonError> {
        v.as_object().ok_or_else(|| self.shape(at, "an object"))
    }

    fn array<'v>(&self, v: &'v Value, at: &str) -> Result<&'v Vec<Value>, GeoJsonError> {
        v.as_array().ok_or_else(|| self.shape(at, "an array"))
    }

    fn member<'v>(
        &self,
        obj: &'v Map<String, Value>,
        name: &'static str,
        at: &str,
    ) -> Result<&'v Value, GeoJsonError> {
        obj.get(name)
            .ok_or_else(|| self.shape(&format!("{at}.{name}"), "a member here (it is missing)"))
    }

    fn type_of<'v>(&self, obj: &'v Map<String, Value>, at: &str) -> Result<&'v str, GeoJsonError> {
        self.member(obj, "type", at)?
            .as_str()
            .ok_or_else(|| self.shape(&format!("{at}.type"), "a string"))
    }

    fn feature(
        &self,
        f: &Value,
        at: &str,
        polygons: &mut Vec<Polygon>,
        crs: &mut Option<String>,
        max_edge: &mut Option<f64>,
    ) -> Result<(), GeoJsonError> {
        let obj = self.object(f, at)?;
        if self.type_of(obj, at)? != "Feature" {
            return Err(self.shape(&format!("{at}.type"), "\"Feature\""));
        }
        if let Some(props) = obj.get("properties").filter(|p| !p.is_null()) {
            let pat = format!("{at}.properties");
            let props = self.object(props, &pat)?;
            if let Some(c) = props.get("crs") {
                let c = c
                    .as_str()
                    .ok_or_else(|| self.shape(&format!("{pat}.crs"), "a string"))?;
                crs.get_or_insert_with(|| c.to_string());
            }
            if let Some(m) = props.get("max_edge") {
                let m = m
                    .as_f64()
                    .ok_or_else(|| self.shape(&format!("{pat}.max_edge"), "a number"))?;
                max_edge.get_or_insert(m);
            }
        }
        let gat = format!("{at}.geometry");
        match self.member(obj, "geometry", at)? {
            Value::Null => Ok(()),
            g => self.geometry(self.object(g, &gat)?, &gat, polygons),
        }
    }

    fn geometry(
        &self,
        g: &Map<String, Value>,
        at: &str,
        polygons: &mut Vec<Polygon>,
    ) -> Result<(), GeoJsonError> {
        let cat = format!("{at}.coordinates");
        match self.type_of(g, at)? {
            "Polygon" => {
                let c = self.member(g, "coordinates", at)?;
                polygons.push(self.polygon(c, &cat)?);
            }
            "MultiPolygon" => {
                let c = self.array(self.member(g, "coordinates", at)?, &cat)?;
                for (i, p) in c.iter().enumerate() {
                    polygons.push(self.polygon(p, &format!("{cat}[{i}]"))?);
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

    fn polygon(&self, v: &Value, at: &str) -> Result<Polygon, GeoJsonError> {
        let rings = self.array(v, at)?;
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

    fn ring(&self, v: &Value, at: &str) -> Result<Ring, GeoJsonError> {
        let positions = self.array(v, at)?;
        if positions.len() < 4 {
            return Err(self.shape(at, "a ring of at least 4 positions"));
        }
        let mut ring = positions
            .iter()
            .enumerate()
            .map(|(i, p)| {
                let pat = format!("{at}[{i}]");
                let p = self.array(p, &pat)?;
                let num = |k: usize| {
                    p.get(k).and_then(Value::as_f64).ok_or_else(|| {
                        self.shape(&pat, "a position [x, y] of at least two numbers")
                    })
                };
                Ok([num(0)?, num(1)?])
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
    fn crs_member(&self, member: &Value) -> Result<Option<String>, GeoJsonError> {
        let Some(obj) = member.as_object() else {
            return Ok(None);
        };
        if obj.get("type").and_then(Value::as_str) != Some("name") {
            return Ok(None);
        }
        let name = obj
            .get("properties")
            .and_then(|p| p.get("name"))
            .and_then(Value::as_str)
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
