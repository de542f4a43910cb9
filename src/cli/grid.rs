//! `dunetess grid`: a fitted `.lr` surface sampled to a DEM (GeoTIFF or EXR by the
//! output's extension) on a grid aligned to the resolution, nodata outside the surface
//! and outside an optional trim extent (see [`crate::terrain::grid`]).

use std::path::PathBuf;
use std::process::ExitCode;

use crate::field::{DemError, DemFormat};
use crate::terrain::Extent;
use crate::terrain::geojson::GeoJsonError;
use crate::terrain::georef::{GeorefError, read_lr};
use crate::terrain::grid::{SampleError, sample};

/// Examples shown by `--help`.
pub const EXAMPLES: &str = "Examples:
  dunetess grid out/epoch-1.lr --resolution 2 -o out/epoch-1.tif
  dunetess grid out/epoch-1.lr --resolution 1 --trim out/extent.geojson -o out/epoch-1.exr
  dunetess grid out/norway.lr --resolution 2 --crs EPSG:25832 -o out/norway.tif";

/// `dunetess grid ...`
#[derive(Debug, clap::Args)]
pub struct GridArgs {
    /// The surface: a `.lr` file (with its `# dunetess origin` and `crs` lines).
    pub surface: PathBuf,
    /// Cell size in the CRS's units; cell edges fall on its multiples.
    #[arg(long)]
    pub resolution: f64,
    /// Nodata outside this extent (GeoJSON, as `dunetess trim` writes).
    #[arg(long)]
    pub trim: Option<PathBuf>,
    /// The DEM to write: .tif/.tiff (GeoTIFF) or .exr.
    #[arg(short = 'o', long)]
    pub output: PathBuf,
    /// The CRS, `EPSG:N`; replaces the surface's own.
    #[arg(long, value_parser = super::trim::parse_crs)]
    pub crs: Option<String>,
}

/// Why `grid` failed.
#[derive(Debug, thiserror::Error)]
pub enum GridCliError {
    /// The surface file could not be read.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The system's error.
        source: std::io::Error,
    },
    /// The surface file is not a valid `.lr` surface.
    #[error("{}: {source}", path.display())]
    Surface {
        /// The file.
        path: PathBuf,
        /// Where and what.
        source: GeorefError,
    },
    /// The trim extent could not be read.
    #[error(transparent)]
    Trim(#[from] GeoJsonError),
    /// The surface and the trim extent are in different CRSs.
    #[error(
        "{}: the extent's CRS {trim} is not the surface's {surface}; expected the same \
         CRS (or --crs to say which the surface is in)",
        path.display()
    )]
    CrsMismatch {
        /// The extent's file.
        path: PathBuf,
        /// The extent's CRS.
        trim: String,
        /// The surface's CRS.
        surface: String,
    },
    /// The sampling was refused (a bad resolution, too many cells).
    #[error("--resolution: {0}")]
    Sample(#[from] SampleError),
    /// The output's extension, or writing it.
    #[error(transparent)]
    Dem(#[from] DemError),
}

/// Runs `grid`.
pub fn run(args: GridArgs) -> Result<ExitCode, GridCliError> {
    // The output's format first, so a wrong name costs nothing.
    DemFormat::of(&args.output)?;
    if !(args.resolution.is_finite() && args.resolution > 0.0) {
        return Err(SampleError::Resolution(args.resolution).into());
    }
    let text = std::fs::read_to_string(&args.surface).map_err(|source| GridCliError::Io {
        path: args.surface.clone(),
        source,
    })?;
    let (surface, mut georef) = read_lr(&text).map_err(|source| GridCliError::Surface {
        path: args.surface.clone(),
        source,
    })?;
    if let Some(crs) = args.crs {
        georef.crs = Some(crs);
    }
    let extent = match &args.trim {
        None => None,
        Some(path) => {
            let e = Extent::read_geojson(path)?;
            if let (Some(t), Some(s)) = (e.crs(), georef.crs.as_deref())
                && t != s
            {
                return Err(GridCliError::CrsMismatch {
                    path: path.clone(),
                    trim: t.into(),
                    surface: s.into(),
                });
            }
            if georef.crs.is_none() {
                georef.crs = e.crs().map(str::to_string);
            }
            Some(e)
        }
    };
    let dem = sample(&surface, &georef, args.resolution, extent.as_ref())?;
    dem.write(&args.output)?;
    let [x0, y0, x1, y1] = dem.extent();
    eprintln!(
        "{}: {} x {} cells of {}, [{x0}, {x1}] x [{y0}, {y1}], {} nodata, CRS {}",
        args.output.display(),
        dem.width(),
        dem.height(),
        args.resolution,
        dem.nodata_count(),
        dem.crs().unwrap_or("unknown"),
    );
    Ok(ExitCode::SUCCESS)
}
