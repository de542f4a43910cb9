//! `dunetess pick`: what the oracle drew at one pixel, read from its id buffer (paper
//! Fig. 3: inspecting the survey's points against the surface). A point of the
//! `[points]` layer is reported with its position and error; a surface pixel with the
//! surface's parameter, element and height there (from the pixel's depth, unprojected);
//! a glyph with its instance; the background as nothing.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Args, ValueEnum};
use glam::{DMat4, DVec4};
use serde_json::json;

use super::render::load;
use super::{CliError, print_out};
use crate::layers::Prepared;
use crate::render;
use crate::scene::Scene;
use crate::surface::SURFACE_IDS;
use crate::surface::points::POINT_ID_BASE;

/// How the answer is printed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum PickFormat {
    /// One line of text.
    Text,
    /// A JSON object.
    Json,
}

#[derive(Debug, Args)]
pub struct PickArgs {
    /// The scene file (TOML).
    pub scene: PathBuf,
    /// The pixel `X,Y`: column from the left, row from the top, as in the PNG.
    #[arg(long, value_name = "X,Y")]
    pub px: String,
    /// Text or JSON.
    #[arg(long, value_enum, default_value_t = PickFormat::Text)]
    pub format: PickFormat,
}

/// Why a pick could not be answered.
#[derive(Debug, thiserror::Error)]
pub enum PickError {
    /// `--px` is not two whole numbers.
    #[error("--px {0:?}: expected X,Y, two whole numbers of pixels")]
    Syntax(String),
    /// `--px` is outside the image.
    #[error("--px {x},{y}: outside the {width}x{height} image")]
    Outside {
        /// Column.
        x: u32,
        /// Row from the top.
        y: u32,
        /// Image width.
        width: u32,
        /// Image height.
        height: u32,
    },
}

fn parse_px(s: &str) -> Result<(u32, u32), PickError> {
    let bad = || PickError::Syntax(s.to_string());
    let (a, b) = s.split_once(',').ok_or_else(bad)?;
    Ok((
        a.trim().parse().map_err(|_| bad())?,
        b.trim().parse().map_err(|_| bad())?,
    ))
}

/// The answer for pixel `(x, y)` (y from the top) of the oracle's picture of `scene`.
pub fn pick(scene: &Scene, prepared: &Prepared, x: u32, y: u32) -> serde_json::Value {
    let frame = render::render(scene, prepared.layers());
    let fb = &frame.framebuffer;
    let row = fb.height() - 1 - y;
    let k = fb.index(x, row);
    let id = fb.ids()[k];
    if let Some(points) = &prepared.points
        && let Some(i) = points.point_of_id(id)
    {
        let p = &points.points[i];
        return json!({
            "pixel": [x, y],
            "what": "point",
            "index": points.source_index[i],
            "position": [p.position.x, p.position.y, p.position.z],
            "error": p.error,
        });
    }
    if id >= SURFACE_IDS
        && let (Some(layer), Some(settings)) = (&prepared.surface, &prepared.surface_settings)
    {
        // The pixel centre at its depth, back to world space in f64.
        let u = &layer.uniforms;
        let vp = DMat4::from_cols_array(&u.view_proj.to_cols_array().map(f64::from));
        let ndc = DVec4::new(
            2.0 * (x as f64 + 0.5) / fb.width() as f64 - 1.0,
            2.0 * (row as f64 + 0.5) / fb.height() as f64 - 1.0,
            2.0 * fb.depth()[k] as f64 - 1.0,
            1.0,
        );
        let w = vp.inverse() * ndc;
        let world = [w.x / w.w, w.y / w.w, w.z / w.w];
        let s = &settings.surface;
        let mut out = json!({
            "pixel": [x, y],
            "what": "surface",
            "patch": id - SURFACE_IDS,
            "position": world,
        });
        if s.dim() == 1 {
            let d = s.domain();
            let (pu, pv) = (world[0].clamp(d[0], d[1]), world[1].clamp(d[2], d[3]));
            out["uv"] = json!([pu, pv]);
            out["element"] = json!(s.element_at(pu, pv));
            if let Some((name, _)) = settings
                .tiles
                .iter()
                .find(|(_, d)| d[0] <= pu && pu <= d[1] && d[2] <= pv && pv <= d[3])
            {
                out["tile"] = json!(name);
            }
            out["height"] = json!(s.evaluate(pu, pv).ok().map(|v| v[0]));
        }
        return out;
    }
    if id > 0
        && id < POINT_ID_BASE
        && let Some(g) = &prepared.glyphs
        && let Some(inst) = g.instances.get(id as usize - 1)
    {
        return json!({
            "pixel": [x, y],
            "what": "glyph",
            "instance": id - 1,
            "center": [inst.center.x, inst.center.y],
            "height": inst.center.z,
            "vector": [inst.dir_and_scale.x, inst.dir_and_scale.y, inst.dir_and_scale.z],
            "color_value": inst.color_value,
            "certainty_value": g.uniforms.uncertainty.map(|_| inst.certainty_value),
        });
    }
    json!({ "pixel": [x, y], "what": "nothing" })
}

fn text(v: &serde_json::Value) -> String {
    let px = &v["pixel"];
    match v["what"].as_str() {
        Some("point") => format!(
            "{px}: point {} at {}, error {}\n",
            v["index"], v["position"], v["error"]
        ),
        Some("surface") => match v.get("uv") {
            Some(uv) => format!(
                "{px}: surface at (u, v) = {uv}, element {}, height {} (patch {}){}\n",
                v["element"],
                v["height"],
                v["patch"],
                v.get("tile")
                    .map_or(String::new(), |t| format!(", tile {t}"))
            ),
            None => format!(
                "{px}: surface at {} (patch {})\n",
                v["position"], v["patch"]
            ),
        },
        Some("glyph") => format!(
            "{px}: glyph {} at {}, height {}, vector x length scale {}, colour value {}\n",
            v["instance"], v["center"], v["height"], v["vector"], v["color_value"]
        ),
        _ => format!("{px}: nothing\n"),
    }
}

pub fn run(args: PickArgs) -> Result<ExitCode, CliError> {
    let (x, y) = parse_px(&args.px)?;
    let (scene, prepared) = load(&args.scene)?;
    let (width, height) = (scene.image.width, scene.image.height);
    if x >= width || y >= height {
        return Err(PickError::Outside {
            x,
            y,
            width,
            height,
        }
        .into());
    }
    let v = pick(&scene, &prepared, x, y);
    match args.format {
        PickFormat::Json => print_out(&format!("{v}\n")),
        PickFormat::Text => print_out(&text(&v)),
    }
}
