//! Fig. 10: the paper's future work for glyphs (section 5). The dune field's certainty
//! (its correlation channel) shown by opacity and by saturation, and the seabed field's
//! glyphs standing on the seabed and tilted by the vertical change.

use tiny_skia::Pixmap;

use super::dune_field::{dunes_scene, parse_scene};
use super::panels_with_colorbars;
use crate::figures::CanvasSize;
use crate::scene::Scene;

/// The seabed field seen from low across the migration, tilted glyphs standing at the
/// crests' height, coloured by the height change.
const SEABED_SCENE: &str = r#"
[image]
width = 420
height = 315

[camera]
eye = [40.0, -70.0, 30.0]
target = [0.0, 0.0, -4.0]
near = 1.0
far = 400.0

[glyphs]
field = { analytic = "seabed", size = [96, 96], rect = [-48.0, -48.0, 48.0, 48.0] }
spacing_mode = "power_of_two"
goal_spacing = 22.0
length_scale = 2.5
lod_factor = 3.0
dz = "dz"
z = "z"
color_source = { channel = "dz" }
color_map = "coolwarm"
range = [-0.8, 0.8]
"#;

/// The dunes scene with the correlation channel driving `mode`.
fn with_certainty(mode: &str) -> Scene {
    let mut s = dunes_scene();
    if let Some(g) = s.glyphs.as_mut() {
        let u = toml::Table::from_iter([
            ("channel".to_string(), "correlation".into()),
            ("mode".to_string(), mode.into()),
            (
                "range".to_string(),
                toml::Value::Array(vec![0.2.into(), 1.0.into()]),
            ),
        ]);
        g.insert("uncertainty".into(), u.into());
    }
    s
}

/// Fig. 10: (a) opacity and (b) saturation by correlation over the dune field, coloured
/// by length; (c) the seabed field standing and tilted, coloured by dz.
pub(super) fn render() -> Result<Pixmap, CanvasSize> {
    let opacity = with_certainty("opacity");
    let saturation = with_certainty("saturation");
    let seabed = parse_scene(SEABED_SCENE, "<glyph figures: seabed>");
    panels_with_colorbars(&[
        (&opacity, "(a) opacity by correlation", "length"),
        (&saturation, "(b) saturation by correlation", "length"),
        (&seabed, "(c) standing on z, tilted by dz", "dz"),
    ])
}
