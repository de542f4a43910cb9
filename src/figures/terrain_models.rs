//! The chart of `docs/terrain.md`'s "Model no more than the scene needs",
//! `terrain-models.png`: the held-out error of regular DEMs, a TIN and LR B-spline
//! surfaces against their degrees of freedom and against their fitting time, one row of
//! panels per survey, both axes logarithmic. It is drawn from the CSV that `dunetess
//! bench --terrain-models` writes ([`crate::terrain::models::csv`]); the same file
//! gives the same bytes.
//!
//! Where the survey has a truth (the synthetic one), the error against the truth is
//! drawn too, in a paler shade of each family's colour: held-out points carry the
//! survey's noise, so their error cannot fall below it, while the truth shows what the
//! model got right. A DEM that leaves more than half of the held-out points uncovered is
//! left out of the chart (its error would be measured on the few points it covers); the
//! table in the docs keeps it.

use std::path::{Path, PathBuf};

use super::draw::{ACCENT, GREY, INK, Rgba, WIRE};
use super::glyphs::{MARGIN, TEXT, TEXT_LINE, canvas};
use super::loglog::{Axes, Line, decades, plot};
use super::{FigureError, write_png};
use crate::terrain::models::{Model, ModelRow, parse_csv};

/// The CSV's name in the data folder.
pub const CSV_NAME: &str = "terrain-models.csv";
/// The chart's file name.
pub const CHART_NAME: &str = "terrain-models.png";

/// DEMs leaving more of the held-out points than this uncovered are not drawn.
const MAX_UNCOVERED: f64 = 0.5;

const GREEN: Rgba = Rgba(40, 140, 60, 255);

fn color(m: Model) -> Rgba {
    match m {
        Model::Dem => WIRE,
        Model::Tin => ACCENT,
        Model::Lr => GREEN,
    }
}

fn pale(c: Rgba) -> Rgba {
    let mix = |v: u8| ((u16::from(v) + 2 * 255) / 3) as u8;
    Rgba(mix(c.0), mix(c.1), mix(c.2), 255)
}

fn label(m: Model) -> &'static str {
    match m {
        Model::Dem => "regular dem",
        Model::Tin => "tin (greedy)",
        Model::Lr => "lr b-spline",
    }
}

/// Draws the chart into `dir` from `data/terrain-models.csv`; `None` (and nothing
/// written) when there is no such file.
pub fn write_terrain_models(dir: &Path, data: &Path) -> Result<Option<PathBuf>, FigureError> {
    let Some((path, text)) = super::read_chart_data(data, CSV_NAME)? else {
        return Ok(None);
    };
    write_chart(dir, &parse_csv(&path, &text)?).map(Some)
}

/// A panel's x-axis label and what it plots along x.
type Panel = (&'static str, fn(&ModelRow) -> f64);

/// The rows drawn: every one with an error, except DEMs that cover too little.
fn drawn(r: &ModelRow) -> bool {
    r.error.is_some() && (r.model != Model::Dem || r.uncovered <= MAX_UNCOVERED) && r.dof > 0
}

/// Draws `rows` as `terrain-models.png` in `dir`: per survey (in the CSV's order), the
/// RMS error against degrees of freedom and against fitting time.
pub fn write_chart(dir: &Path, rows: &[ModelRow]) -> Result<PathBuf, FigureError> {
    super::create_dir(dir)?;
    let mut surveys: Vec<&str> = Vec::new();
    for r in rows {
        if !surveys.contains(&r.survey.as_str()) {
            surveys.push(&r.survey);
        }
    }
    let (pw, ph) = (420.0f32, 260.0f32);
    let left = 80.0;
    let cell_w = left + pw + MARGIN * 2.0;
    let cell_h = 3.0 * TEXT_LINE + ph + 3.0 * TEXT_LINE;
    let head = MARGIN + 2.0 * TEXT_LINE;
    let cw = MARGIN + 2.0 * cell_w;
    let ch = head + surveys.len().max(1) as f32 * cell_h + MARGIN;
    let mut c = canvas(cw as u32, ch as u32).map_err(|(width, height)| FigureError::Canvas {
        path: dir.join(CHART_NAME),
        width,
        height,
    })?;
    c.text(
        MARGIN,
        MARGIN,
        TEXT,
        "rms error at held-out points against model size and fitting time",
        INK,
    );
    let mut lx = MARGIN;
    for m in [Model::Dem, Model::Tin, Model::Lr] {
        lx += c.text(lx, MARGIN + TEXT_LINE, TEXT, label(m), color(m)) + 20.0;
    }
    c.text(
        lx,
        MARGIN + TEXT_LINE,
        TEXT,
        "pale: against the truth",
        GREY,
    );
    let models = [Model::Dem, Model::Tin, Model::Lr];
    for (k, survey) in surveys.iter().enumerate() {
        let of: Vec<&ModelRow> = rows
            .iter()
            .filter(|r| r.survey == *survey && drawn(r))
            .collect();
        let errors = || {
            of.iter().flat_map(|r| {
                [r.error.map(|e| e.rms), r.truth_error.map(|e| e.rms)]
                    .into_iter()
                    .flatten()
            })
        };
        let [y0, y1] = decades(errors());
        let top = head + k as f32 * cell_h + 3.0 * TEXT_LINE;
        let fit_points = of.first().map_or(0, |r| r.fit_points);
        c.text(
            MARGIN,
            top - 2.5 * TEXT_LINE,
            TEXT,
            &format!("{survey}: {fit_points} points fitted"),
            INK,
        );
        let panels: [Panel; 2] = [
            ("degrees of freedom", |r| r.dof as f64),
            ("fitting time (s)", |r| r.time_s.max(1e-5)),
        ];
        for (j, (x_label, x_of)) in panels.into_iter().enumerate() {
            let [x0, x1] = decades(of.iter().map(|r| x_of(r)));
            let a = Axes {
                x: MARGIN + j as f32 * cell_w + left,
                y: top,
                w: pw,
                h: ph,
                decades: [x0, x1, y0, y1],
            };
            let mut lines = Vec::new();
            for m in models {
                // Each family in its order of refinement (size), in both panels, so
                // a line runs from the coarsest model to the finest.
                let mut family: Vec<&&ModelRow> = of.iter().filter(|r| r.model == m).collect();
                family.sort_by_key(|r| r.dof);
                let held: Vec<(f64, f64)> = family
                    .iter()
                    .filter_map(|r| r.error.map(|e| (x_of(r), e.rms.max(1e-12))))
                    .collect();
                let truth: Vec<(f64, f64)> = family
                    .iter()
                    .filter_map(|r| r.truth_error.map(|e| (x_of(r), e.rms.max(1e-12))))
                    .collect();
                lines.push(Line {
                    pts: truth,
                    color: pale(color(m)),
                });
                lines.push(Line {
                    pts: held,
                    color: color(m),
                });
            }
            plot(
                &mut c,
                a,
                &lines,
                &format!("{x_label}, log scale"),
                "rms error (m)",
            );
        }
    }
    write_png(&c.pixmap, dir, CHART_NAME)
}
