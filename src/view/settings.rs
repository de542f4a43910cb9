//! The settings a viewer's page may change: the scene-file keys that change the picture
//! and no others. A page sends `set=LAYER.KEY=VALUE` with VALUE a TOML value; a key not
//! listed here is refused, so a page cannot point a scene at another file. The value is
//! then read by the layer's own parser, whose errors name the key and what it accepts.

use serde::Serialize;
use serde_json::{Value, json};

use crate::color::ColorMap;
use crate::glyph::GlyphParams;
use crate::surface::SurfaceParams;
use crate::surface::points::PointsSettings;

/// The layers of a scene, in drawing order.
pub const LAYERS: [&str; 3] = ["surface", "points", "glyphs"];

/// How the page edits a setting.
#[derive(Clone, Debug, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Kind {
    /// A number at least `min` (above it where `above`).
    Number {
        /// The lower bound.
        min: f64,
        /// Whether the bound itself is refused.
        above: bool,
    },
    /// One of these strings.
    Choice {
        /// The values.
        options: Vec<&'static str>,
    },
    /// A list of some of these strings.
    Flags {
        /// The values.
        options: Vec<&'static str>,
    },
    /// `"auto"` or `[min, max]`.
    Range,
    /// `"length"` or a field channel's name, sent as `{ channel = NAME }`.
    ColorSource,
}

/// One setting.
#[derive(Clone, Debug, Serialize)]
pub struct Setting {
    /// Its table.
    pub layer: &'static str,
    /// Its key.
    pub key: &'static str,
    /// How it is edited.
    #[serde(flatten)]
    pub kind: Kind,
    /// What an unset key means, as JSON.
    pub default: Value,
}

fn maps() -> Vec<&'static str> {
    ColorMap::all().iter().map(|m| m.name()).collect()
}

/// Every setting a page may change.
#[must_use]
pub fn all() -> Vec<Setting> {
    let s = SurfaceParams::default();
    let p = PointsSettings::default();
    let g = GlyphParams::default();
    let number = |min: f64, above: bool| Kind::Number { min, above };
    let setting = |layer, key, kind, default| Setting {
        layer,
        key,
        kind,
        default,
    };
    vec![
        setting(
            "surface",
            "tolerance_px",
            number(0.0, true),
            json!(s.tolerance_px),
        ),
        setting(
            "surface",
            "color_by",
            Kind::Choice {
                options: vec!["height", "slope"],
            },
            json!("height"),
        ),
        setting(
            "surface",
            "color_map",
            Kind::Choice { options: maps() },
            json!(s.color_map.name()),
        ),
        setting("surface", "range", Kind::Range, json!("auto")),
        setting(
            "surface",
            "overlay",
            Kind::Flags {
                options: vec!["elements", "patches", "triangles"],
            },
            json!([]),
        ),
        setting(
            "points",
            "threshold",
            number(0.0, false),
            json!(p.threshold),
        ),
        setting("points", "size_px", number(1.0, false), json!(p.size_px)),
        setting(
            "points",
            "color_map",
            Kind::Choice { options: maps() },
            json!(p.color_map.name()),
        ),
        setting(
            "glyphs",
            "spacing_mode",
            Kind::Choice {
                options: vec!["default", "power_of_two", "whole_fraction"],
            },
            json!("default"),
        ),
        setting(
            "glyphs",
            "goal_spacing",
            number(0.0, true),
            json!(g.goal_spacing),
        ),
        setting(
            "glyphs",
            "lod_factor",
            number(0.0, true),
            json!(g.lod_factor),
        ),
        setting("glyphs", "color_source", Kind::ColorSource, json!("length")),
        setting(
            "glyphs",
            "color_map",
            Kind::Choice { options: maps() },
            json!(g.color_map.name()),
        ),
        setting("glyphs", "range", Kind::Range, json!("auto")),
    ]
}

/// Whether a page may set `layer.key`.
#[must_use]
pub fn allowed(layer: &str, key: &str) -> bool {
    all().iter().any(|s| s.layer == layer && s.key == key)
}

/// The keys measured in pixels, with their defaults: a preview at 1/f of the size
/// divides them by f, so that it places the same glyphs and draws points as large as the
/// full frame does. The surface's tolerance is left as it is: a preview is meant to be
/// coarser.
#[must_use]
pub fn pixel_keys() -> [(&'static str, &'static str, f64, f64); 4] {
    let g = GlyphParams::default();
    let p = PointsSettings::default();
    [
        ("glyphs", "goal_spacing", f64::from(g.goal_spacing), 0.0),
        ("glyphs", "lod_factor", f64::from(g.lod_factor), 0.0),
        ("glyphs", "point_below", f64::from(g.point_below), 0.0),
        ("points", "size_px", f64::from(p.size_px), 1.0),
    ]
}

/// The current value of every setting in a scene's tables, as JSON: what the file says,
/// or the default.
#[must_use]
pub fn values(table: &toml::Table) -> Value {
    let mut out = serde_json::Map::new();
    for s in all() {
        let Some(layer) = table.get(s.layer).and_then(toml::Value::as_table) else {
            continue;
        };
        let v = layer
            .get(s.key)
            .and_then(|v| serde_json::to_value(v).ok())
            .unwrap_or(s.default);
        out.insert(format!("{}.{}", s.layer, s.key), v);
    }
    Value::Object(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn file_keys_are_not_settings() {
        for (layer, key) in [
            ("surface", "lr"),
            ("surface", "tiles"),
            ("points", "file"),
            ("glyphs", "field"),
            ("image", "width"),
        ] {
            assert!(!allowed(layer, key), "{layer}.{key}");
        }
        assert!(allowed("surface", "tolerance_px"));
        assert!(allowed("glyphs", "goal_spacing"));
    }

    #[test]
    fn values_are_the_file_s_or_the_default() {
        let t: toml::Table = "[surface]\nlr = \"a.lr\"\ntolerance_px = 2\n[glyphs]\nfield = 1"
            .parse()
            .unwrap();
        let v = values(&t);
        assert_eq!(v["surface.tolerance_px"], json!(2));
        assert_eq!(v["surface.color_map"], json!("viridis"));
        assert_eq!(v["glyphs.goal_spacing"], json!(40.0));
        assert!(v.get("points.threshold").is_none(), "no [points] table");
    }
}
