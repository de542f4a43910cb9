//! The comparison's CSV file, `docs/terrain-models.csv`: written by `dunetess bench
//! --terrain-models FILE`, read back by the chart in `docs/terrain.md`.
//!
//! One header line, [`CSV_HEADER`], then one row per model:
//!
//! | column | meaning |
//! | --- | --- |
//! | `survey` | the survey's name (no commas) |
//! | `model` | `dem`, `tin` or `lr` |
//! | `setting` | DEM resolution, TIN threshold or LR tolerance, metres |
//! | `dof` | degrees of freedom: cells with data, vertices, basis functions |
//! | `fit_points` | points the model was made from |
//! | `held_out` | held-out points inside the fit set's hull |
//! | `uncovered` | share of those the model has no value at |
//! | `rms`, `p95`, `max` | \|model - z\| over the covered held-out points, metres; empty when none |
//! | `truth_rms`, `truth_p95`, `truth_max` | \|model - truth\| at the same points; empty without a truth |
//! | `time_s` | wall seconds to build the model |
//! | `stop` | why it stopped (see [`super::ModelRow::stop`]) |
//!
//! Heights are written with six decimals (a micrometre), so that a row read back is the
//! row written up to that rounding.

use std::fmt::Write as _;
use std::path::Path;

use super::{ErrorStats, Model, ModelRow};
use crate::csv_rows::{self, CsvError, Invalid, Row, non_negative, positive, share};

/// The CSV's header line (without its newline).
pub const CSV_HEADER: &str = "survey,model,setting,dof,fit_points,held_out,uncovered,rms,p95,\
max,truth_rms,truth_p95,truth_max,time_s,stop";

fn stats_cells(s: Option<ErrorStats>) -> String {
    s.map_or(",,".to_string(), |s| {
        format!("{:.6},{:.6},{:.6}", s.rms, s.p95, s.max)
    })
}

/// The rows as the CSV file's text (see the module docs for the columns).
#[must_use]
pub fn to_csv(rows: &[ModelRow]) -> String {
    let mut s = format!("{CSV_HEADER}\n");
    for r in rows {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{:.6},{},{},{:.6},{}",
            r.survey.replace(',', " "),
            r.model.name(),
            r.setting,
            r.dof,
            r.fit_points,
            r.held_out,
            r.uncovered,
            stats_cells(r.error),
            stats_cells(r.truth_error),
            r.time_s,
            r.stop.replace(',', " "),
        );
    }
    s
}

/// A row of the CSV as the file holds it, before [`parse_csv`] makes it a [`ModelRow`].
#[derive(serde::Deserialize)]
struct ModelRecord {
    survey: String,
    model: String,
    setting: f64,
    dof: usize,
    fit_points: usize,
    held_out: usize,
    uncovered: f64,
    rms: Option<f64>,
    p95: Option<f64>,
    max: Option<f64>,
    truth_rms: Option<f64>,
    truth_p95: Option<f64>,
    truth_max: Option<f64>,
    time_s: f64,
    stop: String,
}

impl Row for ModelRecord {
    const HEADER: &'static str = CSV_HEADER;
}

/// The error statistics of three cells, `None` where all three are empty (nothing to
/// measure against); one empty beside the others is refused.
fn stats(names: [&'static str; 3], cells: [Option<f64>; 3]) -> Result<Option<ErrorStats>, Invalid> {
    if cells.iter().all(Option::is_none) {
        return Ok(None);
    }
    let [rms, p95, max] = [0, 1, 2].map(|k| {
        cells[k]
            .ok_or_else(|| Invalid::new(names[k], "a finite number, 0 or more"))
            .and_then(|v| non_negative(names[k], v))
    });
    Ok(Some(ErrorStats {
        rms: rms?,
        p95: p95?,
        max: max?,
    }))
}

/// Reads the CSV written by [`to_csv`], the file `path`; the error names the file, the
/// line and the cell.
pub fn parse_csv(path: &Path, text: &str) -> Result<Vec<ModelRow>, CsvError> {
    csv_rows::parse(path, text, |r: ModelRecord| {
        Ok(ModelRow {
            setting: positive("setting", r.setting)?,
            uncovered: share("uncovered", r.uncovered)?,
            model: Model::from_name(&r.model).ok_or(Invalid::new("model", "dem, tin or lr"))?,
            survey: r.survey,
            dof: r.dof,
            fit_points: r.fit_points,
            held_out: r.held_out,
            error: stats(["rms", "p95", "max"], [r.rms, r.p95, r.max])?,
            truth_error: stats(
                ["truth_rms", "truth_p95", "truth_max"],
                [r.truth_rms, r.truth_p95, r.truth_max],
            )?,
            time_s: non_negative("time_s", r.time_s)?,
            stop: r.stop,
        })
    })
}

/// The rows as a markdown table (the one in `docs/terrain.md`).
#[must_use]
pub fn table_markdown(rows: &[ModelRow]) -> String {
    let mut s = String::from(
        "| survey | model | setting (m) | dof | uncovered | rms (m) | p95 (m) | max (m) | truth rms (m) | time (s) | stop |\n\
         | --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | --- |\n",
    );
    let cell = |v: Option<f64>| v.map_or("-".to_string(), |x| format!("{x:.3}"));
    for r in rows {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {:.1} % | {} | {} | {} | {} | {:.3} | {} |",
            r.survey,
            r.model.name(),
            r.setting,
            r.dof,
            100.0 * r.uncovered,
            cell(r.error.map(|e| e.rms)),
            cell(r.error.map(|e| e.p95)),
            cell(r.error.map(|e| e.max)),
            cell(r.truth_error.map(|e| e.rms)),
            r.time_s,
            r.stop,
        );
    }
    s
}
