//! The chart of `docs/correlation.md`'s comparison with OpenPIV and scikit-image,
//! `correlation-compare.png`: each method's RMS displacement error on each pair of DEMs
//! against its run time, both axes logarithmic (the errors and times span decades). It
//! is drawn from the CSV that `benches/correlation_compare.py` writes; nothing is timed
//! here, so the same file gives the same bytes.

use std::path::{Path, PathBuf};

use super::draw::{ACCENT, GREY, INK, Rgba, WIRE};
use super::glyphs::{MARGIN, TEXT, TEXT_LINE, canvas};
use super::loglog::{Axes, decades, frame};
use super::{FigureError, write_png};
use crate::csv_rows::{self, CsvError, Row, name, positive, share};

/// The CSV's name in the data folder.
pub const CSV_NAME: &str = "correlation-compare.csv";
/// The chart's file name.
pub const CHART_NAME: &str = "correlation-compare.png";
/// The CSV's header line (without its newline).
pub const CSV_HEADER: &str = "pair,method,rms_px,share_over_1px,valid_fraction,seconds";

/// One method run on one pair of DEMs: a row of the CSV.
#[derive(Clone, Debug, PartialEq, serde::Deserialize)]
pub struct CompareRow {
    /// The pair of DEMs.
    pub pair: String,
    /// The method.
    pub method: String,
    /// RMS error over the nodes the method gives, in pixels.
    pub rms_px: f64,
    /// Share of those nodes more than 1 px off.
    pub share_over_1px: f64,
    /// Share of the nodes the method gives.
    pub valid_fraction: f64,
    /// Run time in seconds.
    pub seconds: f64,
}

impl Row for CompareRow {
    const HEADER: &'static str = CSV_HEADER;
}

/// What is wrong with the comparison's CSV: the CSV files' one error.
pub type CompareCsvError = CsvError;

/// Reads the comparison's CSV, the file `path`; the error names the file, line and cell.
pub fn parse_csv(path: &Path, text: &str) -> Result<Vec<CompareRow>, CompareCsvError> {
    // Both axes are logarithmic: a zero or negative value has no place on them.
    csv_rows::parse(path, text, |r: CompareRow| {
        Ok(CompareRow {
            pair: name("pair", r.pair)?,
            method: name("method", r.method)?,
            rms_px: positive("rms_px", r.rms_px)?,
            share_over_1px: share("share_over_1px", r.share_over_1px)?,
            valid_fraction: share("valid_fraction", r.valid_fraction)?,
            seconds: positive("seconds", r.seconds)?,
        })
    })
}

/// Draws the chart into `dir` from `data/correlation-compare.csv`; `None` (and nothing
/// written) when there is no such file.
pub fn write_correlation_compare(dir: &Path, data: &Path) -> Result<Option<PathBuf>, FigureError> {
    super::chart_from_csv(dir, data, CSV_NAME, parse_csv, write_chart)
}

/// The methods' colours in their order of first appearance, from a fixed palette.
fn palette(rows: &[CompareRow]) -> Vec<(&str, Rgba)> {
    const COLORS: [Rgba; 4] = [ACCENT, WIRE, Rgba(40, 140, 60, 255), GREY];
    let mut methods: Vec<(&str, Rgba)> = Vec::new();
    for r in rows {
        if !methods.iter().any(|(m, _)| *m == r.method) {
            let c = COLORS[methods.len().min(COLORS.len() - 1)];
            methods.push((&r.method, c));
        }
    }
    methods
}

/// Draws `rows` as `correlation-compare.png` in `dir`: one marker per row at (time, RMS
/// error), coloured by method and labelled with its pair.
pub fn write_chart(dir: &Path, rows: &[CompareRow]) -> Result<PathBuf, FigureError> {
    super::create_dir(dir)?;
    let (pw, ph) = (480.0f32, 300.0f32);
    let left = 80.0;
    let top = MARGIN + 4.0 * TEXT_LINE;
    let cw = MARGIN + left + pw + 2.0 * MARGIN;
    let ch = top + ph + 3.0 * TEXT_LINE + MARGIN;
    let mut c = canvas(cw as u32, ch as u32).map_err(|(width, height)| FigureError::Canvas {
        path: dir.join(CHART_NAME),
        width,
        height,
    })?;
    c.text(
        MARGIN,
        MARGIN,
        TEXT,
        "rms error against time, per method and pair",
        INK,
    );
    let methods = palette(rows);
    let mut lx = MARGIN;
    for &(m, color) in &methods {
        lx += c.text(lx, MARGIN + TEXT_LINE, TEXT, m, color) + 20.0;
    }
    let [x0, x1] = decades(rows.iter().map(|r| r.seconds));
    let [y0, y1] = decades(rows.iter().map(|r| r.rms_px));
    let a = Axes {
        x: MARGIN + left,
        y: top,
        w: pw,
        h: ph,
        decades: [x0, x1, y0, y1],
    };
    frame(
        &mut c,
        a,
        "time (s), log scale",
        "rms error (px), log scale",
    );
    for r in rows {
        let color = methods
            .iter()
            .find(|(m, _)| *m == r.method)
            .map_or(GREY, |&(_, c)| c);
        let p = a.at((r.seconds, r.rms_px));
        c.dot(p, 5.0, color);
        c.text(p.0 + 8.0, p.1 - 7.0, TEXT, &r.pair, color);
    }
    write_png(&c.pixmap, dir, CHART_NAME)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn read(text: &str) -> Result<Vec<CompareRow>, CompareCsvError> {
        parse_csv(Path::new(CSV_NAME), text)
    }

    fn csv(rows: &[&str]) -> String {
        let mut s = format!("{CSV_HEADER}\n");
        for r in rows {
            s.push_str(r);
            s.push('\n');
        }
        s
    }

    #[test]
    fn committed_csv_parses_to_its_rows() {
        let text = include_str!("../../docs/correlation-compare.csv");
        let rows = read(text).unwrap();
        assert_eq!(rows.len(), 6);
        assert_eq!(rows[0].pair, "dunes");
        assert_eq!(rows[0].method, "dunetess");
        assert_eq!(rows[0].rms_px, 0.03932);
        assert_eq!(rows[5].seconds, 155.446);
    }

    #[test]
    fn bad_number_names_line_and_column() {
        let e = read(&csv(&["dunes,a,0.1,0,1,2", "lidar,b,x,0,1,2"])).unwrap_err();
        assert_eq!(
            e,
            CompareCsvError::Cell {
                path: CSV_NAME.into(),
                line: 3,
                column: "rms_px",
                value: "x".into(),
                expected: "a number",
            }
        );
        assert_eq!(
            e.to_string(),
            r#"correlation-compare.csv:3: column rms_px: "x" is not a number"#
        );
    }

    #[test]
    fn zero_time_and_share_above_one_are_rejected() {
        let e = read(&csv(&["dunes,a,0.1,0,1,0"])).unwrap_err();
        assert!(matches!(
            e,
            CompareCsvError::Cell {
                line: 2,
                column: "seconds",
                ..
            }
        ));
        let e = read(&csv(&["dunes,a,0.1,1.5,1,2"])).unwrap_err();
        assert!(matches!(
            e,
            CompareCsvError::Cell {
                line: 2,
                column: "share_over_1px",
                ..
            }
        ));
    }

    #[test]
    fn wrong_header_and_columns_are_named() {
        assert!(matches!(
            read("a,b\n"),
            Err(CompareCsvError::Header { line: 1, .. })
        ));
        assert!(matches!(read(""), Err(CompareCsvError::Empty { .. })));
        let e = read(&csv(&["dunes,a,0.1"])).unwrap_err();
        assert!(matches!(
            e,
            CompareCsvError::Columns {
                line: 2,
                found: 3,
                ..
            }
        ));
    }

    #[test]
    fn bad_csv_fails_naming_the_file_and_writes_nothing() {
        let base = std::env::temp_dir().join(format!("dunetess-corr-{}", std::process::id()));
        let (data, out) = (base.join("data"), base.join("out"));
        std::fs::create_dir_all(&data).unwrap();
        std::fs::write(data.join(CSV_NAME), csv(&["dunes,a,0.1,0,nan?,2"])).unwrap();
        let e = write_correlation_compare(&out, &data).unwrap_err();
        let msg = e.to_string();
        let _ = std::fs::remove_dir_all(&base);
        assert!(
            msg.contains(&format!("{CSV_NAME}:2: column valid_fraction")),
            "{msg}"
        );
        assert!(!out.join(CHART_NAME).exists());
    }

    proptest::proptest! {
        #[test]
        fn parse_never_panics(text in "(pair,method,rms_px,share_over_1px,valid_fraction,seconds\n)?[a-z0-9.,\n-]{0,80}") {
            let _ = read(&text);
        }
    }
}
