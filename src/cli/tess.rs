//! `dunetess tess`: one patch through the primitive generator (the oracle, or the GL
//! implementation with `--gpu`), and `dunetess tess check`, the oracle against GL.

use std::process::ExitCode;

use clap::{Args, Subcommand, ValueEnum};
use serde_json::{Value, json};

use super::CliError;
use super::levels::{self, LevelList};
use crate::gpu::{GlContext, TessCapture};
use crate::tess::cases::{self, difference};
use crate::tess::{Domain, Mode, Order, Spacing, TessParams, tessellate};

pub const EXAMPLES: &str = "Examples:
  dunetess tess --domain quads --spacing fractional_odd --order ccw --outer 2.5,3.7,1.2,5 --inner 4.3,2.2
  dunetess tess --domain triangles --spacing equal --outer 3,3,3 --inner 4 --format json
  dunetess tess --domain isolines --spacing fractional_even --outer 3,5.5 --gpu
  dunetess tess check --cases 500 --seed 1";

#[derive(Debug, Args)]
pub struct TessArgs {
    #[command(subcommand)]
    command: Option<TessCommand>,
    /// quads, triangles or isolines.
    #[arg(long, default_value = "quads")]
    domain: Domain,
    /// equal, fractional_even or fractional_odd.
    #[arg(long, default_value = "equal")]
    spacing: Spacing,
    /// cw or ccw (GL's vertex order: winding of the emitted triangles in (u, v)).
    #[arg(long, default_value = "ccw")]
    order: Order,
    /// Emit points instead of triangles or lines.
    #[arg(long)]
    point_mode: bool,
    /// Outer levels, comma separated (4 for quads, 3 for triangles, 2 for isolines:
    /// line count, then segments per line). NaN, inf and negative values are legal.
    #[arg(long, allow_hyphen_values = true)]
    outer: Option<String>,
    /// Inner levels, comma separated (2 for quads, 1 for triangles, none for isolines).
    #[arg(long, allow_hyphen_values = true)]
    inner: Option<String>,
    /// d3d11 (bit-exact with Mesa's llvmpipe) or spec (exact i/n, rounded once).
    #[arg(long, default_value = "d3d11")]
    mode: Mode,
    /// Capture the GL implementation's primitive generator instead of the oracle.
    #[arg(long)]
    gpu: bool,
    #[arg(long, value_enum, default_value_t = Format::Text)]
    format: Format,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
enum Format {
    Text,
    Json,
}

#[derive(Debug, Subcommand)]
enum TessCommand {
    /// Run the edge cases and N random level sets, for every domain, spacing, order and
    /// point mode, through the oracle and the GL implementation; print the mismatches.
    #[command(after_help = "Example:\n  dunetess tess check --cases 500 --seed 1")]
    Check(CheckArgs),
}

#[derive(Debug, Args)]
struct CheckArgs {
    /// Random level sets on top of the hand-picked edge cases.
    #[arg(long, default_value_t = 500)]
    cases: usize,
    /// Seed of the random level sets.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Print at most this many mismatches.
    #[arg(long, default_value_t = 20)]
    show: usize,
}

pub fn run(args: TessArgs) -> Result<ExitCode, CliError> {
    if let Some(TessCommand::Check(check)) = &args.command {
        return run_check(check);
    }
    let outer = levels::parse::<4>(LevelList::Outer, args.outer.as_deref(), args.domain)?;
    let inner = levels::parse::<2>(LevelList::Inner, args.inner.as_deref(), args.domain)?;
    let params = TessParams {
        domain: args.domain,
        spacing: args.spacing,
        order: args.order,
        point_mode: args.point_mode,
        outer,
        inner,
    };
    let (primitives, renderer) = if args.gpu {
        let ctx = GlContext::new()?;
        let mut cap = TessCapture::new(&ctx)?;
        (cap.capture(&params)?, Some(ctx.renderer().to_string()))
    } else {
        (tessellate(&params, args.mode).primitives(), None)
    };
    let text = match args.format {
        Format::Json => {
            let doc = to_json(&params, args.mode, &primitives, renderer.as_deref());
            serde_json::to_string(&doc).expect("JSON of plain values") + "\n"
        }
        Format::Text => text(&params, args.mode, &primitives, renderer.as_deref()),
    };
    super::print_out(&text)
}

/// An f32 as JSON, in its shortest decimal form (`0.33332825`, not the f64 expansion),
/// which reads back to the same f32; a string for the values JSON has no number for.
fn f32_json(x: f32) -> Value {
    if x.is_finite() {
        json!(
            x.to_string()
                .parse::<f64>()
                .expect("Display of a finite f32 parses")
        )
    } else {
        json!(x.to_string())
    }
}

fn to_json(p: &TessParams, mode: Mode, prims: &[Vec<[f32; 3]>], renderer: Option<&str>) -> Value {
    let mut doc = json!({
        "domain": p.domain.to_string(),
        "spacing": p.spacing.to_string(),
        "order": p.order.to_string(),
        "point_mode": p.point_mode,
        "outer": p.outer.iter().map(|&x| f32_json(x)).collect::<Vec<_>>(),
        "inner": p.inner.iter().map(|&x| f32_json(x)).collect::<Vec<_>>(),
        "mode": if renderer.is_some() { "gpu".to_string() } else { mode.to_string() },
        "primitives": prims.iter().map(|prim| {
            prim.iter().map(|c| c.map(f32_json).to_vec()).collect::<Vec<_>>()
        }).collect::<Vec<_>>(),
        "primitive_bits": prims.iter().map(|prim| {
            prim.iter().map(|c| c.map(|x| format!("{:08x}", x.to_bits()))).collect::<Vec<_>>()
        }).collect::<Vec<_>>(),
    });
    if let Some(r) = renderer {
        doc["renderer"] = json!(r);
    }
    doc
}

fn text(p: &TessParams, mode: Mode, prims: &[Vec<[f32; 3]>], renderer: Option<&str>) -> String {
    use std::fmt::Write;
    let source = match renderer {
        Some(r) => format!("GL implementation: {r}"),
        None => format!("oracle, mode {mode}"),
    };
    let mut out = format!("{} ({source})\n", cases::describe(p));
    let _ = writeln!(out, "{} {:?} primitive(s)", prims.len(), p.primitive_kind());
    for (i, prim) in prims.iter().enumerate() {
        let verts: Vec<String> = prim
            .iter()
            .map(|c| format!("({}, {}, {})", c[0], c[1], c[2]))
            .collect();
        let _ = writeln!(out, "{i:5}: {}", verts.join(" "));
    }
    out
}

fn run_check(args: &CheckArgs) -> Result<ExitCode, CliError> {
    let ctx = GlContext::new()?;
    let mut cap = TessCapture::new(&ctx)?;
    let mut levels = cases::edge_cases();
    let edge = levels.len();
    levels.extend(cases::random_cases(args.cases, args.seed));
    let all = cases::sweep(&levels);
    eprintln!(
        "checking {} patches ({} edge-case and {} random level sets x 36 configurations) on {}",
        all.len(),
        edge,
        args.cases,
        ctx.renderer()
    );
    let mut mismatches = 0usize;
    for p in &all {
        let expected = tessellate(p, Mode::D3d11).primitives();
        let actual = cap.capture(p)?;
        if let Some(d) = difference(&expected, &actual) {
            mismatches += 1;
            if mismatches <= args.show {
                println!("MISMATCH {}: {d}", cases::describe(p));
            }
        }
    }
    println!(
        "{} of {} patches differ between the d3d11 oracle and {}",
        mismatches,
        all.len(),
        ctx.renderer()
    );
    Ok(if mismatches == 0 {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    })
}
