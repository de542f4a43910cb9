//! The tile fits as a Slurm array job and the stitch as a job that waits for it.
//!
//! `fit.sbatch` is one array job with a task per tile (`--array=0-N`, the task's
//! `SLURM_ARRAY_TASK_ID` is the tile index K); `stitch.sbatch` runs once every task has
//! succeeded (`--dependency=afterok`) and is cancelled if one fails
//! (`--kill-on-invalid-dep=yes`), so a failed tile never leads to a stitch of what is
//! there. The tasks write only their own tile's files, atomically, so a rerun of one
//! tile (`tiles fit --index K`) and then the stitch completes a run.
//!
//! Memory and time per task come from the largest tile (one array job has one request):
//! measured on the reference machine, a fit holds about [`BYTES_PER_POINT`] per point
//! and fits about [`POINTS_PER_SECOND`]; the requests add a margin of
//! [`MARGIN`] times and a floor.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

use super::plan::Plan;
use super::{TilesError, io_err};

/// Peak resident bytes of a tile's fit per point of its file (measured 0.34 to 0.56 GB
/// for 0.49 to 0.62 million points, docs/scale.md).
pub const BYTES_PER_POINT: f64 = 1000.0;
/// Points of its file a tile's fit gets through per second on one core (measured about
/// 20 s for 0.55 million, two tasks side by side, docs/scale.md).
pub const POINTS_PER_SECOND: f64 = 25_000.0;
/// The requests' margin over the measured figures.
pub const MARGIN: f64 = 3.0;

/// Site settings of the jobs.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SlurmOptions {
    /// `--partition`.
    pub partition: Option<String>,
    /// `--account`.
    pub account: Option<String>,
    /// `--time` per task (`[D-]HH:MM:SS` or minutes), instead of the estimate.
    pub time: Option<String>,
    /// `--mem` per task (e.g. `4G`), instead of the estimate.
    pub mem: Option<String>,
    /// Cores per task.
    pub cpus: usize,
    /// The stitch's continuity, `c0` or `c1`.
    pub continuity: String,
    /// The `dunetess` the jobs run; this executable by default.
    pub program: Option<PathBuf>,
}

/// The two job files written.
#[derive(Clone, Debug, PartialEq)]
pub struct JobFiles {
    /// `fit.sbatch`.
    pub fit: PathBuf,
    /// `stitch.sbatch`.
    pub stitch: PathBuf,
}

/// The per-task memory request in MiB for a tile of `points` points.
#[must_use]
pub fn memory_mib(points: u64) -> u64 {
    let bytes = points as f64 * BYTES_PER_POINT * MARGIN;
    (bytes / (1 << 20) as f64).ceil() as u64 + 512
}

/// The per-task time request in minutes for a tile of `points` points on `cpus` cores.
#[must_use]
pub fn time_minutes(points: u64, cpus: usize) -> u64 {
    let s = points as f64 / (POINTS_PER_SECOND * cpus.max(1) as f64) * MARGIN;
    ((s / 60.0).ceil() as u64).max(10)
}

fn header(name: &str, o: &SlurmOptions, logs: &Path, mem: &str, time: &str) -> String {
    let mut s = format!(
        "#!/bin/bash\n#SBATCH --job-name={name}\n#SBATCH --cpus-per-task={}\n\
         #SBATCH --mem={mem}\n#SBATCH --time={time}\n",
        o.cpus.max(1)
    );
    if let Some(p) = &o.partition {
        s.push_str(&format!("#SBATCH --partition={p}\n"));
    }
    if let Some(a) = &o.account {
        s.push_str(&format!("#SBATCH --account={a}\n"));
    }
    s + &format!(
        "#SBATCH --output={}\n",
        logs.join(format!("{name}-%A_%a.out")).display()
    )
}

fn quote(p: &Path) -> String {
    format!("'{}'", p.display().to_string().replace('\'', r"'\''"))
}

/// Writes `fit.sbatch` and `stitch.sbatch` into the tiles folder `dir`.
pub fn write_jobs(dir: &Path, plan: &Plan, o: &SlurmOptions) -> Result<JobFiles, TilesError> {
    if plan.tiles.is_empty() {
        return Err(TilesError::Setting {
            field: "tiles",
            why: "the plan has no tile to fit".into(),
        });
    }
    let dir = std::path::absolute(dir).map_err(io_err(dir))?;
    let program = match &o.program {
        Some(p) => p.clone(),
        None => std::env::current_exe().map_err(io_err(Path::new("dunetess")))?,
    };
    let logs = dir.join("logs");
    std::fs::create_dir_all(&logs).map_err(io_err(&logs))?;
    let largest = plan.tiles.iter().map(|t| t.points).max().unwrap_or(0);
    let all: u64 = plan.tiles.iter().map(|t| t.points).sum();
    let cpus = o.cpus.max(1);
    let mem = o
        .mem
        .clone()
        .unwrap_or_else(|| format!("{}M", memory_mib(largest)));
    let time = o
        .time
        .clone()
        .unwrap_or_else(|| time_minutes(largest, cpus).to_string());
    // The stitch reads every tile's points once and holds every tile's surface.
    let stitch_mem = format!(
        "{}M",
        memory_mib(largest) + (all as f64 * 48.0 / 1e6) as u64
    );
    let fit = format!(
        "{}#SBATCH --array=0-{}\n\n# One tile per task: SLURM_ARRAY_TASK_ID is the tile's \
         index in plan.json.\nset -euo pipefail\nexport RAYON_NUM_THREADS=\"${{SLURM_CPUS_PER_TASK:-{cpus}}}\"\n\
         exec {} tiles fit {}\n",
        header("dunetess-fit", o, &logs, &mem, &time),
        plan.tiles.len() - 1,
        quote(&program),
        quote(&dir),
    );
    let stitch = format!(
        "{}\n# Submitted with --dependency=afterok on the fit array: runs once every tile is \
         fitted.\nset -euo pipefail\nexport RAYON_NUM_THREADS=\"${{SLURM_CPUS_PER_TASK:-{cpus}}}\"\n\
         exec {} tiles stitch {} --continuity {}\n",
        header("dunetess-stitch", o, &logs, &stitch_mem, &time),
        quote(&program),
        quote(&dir),
        o.continuity,
    );
    let files = JobFiles {
        fit: dir.join("fit.sbatch"),
        stitch: dir.join("stitch.sbatch"),
    };
    crate::atomic_file::write(&files.fit, fit.as_bytes()).map_err(io_err(&files.fit))?;
    crate::atomic_file::write(&files.stitch, stitch.as_bytes()).map_err(io_err(&files.stitch))?;
    Ok(files)
}

/// The submitted jobs' ids.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Submitted {
    /// The fit array's job id.
    pub fit: String,
    /// The stitch's job id.
    pub stitch: String,
}

fn sbatch(args: &[&str]) -> Result<String, TilesError> {
    let out = Command::new("sbatch")
        .args(args)
        .output()
        .map_err(|e| TilesError::Slurm(format!("sbatch: {e} (is Slurm installed?)")))?;
    if !out.status.success() {
        return Err(TilesError::Slurm(format!(
            "sbatch {}: {}",
            args.join(" "),
            String::from_utf8_lossy(&out.stderr).trim()
        )));
    }
    // `--parsable` prints `ID` or `ID;CLUSTER`.
    let text = String::from_utf8_lossy(&out.stdout);
    let id = text.trim().split(';').next().unwrap_or("").to_string();
    if id.is_empty() {
        return Err(TilesError::Slurm(format!(
            "sbatch {}: no job id in {text:?}",
            args.join(" ")
        )));
    }
    Ok(id)
}

/// Submits the two jobs; the stitch waits for every fit task to succeed.
pub fn submit(files: &JobFiles) -> Result<Submitted, TilesError> {
    let fit = sbatch(&["--parsable", &files.fit.display().to_string()])?;
    let stitch = sbatch(&[
        "--parsable",
        &format!("--dependency=afterok:{fit}"),
        "--kill-on-invalid-dep=yes",
        &files.stitch.display().to_string(),
    ])?;
    Ok(Submitted { fit, stitch })
}

/// Waits until neither job is in Slurm's queue (polling `squeue`), at most `limit`.
pub fn wait(jobs: &Submitted, limit: Duration) -> Result<(), TilesError> {
    let start = Instant::now();
    loop {
        let out = Command::new("squeue")
            .args([
                "-h",
                "-o",
                "%i %T %r",
                "-j",
                &format!("{},{}", jobs.fit, jobs.stitch),
            ])
            .output()
            .map_err(|e| TilesError::Slurm(format!("squeue: {e}")))?;
        let text = String::from_utf8_lossy(&out.stdout);
        // A stitch that can never run (a fit task failed) is cancelled by Slurm; one left
        // pending on a dependency that cannot be met is cancelled here.
        if let Some(line) = text
            .lines()
            .find(|l| l.contains("DependencyNeverSatisfied"))
        {
            let _ = Command::new("scancel").arg(&jobs.stitch).status();
            return Err(TilesError::Slurm(format!(
                "a fit task failed, so the stitch ({line}) was cancelled; `dunetess tiles \
                 status` names the tile"
            )));
        }
        if text.trim().is_empty() {
            return Ok(());
        }
        if start.elapsed() > limit {
            return Err(TilesError::Slurm(format!(
                "still queued after {} s: {}",
                limit.as_secs(),
                text.trim()
            )));
        }
        std::thread::sleep(Duration::from_millis(500));
    }
}
