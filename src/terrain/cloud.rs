//! A point cloud as the terrain workflow and the points layer read it, and the one
//! entry point that reads any supported file ([`read_points`]).
//!
//! Coordinates: surveys come in projected coordinates (UTM northings near 6.5e6 m) with
//! centimetre or better resolution, and the later steps work near the data. The cloud
//! keeps an f64 `origin` and every point as f64 coordinates relative to it. The origin is
//! the bounding box's minimum corner rounded down to whole units, so it is short to
//! write (a scene's `origin` can name it) and every relative coordinate is at least 0.
//! Relative coordinates are f64, not f32, so that nothing is lost before a consumer
//! chooses its own frame: for coordinates within a factor of two of the origin (any
//! projected survey tile) the subtraction is exact (Sterbenz's lemma) and
//! `origin + relative` gives back the file's value bit for bit; elsewhere (heights near
//! 0) it is rounded once, to 2^-53 of the relative coordinate.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use super::las::read_las;
use super::xyz::read_xyz;

/// Points in a local frame: `origin + relative[i]` is point `i` in the file's
/// coordinates, with an optional ASPRS classification per point and the CRS.
#[derive(Clone, Debug, PartialEq)]
pub struct PointCloud {
    origin: [f64; 3],
    relative: Vec<[f64; 3]>,
    classes: Option<Vec<u8>>,
    crs: Option<String>,
}

/// Why a [`PointCloud`] cannot be made from the points given.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum PointCloudError {
    /// No points.
    #[error("no points")]
    Empty,
    /// A coordinate is NaN or infinite.
    #[error("point {index} has a coordinate that is not finite")]
    NonFinite {
        /// The point's index.
        index: usize,
    },
    /// The classification does not have one class per point.
    #[error("{classes} classes for {points} points")]
    ClassCount {
        /// Points given.
        points: usize,
        /// Classes given.
        classes: usize,
    },
    /// A class filter asked of points that carry no classification.
    #[error(
        "classes {} asked for, but the points have no classification",
        list(wanted)
    )]
    NoClassification {
        /// The classes asked for.
        wanted: Vec<u8>,
    },
    /// A class filter that keeps no point.
    #[error(
        "no point of classes {} (the points have classes {})",
        list(wanted),
        list(present)
    )]
    EmptySelection {
        /// The classes asked for.
        wanted: Vec<u8>,
        /// The classes the points have.
        present: Vec<u8>,
    },
}

/// `1, 2, 7` (or `none` for an empty list).
fn list(classes: &[u8]) -> String {
    if classes.is_empty() {
        return "none".into();
    }
    classes
        .iter()
        .map(u8::to_string)
        .collect::<Vec<_>>()
        .join(", ")
}

impl PointCloud {
    /// A cloud of `points` in absolute (file) coordinates; the origin is chosen as the
    /// module docs say. `classes`, where given, holds one class per point.
    pub fn from_absolute(
        points: &[[f64; 3]],
        classes: Option<Vec<u8>>,
        crs: Option<String>,
    ) -> Result<PointCloud, PointCloudError> {
        Self::from_absolute_vec(points.to_vec(), classes, crs)
    }

    /// As [`Self::from_absolute`], taking the points by value: their buffer becomes the
    /// relative coordinates, so a large cloud is never held twice.
    pub fn from_absolute_vec(
        mut points: Vec<[f64; 3]>,
        classes: Option<Vec<u8>>,
        crs: Option<String>,
    ) -> Result<PointCloud, PointCloudError> {
        if points.is_empty() {
            return Err(PointCloudError::Empty);
        }
        if let Some(index) = points.iter().position(|p| !p.iter().all(|c| c.is_finite())) {
            return Err(PointCloudError::NonFinite { index });
        }
        if let Some(c) = &classes
            && c.len() != points.len()
        {
            return Err(PointCloudError::ClassCount {
                points: points.len(),
                classes: c.len(),
            });
        }
        let mut origin = points[0];
        for p in &points {
            for k in 0..3 {
                origin[k] = origin[k].min(p[k]);
            }
        }
        let origin = origin.map(f64::floor);
        for p in &mut points {
            *p = [p[0] - origin[0], p[1] - origin[1], p[2] - origin[2]];
        }
        Ok(PointCloud {
            origin,
            relative: points,
            classes,
            crs,
        })
    }

    /// The same points in the local frame of `origin`: how the tiles of one survey are
    /// put in one frame, so their surfaces' domains meet exactly. Each coordinate is
    /// rebuilt as `(old origin + relative) - origin`, exact for the projected
    /// coordinates of a survey (see the module docs).
    #[must_use]
    pub fn reframed(&self, origin: [f64; 3]) -> PointCloud {
        let relative = self
            .absolute_points()
            .map(|p| [p[0] - origin[0], p[1] - origin[1], p[2] - origin[2]])
            .collect();
        PointCloud {
            origin,
            relative,
            classes: self.classes.clone(),
            crs: self.crs.clone(),
        }
    }

    /// The local origin, in the file's coordinates.
    #[must_use]
    pub fn origin(&self) -> [f64; 3] {
        self.origin
    }

    /// Every point relative to [`Self::origin`], in file order.
    #[must_use]
    pub fn relative(&self) -> &[[f64; 3]] {
        &self.relative
    }

    /// Point `i` in the file's coordinates (`origin + relative`), or `None` past the end.
    #[must_use]
    pub fn absolute(&self, i: usize) -> Option<[f64; 3]> {
        let r = self.relative.get(i)?;
        let o = self.origin;
        Some([o[0] + r[0], o[1] + r[1], o[2] + r[2]])
    }

    /// Every point in the file's coordinates, in file order.
    pub fn absolute_points(&self) -> impl Iterator<Item = [f64; 3]> + '_ {
        let o = self.origin;
        self.relative
            .iter()
            .map(move |r| [o[0] + r[0], o[1] + r[1], o[2] + r[2]])
    }

    /// How many points.
    #[must_use]
    pub fn len(&self) -> usize {
        self.relative.len()
    }

    /// Never true for a cloud that was built (a cloud holds at least one point); here for
    /// the `len` convention.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.relative.is_empty()
    }

    /// The ASPRS class of each point, where the file has them.
    #[must_use]
    pub fn classes(&self) -> Option<&[u8]> {
        self.classes.as_deref()
    }

    /// How many points of each class, by class; `None` without classification.
    #[must_use]
    pub fn class_counts(&self) -> Option<BTreeMap<u8, usize>> {
        let classes = self.classes.as_ref()?;
        let mut counts = BTreeMap::new();
        for &c in classes {
            *counts.entry(c).or_insert(0) += 1;
        }
        Some(counts)
    }

    /// The coordinate reference system: `EPSG:N` or WKT, where the file says.
    #[must_use]
    pub fn crs(&self) -> Option<&str> {
        self.crs.as_deref()
    }

    /// The points whose class is one of `wanted`, in file order, in the same origin.
    pub fn select_classes(&self, wanted: &[u8]) -> Result<PointCloud, PointCloudError> {
        let Some(classes) = &self.classes else {
            return Err(PointCloudError::NoClassification {
                wanted: wanted.to_vec(),
            });
        };
        let (relative, kept): (Vec<[f64; 3]>, Vec<u8>) = self
            .relative
            .iter()
            .zip(classes)
            .filter(|(_, c)| wanted.contains(c))
            .map(|(p, &c)| (*p, c))
            .unzip();
        if relative.is_empty() {
            let mut wanted = wanted.to_vec();
            wanted.sort_unstable();
            wanted.dedup();
            return Err(PointCloudError::EmptySelection {
                wanted,
                present: self
                    .class_counts()
                    .map(|m| m.into_keys().collect())
                    .unwrap_or_default(),
            });
        }
        Ok(PointCloud {
            origin: self.origin,
            relative,
            classes: Some(kept),
            crs: self.crs.clone(),
        })
    }
}

/// Why a point-cloud file could not be read; every variant names the file.
#[derive(Debug, thiserror::Error)]
pub enum CloudError {
    /// The file could not be opened or read.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The file system's error.
        source: std::io::Error,
    },
    /// An extension [`read_points`] does not know.
    #[error("{path}: unknown point-cloud extension (expected .xyz, .txt, .csv, .las or .laz)")]
    Extension {
        /// The file.
        path: PathBuf,
    },
    /// A line of an XYZ file is not UTF-8 text.
    #[error("{path}:{line}: not UTF-8 text")]
    NotText {
        /// The file.
        path: PathBuf,
        /// The line, from 1.
        line: usize,
    },
    /// A line of an XYZ file is not a point.
    #[error("{path}:{line}: expected {expected}, found `{found}`")]
    Syntax {
        /// The file.
        path: PathBuf,
        /// The line, from 1.
        line: usize,
        /// What the line should hold.
        expected: &'static str,
        /// What it holds (cut to 80 characters).
        found: String,
    },
    /// The last line of an XYZ file has no line end and is not a whole point: the file
    /// was cut short.
    #[error(
        "{path}:{line}: the file ends inside this line (`{found}`), before a whole point: \
         expected three numbers x y z and a line end (is the file cut short?)"
    )]
    CutShort {
        /// The file.
        path: PathBuf,
        /// The last line, from 1.
        line: usize,
        /// What it holds (cut to 80 characters).
        found: String,
    },
    /// A coordinate of an XYZ file is NaN or infinite.
    #[error("{path}:{line}: coordinate `{value}` is not finite (expected a finite number)")]
    NonFinite {
        /// The file.
        path: PathBuf,
        /// The line, from 1.
        line: usize,
        /// The coordinate as written.
        value: String,
    },
    /// The LAS/LAZ reader failed (header, VLRs or point data).
    #[error("{path}: {source}")]
    Las {
        /// The file.
        path: PathBuf,
        /// The reader's error.
        source: las::Error,
    },
    /// A LAS/LAZ file whose sizes cannot be right (see [`super::las::preflight`]).
    #[error("{path}: corrupt LAS/LAZ: {what}")]
    Corrupt {
        /// The file.
        path: PathBuf,
        /// What is impossible.
        what: super::las::LasDamage,
    },
    /// A LAS/LAZ file that ends before the points its header declares.
    #[error("{path}: {}", truncated(*read, *declared))]
    Truncated {
        /// The file.
        path: PathBuf,
        /// Whole points before the end, where known: an uncompressed file's records have a
        /// fixed size; a LAZ file's are decoded up to the cut, which needs chunks of a fixed
        /// size (variable-size chunks are delimited only by the chunk table at the end,
        /// which the cut took).
        read: Option<u64>,
        /// Points the header declares.
        declared: u64,
    },
    /// The points read do not make a cloud, or the class filter kept none.
    #[error("{path}: {source}")]
    Points {
        /// The file.
        path: PathBuf,
        /// What is wrong with them.
        source: PointCloudError,
    },
}

/// [`CloudError::Truncated`]'s message.
fn truncated(read: Option<u64>, declared: u64) -> String {
    match read {
        Some(n) => format!("the file ends after {n} of the {declared} points its header declares"),
        None => format!(
            "the file ends before the {declared} points its header declares \
             (a LAZ file of variable-size chunks cut short: the chunk table at its end, \
             which says where each chunk ends, is gone)"
        ),
    }
}

impl CloudError {
    /// The file the error is about.
    #[must_use]
    pub fn path(&self) -> &Path {
        match self {
            CloudError::Io { path, .. }
            | CloudError::Extension { path }
            | CloudError::NotText { path, .. }
            | CloudError::Syntax { path, .. }
            | CloudError::NonFinite { path, .. }
            | CloudError::Las { path, .. }
            | CloudError::Corrupt { path, .. }
            | CloudError::Truncated { path, .. }
            | CloudError::CutShort { path, .. }
            | CloudError::Points { path, .. } => path,
        }
    }
}

/// The kinds of file [`read_points`] reads, by extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CloudFormat {
    /// `.xyz`, `.txt`, `.csv`: ASCII, see [`super::xyz`].
    Xyz,
    /// `.las`, `.laz`: ASPRS LAS, compressed or not, see [`super::las`].
    Las,
}

impl CloudFormat {
    /// The format of `path` from its extension (any case), or `None`.
    #[must_use]
    pub fn of(path: &Path) -> Option<CloudFormat> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        match ext.as_str() {
            "xyz" | "txt" | "csv" => Some(CloudFormat::Xyz),
            "las" | "laz" => Some(CloudFormat::Las),
            _ => None,
        }
    }
}

/// Reads the point cloud at `path` (XYZ or LAS/LAZ, by extension), keeping only the
/// points of `classes` where given (an XYZ file has no classes, so a filter on one is
/// an error).
pub fn read_points(path: &Path, classes: Option<&[u8]>) -> Result<PointCloud, CloudError> {
    match CloudFormat::of(path) {
        Some(CloudFormat::Las) => read_las(path, classes),
        Some(CloudFormat::Xyz) => {
            let cloud = read_xyz(path)?;
            match classes {
                None => Ok(cloud),
                Some(c) => cloud
                    .select_classes(c)
                    .map_err(|source| CloudError::Points {
                        path: path.to_path_buf(),
                        source,
                    }),
            }
        }
        None => Err(CloudError::Extension {
            path: path.to_path_buf(),
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn origin_is_the_floored_minimum_corner() {
        let c = PointCloud::from_absolute(
            &[
                [500_000.25, 6_500_000.75, -3.5],
                [500_010.0, 6_499_999.5, 12.0],
            ],
            None,
            None,
        )
        .unwrap();
        assert_eq!(c.origin(), [500_000.0, 6_499_999.0, -4.0]);
        assert_eq!(c.relative()[0], [0.25, 1.75, 0.5]);
        assert_eq!(c.absolute(1), Some([500_010.0, 6_499_999.5, 12.0]));
        assert_eq!(c.absolute(2), None);
    }

    #[test]
    fn construction_errors() {
        assert_eq!(
            PointCloud::from_absolute(&[], None, None),
            Err(PointCloudError::Empty)
        );
        assert_eq!(
            PointCloud::from_absolute(&[[0.0; 3], [1.0, f64::NAN, 0.0]], None, None),
            Err(PointCloudError::NonFinite { index: 1 })
        );
        assert_eq!(
            PointCloud::from_absolute(&[[0.0; 3]], Some(vec![1, 2]), None),
            Err(PointCloudError::ClassCount {
                points: 1,
                classes: 2
            })
        );
    }

    #[test]
    fn selection_keeps_file_order_and_names_classes() {
        let pts = [[0.0; 3], [1.0; 3], [2.0; 3]];
        let c = PointCloud::from_absolute(&pts, Some(vec![2, 7, 2]), None).unwrap();
        let s = c.select_classes(&[2]).unwrap();
        assert_eq!(s.relative(), &[[0.0; 3], [2.0; 3]]);
        assert_eq!(s.origin(), c.origin());
        let e = c.select_classes(&[9, 3, 9]).unwrap_err();
        assert_eq!(
            e.to_string(),
            "no point of classes 3, 9 (the points have classes 2, 7)"
        );
        let plain = PointCloud::from_absolute(&pts, None, None).unwrap();
        assert!(matches!(
            plain.select_classes(&[2]),
            Err(PointCloudError::NoClassification { .. })
        ));
    }

    #[test]
    fn formats_by_extension() {
        assert_eq!(CloudFormat::of(Path::new("a.LAZ")), Some(CloudFormat::Las));
        assert_eq!(CloudFormat::of(Path::new("a.csv")), Some(CloudFormat::Xyz));
        assert_eq!(CloudFormat::of(Path::new("a.tif")), None);
        assert_eq!(CloudFormat::of(Path::new("noext")), None);
        let e = read_points(Path::new("x.tif"), None).unwrap_err();
        assert!(e.to_string().starts_with("x.tif: unknown"), "{e}");
    }
}
