//! ASCII XYZ point files: the simplest form surveys are exchanged in, and the one a
//! person writes by hand for a test.
//!
//! The rules, so that a file is read the same way every time:
//! - One point per line: `x y z` separated by whitespace, or by commas when the line
//!   holds a comma (fields are then trimmed). Columns after the third are ignored.
//! - `#` starts a comment, on its own line or after the point; blank lines are skipped.
//!   Line ends may be `\n` or `\r\n`; a UTF-8 byte-order mark is skipped.
//! - Header lines: before the first point, a line whose first field is not a number
//!   (`x,y,z`, `Easting Northing Height`) is a header line and skipped. Once a point has
//!   been read, every non-blank line must be a point.
//! - A line that starts like a point but is not one, a coordinate that is NaN or
//!   infinite, or a line that is not UTF-8 is an error naming the file and the line.
//! - A file without a point is an error.

use std::path::Path;

use super::cloud::{CloudError, PointCloud};

/// What a data line must hold, as the errors say it.
const EXPECTED: &str = "a point: three numbers x y z separated by whitespace or commas";

/// The longest excerpt of a bad line an error quotes.
const QUOTE_CHARS: usize = 80;

/// Reads the XYZ file at `path`.
pub fn read_xyz(path: &Path) -> Result<PointCloud, CloudError> {
    let bytes = std::fs::read(path).map_err(|source| CloudError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    parse_xyz(&bytes, path)
}

/// Parses XYZ text; `path` names the file in errors.
pub fn parse_xyz(bytes: &[u8], path: &Path) -> Result<PointCloud, CloudError> {
    let bytes = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    let mut points: Vec<[f64; 3]> = Vec::new();
    // The line after the last newline: where a file cut short ends.
    let unfinished = bytes.iter().filter(|&&b| b == b'\n').count() + 1;
    let unfinished = (!bytes.ends_with(b"\n")).then_some(unfinished);
    for (i, raw) in bytes.split(|&b| b == b'\n').enumerate() {
        let line = i + 1;
        let raw = raw.strip_suffix(b"\r").unwrap_or(raw);
        let text = std::str::from_utf8(raw).map_err(|_| CloudError::NotText {
            path: path.to_path_buf(),
            line,
        })?;
        let content = text.split('#').next().unwrap_or("").trim();
        if content.is_empty() {
            continue;
        }
        let (fields, n) = if content.contains(',') {
            first_three(content.split(',').map(str::trim))
        } else {
            first_three(content.split_whitespace())
        };
        let first = fields[0].parse::<f64>();
        if points.is_empty() && first.is_err() {
            // A header line: nothing numeric has been read yet.
            continue;
        }
        let syntax = || {
            let found = content.chars().take(QUOTE_CHARS).collect();
            if unfinished == Some(line) {
                CloudError::CutShort {
                    path: path.to_path_buf(),
                    line,
                    found,
                }
            } else {
                CloudError::Syntax {
                    path: path.to_path_buf(),
                    line,
                    expected: EXPECTED,
                    found,
                }
            }
        };
        if n < 3 {
            return Err(syntax());
        }
        let mut p = [0.0; 3];
        for (k, f) in fields.iter().enumerate() {
            let v: f64 = f.parse().map_err(|_| syntax())?;
            if !v.is_finite() {
                return Err(CloudError::NonFinite {
                    path: path.to_path_buf(),
                    line,
                    value: f.chars().take(QUOTE_CHARS).collect(),
                });
            }
            p[k] = v;
        }
        points.push(p);
    }
    PointCloud::from_absolute(&points, None, None).map_err(|source| CloudError::Points {
        path: path.to_path_buf(),
        source,
    })
}

/// The first three fields and how many fields there are.
fn first_three<'a>(fields: impl Iterator<Item = &'a str>) -> ([&'a str; 3], usize) {
    let mut out = [""; 3];
    let mut n = 0;
    for f in fields {
        if n < 3 {
            out[n] = f;
        }
        n += 1;
    }
    (out, n)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<PointCloud, CloudError> {
        parse_xyz(text.as_bytes(), Path::new("t.xyz"))
    }

    #[test]
    fn whitespace_commas_comments_and_extra_columns() {
        let c = parse("x y z\n# c\n1 2 3 99\r\n\n4,5 , 6,extra # note\n\t7\t8\t9\n").unwrap();
        let pts: Vec<_> = c.absolute_points().collect();
        assert_eq!(pts, [[1.0, 2.0, 3.0], [4.0, 5.0, 6.0], [7.0, 8.0, 9.0]]);
        assert_eq!(c.classes(), None);
        assert_eq!(c.crs(), None);
    }

    #[test]
    fn errors_name_the_line() {
        let e = parse("1 2 3\nx y z\n").unwrap_err();
        assert_eq!(
            e.to_string(),
            "t.xyz:2: expected a point: three numbers x y z separated by whitespace or commas, found `x y z`"
        );
        let e = parse("1 2\n").unwrap_err();
        assert!(matches!(e, CloudError::Syntax { line: 1, .. }), "{e}");
        let e = parse("1,,3\n").unwrap_err();
        assert!(matches!(e, CloudError::Syntax { line: 1, .. }), "{e}");
        let e = parse("1 2 3\n4 nan 5\n").unwrap_err();
        assert_eq!(
            e.to_string(),
            "t.xyz:2: coordinate `nan` is not finite (expected a finite number)"
        );
        let e = parse("inf 2 3\n").unwrap_err();
        assert!(matches!(e, CloudError::NonFinite { line: 1, .. }), "{e}");
        let e = parse_xyz(b"1 2 3\n\xff\n", Path::new("t.xyz")).unwrap_err();
        assert_eq!(e.to_string(), "t.xyz:2: not UTF-8 text");
    }

    #[test]
    fn empty_files_are_errors() {
        for text in ["", "\n\n", "# only a comment\n", "x y z\n"] {
            let e = parse(text).unwrap_err();
            assert_eq!(e.to_string(), "t.xyz: no points", "{text:?}");
        }
    }
}
