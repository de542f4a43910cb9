//! The one reader of the small CSV files this crate writes and reads back: benchmark
//! results in `docs/` that the charts are drawn from, and the terrain models'
//! comparison. Each file has a fixed header and rows of a fixed shape, so a reader is a
//! serde row type, its header, and a check of the values the types alone do not
//! refuse (a time of 0 on a log axis, a share above 1).
//!
//! It exists so that every such file is read the same way and every failure reads the
//! same: one [`CsvError`] that names the file, the line (1-based) and, for a cell, the
//! column by its header name, the cell and what it should hold, as in
//! `docs/surface-tradeoff.csv:4: column p99_error_px: "abc" is not a number`. It sits
//! on the bottom layer and imports nothing of the crate, so that any layer may read its
//! files through it.
//!
//! What it accepts:
//!
//! - The header must be the row type's [`Row::HEADER`], column for column and in order:
//!   the files are ours, and a file with other columns holds other data.
//! - Cells are trimmed, blank lines (or lines of spaces only) are skipped, and a cell
//!   may be quoted as CSV quotes it.
//! - An empty cell is `None` for an `Option` field (a value not measured) and an error
//!   for any other field.
//! - Numbers are Rust's: `f64` fields take `NaN`, `inf` and exponents, and the row's
//!   check refuses what its column cannot hold; whole numbers also take `0x` hex, as
//!   the `csv` crate reads them.

use std::path::{Path, PathBuf};

use serde::de::DeserializeOwned;

/// A row of a CSV file: a struct whose fields are read by the header's names.
///
/// The struct may leave out columns it does not use; the header is checked whole.
pub trait Row: DeserializeOwned {
    /// The header line (without its newline): the columns, comma-separated, in order.
    const HEADER: &'static str;
}

/// What is wrong with a CSV file, naming the file and, where there is one, the line
/// (1-based) and the column.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum CsvError {
    /// No header line.
    #[error("{}: empty, expected the header {expected:?}", .path.display())]
    Empty {
        /// The file.
        path: PathBuf,
        /// The header the row type reads.
        expected: &'static str,
    },
    /// The header is not the row type's.
    #[error("{}:{line}: header {found:?}, expected {expected:?}", .path.display())]
    Header {
        /// The file.
        path: PathBuf,
        /// The header's line.
        line: u64,
        /// The header found, its cells trimmed and joined by commas.
        found: String,
        /// The header the row type reads.
        expected: &'static str,
    },
    /// A row with another number of cells than the header's.
    #[error("{}:{line}: {found} columns, expected {expected}", .path.display())]
    Columns {
        /// The file.
        path: PathBuf,
        /// The row's line.
        line: u64,
        /// Cells in the row.
        found: usize,
        /// Columns of the header.
        expected: usize,
    },
    /// A cell that does not hold what its column needs.
    #[error("{}:{line}: column {column}: {value:?} is not {expected}", .path.display())]
    Cell {
        /// The file.
        path: PathBuf,
        /// The row's line.
        line: u64,
        /// The column's header name.
        column: &'static str,
        /// The cell, trimmed.
        value: String,
        /// What it should hold.
        expected: &'static str,
    },
    /// Anything else the `csv` crate or the row type refuses, in their words.
    #[error("{}:{line}: {message}", .path.display())]
    Malformed {
        /// The file.
        path: PathBuf,
        /// The line where it was found.
        line: u64,
        /// What is wrong.
        message: String,
    },
}

/// A cell that was read but does not hold what its column needs: what a row's check
/// returns, and [`parse`] turns into a [`CsvError::Cell`] with the file, line and cell.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Invalid {
    /// The column's header name.
    pub column: &'static str,
    /// What the cell should hold, after "is not": "a share from 0 to 1".
    pub expected: &'static str,
}

impl Invalid {
    /// The cell of `column` is not `expected`.
    #[must_use]
    pub fn new(column: &'static str, expected: &'static str) -> Invalid {
        Invalid { column, expected }
    }
}

/// `value` where `ok` holds of it; otherwise the cell of `column` is not `expected`.
pub fn require<T>(
    column: &'static str,
    value: T,
    expected: &'static str,
    ok: impl FnOnce(&T) -> bool,
) -> Result<T, Invalid> {
    if ok(&value) {
        Ok(value)
    } else {
        Err(Invalid::new(column, expected))
    }
}

/// `value` if it is finite and above 0 (what a log axis can show).
pub fn positive(column: &'static str, value: f64) -> Result<f64, Invalid> {
    require(column, value, "a finite number above 0", |x| {
        x.is_finite() && *x > 0.0
    })
}

/// `value` if it is finite and 0 or more.
pub fn non_negative(column: &'static str, value: f64) -> Result<f64, Invalid> {
    require(column, value, "a finite number, 0 or more", |x| {
        x.is_finite() && *x >= 0.0
    })
}

/// `value` if it is a share, from 0 to 1.
pub fn share(column: &'static str, value: f64) -> Result<f64, Invalid> {
    require(column, value, "a share from 0 to 1", |x| {
        (0.0..=1.0).contains(x)
    })
}

/// `value` if it is a name: any text but none.
pub fn name(column: &'static str, value: String) -> Result<String, Invalid> {
    require(column, value, "a name", |s| !s.is_empty())
}

/// Reads `text`, the contents of the file `path` (named in the errors only): the header
/// must be `R`'s, and each row is read as an `R` and handed to `check`, which returns
/// what the caller keeps or the cell that is wrong.
///
/// # Panics
/// If `check` names a column that is not in [`Row::HEADER`] (a bug in the row's check).
pub fn parse<R: Row, T>(
    path: &Path,
    text: &str,
    mut check: impl FnMut(R) -> Result<T, Invalid>,
) -> Result<Vec<T>, CsvError> {
    let at = |pos: Option<&csv::Position>| line_at(text, pos.map_or(0, csv::Position::byte));
    let malformed = |e: csv::Error| CsvError::Malformed {
        path: path.to_path_buf(),
        line: at(e.position()),
        message: e.to_string(),
    };
    let names: Vec<&'static str> = R::HEADER.split(',').collect();
    let mut reader = csv::ReaderBuilder::new()
        // Row lengths are checked here, so that the error can say which line.
        .flexible(true)
        .trim(csv::Trim::All)
        .from_reader(text.as_bytes());
    let header = reader.headers().map_err(malformed)?.clone();
    if header.is_empty() {
        return Err(CsvError::Empty {
            path: path.to_path_buf(),
            expected: R::HEADER,
        });
    }
    if !header.iter().eq(names.iter().copied()) {
        return Err(CsvError::Header {
            path: path.to_path_buf(),
            line: at(header.position()),
            found: header.iter().collect::<Vec<_>>().join(","),
            expected: R::HEADER,
        });
    }
    let mut rows = Vec::new();
    for record in reader.records() {
        let record = record.map_err(malformed)?;
        // A line of spaces only, trimmed: blank, as the csv crate skips empty lines.
        if record.len() == 1 && record[0].is_empty() {
            continue;
        }
        let line = || at(record.position());
        if record.len() != names.len() {
            return Err(CsvError::Columns {
                path: path.to_path_buf(),
                line: line(),
                found: record.len(),
                expected: names.len(),
            });
        }
        let cell = |column: &'static str, expected: &'static str| {
            let k = names
                .iter()
                .position(|n| *n == column)
                .expect("a row's check names a column of its header");
            CsvError::Cell {
                path: path.to_path_buf(),
                line: line(),
                column,
                value: record[k].to_string(),
                expected,
            }
        };
        let row: R = record.deserialize(Some(&header)).map_err(|e| {
            if let csv::ErrorKind::Deserialize { err, .. } = e.kind()
                && let Some(column) = err.field().and_then(|k| names.get(k as usize))
                && let Some(expected) = expected_of(err.kind())
            {
                return cell(column, expected);
            }
            malformed(e)
        })?;
        rows.push(check(row).map_err(|Invalid { column, expected }| cell(column, expected))?);
    }
    Ok(rows)
}

/// What a cell the `csv` crate could not read as its field's type should hold; `None`
/// for errors that are not about one cell's text.
fn expected_of(kind: &csv::DeserializeErrorKind) -> Option<&'static str> {
    use std::num::IntErrorKind;
    match kind {
        csv::DeserializeErrorKind::ParseFloat(_) => Some("a number"),
        csv::DeserializeErrorKind::ParseInt(e) => Some(match e.kind() {
            IntErrorKind::PosOverflow | IntErrorKind::NegOverflow => "a whole number in range",
            _ => "a whole number",
        }),
        csv::DeserializeErrorKind::ParseBool(_) => Some("true or false"),
        _ => None,
    }
}

/// The 1-based line of the record the reader began to read at byte `at` of `text`.
///
/// Not the `csv` crate's own line: it counts from where the reader began, before the
/// empty lines it skipped, and it counts a CRLF's `\n` as an empty line of the next
/// record, so that every row of a CRLF file after the first would be a line early.
fn line_at(text: &str, at: u64) -> u64 {
    let bytes = text.as_bytes();
    let mut start = usize::try_from(at).map_or(bytes.len(), |a| a.min(bytes.len()));
    while bytes.get(start).is_some_and(|b| matches!(b, b'\r' | b'\n')) {
        start += 1;
    }
    let before = &bytes[..start];
    // Line ends as the csv crate reads them: LF, CRLF and a lone CR.
    let ends = before
        .iter()
        .enumerate()
        .filter(|&(k, &b)| b == b'\n' || (b == b'\r' && before.get(k + 1) != Some(&b'\n')))
        .count();
    ends as u64 + 1
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A row of two columns, the second optional, and a third the row does not read.
    #[derive(Debug, PartialEq, serde::Deserialize)]
    struct Pair {
        a: f64,
        b: Option<f64>,
        n: u32,
    }

    impl Row for Pair {
        const HEADER: &'static str = "a,b,n,note";
    }

    fn read(text: &str) -> Result<Vec<Pair>, CsvError> {
        parse(Path::new("docs/pairs.csv"), text, |r: Pair| {
            share("a", r.a)?;
            Ok(r)
        })
    }

    #[test]
    fn rows_are_read_by_the_header_with_empty_cells_as_none() {
        let rows = read("a,b,n,note\n0.5,,3,x\n 1 , 2.5 , 0x10 ,\n").unwrap();
        assert_eq!(
            rows,
            [
                Pair {
                    a: 0.5,
                    b: None,
                    n: 3
                },
                Pair {
                    a: 1.0,
                    b: Some(2.5),
                    n: 16
                }
            ]
        );
        assert_eq!(read("a,b,n,note\n"), Ok(Vec::new()));
    }

    #[test]
    fn a_bad_cell_names_the_file_line_and_column() {
        let e = read("a,b,n,note\n0.5,1,2,x\n0.5,abc,2,x\n").unwrap_err();
        assert_eq!(
            e,
            CsvError::Cell {
                path: "docs/pairs.csv".into(),
                line: 3,
                column: "b",
                value: "abc".into(),
                expected: "a number",
            }
        );
        assert_eq!(
            e.to_string(),
            r#"docs/pairs.csv:3: column b: "abc" is not a number"#
        );
        // An empty cell where a value is needed, and a value the row's check refuses.
        let e = read("a,b,n,note\n,1,2,x\n").unwrap_err().to_string();
        assert_eq!(e, r#"docs/pairs.csv:2: column a: "" is not a number"#);
        let e = read("a,b,n,note\n1.5,1,2,x\n").unwrap_err().to_string();
        assert_eq!(
            e,
            r#"docs/pairs.csv:2: column a: "1.5" is not a share from 0 to 1"#
        );
        let e = read("a,b,n,note\n1,1,-2,x\n").unwrap_err().to_string();
        assert_eq!(
            e,
            r#"docs/pairs.csv:2: column n: "-2" is not a whole number"#
        );
    }

    #[test]
    fn lines_count_blank_lines_and_crlf() {
        let at = |text: &str| match read(text) {
            Err(CsvError::Cell { line, .. } | CsvError::Columns { line, .. }) => line,
            other => panic!("{other:?}"),
        };
        assert_eq!(at("a,b,n,note\r\n1,1,1,x\r\n1,x,1,x\r\n"), 3);
        assert_eq!(at("a,b,n,note\n\n1,1,1,x\n\n   \n1,x,1,x\n"), 6);
        assert_eq!(at("\n\na,b,n,note\n1,1\n"), 4);
        assert_eq!(at("a,b,n,note\r1,1,1,x\r1,1\r"), 3);
    }

    #[test]
    fn a_wrong_header_is_refused_naming_both() {
        let e = read("a,n,b,note\n1,2,3,x\n").unwrap_err();
        assert_eq!(
            e,
            CsvError::Header {
                path: "docs/pairs.csv".into(),
                line: 1,
                found: "a,n,b,note".into(),
                expected: "a,b,n,note",
            }
        );
        assert_eq!(
            e.to_string(),
            r#"docs/pairs.csv:1: header "a,n,b,note", expected "a,b,n,note""#
        );
        // Fewer columns, more columns, and none.
        assert!(matches!(read("a,b,n\n"), Err(CsvError::Header { .. })));
        assert!(matches!(
            read("a,b,n,note,more\n"),
            Err(CsvError::Header { .. })
        ));
        assert_eq!(
            read(""),
            Err(CsvError::Empty {
                path: "docs/pairs.csv".into(),
                expected: "a,b,n,note",
            })
        );
    }

    #[test]
    fn a_short_row_names_its_line_and_counts() {
        let e = read("a,b,n,note\n1,1,1,x\n1,1\n").unwrap_err();
        assert_eq!(
            e.to_string(),
            "docs/pairs.csv:3: 2 columns, expected 4",
            "{e:?}"
        );
    }
}
