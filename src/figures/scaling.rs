//! The chart of docs/performance.md's "As the work grows", `glyph-scaling.png`: the glyph
//! frame from a thousand to half a million glyphs, frame time, triangles generated and
//! peak memory against the glyphs placed, both axes logarithmic. It is drawn from the
//! CSV that `benches/glyph_scaling.sh` writes; nothing is timed here, so the same file
//! gives the same bytes.

use std::path::{Path, PathBuf};

use super::chart::three_panels;
use super::draw::{ACCENT, INK, WIRE};
use super::glyphs::{MARGIN, TEXT, TEXT_LINE};
use super::loglog::{Axes, Line, decades, plot};
use super::{FigureError, write_png};
use crate::csv_rows::{self, CsvError, Row, positive, require};

/// The CSV's name in the data folder.
pub const CSV_NAME: &str = "glyph-scaling.csv";
/// The chart's file name.
pub const CHART_NAME: &str = "glyph-scaling.png";
/// The CSV's header line (without its newline), as the script writes it.
pub const CSV_HEADER: &str = "goal_spacing,width,height,glyphs,triangles,rasterized,fragments,placement_ms,oracle_ms,llvmpipe_ms,peak_mb,oracle_peak_mb";

/// One scene of the sweep: the columns of a row that the chart draws.
#[derive(Clone, Copy, Debug, PartialEq, serde::Deserialize)]
pub struct ScalingRow {
    /// Glyphs placed.
    pub glyphs: f64,
    /// Triangles the primitive generator emitted.
    pub triangles: f64,
    /// The oracle's frame, ms (median).
    pub oracle_ms: f64,
    /// llvmpipe's frame, ms (median).
    pub llvmpipe_ms: f64,
    /// Peak memory of the process with both paths, MB.
    pub peak_mb: f64,
    /// Peak memory of the oracle alone, MB.
    pub oracle_peak_mb: f64,
}

impl Row for ScalingRow {
    const HEADER: &'static str = CSV_HEADER;
}

/// Reads the sweep's CSV, the file `path`; the error names the file, line and cell.
pub fn parse_csv(path: &Path, text: &str) -> Result<Vec<ScalingRow>, CsvError> {
    // Counts start at one: the log axes begin at the first decade.
    let count = |column, v| {
        require(column, v, "a finite number, 1 or more", |x: &f64| {
            x.is_finite() && *x >= 1.0
        })
    };
    csv_rows::parse(path, text, |r: ScalingRow| {
        Ok(ScalingRow {
            glyphs: count("glyphs", r.glyphs)?,
            triangles: count("triangles", r.triangles)?,
            oracle_ms: positive("oracle_ms", r.oracle_ms)?,
            llvmpipe_ms: positive("llvmpipe_ms", r.llvmpipe_ms)?,
            peak_mb: positive("peak_mb", r.peak_mb)?,
            oracle_peak_mb: positive("oracle_peak_mb", r.oracle_peak_mb)?,
        })
    })
}

/// Draws the chart into `dir` from `data/glyph-scaling.csv`; `None` (and nothing
/// written) when there is no such file.
pub fn write_glyph_scaling(dir: &Path, data: &Path) -> Result<Option<PathBuf>, FigureError> {
    super::chart_from_csv(dir, data, CSV_NAME, parse_csv, write_chart)
}

/// Draws `rows` as [`CHART_NAME`] in `dir`: three log-log panels against the glyphs
/// placed, oracle in orange and llvmpipe (or the process with both paths) in blue.
pub fn write_chart(dir: &Path, rows: &[ScalingRow]) -> Result<PathBuf, FigureError> {
    super::create_dir(dir)?;
    let (mut c, layout) = three_panels(dir, CHART_NAME, 4.0)?;
    c.text(
        MARGIN,
        MARGIN,
        TEXT,
        "the glyph frame as the work grows (benches/glyph_scaling.sh)",
        INK,
    );
    let lx = MARGIN + c.text(MARGIN, MARGIN + TEXT_LINE, TEXT, "oracle", ACCENT) + 20.0;
    c.text(lx, MARGIN + TEXT_LINE, TEXT, "llvmpipe / both paths", WIRE);
    let line = |f: fn(&ScalingRow) -> f64, color| Line {
        pts: rows.iter().map(|r| (r.glyphs, f(r))).collect(),
        color,
    };
    let panels: [(&str, Vec<Line>); 3] = [
        (
            "frame (ms)",
            vec![line(|r| r.oracle_ms, ACCENT), line(|r| r.llvmpipe_ms, WIRE)],
        ),
        ("triangles generated", vec![line(|r| r.triangles, INK)]),
        (
            "peak memory (MB)",
            vec![
                line(|r| r.oracle_peak_mb, ACCENT),
                line(|r| r.peak_mb, WIRE),
            ],
        ),
    ];
    let [x0, x1] = decades(rows.iter().map(|r| r.glyphs));
    for (k, (title, lines)) in panels.iter().enumerate() {
        let [y0, y1] = decades(lines.iter().flat_map(|l| l.pts.iter().map(|p| p.1)));
        let p = layout.area(k);
        let a = Axes {
            x: p.x,
            y: p.y,
            w: p.w,
            h: p.h,
            decades: [x0, x1, y0, y1],
        };
        plot(&mut c, a, lines, "glyphs placed, log scale", title);
    }
    write_png(&c.pixmap, dir, CHART_NAME)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn read(text: &str) -> Result<Vec<ScalingRow>, CsvError> {
        parse_csv(Path::new(CSV_NAME), text)
    }

    #[test]
    fn committed_csv_parses() {
        let rows = read(include_str!("../../docs/glyph-scaling.csv")).unwrap();
        assert_eq!(rows.len(), 5);
        assert!(rows.windows(2).all(|w| w[0].glyphs < w[1].glyphs));
    }

    proptest::proptest! {
        #[test]
        fn the_parser_never_panics(text in "(goal_spacing,width,height,glyphs,triangles,rasterized,fragments,placement_ms,oracle_ms,llvmpipe_ms,peak_mb,oracle_peak_mb\n)?[-a-z0-9.,e\n ]{0,300}") {
            let _ = read(&text);
        }
    }

    #[test]
    fn errors_name_the_line_and_the_column() {
        let e = read("x\n").unwrap_err().to_string();
        assert!(e.starts_with("glyph-scaling.csv:1: header \"x\""), "{e}");
        let bad = format!("{CSV_HEADER}\n48,1920,1080,716,-1,0,0,1,1,1,1,1\n");
        let e = read(&bad).unwrap_err().to_string();
        assert_eq!(
            e,
            r#"glyph-scaling.csv:2: column triangles: "-1" is not a finite number, 1 or more"#
        );
        let short = format!("{CSV_HEADER}\n48,1920\n");
        let e = read(&short).unwrap_err().to_string();
        assert_eq!(e, "glyph-scaling.csv:2: 2 columns, expected 12");
    }
}
