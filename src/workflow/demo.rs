//! `dunetess demo`: the whole workflow on an embedded synthetic survey with a known
//! migration, so every figure can be checked against the truth.
//!
//! 1. `terrain::synth` makes three epochs of a 600 x 400 m multibeam survey of migrating
//!    dunes from the embedded spec ([`SPEC`], about 60,000 soundings an epoch) and writes
//!    them with their truth into `OUT/survey/`.
//! 2. The pipeline runs on them into `OUT/pipeline/`: fits to 10 cm, a 2 m DEM, each
//!    consecutive pair and each epoch against the first.
//! 3. Each displacement is compared with the synth's truth at its nodes: the truth is
//!    the migration of the large dunes ([`crate::terrain::synth::Truth::displacement`]),
//!    and the spec has no small dunes riding on them, so the pattern a correlation window
//!    sees moves as the truth says (small dunes migrate faster than their hosts, and
//!    with them the truth would not be what a window measures). The error is also split
//!    into its parts across and along the crests: along straight crests a window cannot
//!    see the motion (docs/workflow.md says what that does to the demo's figures).
//! 4. Where OpenGL opens, every result scene is drawn on the GPU path too and checked
//!    against the oracle stage by stage and by image (`check::run`); the images go to
//!    `OUT/gpu/`.
//! 5. `OUT/report.md` states the fit errors, the displacement error against the truth,
//!    the two paths' agreement and each stage's time.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use super::{Summary, WorkflowError, WorkflowOptions, write_atomically};
use crate::field::Field;
use crate::scene::Scene;
use crate::terrain::synth::{
    Format, Survey, SynthSpec, displacement_field, generate, write_survey,
};

/// The embedded survey spec (JSON of [`SynthSpec`]).
pub const SPEC: &str = include_str!("demo-spec.json");

/// The embedded spec of the time-series variant (`dunetess demo --series`): the same
/// seabed surveyed four times on unequally spaced dates (about 0.53, 0.47 and 0.97
/// years apart), each date in its LAS header.
pub const SERIES_SPEC: &str = include_str!("demo-series-spec.json");

/// Which demo runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Variant {
    /// Three undated epochs a year apart ([`SPEC`]).
    Pair,
    /// Four dated epochs ([`SERIES_SPEC`]): the migration rates and tracked crests are
    /// checked against the truth as well.
    Series,
}

impl Variant {
    /// The variant's embedded spec text.
    #[must_use]
    pub fn spec_text(self) -> &'static str {
        match self {
            Variant::Pair => SPEC,
            Variant::Series => SERIES_SPEC,
        }
    }
}

/// A rate is "within 10 %" where its error is at most this share of the true speed.
pub const RATE_TOLERANCE: f64 = 0.1;

/// The DEM resolution of the demo, metres.
pub const RESOLUTION: f64 = 2.0;

/// The fit's tolerance in the demo, metres: about the survey's noise (5 cm at nadir,
/// more at the swath's edges and in deeper water), so the error points of the surface
/// scenes (beyond twice this) are the soundings that stand out, not the noise.
pub const TOLERANCE: f64 = 0.1;

/// Why the demo failed.
#[derive(Debug, thiserror::Error)]
pub enum DemoError {
    /// The embedded spec does not parse (a build with a broken spec).
    #[error("the embedded survey spec: {0}")]
    Spec(#[source] serde_json::Error),
    /// The survey could not be made or written.
    #[error(transparent)]
    Synth(#[from] crate::terrain::synth::SynthError),
    /// The pipeline failed.
    #[error(transparent)]
    Workflow(#[from] WorkflowError),
    /// A result scene could not be read back.
    #[error(transparent)]
    Scene(#[from] crate::scene::SceneError),
    /// The GPU comparison failed to run.
    #[error(transparent)]
    Check(#[from] crate::check::CheckError),
    /// A comparison image could not be written.
    #[error(transparent)]
    Image(#[from] crate::compare::CompareError),
    /// The true displacement field could not be built.
    #[error("the true displacement {}-{}: {source}", .interval.0, .interval.1)]
    Truth {
        /// The interval, 1-based epochs.
        interval: (usize, usize),
        /// Why.
        source: crate::field::FieldError,
    },
    /// A displacement field could not be read.
    #[error(transparent)]
    Field(#[from] crate::field::exr::ExrFieldError),
    /// A displacement field lacks a channel the comparison reads.
    #[error("{}: no channel `{channel}`", path.display())]
    NoChannel {
        /// The field.
        path: std::path::PathBuf,
        /// The channel.
        channel: &'static str,
    },
    /// A correlation stage's record lacks its field's rectangle.
    #[error("the record of {stage} has no `rect_world`")]
    NoRect {
        /// The stage.
        stage: String,
    },
    /// The crest lines could not be read back.
    #[error("{}: {what}", path.display())]
    Crests {
        /// `crests.geojson`.
        path: std::path::PathBuf,
        /// What is wrong.
        what: String,
    },
    /// A folder could not be made.
    #[error("{}: {source}", path.display())]
    Io {
        /// The folder.
        path: std::path::PathBuf,
        /// The file system's error.
        source: std::io::Error,
    },
}

/// The displacement of one interval against the truth.
#[derive(Clone, Debug, PartialEq)]
pub struct TruthError {
    /// The interval, 1-based epochs.
    pub interval: (usize, usize),
    /// Nodes where the truth is defined (dunes there).
    pub truth_nodes: usize,
    /// Of those, the nodes the correlation kept as valid.
    pub valid: usize,
    /// RMS of the vector error over those, metres.
    pub rms_m: f64,
    /// RMS of its component across the crests (along the crest normal of the train that
    /// dominates the node), metres: the motion a window sees as its dunes' flanks move.
    pub rms_across_m: f64,
    /// RMS of its component along the crests, metres: where crests run straight across
    /// a window, a shift along them leaves the window unchanged (the aperture problem),
    /// so this part is set by what little else the window holds.
    pub rms_along_m: f64,
    /// Its mean east and north components (the bias), metres.
    pub bias_m: [f64; 2],
    /// Share of them more than one DEM cell off.
    pub beyond_1px: f64,
    /// The truth's median length there, metres.
    pub truth_median_m: f64,
    /// The truth nodes that are not valid, by reason name.
    pub others: Vec<(&'static str, usize)>,
}

/// One scene on both paths.
#[derive(Clone, Debug, PartialEq)]
pub struct PathAgreement {
    /// The scene's name.
    pub scene: String,
    /// Levels: patches (surface and glyph parts) with every level bit-identical, of all.
    pub levels: (usize, usize),
    /// Vertices bit-identical, of all.
    pub vertices: (usize, usize),
    /// Pixels whose ids differ, of all.
    pub ids: (usize, usize),
    /// Share of exactly equal pixels.
    pub exact_share: f64,
    /// FLIP mean.
    pub flip_mean: f32,
    /// Pixels the position-tolerant comparison leaves unmatched (the larger way).
    pub tolerant_unmatched: u64,
    /// Seconds both paths and the comparison took.
    pub time_s: f64,
}

/// The migration rates against the truth.
#[derive(Clone, Debug, PartialEq)]
pub struct RateTruth {
    /// Nodes of the rate grid where the truth is defined.
    pub truth_nodes: usize,
    /// Of those, the nodes with a full rate, and how many are within
    /// [`RATE_TOLERANCE`] of the true speed.
    pub full: (usize, usize),
    /// The nodes with an across-crest rate, and how many are within [`RATE_TOLERANCE`]
    /// of the true speed of the true rate's component along their normal.
    pub across: (usize, usize),
    /// RMS error of the full rates, m/yr.
    pub rms_full: f64,
    /// RMS error of the across-crest rates, m/yr.
    pub rms_across: f64,
    /// The true speed's median over the truth nodes, m/yr.
    pub truth_median: f64,
    /// The full rates' error over their sigma, per component: its RMS (near 1 where the
    /// sigmas are honest).
    pub z_rms: f64,
}

impl RateTruth {
    /// Share of the nodes with a full rate that are within tolerance.
    #[must_use]
    pub fn full_share(&self) -> f64 {
        self.full.1 as f64 / self.full.0.max(1) as f64
    }

    /// Share of the nodes with an across-crest rate that are within tolerance.
    #[must_use]
    pub fn across_share(&self) -> f64 {
        self.across.1 as f64 / self.across.0.max(1) as f64
    }
}

/// The tracked crests against the truth: each vertex of a line of epoch 2 onwards is
/// moved back by the true displacement since the epoch before; where it lands within
/// the tracking's match radius of a line of that epoch, the two lines are one crest by
/// the truth, and the vertex's length counts as kept where their ids agree.
#[derive(Clone, Debug, PartialEq)]
pub struct CrestTruth {
    /// Crest length of epochs 2 onwards the truth associates with a line before, metres.
    pub associated_m: f64,
    /// Of it, the length whose id is that line's.
    pub kept_m: f64,
    /// Crest length of epochs 2 onwards, metres.
    pub total_m: f64,
    /// Crests (distinct ids).
    pub crests: usize,
    /// Crest length of every epoch on a true crest (away from flat seabed), metres.
    pub labelled_m: f64,
    /// Of it, per id and train, the length on the train's crest most of the id's length
    /// on that train is on in that epoch: an id that joins two crests of one train loses
    /// the lesser one's length (one crest running on from one train's field into the
    /// other's is not a join).
    pub pure_m: f64,
}

impl CrestTruth {
    /// Share of the associated crest length whose id is kept.
    #[must_use]
    pub fn kept_share(&self) -> f64 {
        self.kept_m / self.associated_m.max(f64::MIN_POSITIVE)
    }

    /// Share of the labelled crest length whose id holds one true crest.
    #[must_use]
    pub fn pure_share(&self) -> f64 {
        self.pure_m / self.labelled_m.max(f64::MIN_POSITIVE)
    }
}

/// What the demo found.
#[derive(Clone, Debug)]
pub struct DemoOutcome {
    /// The pipeline's run.
    pub pipeline: Summary,
    /// Each interval against the truth.
    pub truth: Vec<TruthError>,
    /// The migration rates against the truth (the series variant).
    pub rates: Option<RateTruth>,
    /// The tracked crests against the truth (the series variant).
    pub crests: Option<CrestTruth>,
    /// Each scene on both paths; `Err` with why where OpenGL is missing.
    pub gpu: Result<(String, Vec<PathAgreement>), String>,
    /// The report's path.
    pub report: PathBuf,
}

/// The embedded spec.
pub fn spec() -> Result<SynthSpec, DemoError> {
    serde_json::from_str(SPEC).map_err(DemoError::Spec)
}

/// Runs the demo into `out`; `log` gets a line per step.
pub fn run(out: &Path, log: &mut dyn FnMut(&str)) -> Result<DemoOutcome, DemoError> {
    run_variant(out, Variant::Pair, log)
}

/// Runs `variant` of the demo into `out`; `log` gets a line per step.
pub fn run_variant(
    out: &Path,
    variant: Variant,
    log: &mut dyn FnMut(&str),
) -> Result<DemoOutcome, DemoError> {
    let started = Instant::now();
    let spec: SynthSpec = serde_json::from_str(variant.spec_text()).map_err(DemoError::Spec)?;
    let survey = generate(&spec)?;
    let survey_dir = out.join("survey");
    let files = write_survey(&survey, &survey_dir, Format::Laz)?;
    let synth_s = started.elapsed().as_secs_f64();
    log(&format!(
        "synth: {} epochs of {} x {} m in {synth_s:.2} s",
        survey.epochs.len(),
        spec.extent[0],
        spec.extent[1]
    ));
    let surveys: Vec<PathBuf> = files
        .iter()
        .filter(|p| p.extension().is_some_and(|e| e == "laz"))
        .cloned()
        .collect();
    let mut opts = WorkflowOptions::new(surveys, RESOLUTION, out.join("pipeline"));
    opts.against_first = true;
    opts.tolerance = TOLERANCE;
    let summary = super::run(&opts, log)?;
    let truth = opts
        .intervals()
        .into_iter()
        .map(|(k, l)| against_truth(&survey, &opts, &summary, k, l))
        .collect::<Result<Vec<_>, _>>()?;
    let (rates, crests) = if summary.record("rates").is_some() {
        (
            Some(rates_against_truth(&survey, &opts)?),
            Some(crests_against_truth(&survey, &opts)?),
        )
    } else {
        (None, None)
    };
    let gpu = match crate::gpu::GlContext::new() {
        Ok(ctx) => {
            let mut rows = Vec::new();
            for name in scene_names(&opts) {
                let row = both_paths(&ctx, &opts.out, &out.join("gpu"), &name)?;
                log(&format!(
                    "{name}: both paths, {:.2}% of pixels identical",
                    100.0 * row.exact_share
                ));
                rows.push(row);
            }
            Ok((ctx.renderer().to_string(), rows))
        }
        Err(e) => {
            log(&format!(
                "no OpenGL here ({e}): the GPU comparison is skipped"
            ));
            Err(e.to_string())
        }
    };
    let total_s = started.elapsed().as_secs_f64();
    let outcome = DemoOutcome {
        pipeline: summary,
        truth,
        rates,
        crests,
        gpu,
        report: out.join("report.md"),
    };
    let text = report(&spec, &opts, &outcome, synth_s, total_s);
    write_atomically(&outcome.report, text.as_bytes())?;
    Ok(outcome)
}

fn scene_names(opts: &WorkflowOptions) -> Vec<String> {
    let mut names: Vec<String> = (1..=opts.surveys.len())
        .map(|k| format!("surface-{k}"))
        .collect();
    names.extend(
        opts.intervals()
            .iter()
            .map(|(k, l)| format!("glyphs-{k}-{l}")),
    );
    if opts.out.join("rates.toml").is_file() {
        names.push("rates".into());
    }
    names
}

/// The displacement of `(k, l)` against the truth at its nodes.
fn against_truth(
    survey: &Survey,
    opts: &WorkflowOptions,
    summary: &Summary,
    k: usize,
    l: usize,
) -> Result<TruthError, DemoError> {
    let truth: Field = displacement_field(&survey.truth, k - 1, l - 1, survey.spec.truth_cell)
        .map_err(|source| DemoError::Truth {
            interval: (k, l),
            source,
        })?;
    let path = opts.out.join(format!("disp-{k}-{l}.exr"));
    let ch = crate::field::exr::read(&path)?;
    let get = |n: &'static str| {
        ch.channel(n).ok_or_else(|| DemoError::NoChannel {
            path: path.clone(),
            channel: n,
        })
    };
    let (east, north, reason) = (get("east")?, get("north")?, get("reason")?);
    let rect: [f64; 4] = summary
        .record(&format!("correlate-{k}-{l}"))
        .and_then(|r| serde_json::from_value(r.figures["rect_world"].clone()).ok())
        .ok_or_else(|| DemoError::NoRect {
            stage: format!("correlate-{k}-{l}"),
        })?;
    let [ox, oy] = survey.spec.origin;
    let (w, h) = (ch.width, ch.height);
    let (mut n_truth, mut n_valid, mut beyond) = (0usize, 0usize, 0usize);
    let (mut sq, mut be, mut bn) = (0.0f64, 0.0f64, 0.0f64);
    let (mut sq_across, mut sq_along) = (0.0f64, 0.0f64);
    let mid = 0.5 * (survey.truth.time_of(k - 1) + survey.truth.time_of(l - 1));
    let mut lengths = Vec::new();
    let mut others = std::collections::BTreeMap::new();
    for j in 0..h {
        for i in 0..w {
            // FieldChannels rows run bottom-up.
            let x = rect[0] + (i as f64 + 0.5) * (rect[2] - rect[0]) / w as f64 - ox;
            let y = rect[1] + (j as f64 + 0.5) * (rect[3] - rect[1]) / h as f64 - oy;
            let tx = f64::from(truth.sample(truth.dx(), x as f32, y as f32));
            let ty = f64::from(truth.sample(truth.dy(), x as f32, y as f32));
            if !(tx.is_finite() && ty.is_finite()) {
                continue;
            }
            n_truth += 1;
            let code = reason[j * w + i];
            if code != 0.0 {
                let name = crate::correlate::Reason::from_code(code as u8)
                    .map_or("unknown", crate::correlate::Reason::name);
                *others.entry(name).or_insert(0) += 1;
            }
            let (e, n) = (f64::from(east[j * w + i]), f64::from(north[j * w + i]));
            if !(e.is_finite() && n.is_finite()) {
                continue;
            }
            n_valid += 1;
            let (de, dn) = (e - tx, n - ty);
            sq += de * de + dn * dn;
            let [across, along] = split([de, dn], crest_normal(&survey.truth, mid, x, y));
            sq_across += across * across;
            sq_along += along * along;
            be += de;
            bn += dn;
            beyond += usize::from((de * de + dn * dn).sqrt() > opts.resolution);
            lengths.push(tx.hypot(ty));
        }
    }
    lengths.sort_by(f64::total_cmp);
    let nv = n_valid.max(1) as f64;
    Ok(TruthError {
        interval: (k, l),
        truth_nodes: n_truth,
        valid: n_valid,
        rms_m: (sq / nv).sqrt(),
        rms_across_m: (sq_across / nv).sqrt(),
        rms_along_m: (sq_along / nv).sqrt(),
        bias_m: [be / nv, bn / nv],
        beyond_1px: beyond as f64 / nv,
        truth_median_m: crate::numeric::percentile(&lengths, 0.5).unwrap_or(f64::NAN),
        others: others.into_iter().collect(),
    })
}

/// `crests.geojson` against the truth (see [`CrestTruth`]).
fn crests_against_truth(survey: &Survey, opts: &WorkflowOptions) -> Result<CrestTruth, DemoError> {
    use crate::workflow::crest_track::{MATCH_CELLS, nearest_line, polyline_length};
    let path = opts.out.join("crests.geojson");
    let bad = |what: String| DemoError::Crests {
        path: path.clone(),
        what,
    };
    let text = std::fs::read_to_string(&path).map_err(|e| bad(e.to_string()))?;
    let collection: geojson::FeatureCollection = text
        .parse::<geojson::GeoJson>()
        .map_err(|e| bad(e.to_string()))?
        .try_into()
        .map_err(|e: geojson::Error| bad(e.to_string()))?;
    // (epoch, id, vertices) per feature.
    let mut lines: Vec<(usize, usize, Vec<[f64; 2]>)> = Vec::new();
    for (i, f) in collection.features.iter().enumerate() {
        let prop = |k: &str| {
            f.property(k)
                .and_then(serde_json::Value::as_u64)
                .map(|v| v as usize)
                .ok_or_else(|| bad(format!("feature {i}: no `{k}`")))
        };
        let Some(geojson::GeometryValue::LineString { coordinates }) =
            f.geometry.as_ref().map(|g| &g.value)
        else {
            return Err(bad(format!("feature {i}: not a LineString")));
        };
        let pts = coordinates.iter().map(|p| [p[0], p[1]]).collect();
        lines.push((prop("epoch")?, prop("crest")?, pts));
    }
    let radius = MATCH_CELLS * opts.resolution;
    let [ox, oy] = survey.spec.origin;
    let mut out = CrestTruth {
        associated_m: 0.0,
        kept_m: 0.0,
        total_m: 0.0,
        crests: 0,
        labelled_m: 0.0,
        pure_m: 0.0,
    };
    let mut ids: Vec<usize> = lines.iter().map(|l| l.1).collect();
    ids.sort_unstable();
    ids.dedup();
    out.crests = ids.len();
    // Purity: per epoch and id, the length on each true crest.
    for e in 1..=survey.epochs.len() {
        let time = survey.truth.time_of(e - 1);
        let mut on: std::collections::BTreeMap<(usize, (usize, i64)), f64> =
            std::collections::BTreeMap::new();
        for (_, id, pts) in lines.iter().filter(|l| l.0 == e) {
            for w in pts.windows(2) {
                let mid = [0.5 * (w[0][0] + w[1][0]), 0.5 * (w[0][1] + w[1][1])];
                if let Some(c) = survey.truth.crest_at(time, mid[0] - ox, mid[1] - oy) {
                    *on.entry((*id, c)).or_insert(0.0) += polyline_length(w);
                }
            }
        }
        let mut best: std::collections::BTreeMap<(usize, usize), f64> =
            std::collections::BTreeMap::new();
        for (&(id, (train, _)), &len) in &on {
            out.labelled_m += len;
            let b = best.entry((id, train)).or_insert(0.0);
            *b = b.max(len);
        }
        out.pure_m += best.values().sum::<f64>();
    }
    for e in 2..=survey.epochs.len() {
        let before: Vec<&(usize, usize, Vec<[f64; 2]>)> =
            lines.iter().filter(|l| l.0 == e - 1).collect();
        let shapes: Vec<Vec<[f64; 2]>> = before.iter().map(|l| l.2.clone()).collect();
        for (_, id, pts) in lines.iter().filter(|l| l.0 == e) {
            for w in pts.windows(2) {
                // Each segment's length goes to its midpoint.
                let len = polyline_length(w);
                let mid = [0.5 * (w[0][0] + w[1][0]), 0.5 * (w[0][1] + w[1][1])];
                out.total_m += len;
                let d = survey
                    .truth
                    .displacement(e - 2, e - 1, mid[0] - ox, mid[1] - oy);
                if !(d[0].is_finite() && d[1].is_finite()) {
                    continue;
                }
                let back = [mid[0] - d[0], mid[1] - d[1]];
                if let Some((i, _)) = nearest_line(&shapes, back, radius) {
                    out.associated_m += len;
                    if before[i].1 == *id {
                        out.kept_m += len;
                    }
                }
            }
        }
    }
    Ok(out)
}

/// `rate.exr` against the truth's rate at each node, taken at the series' mid time.
fn rates_against_truth(survey: &Survey, opts: &WorkflowOptions) -> Result<RateTruth, DemoError> {
    let path = opts.out.join("rate.exr");
    let ch = crate::field::exr::read_all(&path)?;
    let get = |n: &'static str| {
        ch.channel(n).ok_or_else(|| DemoError::NoChannel {
            path: path.clone(),
            channel: n,
        })
    };
    let (east, north) = (get("rate_east")?, get("rate_north")?);
    let (se, sn) = (get("sigma_rate_east")?, get("sigma_rate_north")?);
    let (across, angle) = (get("rate_across")?, get("rate_angle")?);
    let rect = crate::workflow::cache::Stages::read(&opts.out)
        .ok()
        .and_then(|s| {
            s.get("rates").and_then(|r| {
                serde_json::from_value::<[f64; 4]>(r.figures["rect_world"].clone()).ok()
            })
        })
        .ok_or_else(|| DemoError::NoRect {
            stage: "rates".into(),
        })?;
    let truth = &survey.truth;
    let mid = 0.5 * truth.time_of(survey.epochs.len() - 1);
    let [ox, oy] = survey.spec.origin;
    let (w, h) = (ch.width, ch.height);
    let mut out = RateTruth {
        truth_nodes: 0,
        full: (0, 0),
        across: (0, 0),
        rms_full: 0.0,
        rms_across: 0.0,
        truth_median: f64::NAN,
        z_rms: 0.0,
    };
    let (mut sq_full, mut sq_across, mut sq_z) = (0.0f64, 0.0f64, 0.0f64);
    let mut speeds = Vec::new();
    for j in 0..h {
        for i in 0..w {
            let x = rect[0] + (i as f64 + 0.5) * (rect[2] - rect[0]) / w as f64 - ox;
            let y = rect[1] + (j as f64 + 0.5) * (rect[3] - rect[1]) / h as f64 - oy;
            let [tx, ty] = truth.rate(mid, x, y);
            if !(tx.is_finite() && ty.is_finite()) {
                continue;
            }
            out.truth_nodes += 1;
            let speed = tx.hypot(ty);
            speeds.push(speed);
            let k = j * w + i;
            let (e, n) = (f64::from(east[k]), f64::from(north[k]));
            if e.is_finite() && n.is_finite() {
                let err = (e - tx).hypot(n - ty);
                out.full.0 += 1;
                out.full.1 += usize::from(err <= RATE_TOLERANCE * speed);
                sq_full += err * err;
                sq_z +=
                    ((e - tx) / f64::from(se[k])).powi(2) + ((n - ty) / f64::from(sn[k])).powi(2);
            }
            let a = f64::from(across[k]);
            if a.is_finite() {
                let t = f64::from(angle[k]).to_radians();
                let err = a - (tx * libm::cos(t) + ty * libm::sin(t));
                out.across.0 += 1;
                out.across.1 += usize::from(err.abs() <= RATE_TOLERANCE * speed);
                sq_across += err * err;
            }
        }
    }
    out.rms_full = (sq_full / out.full.0.max(1) as f64).sqrt();
    out.rms_across = (sq_across / out.across.0.max(1) as f64).sqrt();
    out.z_rms = (sq_z / (2 * out.full.0).max(1) as f64).sqrt();
    out.truth_median = crate::numeric::median(&mut speeds).unwrap_or(f64::NAN);
    Ok(out)
}

/// The unit crest normal, `[east, north]`, of the large train with the largest amplitude
/// at local `(x, y)` at time `time` (the train the truth there is mostly made of).
fn crest_normal(truth: &crate::terrain::synth::Truth, time: f64, x: f64, y: f64) -> [f64; 2] {
    let amps = truth.amplitudes(time, x, y);
    let large = truth
        .trains
        .iter()
        .filter(|t| t.kind == crate::terrain::synth::TrainKind::Large);
    let dominant = large
        .zip(&amps)
        .max_by(|a, b| a.1.total_cmp(b.1))
        .map_or(0.0, |(t, _)| t.direction.to_radians());
    [libm::cos(dominant), libm::sin(dominant)]
}

/// The components of `error` (`[east, north]`) along the unit crest normal `normal` and
/// along the crest (the normal turned a quarter counter-clockwise).
fn split(error: [f64; 2], normal: [f64; 2]) -> [f64; 2] {
    let ([e, n], [kx, ky]) = (error, normal);
    [e * kx + n * ky, n * kx - e * ky]
}

/// Scene `name` of `dir` on both paths; the GPU's image, the difference and the FLIP map
/// go to `gpu_dir`.
fn both_paths(
    ctx: &crate::gpu::GlContext,
    dir: &Path,
    gpu_dir: &Path,
    name: &str,
) -> Result<PathAgreement, DemoError> {
    let started = Instant::now();
    let scene = Scene::load(&dir.join(format!("{name}.toml")))?;
    let outcome = crate::check::run(ctx, &scene, true)?;
    std::fs::create_dir_all(gpu_dir).map_err(|source| DemoError::Io {
        path: gpu_dir.to_path_buf(),
        source,
    })?;
    outcome.comparison.write_images(
        &gpu_dir.join(format!("{name}.gpu.png")),
        &outcome.cpu,
        &outcome.gpu,
        crate::compare::DiffStyle::default(),
    )?;
    let (mut lv, mut lt, mut vx, mut vt) = (0, 0, 0, 0);
    if let Some(s) = &outcome.surface_stages {
        lv += s.levels.patches - s.levels.mismatched;
        lt += s.levels.patches;
        vx += s.vertices.exact;
        vt += s.vertices.vertices;
    }
    if let Some(s) = &outcome.stages {
        lv += s.levels.patches - s.levels.mismatched;
        lt += s.levels.patches;
        vx += s.vertices.exact;
        vt += s.vertices.vertices;
    }
    let r = &outcome.comparison.report;
    Ok(PathAgreement {
        scene: name.into(),
        levels: (lv, lt),
        vertices: (vx, vt),
        ids: (outcome.ids.mismatched, outcome.ids.pixels),
        exact_share: r.exact.share(),
        flip_mean: r.flip.as_ref().map_or(f32::NAN, |f| f.mean),
        tolerant_unmatched: r.tolerant.a_unmatched.max(r.tolerant.b_unmatched),
        time_s: started.elapsed().as_secs_f64(),
    })
}

fn report(
    spec: &SynthSpec,
    opts: &WorkflowOptions,
    o: &DemoOutcome,
    synth_s: f64,
    total_s: f64,
) -> String {
    let mut s = String::from("# dunetess demo\n\n");
    let _ = writeln!(
        s,
        "The whole workflow on a synthetic multibeam survey with a known migration: {} epochs \
         of a {} x {} m dune field (seed {}, about {} soundings an epoch, {} large dune \
         trains of {} to {} m wavelength, no small dunes), fitted to {} m, gridded at {} m, \
         correlated pair by pair and against the first epoch with {} px windows, drawn by \
         the oracle{}. The pipeline's own report, with \
         every stage's figures, is [pipeline/report.md](pipeline/report.md).\n",
        spec.epochs,
        spec.extent[0],
        spec.extent[1],
        spec.seed,
        spec.points,
        spec.large_trains,
        spec.large_wavelength[0],
        spec.large_wavelength[1],
        opts.tolerance,
        opts.resolution,
        opts.correlate.window,
        if o.gpu.is_ok() {
            " and by the GPU path"
        } else {
            ""
        },
    );
    let rec = |n: &str| o.pipeline.record(n);
    s.push_str("## Fit errors\n\n| epoch | points | functions | RMS (m) | max (m) | within tolerance | beyond 2x tolerance |\n| ---: | ---: | ---: | ---: | ---: | ---: | ---: |\n");
    for k in 1..=opts.surveys.len() {
        if let Some(r) = rec(&format!("fit-{k}")) {
            let f = &r.figures;
            let _ = writeln!(
                s,
                "| {k} | {} | {} | {:.4} | {:.4} | {:.1}% | {} |",
                f["points"],
                f["functions"],
                f["rms_m"].as_f64().unwrap_or(f64::NAN),
                f["max_m"].as_f64().unwrap_or(f64::NAN),
                100.0 * f["within_tolerance"].as_f64().unwrap_or(f64::NAN),
                f["beyond_2x_tolerance"],
            );
        }
    }
    let _ = writeln!(
        s,
        "\n## Displacement against the known migration\n\n\
         At every node of each displacement field, the synth's truth (the large dunes' \
         migration, energy-weighted where two trains overlap) sampled bilinearly from its \
         {} m grid, against the correlation's `east`/`north`. Only nodes where the truth is \
         defined (the summed dune amplitude is at least 1 m) count; \"valid\" is the share of \
         them the correlation kept. One pixel is {} m. The error is also split into its \
         component across the crests (along the crest normal of the train that dominates \
         the node) and along them: where crests run straight through a window, a shift \
         along them leaves the window unchanged, so the second is what the window could \
         not see.\n\n\
         | epochs | truth nodes | valid | truth median (m) | RMS error (m) | RMS error (px) | across the crests (m) | along the crests (m) | bias east, north (m) | more than 1 px off |\n\
         | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | --- | ---: |",
        spec.truth_cell, opts.resolution
    );
    for t in &o.truth {
        let _ = writeln!(
            s,
            "| {} to {} | {} | {:.1}% | {:.2} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3}, {:.3} | {:.2}% |",
            t.interval.0,
            t.interval.1,
            t.truth_nodes,
            100.0 * t.valid as f64 / t.truth_nodes.max(1) as f64,
            t.truth_median_m,
            t.rms_m,
            t.rms_m / opts.resolution,
            t.rms_across_m,
            t.rms_along_m,
            t.bias_m[0],
            t.bias_m[1],
            100.0 * t.beyond_1px,
        );
    }
    s.push_str("\nWhere the other truth nodes go, by reason (docs/correlation.md):\n\n");
    for t in &o.truth {
        let parts: Vec<String> = t.others.iter().map(|(n, c)| format!("{n} {c}")).collect();
        let _ = writeln!(
            s,
            "- {} to {}: {}",
            t.interval.0,
            t.interval.1,
            parts.join(", ")
        );
    }
    if let Some(r) = &o.rates {
        let _ = writeln!(
            s,
            "\n## Migration rates against the truth\n\n\
             `rate.exr`, fitted per node over every interval ({} dates, from the surveys' \
             LAS headers), against the synth's true rate (the large dunes' migration per \
             year, energy-weighted, at the series' mid time) at the nodes where the truth is \
             defined. A rate is within tolerance where its error is at most {:.0} % of the \
             true speed; the across-crest rate is compared with the true rate's component \
             along the node's normal.\n\n\
             | truth nodes | true speed, median (m/yr) | full rates | within {:.0} % | RMS error (m/yr) | error / sigma, RMS | across-crest rates | within {:.0} % | RMS error (m/yr) |\n\
             | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |\n\
             | {} | {:.2} | {} | {:.1}% | {:.3} | {:.2} | {} | {:.1}% | {:.3} |",
            opts.surveys.len(),
            100.0 * RATE_TOLERANCE,
            100.0 * RATE_TOLERANCE,
            100.0 * RATE_TOLERANCE,
            r.truth_nodes,
            r.truth_median,
            r.full.0,
            100.0 * r.full_share(),
            r.rms_full,
            r.z_rms,
            r.across.0,
            100.0 * r.across_share(),
            r.rms_across,
        );
    }
    if let Some(c) = &o.crests {
        let _ = writeln!(
            s,
            "\n## Tracked crests against the truth\n\n\
             `crests.geojson`: {} crests. Each stretch of a crest line of epoch 2 onwards, \
             moved back by the true displacement since the epoch before, lands on a line of \
             that epoch for {:.0} of its {:.0} m; the tracking gave it that line's id for \
             {:.0} m, **{:.1} %** of the crest length the truth associates. Each id holds \
             one true crest per train (the dominant train's crest number at each stretch) \
             for **{:.1} %** of the crest length on dunes: the ids do not join parallel \
             crests.",
            c.crests,
            c.associated_m,
            c.total_m,
            c.kept_m,
            100.0 * c.kept_share(),
            100.0 * c.pure_share()
        );
    }
    s.push_str("\n## The two paths\n\n");
    match &o.gpu {
        Ok((renderer, rows)) => {
            let _ = writeln!(
                s,
                "Every scene drawn by the oracle and by the GLSL twins on {renderer}, compared \
                 stage by stage (the control stage's levels and the evaluation stage's \
                 vertices, bit for bit) and then by ids and image; the GPU images and the \
                 difference images are in `gpu/`.\n\n\
                 | scene | levels bit-exact | vertices bit-exact | ids unequal | pixels identical | position-tolerant unmatched | FLIP mean | time (s) |\n\
                 | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"
            );
            for r in rows {
                let _ = writeln!(
                    s,
                    "| [{}](pipeline/{}.png) | {} of {} | {} of {} | {} of {} | {:.2}% | {} | {:.5} | {:.2} |",
                    r.scene,
                    r.scene,
                    r.levels.0,
                    r.levels.1,
                    r.vertices.0,
                    r.vertices.1,
                    r.ids.0,
                    r.ids.1,
                    100.0 * r.exact_share,
                    r.tolerant_unmatched,
                    r.flip_mean,
                    r.time_s
                );
            }
        }
        Err(why) => {
            let _ = writeln!(s, "Not compared: no OpenGL here ({why}).");
        }
    }
    s.push_str("\n## Figures\n\n");
    for name in scene_names(opts) {
        let _ = writeln!(s, "- [{name}](pipeline/{name}.png)");
    }
    s.push_str(
        "- [crests](pipeline/crests.png): the dune crests of every epoch on one map, tracked\n",
    );
    if o.crests.is_some() {
        s.push_str("- [crest migration](pipeline/crest-migration.png): each tracked crest's migration over time\n");
    }
    s.push_str("\n## Time\n\n| step | time (s) |\n| --- | ---: |\n");
    let _ = writeln!(s, "| synth (write the survey) | {synth_s:.2} |");
    for st in &o.pipeline.stages {
        let _ = writeln!(
            s,
            "| {}{} | {:.2} |",
            st.name,
            if st.ran {
                ""
            } else {
                " (kept from an earlier run)"
            },
            st.record.time_s
        );
    }
    if let Ok((_, rows)) = &o.gpu {
        let gpu: f64 = rows.iter().map(|r| r.time_s).sum();
        let _ = writeln!(s, "| both paths, every scene | {gpu:.2} |");
    }
    let _ = writeln!(s, "| the whole demo | {total_s:.2} |");
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_error_splits_into_across_and_along_the_crests_without_loss() {
        let normal = [libm::cos(0.7), libm::sin(0.7)];
        let [across, along] = split([3.0 * normal[0], 3.0 * normal[1]], normal);
        assert!((across - 3.0).abs() < 1e-12 && along.abs() < 1e-12);
        let [across, along] = split([-2.0 * normal[1], 2.0 * normal[0]], normal);
        assert!(across.abs() < 1e-12 && (along - 2.0).abs() < 1e-12);
        let e = [1.3, -0.4];
        let [a, b] = split(e, normal);
        assert!((a * a + b * b - (e[0] * e[0] + e[1] * e[1])).abs() < 1e-12);
    }

    #[test]
    fn the_crest_normal_is_the_dominant_trains() {
        let truth = crate::terrain::synth::Truth::new(&spec().unwrap());
        let mut seen = [false; 2];
        for j in 0..40 {
            for i in 0..60 {
                let (x, y) = (10.0 * i as f64 + 5.0, 10.0 * j as f64 + 5.0);
                let amps = truth.amplitudes(0.5, x, y);
                if amps[0] == amps[1] {
                    continue;
                }
                let k = usize::from(amps[1] > amps[0]);
                let d = truth.trains[k].direction.to_radians();
                assert_eq!(
                    crest_normal(&truth, 0.5, x, y),
                    [libm::cos(d), libm::sin(d)]
                );
                seen[k] = true;
            }
        }
        assert_eq!(seen, [true, true], "both trains dominate somewhere");
    }
}
