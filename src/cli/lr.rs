//! `dunetess lr info|eval|refine|bezier|dunes|from-dem`: the LR B-spline tools on the
//! command line, and the built-in surfaces of [`crate::surface::samples`] as `.lr` files.
//! The binary's CLI module wires [`LrArgs`] in as the `lr` subcommand and calls [`run`].

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use crate::field::{Dem, DemError};
use crate::lr::{BezierError, Evaluator, LrSurface, RefineOptions, Strategy, io};
use crate::surface::samples::{self, SampleError};
use crate::terrain::georef::{self, Georef, GeorefError};

/// `dunetess lr ...`
#[derive(Debug, clap::Args)]
#[command(
    about = "LR B-spline surfaces: inspect, evaluate, refine, Bezier-extract .lr files; \
             make the built-in dune and DEM surfaces",
    after_help = "Example: dunetess lr eval golden/surfaces/dunes.lr --uv 100,75 --derivs 1 --format json"
)]
pub struct LrArgs {
    #[command(subcommand)]
    cmd: LrCmd,
}

#[derive(Debug, clap::Subcommand)]
enum LrCmd {
    /// Orders, counts, domain, linear independence.
    Info { file: PathBuf },
    /// Value (and derivatives) at parameter points.
    Eval {
        file: PathBuf,
        /// A point `U,V`; repeat for more.
        #[arg(long = "uv", required = true)]
        uv: Vec<String>,
        /// 0, 1 or 2.
        #[arg(long, default_value_t = 0)]
        derivs: usize,
        #[arg(long, default_value = "text")]
        format: String,
    },
    /// Refine elements and write the result.
    Refine {
        file: PathBuf,
        #[arg(long, default_value = "full-span")]
        strategy: String,
        /// Element indices `I,J,...`.
        #[arg(long, required = true)]
        elements: String,
        #[arg(short = 'o', long)]
        output: PathBuf,
    },
    /// Extraction matrix and Bezier coefficients of one element.
    Bezier {
        file: PathBuf,
        #[arg(long)]
        element: usize,
        #[arg(long, default_value = "text")]
        format: String,
    },
    /// The built-in field of sand dunes over [0, 200] x [0, 150] m, locally refined.
    #[command(after_help = "Example: dunetess lr dunes --elements 500 --order 3 -o out/dunes.lr")]
    Dunes {
        /// Refine until the surface has at least this many elements.
        #[arg(long)]
        elements: usize,
        /// Order (degree + 1) in both directions.
        #[arg(long, default_value_t = 3)]
        order: usize,
        /// The `.lr` file to write.
        #[arg(short = 'o', long)]
        output: PathBuf,
    },
    /// A single-band GeoTIFF DEM, quasi-interpolated in local coordinates (metres from
    /// its lower-left corner) and locally refined where it is furthest from the DEM.
    #[command(
        after_help = "Example: dunetess lr from-dem tests/data/lidar-dem-minnesota-1m.tif --knot-spacing 16 --refine 3 -o out/lidar.lr"
    )]
    FromDem {
        /// The DEM: a single-band GeoTIFF.
        dem: PathBuf,
        /// Cells between the knots of the initial tensor mesh.
        #[arg(long, default_value_t = 8)]
        knot_spacing: usize,
        /// Refinement steps, each growing the basis by 30% where the error is largest.
        #[arg(long, default_value_t = 2)]
        refine: usize,
        /// Order (degree + 1) in both directions.
        #[arg(long, default_value_t = 3)]
        order: usize,
        /// The `.lr` file to write.
        #[arg(short = 'o', long)]
        output: PathBuf,
    },
    /// A DEM's cell centres as an XYZ survey in the local frame of `from-dem`'s surface
    /// (metres from the DEM's lower-left corner), every `--every`-th cell each way: the
    /// data a `[points]` layer shows against that surface.
    #[command(
        after_help = "Example: dunetess lr dem-points tests/data/lidar-dem-minnesota-1m.tif --every 8 -o out/lidar-points.xyz"
    )]
    DemPoints {
        /// The DEM: a single-band GeoTIFF.
        dem: PathBuf,
        /// Take every n-th column and row, starting from the first.
        #[arg(long, default_value_t = 1)]
        every: usize,
        /// The XYZ file to write.
        #[arg(short = 'o', long)]
        output: PathBuf,
    },
}

/// Why an `lr` command failed.
#[derive(Debug, thiserror::Error)]
pub enum LrCliError {
    /// The file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// Which file.
        path: PathBuf,
        /// The system error.
        source: std::io::Error,
    },
    /// The file is not a valid `.lr` surface, or its georeferencing lines are malformed.
    #[error("{path}: {source}")]
    Parse {
        /// Which file.
        path: PathBuf,
        /// Where and what.
        source: GeorefError,
    },
    /// `--derivs` above 2.
    #[error("--derivs {got}: expected 0, 1 or 2")]
    Derivs {
        /// The value given.
        got: usize,
    },
    /// A `--uv` value that is not two numbers.
    #[error("--uv {text}: expected U,V")]
    Point {
        /// The value given.
        text: String,
    },
    /// A `--uv` point outside the surface's parameter domain.
    #[error(
        "--uv {u},{v}: expected a point inside the domain [{}, {}] x [{}, {}]",
        domain[0], domain[1], domain[2], domain[3]
    )]
    OutsideDomain {
        /// The first parameter.
        u: f64,
        /// The second parameter.
        v: f64,
        /// The surface's domain: u0, u1, v0, v1.
        domain: [f64; 4],
    },
    /// A `--strategy` that names no refinement strategy.
    #[error("--strategy {got}: expected full-span, min-span or structured")]
    Strategy {
        /// The value given.
        got: String,
    },
    /// An `--elements` list with an entry that is no index.
    #[error("--elements {text}: expected element indices I,J,...")]
    Elements {
        /// The value given.
        text: String,
    },
    /// An `--element` beyond the surface's elements.
    #[error("--element {index}: expected an element index below {count}")]
    Element {
        /// The value given.
        index: usize,
        /// How many elements the surface has.
        count: usize,
    },
    /// An element whose support list is out of date (a fault in the surface's
    /// bookkeeping, not in the input).
    #[error("element {element} has a stale support list")]
    StaleSupport {
        /// The element.
        element: usize,
    },
    /// Refinement refused.
    #[error(transparent)]
    Refine(#[from] crate::lr::RefineError),
    /// The DEM could not be read (the error names the file).
    #[error(transparent)]
    Dem(#[from] DemError),
    /// The dune surface could not be made with the options given.
    #[error("dunes: {0}")]
    Dunes(SampleError),
    /// The DEM's surface could not be made with the options given.
    #[error("{path}: {source}")]
    FromDem {
        /// The DEM.
        path: PathBuf,
        /// Why.
        source: SampleError,
    },
}

impl From<BezierError> for LrCliError {
    fn from(e: BezierError) -> Self {
        match e {
            BezierError::NoSuchElement { index, count } => LrCliError::Element { index, count },
            BezierError::StaleSupport { element } => LrCliError::StaleSupport { element },
        }
    }
}

/// Reads a `.lr` file with its georeferencing lines (a fitted surface's origin and CRS),
/// so that a command that rewrites the surface keeps them.
fn load_georef(path: &PathBuf) -> Result<(LrSurface, Georef), LrCliError> {
    let text = std::fs::read_to_string(path).map_err(|source| LrCliError::Io {
        path: path.clone(),
        source,
    })?;
    georef::read_lr(&text).map_err(|source| LrCliError::Parse {
        path: path.clone(),
        source,
    })
}

fn load(path: &PathBuf) -> Result<LrSurface, LrCliError> {
    Ok(load_georef(path)?.0)
}

/// Writes `s` to `output` through a temporary file beside it, so that a failed write
/// never leaves a partial `.lr` file under the name asked for.
fn write_surface(s: &LrSurface, georef: &Georef, output: &Path) -> Result<(), LrCliError> {
    let text = if *georef == Georef::default() {
        io::write(s)
    } else {
        georef::write_lr(s, georef)
    };
    crate::atomic_file::write(output, text.as_bytes()).map_err(|source| LrCliError::Io {
        path: output.into(),
        source,
    })
}

/// `U,V` as two finite numbers; anything else (a third entry, a word) is `None`, never a
/// point made of the entries that happened to parse.
fn parse_uv(text: &str) -> Option<[f64; 2]> {
    let parts: Vec<f64> = text
        .split(',')
        .map(|x| x.trim().parse::<f64>().ok().filter(|x| x.is_finite()))
        .collect::<Option<_>>()?;
    parts.try_into().ok()
}

/// Runs one `lr` subcommand.
pub fn run(args: LrArgs) -> Result<ExitCode, LrCliError> {
    match args.cmd {
        LrCmd::Info { file } => {
            let s = load(&file)?;
            let o = s.order();
            let d = s.domain();
            println!(
                "orders {} {}\ndimension {}\nfunctions {}\nmesh lines {}\nelements {}",
                o[0],
                o[1],
                s.dim(),
                s.num_basis(),
                s.num_lines(),
                s.num_elements()
            );
            println!("domain [{}, {}] x [{}, {}]", d[0], d[1], d[2], d[3]);
            let r = s.linear_independence();
            println!(
                "linearly independent {} (rank {} of {}, exact; {} overloaded elements, at most {} functions on one element)",
                if r.independent() { "yes" } else { "no" },
                r.rank,
                r.functions,
                r.overloaded_elements,
                r.max_support
            );
        }
        LrCmd::Eval {
            file,
            uv,
            derivs,
            format,
        } => {
            let s = load(&file)?;
            if derivs > 2 {
                return Err(LrCliError::Derivs { got: derivs });
            }
            let ev = Evaluator::new(&s)?;
            let n = [1, 3, 6][derivs] * s.dim();
            let mut rows = Vec::new();
            for p in &uv {
                let Some([u, v]) = parse_uv(p) else {
                    return Err(LrCliError::Point { text: p.clone() });
                };
                let mut out = vec![0.0; 6 * s.dim()];
                if !ev.evaluate_into(u, v, derivs, &mut out) {
                    return Err(LrCliError::OutsideDomain {
                        u,
                        v,
                        domain: s.domain(),
                    });
                }
                out.truncate(n);
                rows.push((u, v, out));
            }
            if format == "json" {
                let j: Vec<_> = rows
                    .iter()
                    .map(|(u, v, o)| serde_json::json!({"u": u, "v": v, "values": o}))
                    .collect();
                println!("{}", serde_json::Value::Array(j));
            } else {
                for (u, v, o) in rows {
                    let vals: Vec<String> = o.iter().map(f64::to_string).collect();
                    println!("{u} {v} {}", vals.join(" "));
                }
            }
        }
        LrCmd::Refine {
            file,
            strategy,
            elements,
            output,
        } => {
            let (mut s, georef) = load_georef(&file)?;
            let strategy = match strategy.as_str() {
                "full-span" => Strategy::FullSpan,
                "min-span" => Strategy::MinSpan,
                "structured" => Strategy::Structured,
                _ => return Err(LrCliError::Strategy { got: strategy }),
            };
            let ids: Result<Vec<usize>, _> = elements
                .split(',')
                .map(|x| x.trim().parse::<usize>())
                .collect();
            let ids = ids.map_err(|_| LrCliError::Elements {
                text: elements.clone(),
            })?;
            s.refine_elements(
                &ids,
                &RefineOptions {
                    strategy,
                    ..Default::default()
                },
            )?;
            write_surface(&s, &georef, &output)?;
        }
        LrCmd::Dunes {
            elements,
            order,
            output,
        } => {
            let s = samples::dune_surface(elements, order).map_err(LrCliError::Dunes)?;
            write_surface(&s, &Georef::default(), &output)?;
        }
        LrCmd::FromDem {
            dem,
            knot_spacing,
            refine,
            order,
            output,
        } => {
            let grid = Dem::read_geotiff(&dem)?;
            let s = samples::dem_surface(&grid, knot_spacing, refine, order)
                .map_err(|source| LrCliError::FromDem { path: dem, source })?;
            write_surface(&s, &Georef::default(), &output)?;
        }
        LrCmd::DemPoints { dem, every, output } => {
            let grid = Dem::read_geotiff(&dem)?;
            let every = every.max(1);
            let mut text =
                String::from("# x y z: cell centres in metres from the DEM's lower-left corner\n");
            for row in (0..grid.height()).step_by(every) {
                for col in (0..grid.width()).step_by(every) {
                    let Some(z) = grid.value(col, row).filter(|z| z.is_finite()) else {
                        continue;
                    };
                    let [x, y] = grid.local_cell_centre(col, row);
                    text.push_str(&format!("{x} {y} {z}\n"));
                }
            }
            crate::atomic_file::write(&output, text.as_bytes()).map_err(|source| {
                LrCliError::Io {
                    path: output.clone(),
                    source,
                }
            })?;
        }
        LrCmd::Bezier {
            file,
            element,
            format,
        } => {
            let s = load(&file)?;
            let m = s.bezier_extraction(element)?;
            let c = s.bezier_coefficients(element)?;
            if format == "json" {
                println!(
                    "{}",
                    serde_json::json!({"element": element, "rect": s.elements()[element].rect, "support": s.elements()[element].support, "extraction": m, "coefficients": c})
                );
            } else {
                for row in &m {
                    let r: Vec<String> = row.iter().map(f64::to_string).collect();
                    println!("{}", r.join(" "));
                }
                let cs: Vec<String> = c.iter().map(f64::to_string).collect();
                println!("coefficients {}", cs.join(" "));
            }
        }
    }
    Ok(ExitCode::SUCCESS)
}

#[cfg(test)]
mod tests {
    use super::parse_uv;

    #[test]
    fn uv_is_two_finite_numbers_and_nothing_else() {
        assert_eq!(parse_uv("0.5, 0.25"), Some([0.5, 0.25]));
        for bad in [
            "0.5,abc,0.3",
            "0.5",
            "0.5,0.3,0.1",
            "0.5,nan",
            "0.5,",
            "a,b",
        ] {
            assert_eq!(parse_uv(bad), None, "{bad}");
        }
    }
}
