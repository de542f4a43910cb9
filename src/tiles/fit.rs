//! One tile, one task: fitting tile K of a plan with the workflow's own fit, and what
//! state every tile is in.
//!
//! A task writes, in `fit/`:
//! - `I_J.running` when it starts (host, process id, Slurm job), removed when it ends;
//! - `I_J.lr`, then `I_J.json` (the record: the plan's id, the digests of the points
//!   read and of the surface written, the fit's report) when it succeeds;
//! - `I_J.failed` (the error) when it fails.
//!
//! The record is written last, so a tile is done exactly when its record names this
//! plan and its inputs and the surface on disk has the digest the record gives: a rerun
//! of a done tile does nothing, and a surface damaged since is seen. A `.running` file
//! whose process is gone (killed, out of memory) is reported as failed.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::plan::{Plan, Tile};
use super::{TileId, TilesError, digest, digest_file, io_err, write_json};
use crate::terrain::georef::{Georef, write_lr};
use crate::terrain::read_points;

/// The tile fit's method; a record of another method is not done. Version 1: fitted
/// over the square widened by the overlap, then cut back to the square.
pub const METHOD: u32 = 1;

/// The record of a finished fit, `fit/I_J.json`.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct FitRecord {
    /// [`METHOD`].
    pub method: u32,
    /// The plan's id ([`Plan::id`]).
    pub plan: String,
    /// The tile.
    pub tile: TileId,
    /// The SHA-256 of the point file fitted.
    pub points_sha256: String,
    /// The SHA-256 of the `.lr` file written.
    pub surface_sha256: String,
    /// The fit's report (see `dunetess fit --report`).
    pub report: serde_json::Value,
}

/// Who is fitting a tile, `fit/I_J.running`.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Running {
    /// The host's name.
    pub host: String,
    /// The process id.
    pub pid: u32,
    /// `SLURM_JOB_ID`, where the task is a Slurm job.
    pub slurm_job: Option<String>,
}

/// What a call to [`fit_tile`] did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Outcome {
    /// The tile was fitted.
    Fitted,
    /// The tile was done already with the same inputs.
    Unchanged,
}

/// A tile's state, as `dunetess tiles status` prints it.
#[derive(Clone, Debug, PartialEq)]
pub enum TileState {
    /// Fitted, for this plan and these points.
    Done,
    /// A task is at it.
    Running(String),
    /// The last try failed, with why.
    Failed(String),
    /// Not tried (or tried for another plan).
    Missing(String),
}

impl TileState {
    /// One word.
    #[must_use]
    pub fn word(&self) -> &'static str {
        match self {
            TileState::Done => "done",
            TileState::Running(_) => "running",
            TileState::Failed(_) => "failed",
            TileState::Missing(_) => "missing",
        }
    }
}

/// The files of tile `t` under `DIR/fit/`.
pub(crate) struct TileFiles {
    pub lr: PathBuf,
    pub record: PathBuf,
    pub running: PathBuf,
    pub failed: PathBuf,
}

pub(crate) fn files(dir: &Path, t: TileId) -> TileFiles {
    let f = dir.join("fit");
    let n = t.name();
    TileFiles {
        lr: f.join(format!("{n}.lr")),
        record: f.join(format!("{n}.json")),
        running: f.join(format!("{n}.running")),
        failed: f.join(format!("{n}.failed")),
    }
}

/// The tile index K of this task: `index`, else `SLURM_ARRAY_TASK_ID`.
pub fn task_index(index: Option<usize>) -> Result<usize, TilesError> {
    if let Some(k) = index {
        return Ok(k);
    }
    match std::env::var("SLURM_ARRAY_TASK_ID") {
        Ok(v) => v.trim().parse().map_err(|_| TilesError::TaskId(v)),
        Err(_) => Err(TilesError::NoIndex),
    }
}

/// Whether tile `tile` of `plan` is done, and if not why not; checks the digests.
pub fn done(dir: &Path, plan: &Plan, tile: &Tile) -> Result<(), String> {
    let f = files(dir, tile.id);
    let text = std::fs::read_to_string(&f.record).map_err(|_| "not fitted".to_string())?;
    let record: FitRecord =
        serde_json::from_str(&text).map_err(|e| format!("{}: {e}", f.record.display()))?;
    if record.method != METHOD {
        return Err(format!(
            "fitted by tile method {} (now {METHOD})",
            record.method
        ));
    }
    if record.plan != plan.id() {
        return Err("fitted for another plan".into());
    }
    if record.points_sha256 != tile.sha256 {
        return Err("fitted from other points".into());
    }
    let bytes = std::fs::read(&f.lr).map_err(|e| format!("{}: {e}", f.lr.display()))?;
    if digest(&bytes) != record.surface_sha256 {
        return Err(format!(
            "{} is damaged (its digest is not the one its fit recorded)",
            f.lr.display()
        ));
    }
    Ok(())
}

/// Fits tile `k` of the plan in `dir`, unless it is done with the same inputs.
pub fn fit_tile(dir: &Path, plan: &Plan, k: usize) -> Result<Outcome, TilesError> {
    let tile = plan.tiles.get(k).ok_or(TilesError::NoSuchTile {
        index: k,
        count: plan.tiles.len(),
    })?;
    if done(dir, plan, tile).is_ok() {
        return Ok(Outcome::Unchanged);
    }
    let f = files(dir, tile.id);
    let fit_dir = dir.join("fit");
    std::fs::create_dir_all(&fit_dir).map_err(io_err(&fit_dir))?;
    let running = Running {
        host: hostname(),
        pid: std::process::id(),
        slurm_job: std::env::var("SLURM_JOB_ID").ok(),
    };
    write_json(&f.running, &running)?;
    let result = fit_now(dir, plan, tile, &f);
    let _ = std::fs::remove_file(&f.running);
    match &result {
        Ok(()) => {
            let _ = std::fs::remove_file(&f.failed);
        }
        Err(e) => {
            let _ = crate::atomic_file::write(&f.failed, format!("{e}\n").as_bytes());
        }
    }
    result.map(|()| Outcome::Fitted)
}

fn fit_now(dir: &Path, plan: &Plan, tile: &Tile, f: &TileFiles) -> Result<(), TilesError> {
    let points = dir.join(&tile.file);
    let sha = digest_file(&points)?;
    if sha != tile.sha256 {
        return Err(TilesError::Mismatch {
            path: points,
            why: "its digest is not the plan's: the file was damaged or replaced since \
                  the plan (run `dunetess tiles plan` again)"
                .into(),
        });
    }
    let cloud = read_points(&points, None)?.reframed(plan.grid.origin);
    // Fitted past its square, over the points of the overlap, so that near its border
    // the surface follows the data on both sides; then cut back to the square, where it
    // is that fit exactly.
    let square = plan.grid.local_square(tile.id);
    let o = plan.grid.overlap;
    let widened = [square[0] - o, square[1] + o, square[2] - o, square[3] + o];
    let options = plan.fit.options(widened);
    let fit_err = |source| TilesError::Fit {
        tile: tile.id,
        source,
    };
    let mut fitted = crate::terrain::fit::fit(&cloud, &options, |_| {}).map_err(fit_err)?;
    fitted.surface = fitted.surface.restricted(square).map_err(|e| {
        fit_err(crate::terrain::fit::FitError::Setting {
            field: "tile",
            why: format!("cutting the fit back to its square: {e}"),
        })
    })?;
    let georef = Georef {
        origin: plan.grid.origin,
        crs: plan.crs.clone(),
    };
    let text = write_lr(&fitted.surface, &georef);
    crate::atomic_file::write(&f.lr, text.as_bytes()).map_err(io_err(&f.lr))?;
    let record = FitRecord {
        method: METHOD,
        plan: plan.id(),
        tile: tile.id,
        points_sha256: sha,
        surface_sha256: digest(text.as_bytes()),
        report: timeless(serde_json::to_value(&fitted.report).expect("plain data serialises")),
    };
    write_json(&f.record, &record)
}

/// The report without its clock readings, so that a record is the same bytes however
/// and wherever the tile ran.
fn timeless(mut report: serde_json::Value) -> serde_json::Value {
    if let Some(its) = report.get_mut("iterations").and_then(|i| i.as_array_mut()) {
        for it in its {
            if let Some(o) = it.as_object_mut() {
                o.remove("time_s");
            }
        }
    }
    report
}

/// Fits every tile in turn (the local loop); a failed tile does not stop the others.
/// Returns each tile's outcome, or the failures.
pub fn fit_all(
    dir: &Path,
    plan: &Plan,
    mut progress: impl FnMut(usize, &Tile, &Result<Outcome, TilesError>),
) -> Result<Vec<Outcome>, TilesError> {
    let mut outcomes = Vec::new();
    let mut failed = Vec::new();
    for (k, tile) in plan.tiles.iter().enumerate() {
        let r = fit_tile(dir, plan, k);
        progress(k, tile, &r);
        match r {
            Ok(o) => outcomes.push(o),
            Err(e) => failed.push((tile.id, e.to_string())),
        }
    }
    if failed.is_empty() {
        Ok(outcomes)
    } else {
        Err(TilesError::Unfinished(failed))
    }
}

/// Every tile's state.
pub fn status(dir: &Path, plan: &Plan) -> Vec<(usize, TileId, TileState)> {
    plan.tiles
        .iter()
        .enumerate()
        .map(|(k, t)| (k, t.id, state(dir, plan, t)))
        .collect()
}

fn state(dir: &Path, plan: &Plan, tile: &Tile) -> TileState {
    let f = files(dir, tile.id);
    if let Ok(text) = std::fs::read_to_string(&f.running) {
        return match serde_json::from_str::<Running>(&text) {
            Ok(r) if alive(&r) => TileState::Running(describe(&r)),
            Ok(r) => TileState::Failed(format!(
                "{} ended without a result (killed, or out of memory or time)",
                describe(&r)
            )),
            Err(_) => TileState::Failed(format!("{} is damaged", f.running.display())),
        };
    }
    match done(dir, plan, tile) {
        Ok(()) => TileState::Done,
        Err(why) => match std::fs::read_to_string(&f.failed) {
            Ok(e) => TileState::Failed(e.trim().to_string()),
            Err(_) if why == "not fitted" => TileState::Missing(why),
            Err(_) if why.contains("damaged") => TileState::Failed(why),
            Err(_) => TileState::Missing(why),
        },
    }
}

fn describe(r: &Running) -> String {
    match &r.slurm_job {
        Some(j) => format!("Slurm job {j} (process {} on {})", r.pid, r.host),
        None => format!("process {} on {}", r.pid, r.host),
    }
}

/// Whether the task that wrote `r` is still at it: on this host, by its process; on
/// another, by Slurm's queue where the task is a Slurm job (else it is assumed alive).
fn alive(r: &Running) -> bool {
    if r.host == hostname() {
        return Path::new(&format!("/proc/{}", r.pid)).exists();
    }
    match &r.slurm_job {
        Some(job) => std::process::Command::new("squeue")
            .args(["-h", "-j", job, "-o", "%T"])
            .output()
            .map_or(true, |o| {
                !String::from_utf8_lossy(&o.stdout).trim().is_empty()
            }),
        None => true,
    }
}

/// This machine's name (`/proc/sys/kernel/hostname`, else `HOSTNAME`).
pub(crate) fn hostname() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .map(|s| s.trim().to_string())
        .or_else(|_| std::env::var("HOSTNAME"))
        .unwrap_or_else(|_| "localhost".into())
}
