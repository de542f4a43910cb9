//! Reading the small CSV files benchmarks write into `docs/` for the charts: a fixed
//! header, then rows of a fixed number of cells, every error naming the line (1-based),
//! the column and what the cell should hold.

/// What is wrong with a chart's CSV.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum CsvError {
    /// No header line.
    #[error("empty file")]
    Empty,
    /// The first line is not the header.
    #[error("line 1: header {found:?}, expected {expected:?}")]
    Header {
        /// The line found.
        found: String,
        /// The header the chart reads.
        expected: &'static str,
    },
    /// A row with another number of cells than the header's.
    #[error("line {line}: {columns} columns, expected {expected}: {text:?}")]
    Columns {
        /// The line.
        line: usize,
        /// Columns found.
        columns: usize,
        /// Columns of the header.
        expected: usize,
        /// The row.
        text: String,
    },
    /// A cell that does not hold what its column needs.
    #[error("line {line}: {column} {value:?}, expected {expected}")]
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

/// One row's cells, with the line they came from, for the row parser.
pub struct Cells<'a> {
    line: usize,
    names: &'a [&'static str],
    cells: Vec<&'a str>,
}

impl Cells<'_> {
    /// The cell of column `name`, trimmed.
    ///
    /// # Panics
    /// If `name` is not a column of the header (a bug in the chart's code).
    fn cell(&self, name: &'static str) -> &str {
        let k = self
            .names
            .iter()
            .position(|n| *n == name)
            .expect("a column of the header");
        self.cells[k].trim()
    }

    fn bad(&self, column: &'static str, value: &str, expected: &'static str) -> CsvError {
        CsvError::Cell {
            line: self.line,
            column,
            value: value.into(),
            expected,
        }
    }

    /// The cell of column `name` as a name: any text but none.
    pub fn name(&self, name: &'static str) -> Result<String, CsvError> {
        let v = self.cell(name);
        if v.is_empty() {
            Err(self.bad(name, v, "a name"))
        } else {
            Ok(v.to_string())
        }
    }

    /// The cell of column `name` as a share, from 0 to 1.
    pub fn share(&self, name: &'static str) -> Result<f64, CsvError> {
        let v = self.cell(name);
        v.parse::<f64>()
            .ok()
            .filter(|x| (0.0..=1.0).contains(x))
            .ok_or_else(|| self.bad(name, v, "a share from 0 to 1"))
    }

    /// The cell of column `name` as a finite number of at least `min`.
    pub fn number(&self, name: &'static str, min: f64) -> Result<f64, CsvError> {
        let v = self.cell(name);
        v.parse::<f64>()
            .ok()
            .filter(|x| x.is_finite() && *x >= min)
            .ok_or_else(|| {
                let expected = if min > 0.0 {
                    "a finite number above 0"
                } else {
                    "a finite number, 0 or more"
                };
                self.bad(name, v, expected)
            })
    }
}

/// Reads `text`: the first line must be `header`; every other non-blank line is split
/// at commas and handed to `row`.
pub fn parse<T>(
    text: &str,
    header: &'static str,
    mut row: impl FnMut(&Cells<'_>) -> Result<T, CsvError>,
) -> Result<Vec<T>, CsvError> {
    let mut lines = text.lines().enumerate();
    match lines.next() {
        Some((_, h)) if h.trim_end() == header => {}
        Some((_, h)) => {
            return Err(CsvError::Header {
                found: h.into(),
                expected: header,
            });
        }
        None => return Err(CsvError::Empty),
    }
    let names: Vec<&'static str> = header.split(',').collect();
    lines
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(i, l)| {
            let cells: Vec<&str> = l.trim_end().split(',').collect();
            if cells.len() != names.len() {
                return Err(CsvError::Columns {
                    line: i + 1,
                    columns: cells.len(),
                    expected: names.len(),
                    text: l.into(),
                });
            }
            row(&Cells {
                line: i + 1,
                names: &names,
                cells,
            })
        })
        .collect()
}
