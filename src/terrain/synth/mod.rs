//! Synthetic multibeam surveys of a dune field with a known truth, for the tests,
//! benchmarks and demo of the terrain workflow: every later step (fitting, gridding,
//! correlation) can be checked against the height and displacement the survey was made
//! from.
//!
//! - [`spec`]: [`SynthSpec`], what to generate, with documented defaults (a 1.5 km x
//!   1 km survey of about 2e5 points per epoch, two epochs).
//! - [`dunes`]: [`Truth`], the seabed: trains of asymmetric dunes on a tilted floor,
//!   each train migrating by its own vector; [`Truth::height`] and
//!   [`Truth::displacement`] (whose meaning the module docs pin down).
//! - [`survey`]: the multibeam sampling: swaths, beams, gaps, noise and spikes.
//! - [`write`](mod@write): the files: one LAZ (or XYZ) per epoch, `truth.json`, and the true
//!   displacement between consecutive epochs as EXR fields.
//!
//! Everything is drawn from ChaCha8 streams of the seed, one stream per purpose, epoch
//! and survey line, so the same spec gives the same bytes for any thread
//! count.

pub mod dunes;
pub mod spec;
pub mod survey;
pub mod write;

use std::path::PathBuf;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::cloud::{PointCloud, PointCloudError};
pub use dunes::{MIN_AMPLITUDE, Train, TrainKind, Truth};
pub use spec::{GapSpec, SynthSpec};
pub use survey::{Plan, Sampled};
pub use write::{Format, displacement_field, write_survey};

/// Why a synthetic survey could not be made or written; each names the field or file.
#[derive(Debug, thiserror::Error)]
pub enum SynthError {
    /// The spec's `dates` are not one date per epoch in time order.
    #[error("synth spec: dates = {value}: expected {expected}")]
    Dates {
        /// The dates as given, comma-separated.
        value: String,
        /// What they should be.
        expected: String,
    },
    /// A spec field out of range.
    #[error("synth spec: {field} = {value}: expected {expected}")]
    Spec {
        /// The field, as `truth.json` and the spec name it.
        field: &'static str,
        /// Its value as given.
        value: String,
        /// What it should be.
        expected: &'static str,
    },
    /// An epoch's survey has no point in the extent (gaps and holes took everything).
    #[error("epoch {epoch}: {source}")]
    Points {
        /// The epoch, from 1 as in the file names.
        epoch: usize,
        /// Why the points make no cloud.
        source: PointCloudError,
    },
    /// A file or directory could not be written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// The file system's error.
        source: std::io::Error,
    },
    /// The LAS/LAZ writer failed.
    #[error("{}: cannot write LAS/LAZ: {source}", path.display())]
    Las {
        /// The file.
        path: PathBuf,
        /// The writer's error.
        source: las::Error,
    },
    /// A true displacement field could not be built.
    #[error("{}: {source}", path.display())]
    Field {
        /// The file it was for.
        path: PathBuf,
        /// Why.
        source: crate::field::FieldError,
    },
    /// A true displacement field could not be written.
    #[error(transparent)]
    FieldWrite(#[from] crate::field::exr::ExrFieldError),
    /// A truth DEM could not be made.
    #[error("{}: {source}", path.display())]
    TruthGrid {
        /// The file it was for.
        path: PathBuf,
        /// Why.
        source: crate::field::GridError,
    },
    /// A truth DEM could not be written.
    #[error(transparent)]
    TruthWrite(#[from] crate::field::DemError),
}

/// What a random stream is for; each purpose, epoch and line has its own stream.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Purpose {
    /// The dune field.
    Truth = 1,
    /// An epoch's survey plan.
    Plan = 2,
    /// The beams of one line of one epoch.
    Line = 3,
}

/// The ChaCha8 stream of `seed` for one purpose, epoch and line: streams of one seed
/// never overlap, so each can be drawn from on its own thread.
pub(crate) fn rng_for(seed: u64, purpose: Purpose, epoch: usize, line: usize) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let id = ((purpose as u64) << 56)
        | (((epoch as u64) & 0xFF_FFFF) << 32)
        | ((line as u64) & 0xFFFF_FFFF);
    rng.set_stream(id);
    rng
}

/// One epoch of a survey.
#[derive(Clone, Debug, PartialEq)]
pub struct SurveyEpoch {
    /// The points in the spec's CRS, class 2 (ground), spikes included.
    pub cloud: PointCloud,
    /// Which points are spikes (the survey does not know; the truth does).
    pub spike: Vec<bool>,
    /// The noise standard deviation of each point, metres.
    pub sigma: Vec<f32>,
    /// The survey line of each point.
    pub line: Vec<u16>,
    /// How it was surveyed.
    pub plan: Plan,
}

impl SurveyEpoch {
    /// How many spikes.
    #[must_use]
    pub fn spikes(&self) -> usize {
        self.spike.iter().filter(|&&s| s).count()
    }
}

/// A synthetic survey: the truth and every epoch's points.
#[derive(Clone, Debug, PartialEq)]
pub struct Survey {
    /// What it was made from.
    pub spec: SynthSpec,
    /// The seabed.
    pub truth: Truth,
    /// The epochs in order (the first is `epoch-1`).
    pub epochs: Vec<SurveyEpoch>,
}

/// ASPRS class of every point: ground (the seabed).
pub const SEABED_CLASS: u8 = 2;

/// Generates the survey `spec` describes.
pub fn generate(spec: &SynthSpec) -> Result<Survey, SynthError> {
    spec.validate()?;
    let truth = Truth::new(spec);
    let mut epochs = Vec::with_capacity(spec.epochs);
    for e in 0..spec.epochs {
        let plan = survey::plan(spec, &truth, e);
        let mut s = survey::sample(spec, &truth, &plan, e);
        let [ox, oy] = spec.origin;
        // In place: an epoch's points are the bulk of the generator's memory, and are
        // held once.
        let mut absolute = std::mem::take(&mut s.points);
        for p in &mut absolute {
            *p = [ox + p[0], oy + p[1], p[2]];
        }
        let n = absolute.len();
        let cloud = PointCloud::from_absolute_vec(
            absolute,
            Some(vec![SEABED_CLASS; n]),
            Some(spec_crs(spec)),
        )
        .map_err(|source| SynthError::Points {
            epoch: e + 1,
            source,
        })?;
        epochs.push(SurveyEpoch {
            cloud,
            spike: s.spike,
            sigma: s.sigma,
            line: s.line,
            plan,
        });
    }
    Ok(Survey {
        spec: spec.clone(),
        truth,
        epochs,
    })
}

/// The spec's CRS as the readers write it back (`EPSG:N`).
fn spec_crs(spec: &SynthSpec) -> String {
    spec::crs_code(&spec.crs).map_or_else(|| spec.crs.clone(), |c| format!("EPSG:{c}"))
}
