//! The charts of the surface program's speed against its accuracy in
//! `docs/surface.md`: triangles, the frame time of both paths and the measured screen
//! error against the tolerance, drawn from the CSV files `dunetess bench SCENE
//! --tolerance-sweep FILE` writes ([`super::tradeoff`] says what is in them). The same
//! file gives the same bytes.
//!
//! The error panel carries the line y = x: the tolerance is a bound, so the measured
//! error should stay under it; how far under is what the bound costs in triangles.

use std::path::{Path, PathBuf};

use super::tradeoff::{SweepRow, parse_csv};
use crate::figures::chart::{Series, plot, three_panels};
use crate::figures::draw::{ACCENT, INK, Rgba, WIRE};
use crate::figures::glyphs::{MARGIN, TEXT, TEXT_LINE};
use crate::figures::{FigureError, write_png};

/// The CSV of the dune bench scene (`benches/scenes/surface-dunes.toml`) in the data
/// folder.
pub const DUNES_CSV: &str = "surface-tradeoff.csv";
/// The chart drawn from [`DUNES_CSV`].
pub const DUNES_CHART: &str = "surface-tradeoff.png";
/// The CSV of the lidar bench scene (`benches/scenes/surface-lidar.toml`).
pub const LIDAR_CSV: &str = "surface-tradeoff-lidar.csv";
/// The chart drawn from [`LIDAR_CSV`].
pub const LIDAR_CHART: &str = "surface-tradeoff-lidar.png";

const GREEN: Rgba = Rgba(40, 140, 60, 255);

/// One panel: its title, its series with their legend names, and whether it carries
/// the line y = x.
type Panel<'a> = (&'a str, Vec<(Series<'a>, String)>, bool);

/// Draws both charts into `dir` from their CSV files in `data`, each only where its
/// file exists (a checkout without the benchmark's output draws none).
pub fn write_surface_tradeoff(dir: &Path, data: &Path) -> Result<Vec<PathBuf>, FigureError> {
    let mut written = Vec::new();
    for (csv, chart, name) in [
        (DUNES_CSV, DUNES_CHART, "dune field"),
        (LIDAR_CSV, LIDAR_CHART, "lidar dem"),
    ] {
        let Some((path, text)) = crate::figures::read_chart_data(data, csv)? else {
            continue;
        };
        written.push(write_chart(dir, chart, name, &parse_csv(&path, &text)?)?);
    }
    Ok(written)
}

/// Draws `rows` as the chart `name` in `dir`.
pub fn write_chart(
    dir: &Path,
    name: &str,
    surface: &str,
    rows: &[SweepRow],
) -> Result<PathBuf, FigureError> {
    crate::figures::create_dir(dir)?;
    let (mut c, layout) = three_panels(dir, name, 4.0)?;
    let xs: Vec<f32> = rows.iter().map(|r| r.tolerance_px).collect();
    let nan = f64::NAN;
    let triangles: Vec<f64> = rows.iter().map(|r| r.triangles as f64).collect();
    let oracle: Vec<f64> = rows.iter().map(|r| r.oracle_ms).collect();
    let gpu: Vec<f64> = rows.iter().map(|r| r.gpu_ms.unwrap_or(nan)).collect();
    let max: Vec<f64> = rows.iter().map(|r| r.max_error_px.unwrap_or(nan)).collect();
    let p99: Vec<f64> = rows.iter().map(|r| r.p99_error_px.unwrap_or(nan)).collect();
    let gpu_name = rows
        .iter()
        .find(|r| !r.gpu.is_empty())
        .map_or("gpu path", |r| {
            r.gpu.split(" (").next().unwrap_or("gpu path")
        });
    let heading = match rows.first() {
        Some(r) => format!(
            "speed against accuracy: {surface}, {} elements, {}x{}",
            r.elements, r.width, r.height
        ),
        None => format!("speed against accuracy: {surface}"),
    };
    c.text(MARGIN, MARGIN, TEXT, &heading, INK);
    let panels: [Panel<'_>; 3] = [
        (
            "triangles generated",
            vec![(
                Series {
                    ys: &triangles,
                    color: WIRE,
                },
                String::new(),
            )],
            false,
        ),
        (
            "frame time (ms)",
            vec![
                (
                    Series {
                        ys: &oracle,
                        color: GREEN,
                    },
                    "cpu oracle".to_string(),
                ),
                (
                    Series {
                        ys: &gpu,
                        color: WIRE,
                    },
                    gpu_name.to_lowercase(),
                ),
            ],
            false,
        ),
        (
            "screen error (px)",
            vec![
                (
                    Series {
                        ys: &max,
                        color: ACCENT,
                    },
                    "max".to_string(),
                ),
                (
                    Series {
                        ys: &p99,
                        color: Rgba(150, 60, 160, 255),
                    },
                    "99th percentile".to_string(),
                ),
            ],
            true,
        ),
    ];
    for (k, (title, series, diagonal)) in panels.into_iter().enumerate() {
        let area = layout.area(k);
        let (x, top) = (area.x, layout.top);
        c.text(x, top - 3.0 * TEXT_LINE + 4.0, TEXT, title, INK);
        // A legend line under the title: each series' name in its colour.
        let mut lx = x;
        for (s, label) in &series {
            if !label.is_empty() {
                lx += c.text(lx, top - 2.0 * TEXT_LINE + 4.0, TEXT, label, s.color) + 16.0;
            }
        }
        if diagonal {
            c.text(
                lx,
                top - 2.0 * TEXT_LINE + 4.0,
                TEXT,
                "y = x",
                crate::figures::draw::GREY,
            );
        }
        let s: Vec<Series<'_>> = series.into_iter().map(|(s, _)| s).collect();
        plot(
            &mut c,
            area,
            &xs,
            &s,
            true,
            "tolerance (px, log scale)",
            diagonal,
        );
    }
    write_png(&c.pixmap, dir, name)
}
