//! LR B-spline figures for `docs/lr-splines.md`:
//!
//! - `lr-mesh.png`: the mesh of a surface refined near one corner (full span), every
//!   element outlined, and the support of one basis function shaded with the elements
//!   it covers;
//! - `lr-refine-cost.png`: time per refinement call against the number of functions,
//!   dunetess and LRSplines, from `docs/lr-refine-sweep.csv` (written by
//!   `benches/lr_compare.py`; the chart is redrawn from the CSV without Python, and
//!   skipped if the CSV is absent).

use std::path::{Path, PathBuf};

use super::draw::{ACCENT, Canvas, GREY, INK, Rgba, WIRE};
use super::{FigureError, create_dir, read_chart_data, write_png};
use crate::csv_rows::{self, CsvError, Row, positive};
use crate::lr::{LrSurface, RefineOptions};

const SIZE: u32 = 520;

/// The sweep's CSV file, in the data folder.
pub const SWEEP_CSV: &str = "lr-refine-sweep.csv";

/// The chart drawn from [`SWEEP_CSV`].
pub const COST_CHART: &str = "lr-refine-cost.png";

fn canvas(dir: &Path, name: &str, w: u32, h: u32) -> Result<Canvas, FigureError> {
    Canvas::new(w, h).ok_or_else(|| FigureError::Canvas {
        path: dir.join(name),
        width: w,
        height: h,
    })
}

/// The surface of the mesh figure: bi-quadratic on 6 x 6 elements, refined three times
/// around the corner (0, 0).
#[must_use]
pub fn mesh_figure_surface() -> LrSurface {
    let k: Vec<f64> = [0.0, 0.0, 0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 6.0, 6.0].to_vec();
    let n = (k.len() - 3) * (k.len() - 3);
    let mut s = LrSurface::from_tensor([3, 3], &k, &k, &vec![0.0; n], 1).expect("valid knots");
    for c in [3.0, 1.5, 0.75] {
        let ids: Vec<usize> = (0..s.num_elements())
            .filter(|&e| s.elements()[e].umin() < c && s.elements()[e].vmin() < c)
            .collect();
        s.refine_elements(&ids, &RefineOptions::default())
            .expect("refinable");
    }
    s
}

fn mesh(dir: &Path) -> Result<PathBuf, FigureError> {
    let name = "lr-mesh.png";
    let s = mesh_figure_surface();
    let mut c = canvas(dir, name, SIZE, SIZE + 30)?;
    let d = s.domain();
    let (m, w) = (20.0f32, SIZE as f32 - 40.0);
    let px = |u: f64, v: f64| {
        (
            m + w * ((u - d[0]) / (d[1] - d[0])) as f32,
            m + w * (1.0 - ((v - d[2]) / (d[3] - d[2])) as f32),
        )
    };
    // One function of the refined region: the one whose support centre is nearest
    // (1.2, 1.2).
    let (_, f) = s
        .basis()
        .min_by(|a, b| {
            let dist = |f: &crate::lr::BasisFunction| {
                let r = f.support();
                ((r[0] + r[1]) / 2.0 - 1.2).abs() + ((r[2] + r[3]) / 2.0 - 1.2).abs()
            };
            dist(a.1).total_cmp(&dist(b.1))
        })
        .expect("a basis");
    let r = f.support();
    let (a, b) = (px(r[0], r[3]), px(r[1], r[2]));
    c.rect(a.0, a.1, b.0 - a.0, b.1 - a.1, Rgba(255, 214, 160, 255));
    for el in s.elements() {
        let [u0, u1, v0, v1] = el.rect;
        let inside = r[0] <= u0 && u1 <= r[1] && r[2] <= v0 && v1 <= r[3];
        let pts = [px(u0, v0), px(u1, v0), px(u1, v1), px(u0, v1), px(u0, v0)];
        c.outline(&pts, if inside { ACCENT } else { WIRE }, 1.0);
    }
    // The function's local knots, as ticks on the support's edges.
    for &x in &f.knots_u {
        let p = px(x, r[2]);
        c.line((p.0, p.1), (p.0, p.1 + 6.0), INK, 2.0);
    }
    for &y in &f.knots_v {
        let p = px(r[0], y);
        c.line((p.0 - 6.0, p.1), (p.0, p.1), INK, 2.0);
    }
    let caption = format!(
        "{} functions, {} elements, {} mesh lines; shaded: support of one function",
        s.num_basis(),
        s.num_elements(),
        s.num_lines()
    );
    c.text(m, SIZE as f32 + 8.0, 1, &caption, INK);
    write_png(&c.pixmap, dir, name)
}

/// The sweep CSV's header line, as `benches/lr_compare.py` writes it.
pub const SWEEP_HEADER: &str = "library,functions_before,seconds";

/// One refinement call of the sweep: a row of [`SWEEP_CSV`].
#[derive(Clone, Debug, PartialEq, serde::Deserialize)]
pub struct RefineCall {
    /// The library timed: `dunetess` or `lrsplines`.
    pub library: String,
    /// Functions of the surface before the call.
    pub functions_before: f64,
    /// Seconds the call took.
    pub seconds: f64,
}

impl Row for RefineCall {
    const HEADER: &'static str = SWEEP_HEADER;
}

/// Reads the sweep's CSV, the file `path`; the error names the file, line and cell (a
/// row that does not read is an error, not a point left out of the chart).
pub fn parse_sweep(path: &Path, text: &str) -> Result<Vec<RefineCall>, CsvError> {
    // Both axes are logarithmic: a zero or negative value has no place on them.
    csv_rows::parse(path, text, |r: RefineCall| {
        Ok(RefineCall {
            library: csv_rows::name("library", r.library)?,
            functions_before: positive("functions_before", r.functions_before)?,
            seconds: positive("seconds", r.seconds)?,
        })
    })
}

/// Draws the refinement cost chart into `dir` from `data/lr-refine-sweep.csv`; `None`
/// (and nothing written) where there is no such file, an error where it does not parse.
fn cost_chart(dir: &Path, data: &Path) -> Result<Option<PathBuf>, FigureError> {
    let name = COST_CHART;
    let Some((path, text)) = read_chart_data(data, SWEEP_CSV)? else {
        return Ok(None);
    };
    let rows = parse_sweep(&path, &text)?;
    let (w, h) = (640u32, 420u32);
    let mut c = canvas(dir, name, w, h)?;
    let (x0, x1, y0, y1) = (70.0f32, w as f32 - 20.0, 30.0f32, h as f32 - 50.0);
    // Log axes: 100 to 100,000 functions, 1 us to 10 s per call.
    let (lx0, lx1, ly0, ly1) = (2.0f64, 5.0f64, -6.0f64, 1.0f64);
    let at = |n: f64, t: f64| {
        (
            x0 + (x1 - x0) * ((n.log10() - lx0) / (lx1 - lx0)) as f32,
            y1 - (y1 - y0) * ((t.log10() - ly0) / (ly1 - ly0)) as f32,
        )
    };
    for e in 2..=5 {
        let (x, _) = at(10f64.powi(e), 1.0);
        c.line((x, y0), (x, y1), GREY, 1.0);
        c.text(x - 12.0, y1 + 8.0, 1, &format!("1e{e}"), INK);
    }
    for e in -6..=1 {
        let (_, y) = at(100.0, 10f64.powi(e));
        c.line((x0, y), (x1, y), GREY, 1.0);
        c.text(8.0, y - 3.0, 1, &format!("1e{e} s"), INK);
    }
    for r in &rows {
        let colour = if r.library == "dunetess" {
            WIRE
        } else {
            ACCENT
        };
        c.dot(at(r.functions_before, r.seconds), 1.5, colour);
    }
    c.text(
        x0,
        10.0,
        1,
        "time per refine call (5 elements, full span)",
        INK,
    );
    c.text(x0 + 300.0, 10.0, 1, "LRSplines", ACCENT);
    c.text(x0 + 380.0, 10.0, 1, "dunetess", WIRE);
    c.text(
        x0 + 150.0,
        h as f32 - 20.0,
        1,
        "functions before the call",
        INK,
    );
    write_png(&c.pixmap, dir, name).map(Some)
}

/// Writes the LR B-spline figures into `dir` (the chart only if `data/lr-refine-sweep.csv`
/// exists) and returns the written paths.
pub fn write_lr_figures(dir: &Path, data: &Path) -> Result<Vec<PathBuf>, FigureError> {
    create_dir(dir)?;
    let mut out = vec![mesh(dir)?];
    out.extend(cost_chart(dir, data)?);
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_committed_sweep_parses() {
        let text = include_str!("../../docs/lr-refine-sweep.csv");
        let rows = parse_sweep(Path::new(SWEEP_CSV), text).unwrap();
        assert_eq!(rows.len(), 784);
        assert_eq!(rows[0].library, "lrsplines");
        assert_eq!(rows[0].functions_before, 100.0);
    }

    #[test]
    fn a_bad_row_is_an_error_naming_its_cell() {
        let text = format!("{SWEEP_HEADER}\ndunetess,100,0.001\ndunetess,151,0\n");
        let e = parse_sweep(Path::new(SWEEP_CSV), &text).unwrap_err();
        assert_eq!(
            e.to_string(),
            r#"lr-refine-sweep.csv:3: column seconds: "0" is not a finite number above 0"#
        );
    }

    #[test]
    fn a_missing_sweep_draws_no_chart_and_a_bad_one_fails() {
        let base = std::env::temp_dir().join(format!("dunetess-lr-sweep-{}", std::process::id()));
        let (data, out) = (base.join("data"), base.join("out"));
        std::fs::create_dir_all(&data).unwrap();
        let none = cost_chart(&out, &data);
        std::fs::write(
            data.join(SWEEP_CSV),
            format!("{SWEEP_HEADER}\ndunetess,x,1\n"),
        )
        .unwrap();
        let bad = cost_chart(&out, &data);
        let _ = std::fs::remove_dir_all(&base);
        assert!(matches!(none, Ok(None)), "{none:?}");
        let msg = bad.unwrap_err().to_string();
        assert!(
            msg.ends_with(r#"lr-refine-sweep.csv:2: column functions_before: "x" is not a number"#),
            "{msg}"
        );
    }
}
