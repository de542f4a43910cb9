//! A regular DEM made straight from points by binning, as DEMs of surveys are made in
//! practice: each cell holds the mean height of the points that fall in it, and a cell
//! without points is nodata. [`super`] compares it with the adaptive models.
//!
//! The grid lies in the points' frame with cell edges at whole multiples of the
//! resolution from its origin (`k * resolution`), and it is the smallest such grid
//! holding every point; a point on an inner edge belongs to the cell above it in x
//! and y. The result is a [`Dem`] whose local frame is the points' frame, so
//! [`Dem::sample_local`] interpolates it bilinearly between cell centres at the points'
//! own coordinates.
//!
//! Sums run over the points in order, one cell at a time, so the DEM is the same bit for
//! bit on every run.

use crate::field::dem::MAX_CELLS;
use crate::field::{Dem, GeoTransform};

/// Why points cannot be binned.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum BinError {
    /// A resolution that is not a finite length above 0.
    #[error("DEM resolution {0}: expected a finite cell size greater than 0")]
    Resolution(f64),
    /// A point with a negative or non-finite coordinate.
    #[error("point {index}: expected finite coordinates at least 0 (the points' local frame)")]
    Point {
        /// The point's index.
        index: usize,
    },
    /// No points at all.
    #[error("no points to bin")]
    Empty,
    /// More cells than a DEM may hold.
    #[error("DEM resolution {resolution}: {cells} cells, more than the {MAX_CELLS} a DEM may hold")]
    TooManyCells {
        /// The resolution.
        resolution: f64,
        /// Cells the grid would need.
        cells: f64,
    },
}

/// The mean-of-points DEM of `points` (`[x, y, z]`, coordinates at least 0) at
/// `resolution`; see the module docs.
pub fn bin(points: &[[f64; 3]], resolution: f64) -> Result<Dem, BinError> {
    if !(resolution.is_finite() && resolution > 0.0) {
        return Err(BinError::Resolution(resolution));
    }
    if points.is_empty() {
        return Err(BinError::Empty);
    }
    let (mut x1, mut y1) = (0.0f64, 0.0f64);
    for (index, p) in points.iter().enumerate() {
        if !(p.iter().all(|c| c.is_finite()) && p[0] >= 0.0 && p[1] >= 0.0) {
            return Err(BinError::Point { index });
        }
        x1 = x1.max(p[0]);
        y1 = y1.max(p[1]);
    }
    let cols = (x1 / resolution).floor() + 1.0;
    let rows = (y1 / resolution).floor() + 1.0;
    if cols * rows > MAX_CELLS as f64 {
        return Err(BinError::TooManyCells {
            resolution,
            cells: cols * rows,
        });
    }
    let (width, height) = (cols as usize, rows as usize);
    let mut sum = vec![0.0f64; width * height];
    let mut count = vec![0u32; width * height];
    for p in points {
        let col = ((p[0] / resolution).floor() as usize).min(width - 1);
        let row_up = ((p[1] / resolution).floor() as usize).min(height - 1);
        // Row 0 of a DEM is the northernmost.
        let cell = (height - 1 - row_up) * width + col;
        sum[cell] += p[2];
        count[cell] += 1;
    }
    let values = sum
        .iter()
        .zip(&count)
        .map(|(&s, &n)| {
            if n == 0 {
                f32::NAN
            } else {
                (s / f64::from(n)) as f32
            }
        })
        .collect();
    let geo = GeoTransform {
        left: 0.0,
        top: rows * resolution,
        cell_width: resolution,
        cell_height: resolution,
    };
    Dem::new(width, height, values, geo, None).map_err(|_| BinError::TooManyCells {
        resolution,
        cells: cols * rows,
    })
}

/// Cells holding data.
#[must_use]
pub fn cells_with_data(dem: &Dem) -> usize {
    dem.values().iter().filter(|v| !v.is_nan()).count()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_input_is_an_error() {
        assert_eq!(bin(&[[0.0; 3]], 0.0), Err(BinError::Resolution(0.0)));
        assert_eq!(bin(&[], 1.0), Err(BinError::Empty));
        assert_eq!(
            bin(&[[0.0; 3], [-1.0, 0.0, 0.0]], 1.0),
            Err(BinError::Point { index: 1 })
        );
    }

    #[test]
    fn empty_cells_are_nodata() {
        let dem = bin(&[[0.5, 0.5, 1.0], [2.5, 0.5, 3.0], [2.2, 0.1, 5.0]], 1.0).unwrap();
        assert_eq!((dem.width(), dem.height()), (3, 1));
        assert_eq!(dem.value(0, 0), Some(1.0));
        assert!(dem.value(1, 0).unwrap().is_nan());
        assert_eq!(dem.value(2, 0), Some(4.0));
        assert_eq!(cells_with_data(&dem), 2);
    }
}
