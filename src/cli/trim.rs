//! `dunetess trim`: the outline of a point cloud as GeoJSON polygons with holes (see
//! [`crate::terrain::trim`]), the extent `dunetess grid --trim` keeps.

use std::path::PathBuf;
use std::process::ExitCode;

use crate::terrain::geojson::GeoJsonError;
use crate::terrain::trim::{DEFAULT_SPACING_FACTOR, TrimError};
use crate::terrain::{CloudError, read_points, trim};

/// Examples shown by `--help`.
pub const EXAMPLES: &str = "Examples:
  dunetess trim out/survey/epoch-1.laz -o out/extent.geojson
  dunetess trim tests/data/norway-32-1-472-150-76.laz --class 2,9 --max-edge 5 -o out/norway-extent.geojson
  dunetess trim out/xyz/epoch-1.xyz --crs EPSG:32630 -o out/xyz-extent.geojson";

/// `dunetess trim ...`
#[derive(Debug, clap::Args)]
pub struct TrimArgs {
    /// The point cloud: .xyz, .txt, .csv, .las or .laz.
    pub input: PathBuf,
    /// The GeoJSON file to write.
    #[arg(short = 'o', long)]
    pub output: PathBuf,
    /// Longest triangle edge kept, in the CRS's units; a gap wider than this becomes a
    /// hole. Default: 4 times the 90th percentile of the nearest-neighbour distances.
    #[arg(long)]
    pub max_edge: Option<f64>,
    /// Keep only the points of these ASPRS classes (LAS/LAZ), such as 2,9 for ground
    /// and water.
    #[arg(long, value_delimiter = ',')]
    pub class: Vec<u8>,
    /// The CRS of the coordinates, `EPSG:N`; replaces the file's own.
    #[arg(long, value_parser = parse_crs)]
    pub crs: Option<String>,
}

/// Why `trim` failed.
#[derive(Debug, thiserror::Error)]
pub enum TrimCliError {
    /// The point cloud could not be read.
    #[error(transparent)]
    Cloud(#[from] CloudError),
    /// The cloud has no outline.
    #[error("{}: {source}", path.display())]
    Trim {
        /// The point cloud.
        path: PathBuf,
        /// Why.
        source: TrimError,
    },
    /// The GeoJSON could not be written.
    #[error(transparent)]
    GeoJson(#[from] GeoJsonError),
}

/// `--crs`: `EPSG:N` with N a positive whole number.
pub(super) fn parse_crs(text: &str) -> Result<String, String> {
    match text.strip_prefix("EPSG:").map(str::parse::<u32>) {
        Some(Ok(n)) if n > 0 => Ok(format!("EPSG:{n}")),
        _ => Err(format!("`{text}`: expected EPSG:N, such as EPSG:25832")),
    }
}

/// Runs `trim`.
pub fn run(args: TrimArgs) -> Result<ExitCode, TrimCliError> {
    let classes = (!args.class.is_empty()).then_some(args.class.as_slice());
    let cloud = read_points(&args.input, classes)?;
    let extent = trim(&cloud, args.max_edge).map_err(|source| TrimCliError::Trim {
        path: args.input.clone(),
        source,
    })?;
    let extent = match args.crs {
        Some(crs) => extent.with_crs(Some(crs)),
        None => extent,
    };
    extent.write_geojson(&args.output)?;
    let holes: usize = extent.polygons().iter().map(|p| p.holes.len()).sum();
    let how = if args.max_edge.is_some() {
        String::new()
    } else {
        format!(" ({DEFAULT_SPACING_FACTOR} x the 90th percentile of the point spacing)")
    };
    eprintln!(
        "{}: {} points, {} polygon(s) with {holes} hole(s), area {:.1}, max edge {:.3}{how}, CRS {}",
        args.output.display(),
        cloud.len(),
        extent.polygons().len(),
        extent.area(),
        extent.max_edge().unwrap_or(f64::NAN),
        extent.crs().unwrap_or("unknown"),
    );
    Ok(ExitCode::SUCCESS)
}
