//! One DEM from a tile set: the grid of [`crate::terrain::grid`] (cells aligned to whole
//! multiples of the resolution in the CRS) over the union of the tiles' squares, each
//! cell sampled from the tile whose square holds its centre, one tile in memory at a
//! time.
//!
//! Ownership is by the centre, `floor(x / S)` and `floor(y / S)`: a resolution that
//! divides the tile size puts no centre on a border, and either way every cell has one
//! owner. Cells owned by a tile that is not in the set (empty or sparse) are nodata, as
//! are cells outside the trim extent.

use std::path::{Path, PathBuf};

use rayon::prelude::*;

use super::plan::Plan;
use super::{TilesError, io_err};
use crate::field::dem::MAX_CELLS;
use crate::field::{Dem, GeoTransform};
use crate::lr::Evaluator;
use crate::terrain::georef::read_lr;
use crate::terrain::grid::SampleError;
use crate::terrain::trim::Extent;

/// Which surfaces to sample: the stitched tiles (the default) or the fits as they are.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Source {
    /// `stitched/I_J.lr`, checked against the stitch report's plan.
    Stitched,
    /// `fit/I_J.lr`, unjoined: for comparison.
    Fitted,
}

fn surface_path(dir: &Path, source: Source, name: &str) -> PathBuf {
    match source {
        Source::Stitched => dir.join("stitched").join(format!("{name}.lr")),
        Source::Fitted => dir.join("fit").join(format!("{name}.lr")),
    }
}

/// Checks that `stitched/` was stitched from this plan.
fn check_stitched(dir: &Path, plan: &Plan) -> Result<(), TilesError> {
    let path = dir.join("stitched").join("report.json");
    let text = std::fs::read_to_string(&path).map_err(|_| TilesError::Mismatch {
        path: path.clone(),
        why: "no stitched tiles: run `dunetess tiles stitch` first".into(),
    })?;
    let v: serde_json::Value = serde_json::from_str(&text).map_err(|e| TilesError::Mismatch {
        path: path.clone(),
        why: e.to_string(),
    })?;
    if v.get("plan").and_then(|p| p.as_str()) != Some(plan.id().as_str()) {
        return Err(TilesError::Mismatch {
            path,
            why: "stitched from another plan: run `dunetess tiles stitch` again".into(),
        });
    }
    Ok(())
}

/// The DEM of the tile set in `dir` at `resolution`, nodata outside `trim`.
pub fn tiled_dem(
    dir: &Path,
    plan: &Plan,
    resolution: f64,
    trim: Option<&Extent>,
    source: Source,
) -> Result<Dem, TilesError> {
    if !(resolution.is_finite() && resolution > 0.0) {
        return Err(SampleError::Resolution(resolution).into());
    }
    match source {
        Source::Stitched => check_stitched(dir, plan)?,
        Source::Fitted => {
            let unfinished: Vec<_> = plan
                .tiles
                .iter()
                .filter_map(|t| super::fit::done(dir, plan, t).err().map(|w| (t.id, w)))
                .collect();
            if !unfinished.is_empty() {
                return Err(TilesError::Unfinished(unfinished));
            }
        }
    }
    let mut bounds = [
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    ];
    for t in &plan.tiles {
        bounds = [
            bounds[0].min(t.extent[0]),
            bounds[1].max(t.extent[1]),
            bounds[2].min(t.extent[2]),
            bounds[3].max(t.extent[3]),
        ];
    }
    if plan.tiles.is_empty() {
        return Err(TilesError::Setting {
            field: "tiles",
            why: "the plan has no tile to grid".into(),
        });
    }
    let (k0, j_top, cols, rows) =
        crate::terrain::grid::aligned(bounds[0], bounds[1], bounds[2], bounds[3], resolution);
    if cols * rows > MAX_CELLS as f64 {
        return Err(SampleError::TooManyCells {
            resolution,
            columns: cols,
            rows,
        }
        .into());
    }
    let (width, height) = (cols as usize, rows as usize);
    let mut values = vec![f32::NAN; width * height];
    let size = plan.grid.size;
    let [ox, oy, oz] = plan.grid.origin;
    let centre_x = |col: usize| (k0 + col as f64 + 0.5) * resolution;
    let centre_y = |row: usize| (j_top - row as f64 - 0.5) * resolution;
    for t in &plan.tiles {
        let path = surface_path(dir, source, &t.id.name());
        let text = std::fs::read_to_string(&path).map_err(io_err(&path))?;
        let (surface, _) = read_lr(&text).map_err(|source| TilesError::Surface { path, source })?;
        let eval = Evaluator::new(&surface).map_err(SampleError::from)?;
        let owns = |x: f64, k: i64| (x / size).floor() as i64 == k;
        let cols: Vec<usize> = (0..width).filter(|&c| owns(centre_x(c), t.id.i)).collect();
        values
            .par_chunks_mut(width)
            .enumerate()
            .filter(|(row, _)| owns(centre_y(*row), t.id.j))
            .for_each(|(row, out)| {
                let y = centre_y(row);
                let mut h = [0.0f64; 1];
                for &col in &cols {
                    let x = centre_x(col);
                    if trim.is_some_and(|e| !e.contains(x, y)) {
                        continue;
                    }
                    if eval.evaluate_into(x - ox, y - oy, 0, &mut h) {
                        out[col] = (h[0] + oz) as f32;
                    }
                }
            });
    }
    let geo = GeoTransform {
        left: k0 * resolution,
        top: j_top * resolution,
        cell_width: resolution,
        cell_height: resolution,
    };
    Ok(Dem::new(width, height, values, geo, plan.crs.clone())?)
}
