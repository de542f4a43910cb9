//! Where a fitted surface sits on the Earth: the local origin its coordinates are
//! relative to and the CRS, carried inside the `.lr` file as comment lines.
//!
//! Surfaces are fitted in a survey's local frame (see [`super::cloud`]): the parameter
//! plane is `(x, y)` minus the origin and the coefficient is the height minus the origin's
//! `z`. Every later step (trimming, DEMs, the surface view's points layer) needs that
//! origin and the CRS back, so they travel in the file itself rather than beside it,
//! where they could be lost or mismatched:
//!
//! ```text
//! # LRSPLINE SURFACE
//! # dunetess origin 472000 6150000 0
//! # dunetess crs EPSG:25832
//! #   p1  p2  Nbasis ...
//! ```
//!
//! LRSplines and [`crate::lr::io::read`] skip comment lines before the counts, so such a
//! file still reads anywhere `.lr` files do; a file without the lines has the origin
//! `(0, 0, 0)` and no CRS.

use crate::lr::LrSurface;
use crate::lr::io::{self, ReadError};

/// The local origin and the CRS of a surface, a DEM or a point cloud.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Georef {
    /// Added to local coordinates to give the CRS's coordinates.
    pub origin: [f64; 3],
    /// `EPSG:N` or WKT (on one line), where known.
    pub crs: Option<String>,
}

/// The comment prefix of the georeferencing lines.
const PREFIX: &str = "# dunetess ";

/// Why a `.lr` file's georeferencing lines cannot be read.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GeorefError {
    /// The surface itself is malformed.
    #[error(transparent)]
    Surface(#[from] ReadError),
    /// A `# dunetess origin` line without three finite numbers.
    #[error("line {line}: `# dunetess origin` needs three finite numbers, found `{found}`")]
    Origin {
        /// 1-based line.
        line: usize,
        /// What follows `origin`.
        found: String,
    },
}

impl Georef {
    /// The georeferencing of a point cloud's local frame.
    #[must_use]
    pub fn of_cloud(cloud: &super::PointCloud) -> Georef {
        Georef {
            origin: cloud.origin(),
            crs: cloud.crs().map(str::to_string),
        }
    }

    /// The EPSG code, where the CRS is written `EPSG:N`.
    #[must_use]
    pub fn epsg(&self) -> Option<u16> {
        self.crs
            .as_deref()
            .and_then(|c| c.strip_prefix("EPSG:"))
            .and_then(|n| n.trim().parse().ok())
    }
}

/// Writes `surface` as `.lr` text with the georeferencing lines after the header.
#[must_use]
pub fn write_lr(surface: &LrSurface, georef: &Georef) -> String {
    let text = io::write(surface);
    let (head, rest) = text.split_once('\n').unwrap_or((&text, ""));
    let mut out = String::with_capacity(text.len() + 128);
    out.push_str(head);
    out.push('\n');
    let [x, y, z] = georef.origin;
    out.push_str(&format!("{PREFIX}origin {x:?} {y:?} {z:?}\n"));
    if let Some(crs) = &georef.crs {
        // WKT can span lines; a comment cannot.
        let one_line: String = crs
            .chars()
            .map(|c| if c == '\n' || c == '\r' { ' ' } else { c })
            .collect();
        out.push_str(&format!("{PREFIX}crs {one_line}\n"));
    }
    out.push_str(rest);
    out
}

/// Reads `.lr` text and its georeferencing lines (origin `(0, 0, 0)` and no CRS where
/// the file has none).
pub fn read_lr(text: &str) -> Result<(LrSurface, Georef), GeorefError> {
    let surface = io::read(text)?;
    let mut georef = Georef::default();
    for (i, line) in text.lines().enumerate() {
        if !line.starts_with('#') {
            // The georeferencing lines are part of the header block.
            break;
        }
        let Some(rest) = line.strip_prefix(PREFIX) else {
            continue;
        };
        if let Some(v) = rest.strip_prefix("origin") {
            let nums: Vec<f64> = v
                .split_whitespace()
                .map(str::parse::<f64>)
                .collect::<Result<_, _>>()
                .unwrap_or_default();
            if nums.len() != 3 || !nums.iter().all(|x| x.is_finite()) {
                return Err(GeorefError::Origin {
                    line: i + 1,
                    found: v.trim().chars().take(60).collect(),
                });
            }
            georef.origin = [nums[0], nums[1], nums[2]];
        } else if let Some(v) = rest.strip_prefix("crs ") {
            let v = v.trim();
            if !v.is_empty() {
                georef.crs = Some(v.to_string());
            }
        }
    }
    Ok((surface, georef))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plane() -> LrSurface {
        let mut s = LrSurface::from_tensor(
            [2, 2],
            &[0.0, 0.0, 1.0, 1.0],
            &[0.0, 0.0, 1.0, 1.0],
            &[0.0, 1.0, 2.0, 3.0],
            1,
        )
        .expect("a bilinear patch");
        s.set_coefficients(1, |b| vec![b.knots_u[1] + 2.0 * b.knots_v[1]])
            .expect("finite");
        s
    }

    #[test]
    fn origin_and_crs_round_trip_and_the_file_stays_an_lr_file() {
        let s = plane();
        let g = Georef {
            origin: [472_000.25, 6_150_000.0, -12.5],
            crs: Some("EPSG:25832".into()),
        };
        let text = write_lr(&s, &g);
        let (back, g2) = read_lr(&text).expect("reads");
        assert_eq!(g2, g);
        assert_eq!(g2.epsg(), Some(25832));
        assert_eq!(io::write(&back), io::write(&s));
        // The plain reader sees the same surface.
        assert_eq!(io::write(&io::read(&text).expect("plain")), io::write(&s));
    }

    #[test]
    fn a_file_without_the_lines_is_at_the_origin_and_a_bad_origin_is_named() {
        let text = io::write(&plane());
        assert_eq!(read_lr(&text).expect("reads").1, Georef::default());
        let bad = text.replacen('\n', "\n# dunetess origin 1 two 3\n", 1);
        match read_lr(&bad) {
            Err(GeorefError::Origin { line: 2, found }) => assert_eq!(found, "1 two 3"),
            other => panic!("expected an origin error, got {other:?}"),
        }
    }

    #[test]
    fn multi_line_wkt_is_kept_on_one_line() {
        let g = Georef {
            origin: [0.0; 3],
            crs: Some("PROJCS[\"x\",\n GEOGCS[\"y\"]]".into()),
        };
        let (_, g2) = read_lr(&write_lr(&plane(), &g)).expect("reads");
        assert_eq!(g2.crs.as_deref(), Some("PROJCS[\"x\",  GEOGCS[\"y\"]]"));
        assert_eq!(g2.epsg(), None);
    }
}
