//! `report.md`: each stage's figures and time, from the records of `stages.json`.
//!
//! It is written from the records alone, so a run that keeps every stage writes the same
//! bytes as the run that made them (the times are those of the runs that did the work).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde_json::Value;

use super::cache::{Record, Stages};
use super::{WorkflowError, WorkflowOptions, write_atomically};

/// The report's file name.
pub const FILE: &str = "report.md";

/// A figure of a record: a number with `digits` decimals, a string as it is, `-` if
/// missing or null.
fn fig(r: &Record, key: &str, digits: usize) -> String {
    value(&r.figures[key], digits)
}

fn value(v: &Value, digits: usize) -> String {
    match v {
        Value::Number(n) if n.is_u64() || n.is_i64() => n.to_string(),
        Value::Number(n) => format!("{:.digits$}", n.as_f64().unwrap_or(f64::NAN)),
        Value::String(s) => s.clone(),
        Value::Null => "-".into(),
        other => other.to_string(),
    }
}

fn pct(r: &Record, key: &str) -> String {
    r.figures[key]
        .as_f64()
        .map_or("-".into(), |v| format!("{:.1}%", 100.0 * v))
}

fn records<'a>(stages: &'a Stages, prefix: &'a str) -> impl Iterator<Item = &'a Record> + 'a {
    stages.stages.iter().filter(move |r| {
        r.name
            .strip_prefix(prefix)
            .is_some_and(|rest| rest.starts_with(|c: char| c.is_ascii_digit()))
    })
}

fn suffix<'a>(r: &'a Record, prefix: &str) -> &'a str {
    r.name.strip_prefix(prefix).unwrap_or(&r.name)
}

/// The report's text.
#[must_use]
pub fn render(opts: &WorkflowOptions, stages: &Stages) -> String {
    let mut s = String::from("# Pipeline report\n\n");
    let _ = writeln!(s, "dunetess {}.\n", stages.version);
    s.push_str("| epoch | survey |\n| ---: | --- |\n");
    for (i, p) in opts.surveys.iter().enumerate() {
        let _ = writeln!(s, "| {} | `{}` |", i + 1, p.display());
    }
    let _ = writeln!(
        s,
        "\nDEM resolution {} m; fit tolerance {} m; error points beyond {} m; correlation \
         window {} px, search {} px, a node every {} px, {} pyramid levels.\n",
        opts.resolution,
        opts.tolerance,
        super::stages::ERROR_POINTS_TOLERANCES * opts.tolerance,
        opts.correlate.window,
        opts.correlate.search,
        opts.correlate.step,
        opts.correlate.levels,
    );

    s.push_str("## Fits (`fit-K.lr`, `fit-K.json`, `errors-K.xyz`)\n\n");
    s.push_str(
        "| epoch | points | spikes left out | iterations | functions | RMS (m) | max (m) | within tolerance | beyond 2x tolerance | stopped by | time (s) |\n\
         | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | --- | ---: |\n",
    );
    for r in records(stages, "fit-") {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {:.2} |",
            suffix(r, "fit-"),
            fig(r, "points", 0),
            fig(r, "spikes", 0),
            fig(r, "iterations", 0),
            fig(r, "functions", 0),
            fig(r, "rms_m", 4),
            fig(r, "max_m", 4),
            pct(r, "within_tolerance"),
            fig(r, "beyond_2x_tolerance", 0),
            fig(r, "stopped_by", 0),
            r.time_s
        );
    }

    s.push_str("\n## Outlines (`extent-K.geojson`)\n\n");
    s.push_str("| epoch | polygons | holes | area (m²) | longest edge kept (m) | time (s) |\n| ---: | ---: | ---: | ---: | ---: | ---: |\n");
    for r in records(stages, "trim-") {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {:.2} |",
            suffix(r, "trim-"),
            fig(r, "polygons", 0),
            fig(r, "holes", 0),
            fig(r, "area_m2", 0),
            fig(r, "max_edge_m", 2),
            r.time_s
        );
    }

    s.push_str("\n## DEMs (`dem-K.tif`)\n\n");
    s.push_str("| epoch | cells | nodata | heights (m) | time (s) |\n| ---: | ---: | ---: | --- | ---: |\n");
    for r in records(stages, "grid-") {
        let _ = writeln!(
            s,
            "| {} | {} x {} | {} | {} to {} | {:.2} |",
            suffix(r, "grid-"),
            fig(r, "width", 0),
            fig(r, "height", 0),
            pct(r, "nodata_share"),
            fig(r, "min_m", 2),
            fig(r, "max_m", 2),
            r.time_s
        );
    }

    s.push_str("\n## Displacements (`disp-K-L.exr`, `disp-K-L.json`)\n\n");
    s.push_str(
        "| epochs | nodes | valid | median east, north (m) | median correlation | low correlation | search border | low texture | ambiguous | nodata | time (s) |\n\
         | --- | ---: | ---: | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |\n",
    );
    for r in records(stages, "correlate-") {
        let inv = &r.figures["invalid"];
        let _ = writeln!(
            s,
            "| {} | {} | {} | {}, {} | {} | {} | {} | {} | {} | {} | {:.2} |",
            suffix(r, "correlate-").replace('-', " to "),
            fig(r, "nodes", 0),
            pct(r, "valid_fraction"),
            fig(r, "median_east_m", 2),
            fig(r, "median_north_m", 2),
            fig(r, "median_correlation", 3),
            value(&inv["low_correlation"], 0),
            value(&inv["search_border"], 0),
            value(&inv["low_texture"], 0),
            value(&inv["ambiguous"], 0),
            value(&inv["nodata"], 0),
            r.time_s
        );
    }

    s.push_str("\n## Scenes, rendered by the oracle (`NAME.toml`, `NAME.png`)\n\n");
    s.push_str("| scene | patches | points | glyphs | triangles | time (s) |\n| --- | ---: | ---: | ---: | ---: | ---: |\n");
    let rate_map = stages.get("rate-map").into_iter();
    for r in records(stages, "surface-")
        .chain(records(stages, "glyphs-"))
        .chain(rate_map)
    {
        let _ = writeln!(
            s,
            "| [{}]({}.png) | {} | {} | {} | {} | {:.2} |",
            r.name,
            r.name,
            fig(r, "patches", 0),
            fig(r, "points", 0),
            fig(r, "glyphs", 0),
            fig(r, "triangles", 0),
            r.time_s
        );
    }

    if let Some(r) = stages.get("rates") {
        let m = &r.figures["summary"];
        s.push_str("\n## Migration rates (`rate.exr`, `rate.json`)\n\n");
        let dates: Vec<String> = r.figures["dates"]
            .as_array()
            .into_iter()
            .flatten()
            .map(|d| value(d, 0))
            .collect();
        let _ = writeln!(
            s,
            "Epoch dates {}; a constant velocity per node fitted by weighted least squares \
             over every interval (at least two).\n",
            dates.join(", ")
        );
        s.push_str(
            "| nodes | full rate | across-crest rate | median speed (m/yr) | median sigma (m/yr) | median across (m/yr) | median sigma across (m/yr) | median residual (m) | median chi2 | time (s) |\n\
             | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |\n",
        );
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {:.2} |",
            value(&m["nodes"], 0),
            value(&m["full"], 0),
            value(&m["across"], 0),
            value(&m["median_speed_m_per_yr"], 2),
            value(&m["median_sigma_m_per_yr"], 3),
            value(&m["median_across_m_per_yr"], 2),
            value(&m["median_sigma_across_m_per_yr"], 3),
            value(&m["median_residual_m"], 3),
            value(&m["median_chi2"], 2),
            r.time_s
        );
    }

    if let Some(r) = stages.get("crests") {
        s.push_str("\n## Crests (`crests.png`, `crests.json`, `crests.geojson`, `crest-migration.png`)\n\n");
        s.push_str("| epoch | crest cells | median distance to the previous epoch's nearest crest cell (m) |\n| ---: | ---: | ---: |\n");
        for e in r.figures["epochs"].as_array().into_iter().flatten() {
            let _ = writeln!(
                s,
                "| {} | {} | {} |",
                value(&e["epoch"], 0),
                value(&e["crest_cells"], 0),
                value(&e["median_nearest_crest_m"], 2)
            );
        }
        let t = &r.figures["tracked"];
        let _ = writeln!(
            s,
            "\nCrest lines traced per epoch and tracked across epochs (`crests.geojson`, one \
             LineString per crest per epoch with its id): {} crests.\n\n\
             | epoch | lines | length (m) | continuing a crest of the epoch before | median migration normal to the crest (m) |\n\
             | ---: | ---: | ---: | ---: | ---: |",
            value(&t["crests"], 0)
        );
        for e in t["epochs"].as_array().into_iter().flatten() {
            let share = e["tracked_share"]
                .as_f64()
                .map_or("-".into(), |v| format!("{:.1}%", 100.0 * v));
            let _ = writeln!(
                s,
                "| {} | {} | {} | {share} | {} |",
                value(&e["epoch"], 0),
                value(&e["lines"], 0),
                value(&e["length_m"], 0),
                value(&e["median_migration_m"], 2)
            );
        }
        let _ = writeln!(
            s,
            "\n![crests](crests.png)\n\n![crest migration](crest-migration.png)\n\nTime {:.2} s.",
            r.time_s
        );
    }

    s.push_str("\n## Stage times\n\n| stage | time (s) |\n| --- | ---: |\n");
    let mut total = 0.0;
    for r in &stages.stages {
        total += r.time_s;
        let _ = writeln!(s, "| {} | {:.2} |", r.name, r.time_s);
    }
    let _ = writeln!(s, "| all | {total:.2} |");
    s
}

/// Writes `report.md` into `dir`; returns its path.
pub fn write(
    dir: &Path,
    opts: &WorkflowOptions,
    stages: &Stages,
) -> Result<PathBuf, WorkflowError> {
    let path = dir.join(FILE);
    write_atomically(&path, render(opts, stages).as_bytes())?;
    Ok(path)
}
