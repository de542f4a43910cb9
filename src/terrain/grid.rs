//! A fitted surface sampled to a DEM: the step that turns an LR B-spline seabed into
//! the grids the correlation compares and GIS tools read.
//!
//! - Alignment: cells are squares of side `resolution` with edges at whole multiples of
//!   it in the CRS (`k * resolution`), so DEMs of two epochs at one resolution share
//!   their cells whatever each survey covered, and cell `k` has its centre at
//!   `(k + 0.5) * resolution` in both.
//! - Extent: every cell that meets the surface's domain (shifted by the origin), so the
//!   grid is the smallest aligned one covering the surface. A cell whose centre falls
//!   outside the domain (at its edge) is nodata.
//! - Values: the surface's height at the cell centre plus the origin's z, rounded once
//!   to f32; NaN outside the domain and, where a trim [`Extent`] is given, at centres
//!   it does not contain (a centre on the outline is inside).
//! - Rows run in parallel (rayon); each cell is computed alone from its own centre, so
//!   the result is the same bit for bit for any number of threads.

use rayon::prelude::*;

use crate::field::dem::MAX_CELLS;
use crate::field::{Dem, GeoTransform, GridError};
use crate::lr::{BezierError, Evaluator, LrSurface};

use super::Georef;
use super::trim::Extent;

/// Why a surface could not be sampled to a DEM.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SampleError {
    /// A resolution that is not a finite positive length.
    #[error("resolution {0}: expected a finite cell size greater than 0")]
    Resolution(f64),
    /// More cells than a DEM may hold.
    #[error(
        "resolution {resolution}: {columns} x {rows} cells, more than the {MAX_CELLS} a \
         DEM may hold; expected a coarser resolution"
    )]
    TooManyCells {
        /// The resolution asked for.
        resolution: f64,
        /// Columns the grid would need.
        columns: f64,
        /// Rows the grid would need.
        rows: f64,
    },
    /// The surface is not a height field (its dimension is not 1).
    #[error("the surface has dimension {0}; a DEM needs a height field (dimension 1)")]
    Dimension(usize),
    /// The surface's evaluator could not be built.
    #[error("surface: {0}")]
    Surface(#[from] BezierError),
    /// The grid does not make a DEM.
    #[error(transparent)]
    Grid(#[from] GridError),
}

/// The aligned grid over `[x0, x1] x [y0, y1]` (absolute): the first column's index,
/// the top row's index (of cells counted northwards from y = 0) and the size. The tiled
/// DEM (`tiles::grid`) lays its grid by the same rule.
pub(crate) fn aligned(x0: f64, x1: f64, y0: f64, y1: f64, res: f64) -> (f64, f64, f64, f64) {
    let k0 = (x0 / res).floor();
    let k1 = ((x1 / res).ceil()).max(k0 + 1.0);
    let j0 = (y0 / res).floor();
    let j1 = ((y1 / res).ceil()).max(j0 + 1.0);
    (k0, j1, k1 - k0, j1 - j0)
}

/// Samples `surface` (in the local frame of `georef`) at the cell centres of the
/// aligned grid of `resolution` over its domain; see the module docs.
pub fn sample(
    surface: &LrSurface,
    georef: &Georef,
    resolution: f64,
    trim: Option<&Extent>,
) -> Result<Dem, SampleError> {
    if !(resolution.is_finite() && resolution > 0.0) {
        return Err(SampleError::Resolution(resolution));
    }
    if surface.dim() != 1 {
        return Err(SampleError::Dimension(surface.dim()));
    }
    let [u0, u1, v0, v1] = surface.domain();
    let [ox, oy, oz] = georef.origin;
    let (k0, j_top, cols, rows) = aligned(ox + u0, ox + u1, oy + v0, oy + v1, resolution);
    if cols * rows > MAX_CELLS as f64 {
        return Err(SampleError::TooManyCells {
            resolution,
            columns: cols,
            rows,
        });
    }
    let (width, height) = (cols as usize, rows as usize);
    let eval = Evaluator::new(surface)?;
    let mut values = vec![f32::NAN; width * height];
    values
        .par_chunks_mut(width)
        .enumerate()
        .for_each(|(row, out)| {
            let y = (j_top - row as f64 - 0.5) * resolution;
            let v = y - oy;
            let mut h = [0.0f64; 1];
            for (col, cell) in out.iter_mut().enumerate() {
                let x = (k0 + col as f64 + 0.5) * resolution;
                if trim.is_some_and(|t| !t.contains(x, y)) {
                    continue;
                }
                if eval.evaluate_into(x - ox, v, 0, &mut h) {
                    *cell = (h[0] + oz) as f32;
                }
            }
        });
    let geo = GeoTransform {
        left: k0 * resolution,
        top: j_top * resolution,
        cell_width: resolution,
        cell_height: resolution,
    };
    Ok(Dem::new(width, height, values, geo, georef.crs.clone())?)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_grid_is_the_smallest_aligned_one_around_the_domain() {
        assert_eq!(aligned(0.5, 9.5, 2.0, 4.0, 1.0), (0.0, 4.0, 10.0, 2.0));
        assert_eq!(aligned(-3.2, 3.2, -0.1, 0.1, 2.0), (-2.0, 1.0, 4.0, 2.0));
        // A domain of zero width on a cell edge still gets one cell: the one above and to
        // the right of the edge, whose top edge is at 6 = 3 * 2.
        assert_eq!(aligned(4.0, 4.0, 4.0, 4.0, 2.0), (2.0, 3.0, 1.0, 1.0));
    }
}
