//! The whole survey-to-displacement workflow as one run: `dunetess pipeline` and the
//! demo stand on it.
//!
//! For N surveys of one seabed (epochs in order) it fits each (`terrain::fit`), trims it
//! (`terrain::trim`) and grids it (`terrain::grid`), correlates each consecutive pair of
//! DEMs (and each epoch against the first, if asked), and writes the scenes that show the
//! result, rendered by the oracle: `surface-K` (the fitted surface with the survey points
//! more than twice the tolerance off it) and `glyphs-K-L` (the displacement from epoch K
//! to L as glyphs over the seabed, coloured by correlation); then `crests`, the dune
//! crests of every epoch on one chart, and `report.md`. See docs/workflow.md.
//!
//! It is layer 5 (it runs `terrain`, `correlate`, the render path and `figures`); the
//! commands in `src/cli/` only parse arguments and print.
//!
//! - [`cache`][]: `stages.json`, the keys that let a stage whose inputs are unchanged be
//!   skipped.
//! - [`stages`][]: the stages themselves.
//! - [`scenes`][]: the scene files of the results.
//! - [`crests`][]: the crest cells of a DEM.
//! - [`crest_track`][]: crest lines per epoch, tracked across epochs (`crests.geojson`).
//! - [`report`][]: `report.md`.
//! - [`demo`][]: `dunetess demo`, the pipeline on an embedded synthetic survey checked
//!   against its truth and on both render paths.
//!
//! Outputs: every stage writes its files under temporary names and renames them into
//! place only once all are written, then records itself in `stages.json`, so a failed
//! stage leaves nothing of itself and the stages before it are kept for the next run.
//! Bad arguments (a missing survey, a bad resolution) are found before anything is
//! written.

pub mod cache;
pub mod crest_track;
pub mod crests;
pub mod demo;
pub mod report;
pub mod scenes;
pub mod stages;

use std::path::{Path, PathBuf};
use std::time::Instant;

use cache::{Record, Stages};

/// What a pipeline run is asked to do.
#[derive(Clone, Debug)]
pub struct WorkflowOptions {
    /// The surveys, epoch 1 first (XYZ or LAS/LAZ).
    pub surveys: Vec<PathBuf>,
    /// The DEMs' cell size, in the surveys' units (metres).
    pub resolution: f64,
    /// The fit's tolerance (metres).
    pub tolerance: f64,
    /// The output folder (created if missing).
    pub out: PathBuf,
    /// Also correlate every epoch against the first.
    pub against_first: bool,
    /// The correlation's settings.
    pub correlate: stages::CorrelateSettings,
    /// The survey dates, epoch 1 first (`--dates`); `None`: from the LAS headers where
    /// every survey has one.
    pub dates: Option<Vec<chrono::NaiveDate>>,
    /// Fit each survey as tiles (`--tile-size`, `--slurm`) instead of in one piece.
    pub tiles: Option<TiledFit>,
}

/// How the tiled fit runs (see [`crate::tiles`]).
#[derive(Clone, Debug, PartialEq)]
pub struct TiledFit {
    /// The tile side, metres.
    pub tile_size: f64,
    /// The tiles as a Slurm array job (submitted and waited for), else a local loop.
    pub slurm: bool,
}

impl WorkflowOptions {
    /// The defaults for `surveys` into `out` at `resolution`.
    #[must_use]
    pub fn new(surveys: Vec<PathBuf>, resolution: f64, out: PathBuf) -> WorkflowOptions {
        WorkflowOptions {
            surveys,
            resolution,
            tolerance: crate::terrain::fit::FitOptions::default().tolerance,
            out,
            against_first: false,
            correlate: stages::default_correlate(),
            dates: None,
            tiles: None,
        }
    }

    /// The intervals correlated, as 1-based epoch pairs: consecutive ones, then each
    /// later epoch against the first (those not already consecutive) if asked.
    #[must_use]
    pub fn intervals(&self) -> Vec<(usize, usize)> {
        let n = self.surveys.len();
        let mut out: Vec<(usize, usize)> = (1..n).map(|k| (k, k + 1)).collect();
        if self.against_first {
            out.extend((3..=n).map(|l| (1, l)));
        }
        out
    }
}

/// Why a pipeline could not run; each names the file or setting and what was expected.
#[derive(Debug, thiserror::Error)]
pub enum WorkflowError {
    /// Fewer than two surveys.
    #[error("{0} survey(s) given: expected two or more, epoch 1 first")]
    TooFewSurveys(usize),
    /// A resolution that is not a positive number.
    #[error("--resolution {0}: expected a finite number > 0 (the DEM cell size in metres)")]
    Resolution(f64),
    /// A tolerance that is not a positive number.
    #[error("--tolerance {0}: expected a finite number > 0 (metres)")]
    Tolerance(f64),
    /// Dates that are not one per survey in time order.
    #[error("--dates: {0}")]
    Dates(String),
    /// Survey dates read from the LAS headers that are not in time order.
    #[error("the surveys' LAS header dates: {0} (give --dates to set them)")]
    HeaderDates(String),
    /// The rates could not be fitted.
    #[error("{}: {source}", path.display())]
    Rates {
        /// `stages.json`, whose records give the intervals.
        path: PathBuf,
        /// Why.
        source: crate::correlate::rate::RateError,
    },
    /// A correlation option out of its range.
    #[error(transparent)]
    CorrelateOption(crate::correlate::CorrelateError),
    /// A survey that is missing or unreadable.
    #[error("{}: cannot read the survey: {source}", path.display())]
    Survey {
        /// The file.
        path: PathBuf,
        /// The file system's error.
        source: std::io::Error,
    },
    /// A file or folder could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// The file system's error.
        source: std::io::Error,
    },
    /// `stages.json` is not what this program writes.
    #[error("{}: {what} (delete it to run every stage again)", path.display())]
    Stages {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        what: String,
    },
    /// A survey's points could not be read.
    #[error(transparent)]
    Cloud(#[from] crate::terrain::CloudError),
    /// A survey could not be fitted.
    #[error("{}: {source}", path.display())]
    Fit {
        /// The survey.
        path: PathBuf,
        /// Why.
        source: crate::terrain::fit::FitError,
    },
    /// A survey's tiled fit failed.
    #[error("{}: {source}", path.display())]
    Tiles {
        /// The survey.
        path: PathBuf,
        /// Why.
        source: crate::tiles::TilesError,
    },
    /// A survey's stitched tiles do not make one surface (a tile missing inside).
    #[error(
        "{}: the stitched tiles leave a gap (an empty or sparse tile inside the survey), \
         so they do not make one surface; fit it in one piece or with larger tiles",
        path.display()
    )]
    TileGap {
        /// The survey.
        path: PathBuf,
    },
    /// A survey's outline could not be made.
    #[error("{}: {source}", path.display())]
    Trim {
        /// The survey.
        path: PathBuf,
        /// Why.
        source: crate::terrain::trim::TrimError,
    },
    /// An outline could not be written or read.
    #[error(transparent)]
    GeoJson(#[from] crate::terrain::geojson::GeoJsonError),
    /// A fitted surface file could not be read.
    #[error("{}: {source}", path.display())]
    Surface {
        /// The `.lr` file.
        path: PathBuf,
        /// Why.
        source: crate::terrain::georef::GeorefError,
    },
    /// A surface could not be gridded.
    #[error("{}: --resolution: {source}", path.display())]
    Grid {
        /// The `.lr` file.
        path: PathBuf,
        /// Why.
        source: crate::terrain::grid::SampleError,
    },
    /// A DEM could not be written or read.
    #[error(transparent)]
    Dem(#[from] crate::field::DemError),
    /// Two DEMs could not be correlated.
    #[error("{}: {source}", path.display())]
    Correlate {
        /// The epoch-1 DEM of the pair.
        path: PathBuf,
        /// Why.
        source: crate::correlate::CorrelateError,
    },
    /// A correlation stage's record lacks the field's rectangle.
    #[error("{}: the record of {stage} has no `rect_world`; delete the file to run every stage again", path.display())]
    NoRect {
        /// `stages.json`.
        path: PathBuf,
        /// The stage.
        stage: String,
    },
    /// A displacement field could not be read for its scene.
    #[error(transparent)]
    Field(#[from] crate::field::exr::ExrFieldError),
    /// A result scene could not be read back or prepared.
    #[error(transparent)]
    Scene(#[from] crate::scene::SceneError),
    /// A scene's layers could not be prepared.
    #[error(transparent)]
    Prepare(#[from] crate::layers::PrepareError),
    /// A rendered image could not be written.
    #[error(transparent)]
    Framebuffer(#[from] crate::raster::FramebufferError),
    /// A chart could not be drawn.
    #[error(transparent)]
    Figure(#[from] crate::figures::FigureError),
}

/// What happened to one stage in a run.
#[derive(Clone, Debug, PartialEq)]
pub struct StageOutcome {
    /// The stage's name.
    pub name: String,
    /// Whether it ran (false: its inputs were unchanged and its outputs kept).
    pub ran: bool,
    /// Its record, as `stages.json` holds it.
    pub record: Record,
}

/// What a run did, stage by stage, in order.
#[derive(Clone, Debug, PartialEq)]
pub struct Summary {
    /// Every stage of the run.
    pub stages: Vec<StageOutcome>,
    /// The report's path.
    pub report: PathBuf,
}

impl Summary {
    /// The names of the stages that ran.
    #[must_use]
    pub fn ran(&self) -> Vec<&str> {
        self.stages
            .iter()
            .filter(|s| s.ran)
            .map(|s| s.name.as_str())
            .collect()
    }

    /// The record of stage `name`.
    #[must_use]
    pub fn record(&self, name: &str) -> Option<&Record> {
        self.stages
            .iter()
            .find(|s| s.name == name)
            .map(|s| &s.record)
    }
}

/// Checks the options before anything is written: at least two surveys, each readable,
/// a positive resolution and tolerance, and correlation options in their ranges.
pub fn validate(opts: &WorkflowOptions) -> Result<(), WorkflowError> {
    if opts.surveys.len() < 2 {
        return Err(WorkflowError::TooFewSurveys(opts.surveys.len()));
    }
    if !(opts.resolution.is_finite() && opts.resolution > 0.0) {
        return Err(WorkflowError::Resolution(opts.resolution));
    }
    if !(opts.tolerance.is_finite() && opts.tolerance > 0.0) {
        return Err(WorkflowError::Tolerance(opts.tolerance));
    }
    opts.correlate
        .check()
        .map_err(WorkflowError::CorrelateOption)?;
    for path in &opts.surveys {
        std::fs::File::open(path).map_err(|source| WorkflowError::Survey {
            path: path.clone(),
            source,
        })?;
    }
    for path in &opts.surveys {
        if crate::terrain::cloud::CloudFormat::of(path).is_none() {
            return Err(crate::terrain::CloudError::Extension { path: path.clone() }.into());
        }
    }
    epoch_dates(opts)?;
    Ok(())
}

/// The survey dates of `opts`: `--dates` where given (one per survey, in time order),
/// else those of the LAS headers where every survey is a LAS or LAZ file that has
/// one; `None` otherwise (then there are no rates).
pub fn epoch_dates(
    opts: &WorkflowOptions,
) -> Result<Option<Vec<chrono::NaiveDate>>, WorkflowError> {
    use crate::terrain::cloud::CloudFormat;
    if let Some(dates) = &opts.dates {
        if dates.len() != opts.surveys.len() {
            return Err(WorkflowError::Dates(format!(
                "{} date(s) for {} surveys: expected one per survey, epoch 1 first",
                dates.len(),
                opts.surveys.len()
            )));
        }
        crate::terrain::dates::check_increasing(dates).map_err(WorkflowError::Dates)?;
        return Ok(Some(dates.clone()));
    }
    let mut dates = Vec::with_capacity(opts.surveys.len());
    for path in &opts.surveys {
        if CloudFormat::of(path) != Some(CloudFormat::Las) {
            return Ok(None);
        }
        match crate::terrain::las::survey_date(path)? {
            Some(d) => dates.push(d),
            None => return Ok(None),
        }
    }
    crate::terrain::dates::check_increasing(&dates).map_err(WorkflowError::HeaderDates)?;
    Ok(Some(dates))
}

/// Runs the pipeline (see the module docs); `log` gets one line per stage as it ends.
pub fn run(opts: &WorkflowOptions, log: &mut dyn FnMut(&str)) -> Result<Summary, WorkflowError> {
    validate(opts)?;
    std::fs::create_dir_all(&opts.out).map_err(|source| WorkflowError::Io {
        path: opts.out.clone(),
        source,
    })?;
    let mut runner = Runner {
        dir: opts.out.clone(),
        previous: Stages::read(&opts.out)?,
        done: Stages {
            version: cache::VERSION.into(),
            stages: Vec::new(),
        },
        outcomes: Vec::new(),
        log,
    };
    stages::run_all(opts, &mut runner)?;
    runner.save_final()?;
    let report = report::write(&runner.dir, opts, &runner.done)?;
    Ok(Summary {
        stages: runner.outcomes,
        report,
    })
}

/// Runs stages in one folder, skipping those whose key and outputs are unchanged.
pub struct Runner<'a> {
    dir: PathBuf,
    previous: Stages,
    done: Stages,
    outcomes: Vec<StageOutcome>,
    log: &'a mut dyn FnMut(&str),
}

/// Where a stage writes its outputs while it runs: hidden names beside the final ones,
/// with the same extension (writers choose the format by it).
pub struct Staging {
    dir: PathBuf,
    names: Vec<String>,
}

impl Staging {
    /// The temporary path of output `name`; `name` must be one of the stage's outputs.
    #[must_use]
    pub fn path(&self, name: &str) -> PathBuf {
        debug_assert!(self.names.iter().any(|n| n == name), "{name} is no output");
        self.dir.join(format!(".stage-{name}"))
    }

    /// Writes `bytes` as output `name`.
    pub fn write(&self, name: &str, bytes: &[u8]) -> Result<(), WorkflowError> {
        let path = self.path(name);
        std::fs::write(&path, bytes).map_err(|source| WorkflowError::Io { path, source })
    }

    fn remove_all(&self) {
        for n in &self.names {
            // Best effort: the stage's own error is the one reported.
            let _ = std::fs::remove_file(self.path(n));
        }
    }
}

impl Runner<'_> {
    /// The folder.
    #[must_use]
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The record of a stage this run has passed (run or kept).
    #[must_use]
    pub fn record(&self, name: &str) -> Option<&Record> {
        self.done.get(name)
    }

    /// The path of a file in the folder.
    #[must_use]
    pub fn path(&self, name: &str) -> PathBuf {
        self.dir.join(name)
    }

    /// Runs stage `name` (or keeps its outputs, see [`cache`]): `body` writes every name
    /// of `outputs` through the [`Staging`] it is given and returns the stage's figures.
    pub fn stage(
        &mut self,
        name: &str,
        inputs: &[PathBuf],
        params: serde_json::Value,
        outputs: &[String],
        body: impl FnOnce(&Staging) -> Result<serde_json::Value, WorkflowError>,
    ) -> Result<&Record, WorkflowError> {
        let key = cache::key(name, &params, inputs)?;
        if let Some(old) = self.previous.get(name)
            && old.key == key
            && old.outputs.len() == outputs.len()
            && cache::outputs_intact(&self.dir, old)
        {
            let record = old.clone();
            (self.log)(&format!("{name}: inputs unchanged, outputs kept"));
            return Ok(self.finish(record, false));
        }
        let staging = Staging {
            dir: self.dir.clone(),
            names: outputs.to_vec(),
        };
        let start = Instant::now();
        let figures = match body(&staging) {
            Ok(f) => f,
            Err(e) => {
                staging.remove_all();
                return Err(e);
            }
        };
        let time_s = start.elapsed().as_secs_f64();
        let mut hashes = Vec::with_capacity(outputs.len());
        for n in outputs {
            match cache::file_sha256(&staging.path(n)) {
                Ok(sha) => hashes.push((n.clone(), sha)),
                Err(e) => {
                    staging.remove_all();
                    return Err(e);
                }
            }
        }
        for n in outputs {
            let (from, to) = (staging.path(n), self.dir.join(n));
            if let Err(source) = std::fs::rename(&from, &to) {
                staging.remove_all();
                return Err(WorkflowError::Io { path: to, source });
            }
        }
        let record = Record {
            name: name.into(),
            key,
            time_s,
            figures,
            outputs: hashes,
        };
        (self.log)(&format!("{name}: ran in {time_s:.2} s"));
        let record = self.finish(record, true);
        let record = record.clone();
        self.save()?;
        Ok(self.done.get(&record.name).expect("just recorded"))
    }

    fn finish(&mut self, record: Record, ran: bool) -> &Record {
        self.outcomes.push(StageOutcome {
            name: record.name.clone(),
            ran,
            record: record.clone(),
        });
        self.done.stages.push(record);
        self.done.stages.last().expect("just pushed")
    }

    /// Writes `stages.json`: this run's stages so far, then the earlier run's stages this
    /// run has not reached yet, so a failure later keeps what is still valid.
    fn save(&self) -> Result<(), WorkflowError> {
        let mut all = self.done.clone();
        for r in &self.previous.stages {
            if all.get(&r.name).is_none() {
                all.stages.push(r.clone());
            }
        }
        write_atomically(&self.dir.join(cache::FILE), all.to_json().as_bytes())
    }

    /// Writes the final `stages.json`: exactly this run's stages.
    fn save_final(&self) -> Result<(), WorkflowError> {
        write_atomically(&self.dir.join(cache::FILE), self.done.to_json().as_bytes())
    }
}

/// Writes `bytes` to `path` through a temporary file and a rename.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> Result<(), WorkflowError> {
    crate::atomic_file::write(path, bytes).map_err(|source| WorkflowError::Io {
        path: path.to_path_buf(),
        source,
    })
}
