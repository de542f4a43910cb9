//! Documentation figures, rendered to PNG with tiny-skia.
//!
//! The figures in `docs/` are generated, not drawn by hand, so that they always show what
//! the code does: when the generator changes, `dunetess figures` redraws them. Every
//! figure is deterministic (the same bytes on every run and for any thread count), so
//! regenerating them produces no spurious changes and `tests/figures_reproducible.rs`
//! can hold `docs/figures/` to the code byte for byte. Nothing is timed while drawing:
//! the charts of timings are drawn from CSV files that benchmarks write into `docs/`
//! ([`CHART_SOURCES`]). Each file is written through a temporary file and a rename so
//! that a failed run never leaves half a PNG behind.
//!
//! - [`write_tessellation_figures`]: the primitive generator's figures (`tess-*.png`).
//! - [`write_glyph_figures`]: the arrow glyphs' figures, the paper's Figs. 4-9
//!   (`glyphs-fig*.png`).
//! - [`chart::write_lod_tradeoff`]: the glyphs' speed against accuracy
//!   (`glyphs-lod-tradeoff.png`), from `glyph-lod-tradeoff.csv` ([`lod`]).
//! - [`points::write_point_tradeoff`]: what drawing short glyphs as points costs and
//!   saves (`glyphs-point-tradeoff.png`), measured as it is drawn (nothing is timed).
//! - [`lr::write_lr_figures`]: the LR B-spline mesh and refinement cost (`lr-*.png`).
//! - [`surface::write_surface_figures`]: the surface program's Fig. 2 on the lidar
//!   surface (`surface-fig2-*.png`), and [`surface::tradeoff_chart`]: its speed against
//!   accuracy (`surface-tradeoff*.png`) from the CSV files of `dunetess bench
//!   --tolerance-sweep`.
//! - [`terrain_models::write_terrain_models`]: regular DEMs, a TIN and LR surfaces by
//!   held-out error against size and fitting time (`terrain-models.png`), from the CSV
//!   of `dunetess bench --terrain-models`.
//! - [`correlation::write_correlation_compare`]: `dunetess correlate` against OpenPIV and
//!   scikit-image by RMS error against time (`correlation-compare.png`), from the CSV of
//!   `benches/correlation_compare.py`.
//! - [`scaling::write_glyph_scaling`]: the glyph frame's time, triangles and memory from
//!   a thousand to half a million glyphs (`glyph-scaling.png`), from the CSV of
//!   `benches/glyph_scaling.sh`.
//! - [`crests::write_crest_chart`]: a pipeline run's dune crests per epoch on one map
//!   (`crests.png`; drawn by the workflow from its DEMs, not by `write_all`).
//! - [`write_all`]: all of them.

pub mod chart;
pub mod correlation;
pub mod crests;
mod draw;
pub mod glyphs;
pub mod lod;
mod loglog;
pub mod lr;
pub mod points;
pub mod scaling;
pub mod surface;
pub mod terrain_models;
mod tess;
pub mod tiles;

use std::fs;
use std::io;
use std::path::{Path, PathBuf};

use crate::csv_rows::CsvError;

pub use glyphs::write_glyph_figures;
pub use tess::write_tessellation_figures;

/// The CSV files in the data folder that charts are drawn from, each with its chart and
/// the command that writes it.
pub const CHART_SOURCES: [ChartSource; 7] = [
    ChartSource {
        csv: lod::CSV_NAME,
        chart: chart::CHART_NAME,
        command: "GLYPH_LOD_CSV=docs/glyph-lod-tradeoff.csv cargo bench --bench glyph_lod",
    },
    ChartSource {
        csv: lr::SWEEP_CSV,
        chart: lr::COST_CHART,
        command: "LRS_TOOL=lrs_tool python3 benches/lr_compare.py",
    },
    ChartSource {
        csv: surface::tradeoff_chart::DUNES_CSV,
        chart: surface::tradeoff_chart::DUNES_CHART,
        command: "dunetess lr dunes --elements 10000 --order 3 -o benches/scenes/surface-dunes-10k.lr && dunetess bench benches/scenes/surface-dunes.toml --tolerance-sweep docs/surface-tradeoff.csv",
    },
    ChartSource {
        csv: surface::tradeoff_chart::LIDAR_CSV,
        chart: surface::tradeoff_chart::LIDAR_CHART,
        command: "dunetess bench benches/scenes/surface-lidar.toml --tolerance-sweep docs/surface-tradeoff-lidar.csv",
    },
    ChartSource {
        csv: terrain_models::CSV_NAME,
        chart: terrain_models::CHART_NAME,
        command: "dunetess bench --terrain-models docs/terrain-models.csv",
    },
    ChartSource {
        csv: correlation::CSV_NAME,
        chart: correlation::CHART_NAME,
        command: "python3 benches/correlation_compare.py --dunetess target/release/dunetess --csv docs/correlation-compare.csv",
    },
    ChartSource {
        csv: scaling::CSV_NAME,
        chart: scaling::CHART_NAME,
        command: "sh benches/glyph_scaling.sh target/release/dunetess docs/glyph-scaling.csv /tmp/threads.csv",
    },
];

/// A chart drawn from a benchmark's CSV file.
#[derive(Clone, Copy, Debug)]
pub struct ChartSource {
    /// The CSV file's name in the data folder.
    pub csv: &'static str,
    /// The chart's file name.
    pub chart: &'static str,
    /// What writes the CSV file, run from the repository's root.
    pub command: &'static str,
}

/// Writes every figure into `dir`: the tessellation figures, the glyph figures, the LOD
/// chart, the LR figures, the surface figures, the surface's charts, the terrain
/// models' chart and the correlation comparison's chart, and returns the written paths
/// in that order. The charts are drawn from the CSV files of [`CHART_SOURCES`] in `data`
/// (`docs/` in a checkout); a chart whose file is missing is left out.
pub fn write_all(dir: &Path, data: &Path) -> Result<Vec<PathBuf>, FigureError> {
    let mut written = write_tessellation_figures(dir)?;
    written.extend(write_glyph_figures(dir)?);
    written.extend(chart::write_lod_tradeoff(dir, data)?);
    written.push(points::write_point_tradeoff(dir)?);
    written.extend(lr::write_lr_figures(dir, data)?);
    written.extend(surface::write_surface_figures(dir)?);
    written.extend(surface::tradeoff_chart::write_surface_tradeoff(dir, data)?);
    written.extend(terrain_models::write_terrain_models(dir, data)?);
    written.extend(correlation::write_correlation_compare(dir, data)?);
    written.extend(scaling::write_glyph_scaling(dir, data)?);
    Ok(written)
}

/// The size of a canvas that could not be allocated.
type CanvasSize = (u32, u32);

/// Draws one figure.
type Render = fn() -> Result<tiny_skia::Pixmap, CanvasSize>;

/// Renders and writes each `(file name, renderer)` into `dir`, in order.
fn write_each(dir: &Path, figures: &[(&str, Render)]) -> Result<Vec<PathBuf>, FigureError> {
    let mut written = Vec::with_capacity(figures.len());
    for &(name, render) in figures {
        let pixmap = render().map_err(|(width, height)| FigureError::Canvas {
            path: dir.join(name),
            width,
            height,
        })?;
        written.push(write_png(&pixmap, dir, name)?);
    }
    Ok(written)
}

/// A figure that could not be written; every variant names the file (or directory).
#[derive(Debug, thiserror::Error)]
pub enum FigureError {
    /// The output folder could not be made.
    #[error("{}: cannot create the figure directory: {source}", .path.display())]
    CreateDir {
        /// The folder.
        path: PathBuf,
        /// Why.
        source: io::Error,
    },
    /// A canvas of that size could not be allocated.
    #[error("{}: cannot allocate a {width}x{height} canvas", .path.display())]
    Canvas {
        /// The figure.
        path: PathBuf,
        /// Pixels per row.
        width: u32,
        /// Rows.
        height: u32,
    },
    /// The PNG encoder failed (tiny-skia gives its reason as text only).
    #[error("{}: PNG encoding failed: {reason}", .path.display())]
    Encode {
        /// The figure.
        path: PathBuf,
        /// The encoder's reason.
        reason: String,
    },
    /// The file could not be written.
    #[error("{}: cannot write: {source}", .path.display())]
    Write {
        /// The file.
        path: PathBuf,
        /// Why.
        source: io::Error,
    },
    /// A data file could not be read.
    #[error("{}: cannot read: {source}", .path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        source: io::Error,
    },
    /// A chart's CSV file does not parse; the error names the file, line and column.
    #[error(transparent)]
    Csv(#[from] CsvError),
    /// A figure's built-in glyph scene could not be placed.
    #[error("{}: {source}", .path.display())]
    Glyphs {
        /// The figure.
        path: PathBuf,
        /// Why (boxed: the error is large and the figure never fails this way in
        /// practice).
        source: Box<crate::glyph::GlyphLayerError>,
    },
}

/// The text of the chart data file `data/name` with its path, or `None` where there is no
/// such file (a checkout without that benchmark's output draws no chart from it).
pub(crate) fn read_chart_data(
    data: &Path,
    name: &str,
) -> Result<Option<(PathBuf, String)>, FigureError> {
    let path = data.join(name);
    match fs::read_to_string(&path) {
        Ok(t) => Ok(Some((path, t))),
        Err(e) if e.kind() == io::ErrorKind::NotFound => Ok(None),
        Err(source) => Err(FigureError::Read { path, source }),
    }
}

/// Draws into `dir` the chart `draw` makes of the rows `parse` reads from `data/name`;
/// `None` (and nothing written) where there is no such file. The error names the file.
pub(crate) fn chart_from_csv<T>(
    dir: &Path,
    data: &Path,
    name: &str,
    parse: fn(&Path, &str) -> Result<Vec<T>, CsvError>,
    draw: fn(&Path, &[T]) -> Result<PathBuf, FigureError>,
) -> Result<Option<PathBuf>, FigureError> {
    let Some((path, text)) = read_chart_data(data, name)? else {
        return Ok(None);
    };
    let rows = parse(&path, &text)?;
    draw(dir, &rows).map(Some)
}

/// Encodes `pixmap` and writes it to `dir/name` through a temporary file in the same
/// directory (a rename within one directory is atomic, so readers never see a partial
/// file).
fn write_png(pixmap: &tiny_skia::Pixmap, dir: &Path, name: &str) -> Result<PathBuf, FigureError> {
    let path = dir.join(name);
    let bytes = pixmap.encode_png().map_err(|e| FigureError::Encode {
        path: path.clone(),
        reason: e.to_string(),
    })?;
    match crate::atomic_file::write(&path, &bytes) {
        Ok(()) => Ok(path),
        Err(source) => Err(FigureError::Write { path, source }),
    }
}

fn create_dir(dir: &Path) -> Result<(), FigureError> {
    fs::create_dir_all(dir).map_err(|source| FigureError::CreateDir {
        path: dir.to_path_buf(),
        source,
    })
}
