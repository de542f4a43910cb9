//! The surface program's speed against its accuracy: for each tolerance of
//! [`TOLERANCES_PX`], the triangles generated, the frame time of both paths and the
//! screen error measured over the picture; and the CSV file that carries them from
//! `dunetess bench SCENE --tolerance-sweep FILE` to the charts ([`super::tradeoff_chart`]).
//!
//! As for the glyphs' LOD chart ([`crate::figures::lod`]), the timing and the chart
//! live apart: a frame time belongs to one machine at one moment, so the benchmark
//! takes it once and writes the CSV into `docs/`, and `dunetess figures` only reads it.
//! The error is measured on the oracle's last timed frame, untimed
//! ([`super::accuracy`]).
//!
//! # The CSV
//!
//! One header line, [`CSV_HEADER`], then one row per tolerance:
//!
//! | column | meaning |
//! | --- | --- |
//! | `tolerance_px` | the scene's `tolerance_px` for this row |
//! | `patches` | patches in the view's grid (it is divided again as the tolerance falls) |
//! | `triangles` | triangles the primitive generator emitted (the oracle's count) |
//! | `oracle_ms` | median wall-clock time of one oracle frame (edge pass and draw), ms |
//! | `gpu_ms` | median time of one GPU-path frame (draw and read-back), ms; empty when not timed |
//! | `max_error_px` | largest screen error over the measured pixels; empty when none |
//! | `p99_error_px` | its 99th percentile |
//! | `pixels` | pixels measured |
//! | `frames` | timed frames per path behind the medians |
//! | `threads` | rayon threads the oracle ran on |
//! | `width`, `height` | the image, pixels |
//! | `elements` | the surface's elements |
//! | `gpu` | the GL renderer timed (commas dropped), empty when none |

use std::fmt::Write as _;

use crate::scene::Scene;

/// The tolerances swept, in pixels.
pub const TOLERANCES_PX: [f32; 7] = [0.25, 0.5, 1.0, 2.0, 4.0, 8.0, 16.0];

/// The CSV's header line (without its newline).
pub const CSV_HEADER: &str = "tolerance_px,patches,triangles,oracle_ms,gpu_ms,max_error_px,\
p99_error_px,pixels,frames,threads,width,height,elements,gpu";

const COLUMNS: usize = 14;

/// `scene` with its surface's `tolerance_px` replaced (unchanged without a surface).
#[must_use]
pub fn at_tolerance(scene: &Scene, tolerance_px: f32) -> Scene {
    let mut s = scene.clone();
    if let Some(t) = s.surface.as_mut() {
        t.insert("tolerance_px".into(), f64::from(tolerance_px).into());
    }
    s
}

/// One row of the CSV.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepRow {
    /// The tolerance, pixels.
    pub tolerance_px: f32,
    /// Patches in the view's grid.
    pub patches: u64,
    /// Triangles generated.
    pub triangles: u64,
    /// Median oracle frame, ms.
    pub oracle_ms: f64,
    /// Median GPU-path frame, ms, where timed.
    pub gpu_ms: Option<f64>,
    /// Largest screen error, pixels, where any pixel was measured.
    pub max_error_px: Option<f64>,
    /// 99th-percentile screen error, pixels.
    pub p99_error_px: Option<f64>,
    /// Pixels measured.
    pub pixels: usize,
    /// Timed frames per path.
    pub frames: usize,
    /// Rayon threads of the oracle.
    pub threads: usize,
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
    /// Elements of the surface.
    pub elements: usize,
    /// The GL renderer timed, empty when none.
    pub gpu: String,
}

fn opt(v: Option<f64>, digits: usize) -> String {
    v.map_or(String::new(), |x| format!("{x:.digits$}"))
}

/// The rows as the CSV file's text (see the module docs for the columns).
#[must_use]
pub fn to_csv(rows: &[SweepRow]) -> String {
    let mut s = format!("{CSV_HEADER}\n");
    for r in rows {
        let _ = writeln!(
            s,
            "{},{},{},{:.3},{},{},{},{},{},{},{},{},{},{}",
            r.tolerance_px,
            r.patches,
            r.triangles,
            r.oracle_ms,
            opt(r.gpu_ms, 3),
            opt(r.max_error_px, 4),
            opt(r.p99_error_px, 4),
            r.pixels,
            r.frames,
            r.threads,
            r.width,
            r.height,
            r.elements,
            r.gpu.replace(',', ""),
        );
    }
    s
}

/// What is wrong with a sweep CSV; lines are 1-based.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SweepCsvError {
    /// No header line.
    #[error("empty file")]
    Empty,
    /// The first line is not [`CSV_HEADER`].
    #[error("line 1: header {found:?}, expected {CSV_HEADER:?}")]
    Header {
        /// The line found.
        found: String,
    },
    /// A row without the fourteen columns.
    #[error("line {line}: {columns} columns, expected {COLUMNS}: {text:?}")]
    Columns {
        /// The line.
        line: usize,
        /// Columns found.
        columns: usize,
        /// The row.
        text: String,
    },
    /// A cell that does not parse.
    #[error("line {line}: {column} {value:?} is not a number")]
    NotANumber {
        /// The line.
        line: usize,
        /// The column's name.
        column: &'static str,
        /// The cell.
        value: String,
    },
    /// A tolerance that is not a finite number above 0 (the charts' log axis needs it).
    #[error("line {line}: tolerance_px {value} is not a finite number above 0")]
    Tolerance {
        /// The line.
        line: usize,
        /// The value.
        value: f32,
    },
}

/// Reads the CSV written by [`to_csv`]; the error names the line and what is wrong with
/// it.
pub fn parse_csv(text: &str) -> Result<Vec<SweepRow>, SweepCsvError> {
    let mut lines = text.lines().enumerate();
    match lines.next() {
        Some((_, h)) if h.trim_end() == CSV_HEADER => {}
        Some((_, h)) => return Err(SweepCsvError::Header { found: h.into() }),
        None => return Err(SweepCsvError::Empty),
    }
    lines
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(i, l)| parse_row(i + 1, l))
        .collect()
}

fn parse_row(line: usize, text: &str) -> Result<SweepRow, SweepCsvError> {
    let cells: Vec<&str> = text.trim_end().split(',').collect();
    let [
        tol,
        patches,
        triangles,
        oracle,
        gpu_ms,
        max,
        p99,
        pixels,
        frames,
        threads,
        width,
        height,
        elements,
        gpu,
    ] = cells[..]
    else {
        return Err(SweepCsvError::Columns {
            line,
            columns: cells.len(),
            text: text.into(),
        });
    };
    let bad = |column: &'static str, v: &str| SweepCsvError::NotANumber {
        line,
        column,
        value: v.into(),
    };
    let num = |column: &'static str, v: &str| v.parse::<f64>().map_err(|_| bad(column, v));
    let maybe = |column: &'static str, v: &str| {
        if v.is_empty() {
            Ok(None)
        } else {
            num(column, v).map(Some)
        }
    };
    let count = |column: &'static str, v: &str| v.parse::<u64>().map_err(|_| bad(column, v));
    let tolerance_px = num("tolerance_px", tol)? as f32;
    if !(tolerance_px.is_finite() && tolerance_px > 0.0) {
        return Err(SweepCsvError::Tolerance {
            line,
            value: tolerance_px,
        });
    }
    Ok(SweepRow {
        tolerance_px,
        patches: count("patches", patches)?,
        triangles: count("triangles", triangles)?,
        oracle_ms: num("oracle_ms", oracle)?,
        gpu_ms: maybe("gpu_ms", gpu_ms)?,
        max_error_px: maybe("max_error_px", max)?,
        p99_error_px: maybe("p99_error_px", p99)?,
        pixels: count("pixels", pixels)? as usize,
        frames: count("frames", frames)? as usize,
        threads: count("threads", threads)? as usize,
        width: u32::try_from(count("width", width)?).map_err(|_| bad("width", width))?,
        height: u32::try_from(count("height", height)?).map_err(|_| bad("height", height))?,
        elements: count("elements", elements)? as usize,
        gpu: gpu.to_string(),
    })
}

/// The rows as the markdown table of `docs/surface.md`.
#[must_use]
pub fn table_markdown(rows: &[SweepRow]) -> String {
    let gpu = rows
        .iter()
        .find(|r| !r.gpu.is_empty())
        .map_or("GPU path", |r| {
            r.gpu.split(" (").next().unwrap_or("GPU path")
        });
    let mut s = format!(
        "| tolerance (px) | patches | triangles | oracle (ms) | {gpu} (ms) | max error (px) | p99 error (px) |\n\
         | ---: | ---: | ---: | ---: | ---: | ---: | ---: |\n"
    );
    let cell = |v: Option<f64>, d: usize| v.map_or("-".to_string(), |x| format!("{x:.d$}"));
    for r in rows {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {:.1} | {} | {} | {} |",
            r.tolerance_px,
            r.patches,
            r.triangles,
            r.oracle_ms,
            cell(r.gpu_ms, 1),
            cell(r.max_error_px, 3),
            cell(r.p99_error_px, 3),
        );
    }
    s
}
