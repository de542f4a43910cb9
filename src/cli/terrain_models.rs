//! `dunetess bench --terrain-models FILE`: regular DEMs, a TIN and LR B-spline surfaces
//! on the same surveys ([`crate::terrain::models`]), written as the CSV that the chart
//! of `docs/terrain.md` is drawn from.
//!
//! The surveys are fixed, so that the CSV in `docs/` can be remade by one command:
//! - `synthetic dunes`: the first epoch of a synthetic survey of 600 m x 400 m with
//!   1e5 points (seed 1, every other setting `synth`'s default), with its truth;
//! - `minnesota dem`: every second row and column of the 1 m lidar DEM in the data
//!   folder (4e4 cell centres, a gridded survey);
//! - `norway lidar`: the ground and water points (classes 2 and 9) of the Norwegian
//!   airborne lidar tile in the data folder.

use std::path::{Path, PathBuf};

use super::CliError;
use crate::field::Dem;
use crate::terrain::models::{self, ModelRow, ModelsOptions, Survey};
use crate::terrain::synth::SynthSpec;
use crate::terrain::{PointCloud, read_points};

/// The synthetic survey's name in the CSV.
pub const SYNTHETIC: &str = "synthetic dunes";
/// The thinned DEM's name.
pub const MINNESOTA: &str = "minnesota dem";
/// The airborne lidar's name.
pub const NORWAY: &str = "norway lidar";

/// Why the comparison could not run.
#[derive(Debug, thiserror::Error)]
pub enum TerrainModelsError {
    /// A DEM could not be read (the error names the file).
    #[error(transparent)]
    Dem(#[from] crate::field::DemError),
    /// A point cloud could not be read (the error names the file).
    #[error(transparent)]
    Cloud(#[from] crate::terrain::CloudError),
    /// An input's points make no cloud.
    #[error("{}: {source}", path.display())]
    Input {
        /// The file.
        path: PathBuf,
        /// Why its points make no cloud.
        source: crate::terrain::cloud::PointCloudError,
    },
    /// The comparison failed.
    #[error(transparent)]
    Compare(#[from] models::ModelsError),
    /// The synthetic survey could not be made.
    #[error(transparent)]
    Synth(#[from] crate::terrain::synth::SynthError),
}

/// The synthetic survey's spec.
#[must_use]
pub fn synthetic_spec() -> SynthSpec {
    SynthSpec {
        extent: [600.0, 400.0],
        points: 100_000,
        epochs: 1,
        ..SynthSpec::default()
    }
}

/// The cell centres of every `every`-th row and column of a DEM, as a cloud.
fn dem_points(path: &Path, every: usize) -> Result<PointCloud, TerrainModelsError> {
    let dem = Dem::read(path)?;
    let mut pts = Vec::new();
    for row in (0..dem.height()).step_by(every) {
        for col in (0..dem.width()).step_by(every) {
            if let Some(z) = dem.value(col, row).filter(|z| z.is_finite()) {
                let [x, y] = dem.cell_centre(col, row);
                pts.push([x, y, f64::from(z)]);
            }
        }
    }
    PointCloud::from_absolute(&pts, None, dem.crs().map(str::to_string)).map_err(|source| {
        TerrainModelsError::Input {
            path: path.to_path_buf(),
            source,
        }
    })
}

/// The three surveys, reading the real ones from `data`.
fn surveys(data: &Path) -> Result<Vec<Survey>, TerrainModelsError> {
    let synthetic = Survey::synthetic(SYNTHETIC, &synthetic_spec())?;
    let dem = data.join("lidar-dem-minnesota-1m.tif");
    let minnesota = Survey {
        name: MINNESOTA.into(),
        cloud: dem_points(&dem, 2)?,
        truth: None,
    };
    let laz = data.join("norway-32-1-472-150-76.laz");
    let cloud = read_points(&laz, Some(&[2, 9]))?;
    let norway = Survey {
        name: NORWAY.into(),
        cloud,
        truth: None,
    };
    Ok(vec![synthetic, minnesota, norway])
}

/// Runs the comparison on every survey and writes the CSV to `out`.
pub fn run(out: &Path, data: &Path) -> Result<(), CliError> {
    let opts = ModelsOptions::default();
    let mut rows: Vec<ModelRow> = Vec::new();
    for survey in surveys(data)? {
        eprintln!("{}: {} points", survey.name, survey.cloud.len());
        let r = models::compare(&survey, &opts, |row| {
            eprintln!(
                "  {} {:>6}: {:>7} dof, rms {}, {:.3} s, {:.1} % uncovered",
                row.model.name(),
                row.setting,
                row.dof,
                row.error.map_or("-".into(), |e| format!("{:.3} m", e.rms)),
                row.time_s,
                100.0 * row.uncovered
            );
        })
        .map_err(TerrainModelsError::from)?;
        rows.extend(r);
    }
    super::write_atomically(out, models::to_csv(&rows).as_bytes())?;
    print!("{}", models::table_markdown(&rows));
    println!("wrote {}", out.display());
    Ok(())
}
