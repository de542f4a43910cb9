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

use super::{ErrorStats, Model, ModelRow};

/// The CSV's header line (without its newline).
pub const CSV_HEADER: &str = "survey,model,setting,dof,fit_points,held_out,uncovered,rms,p95,\
max,truth_rms,truth_p95,truth_max,time_s,stop";

const COLUMNS: usize = 15;

/// What is wrong with a comparison CSV; lines are 1-based.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ModelCsvError {
    /// No header line.
    #[error("empty file")]
    Empty,
    /// The first line is not [`CSV_HEADER`].
    #[error("line 1: header {found:?}, expected {CSV_HEADER:?}")]
    Header {
        /// The line found.
        found: String,
    },
    /// A row without the fifteen columns.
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
    #[error("line {line}: {column} {value:?}: expected {expected}")]
    Cell {
        /// The line.
        line: usize,
        /// The column's name.
        column: &'static str,
        /// The cell.
        value: String,
        /// What it should be.
        expected: &'static str,
    },
}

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

/// Reads the CSV written by [`to_csv`]; the error names the line and the cell.
pub fn parse_csv(text: &str) -> Result<Vec<ModelRow>, ModelCsvError> {
    let mut lines = text.lines().enumerate();
    match lines.next() {
        Some((_, h)) if h.trim_end() == CSV_HEADER => {}
        Some((_, h)) => return Err(ModelCsvError::Header { found: h.into() }),
        None => return Err(ModelCsvError::Empty),
    }
    lines
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(i, l)| parse_row(i + 1, l))
        .collect()
}

fn parse_row(line: usize, text: &str) -> Result<ModelRow, ModelCsvError> {
    let cells: Vec<&str> = text.trim_end().split(',').collect();
    let [
        survey,
        model,
        setting,
        dof,
        fit_points,
        held_out,
        uncovered,
        rms,
        p95,
        max,
        t_rms,
        t_p95,
        t_max,
        time_s,
        stop,
    ] = cells[..]
    else {
        return Err(ModelCsvError::Columns {
            line,
            columns: cells.len(),
            text: text.into(),
        });
    };
    let bad = |column: &'static str, value: &str, expected: &'static str| ModelCsvError::Cell {
        line,
        column,
        value: value.into(),
        expected,
    };
    let num = |column: &'static str, v: &str| {
        v.parse::<f64>()
            .ok()
            .filter(|x| x.is_finite() && *x >= 0.0)
            .ok_or_else(|| bad(column, v, "a finite number at least 0"))
    };
    let count = |column: &'static str, v: &str| {
        v.parse::<usize>()
            .map_err(|_| bad(column, v, "a whole number"))
    };
    let triple = |names: [&'static str; 3], v: [&str; 3]| -> Result<_, ModelCsvError> {
        if v.iter().all(|c| c.is_empty()) {
            return Ok(None);
        }
        Ok(Some(ErrorStats {
            rms: num(names[0], v[0])?,
            p95: num(names[1], v[1])?,
            max: num(names[2], v[2])?,
        }))
    };
    let setting_v = num("setting", setting)?;
    if setting_v == 0.0 {
        return Err(bad("setting", setting, "a number above 0"));
    }
    let uncovered_v = num("uncovered", uncovered)?;
    if uncovered_v > 1.0 {
        return Err(bad("uncovered", uncovered, "a share from 0 to 1"));
    }
    Ok(ModelRow {
        survey: survey.to_string(),
        model: Model::from_name(model).ok_or_else(|| bad("model", model, "dem, tin or lr"))?,
        setting: setting_v,
        dof: count("dof", dof)?,
        fit_points: count("fit_points", fit_points)?,
        held_out: count("held_out", held_out)?,
        uncovered: uncovered_v,
        error: triple(["rms", "p95", "max"], [rms, p95, max])?,
        truth_error: triple(
            ["truth_rms", "truth_p95", "truth_max"],
            [t_rms, t_p95, t_max],
        )?,
        time_s: num("time_s", time_s)?,
        stop: stop.to_string(),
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
