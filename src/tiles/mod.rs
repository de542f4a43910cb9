//! A survey of any size as a fixed grid of tiles: each tile's points in a file of its
//! own, each tile fitted alone (one scheduler task each), neighbours stitched to C0 or
//! C1, and one DEM sampled from the stitched tiles. The paper's first item of future
//! work: LR B-splines do not scale to a whole campaign in one piece, and the tiled
//! representation must stay continuous across tile borders.
//!
//! ```text
//!   SURVEY.laz ... --plan-->  tiles/plan.json, tiles/points/I_J.laz   (plan.rs)
//!   tile K        --fit--->   tiles/fit/I_J.lr + I_J.json             (fit.rs)
//!   all tiles     --stitch->  tiles/stitched/I_J.lr + report.json     (stitch.rs)
//!   stitched      --grid--->  one DEM, each cell from the tile owning it (grid.rs)
//!   the fits and the stitch as a Slurm array job and its dependant   (slurm.rs)
//! ```
//!
//! The grid is fixed in the CRS: tile `(i, j)` covers `[i S, (i+1) S] x [j S, (j+1) S]`
//! for the tile size `S`, so two surveys of one area share their tiles. Every tile is
//! fitted in one local frame, the plan's `origin` (a grid corner), so the tiles' `.lr`
//! domains meet exactly: the border between tiles `i` and `i + 1` is the same f64 in
//! both (`(i - i0) * S`, computed once by [`Grid::edge`]).
//!
//! Everything here is a function of the plan and the files it names: the fits, the
//! stitch and the DEM are byte-identical whether the tiles ran under Slurm, in a local
//! loop or on any number of threads. Every file is written whole or not at all
//! ([`crate::atomic_file`]); `plan.json` is written last, so a plan that failed half-way
//! leaves no plan.

pub mod fit;
pub mod grid;
pub mod plan;
pub mod slurm;
pub mod stitch;

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::terrain::CloudError;
use crate::terrain::fit::{FitError, FitOptions, SpikeTest};
use crate::terrain::georef::GeorefError;

pub use plan::{Plan, PlanOptions, Tile, plan};

/// The plan file's version; a plan of another version is refused, not guessed at.
pub const PLAN_VERSION: u32 = 1;

/// More tiles than this is refused: a tile size that small is a typo, and every tile is
/// a file and a scheduler task.
pub const MAX_TILES: u64 = 10_000;

/// The plan's file name inside the tiles folder.
pub const PLAN_FILE: &str = "plan.json";

/// A tile's grid index `(i, j)`: it covers `[i S, (i+1) S] x [j S, (j+1) S]` in the CRS.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub struct TileId {
    /// Column, counted eastwards from x = 0.
    pub i: i64,
    /// Row, counted northwards from y = 0.
    pub j: i64,
}

impl TileId {
    /// The tile's file stem, `I_J`.
    #[must_use]
    pub fn name(self) -> String {
        format!("{}_{}", self.i, self.j)
    }
}

impl std::fmt::Display for TileId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "tile {}", self.name())
    }
}

/// The fixed grid and the local frame every tile is fitted in.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Grid {
    /// The tile side, in CRS units.
    pub size: f64,
    /// How far each tile's points reach past its square.
    pub overlap: f64,
    /// The local frame's origin: the south-west corner of the south-west tile, and the
    /// lowest height rounded down. Tile `(i0, j0)` starts at local `(0, 0)`.
    pub origin: [f64; 3],
    /// The south-west tile's index.
    pub first: TileId,
}

impl Grid {
    /// The local coordinate of the grid line `k` (column or row index) in direction
    /// `dir` (0 = x). Both tiles of a border call this with the same `k`, so their
    /// domains share the border's bits.
    #[must_use]
    pub fn edge(&self, dir: usize, k: i64) -> f64 {
        let first = if dir == 0 { self.first.i } else { self.first.j };
        (k - first) as f64 * self.size
    }

    /// The tile's own square in the local frame, `[xmin, xmax, ymin, ymax]`.
    #[must_use]
    pub fn local_square(&self, t: TileId) -> [f64; 4] {
        [
            self.edge(0, t.i),
            self.edge(0, t.i + 1),
            self.edge(1, t.j),
            self.edge(1, t.j + 1),
        ]
    }

    /// The tile's own square in the CRS.
    #[must_use]
    pub fn square(&self, t: TileId) -> [f64; 4] {
        let [x0, x1, y0, y1] = self.local_square(t);
        [
            self.origin[0] + x0,
            self.origin[0] + x1,
            self.origin[1] + y0,
            self.origin[1] + y1,
        ]
    }
}

/// The fit settings every tile is fitted with, as `plan.json` records them.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FitSettings {
    /// Largest allowed |surface - point|.
    pub tolerance: f64,
    /// Orders in x and y.
    pub order: [usize; 2],
    /// Elements of the initial mesh along a tile's side.
    pub initial_elements: usize,
    /// Most refinement iterations.
    pub max_iterations: usize,
    /// Thin-plate smoothing weight.
    pub smoothing: f64,
    /// The spike test's `[sigmas, floor]`, or none.
    pub spikes: Option<[f64; 2]>,
}

impl Default for FitSettings {
    fn default() -> Self {
        let d = FitOptions::default();
        FitSettings {
            tolerance: d.tolerance,
            order: d.order,
            initial_elements: d.initial_elements,
            max_iterations: d.max_iterations,
            smoothing: d.smoothing,
            spikes: d.spikes.map(|s| [s.sigmas, s.floor]),
        }
    }
}

impl FitSettings {
    /// The fit's options for a tile whose square is `extent` (local frame).
    #[must_use]
    pub fn options(&self, extent: [f64; 4]) -> FitOptions {
        FitOptions {
            tolerance: self.tolerance,
            order: self.order,
            initial_elements: self.initial_elements,
            max_iterations: self.max_iterations,
            smoothing: self.smoothing,
            spikes: self
                .spikes
                .map(|[sigmas, floor]| SpikeTest { sigmas, floor }),
            extent: Some(extent),
        }
    }

    /// Fewest points in a tile's own square for it to be fitted: one per function of the
    /// initial mesh. Below that the least squares would be decided by the smoothing
    /// alone over most of the tile, which is extrapolation, not a fit.
    #[must_use]
    pub fn min_points(&self) -> u64 {
        let n = |o: usize| (self.initial_elements + o - 1) as u64;
        n(self.order[0]) * n(self.order[1])
    }
}

/// Why a tiled run failed. Every variant names the file or the tile.
#[derive(Debug, thiserror::Error)]
pub enum TilesError {
    /// A file could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// What the system said.
        source: std::io::Error,
    },
    /// A survey could not be read.
    #[error(transparent)]
    Cloud(#[from] CloudError),
    /// A tile's point file could not be written.
    #[error("{}: {source}", path.display())]
    Las {
        /// The file.
        path: PathBuf,
        /// What the LAS writer said.
        source: las::Error,
    },
    /// A setting out of range.
    #[error("{field}: {why}")]
    Setting {
        /// The option as the command line spells it.
        field: &'static str,
        /// What was expected.
        why: String,
    },
    /// The surveys' extent makes too many tiles.
    #[error(
        "--tile-size {size}: the surveys span {width:.0} x {height:.0}, about {tiles} tiles, \
         more than {MAX_TILES}; expected a larger tile size"
    )]
    TooManyTiles {
        /// The tile size asked for.
        size: f64,
        /// East-west span.
        width: f64,
        /// North-south span.
        height: f64,
        /// Tiles it would make.
        tiles: u64,
    },
    /// The plan file is missing, does not parse, or is of another version.
    #[error("{}: {why}", path.display())]
    Plan {
        /// plan.json.
        path: PathBuf,
        /// What is wrong.
        why: String,
    },
    /// A file does not belong to the plan (another survey's, or damaged since).
    #[error("{}: {why}", path.display())]
    Mismatch {
        /// The file.
        path: PathBuf,
        /// What does not match.
        why: String,
    },
    /// No tile of that index.
    #[error("--index {index}: the plan has {count} tiles (0 to {})", count.saturating_sub(1))]
    NoSuchTile {
        /// The index asked for.
        index: usize,
        /// Tiles in the plan.
        count: usize,
    },
    /// Neither `--index`, `--all` nor `SLURM_ARRAY_TASK_ID`.
    #[error("no tile given: pass --index K or --all, or run as a Slurm array task")]
    NoIndex,
    /// `SLURM_ARRAY_TASK_ID` is not a number.
    #[error("SLURM_ARRAY_TASK_ID={0}: expected a tile index")]
    TaskId(String),
    /// A tile's fit failed.
    #[error("{tile}: {source}")]
    Fit {
        /// The tile.
        tile: TileId,
        /// Why.
        source: FitError,
    },
    /// A tile's surface file does not read.
    #[error("{}: {source}", path.display())]
    Surface {
        /// The `.lr` file.
        path: PathBuf,
        /// Why.
        source: GeorefError,
    },
    /// Tiles that are not fitted (yet, or failed): the stitch and the grid need them all.
    #[error("{}", unfinished_message(.0))]
    Unfinished(Vec<(TileId, String)>),
    /// The stitch could not make a border's spline spaces agree.
    #[error("{between}: {why}")]
    Stitch {
        /// The two tiles.
        between: String,
        /// What failed.
        why: String,
    },
    /// A tiled DEM could not be made.
    #[error(transparent)]
    Sample(#[from] crate::terrain::grid::SampleError),
    /// A tiled DEM could not be made.
    #[error(transparent)]
    Grid(#[from] crate::field::GridError),
    /// Slurm refused or failed.
    #[error("{0}")]
    Slurm(String),
}

fn unfinished_message(tiles: &[(TileId, String)]) -> String {
    let mut s = format!("{} tile(s) not fitted:", tiles.len());
    for (t, why) in tiles.iter().take(10) {
        s.push_str(&format!("\n  {}: {why}", t.name()));
    }
    if tiles.len() > 10 {
        s.push_str(&format!("\n  ... and {} more", tiles.len() - 10));
    }
    s.push_str("\n(`dunetess tiles status` lists them; rerun one with `tiles fit --index K`)");
    s
}

/// An I/O error naming `path`.
pub(crate) fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> TilesError + '_ {
    move |source| TilesError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// The SHA-256 of a file's bytes, as hex: how a fit knows its input is the planned one.
pub(crate) fn digest_file(path: &Path) -> Result<String, TilesError> {
    use sha2::{Digest, Sha256};
    use std::io::Read;
    let mut f = std::fs::File::open(path).map_err(io_err(path))?;
    let mut h = Sha256::new();
    let mut buf = vec![0u8; 1 << 16];
    loop {
        let n = f.read(&mut buf).map_err(io_err(path))?;
        if n == 0 {
            break;
        }
        h.update(&buf[..n]);
    }
    Ok(hex(&h.finalize()))
}

/// The SHA-256 of bytes, as hex.
pub(crate) fn digest(bytes: &[u8]) -> String {
    use sha2::{Digest, Sha256};
    hex(&Sha256::digest(bytes))
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// Writes JSON atomically.
pub(crate) fn write_json<T: Serialize>(path: &Path, value: &T) -> Result<(), TilesError> {
    let mut text = serde_json::to_string_pretty(value).expect("plain data serialises");
    text.push('\n');
    crate::atomic_file::write(path, text.as_bytes()).map_err(io_err(path))
}
