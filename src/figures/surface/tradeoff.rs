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
use std::path::Path;

use crate::csv_rows::{self, CsvError, Row, require};
use crate::scene::Scene;

/// The tolerances swept, in pixels.
pub const TOLERANCES_PX: [f32; 7] = [0.25, 0.5, 1.0, 2.0, 4.0, 8.0, 16.0];

/// The CSV's header line (without its newline).
pub const CSV_HEADER: &str = "tolerance_px,patches,triangles,oracle_ms,gpu_ms,max_error_px,\
p99_error_px,pixels,frames,threads,width,height,elements,gpu";

/// `scene` with its surface's `tolerance_px` replaced (unchanged without a surface).
#[must_use]
pub fn at_tolerance(scene: &Scene, tolerance_px: f32) -> Scene {
    let mut s = scene.clone();
    if let Some(t) = s.surface.as_mut() {
        t.insert("tolerance_px".into(), f64::from(tolerance_px).into());
    }
    s
}

/// One row of the CSV, its fields the columns.
#[derive(Clone, Debug, PartialEq, serde::Deserialize)]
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

impl Row for SweepRow {
    const HEADER: &'static str = CSV_HEADER;
}

/// Reads the CSV written by [`to_csv`], the file `path`; the error names the file, the
/// line and the cell.
pub fn parse_csv(path: &Path, text: &str) -> Result<Vec<SweepRow>, CsvError> {
    csv_rows::parse(path, text, |r: SweepRow| {
        // The charts' x axis is logarithmic in the tolerance.
        require(
            "tolerance_px",
            r.tolerance_px,
            "a finite number above 0",
            |t| t.is_finite() && *t > 0.0,
        )?;
        Ok(r)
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
