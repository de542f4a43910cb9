//! Fig. 10: the paper's future work for glyphs (section 5). The dune field's certainty
//! (its correlation channel) shown by opacity and by saturation, and the seabed field's
//! glyphs standing on the seabed and tilted by the vertical change.

use tiny_skia::Pixmap;

use super::dune_field::{dunes_scene, parse_scene, render_scene};
use super::{COLORBAR_ROOM, MARGIN, TEXT, TEXT_LINE, canvas, colorbar, paste};
use crate::figures::CanvasSize;
use crate::figures::draw::{GREY, INK};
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
    let (w, h) = (opacity.image.width as f32, opacity.image.height as f32);
    let top = MARGIN + TEXT_LINE;
    let cw = MARGIN + 3.0 * (w + MARGIN + COLORBAR_ROOM);
    let ch = top + h + MARGIN + TEXT_LINE;
    let mut c = canvas(cw as u32, ch as u32)?;
    let panels = [
        (&opacity, "(a) opacity by correlation", "length"),
        (&saturation, "(b) saturation by correlation", "length"),
        (&seabed, "(c) standing on z, tilted by dz", "dz"),
    ];
    for (k, (scene, title, bar)) in panels.into_iter().enumerate() {
        let x = MARGIN + k as f32 * (w + MARGIN + COLORBAR_ROOM);
        let (fb, layer) = render_scene(scene);
        paste(&mut c, &fb, x, top);
        c.outline(
            &[(x, top), (x + w, top), (x + w, top + h), (x, top + h)],
            GREY,
            1.0,
        );
        c.text(x, MARGIN, TEXT, title, INK);
        let u = &layer.uniforms;
        colorbar(
            &mut c,
            x + w + 10.0,
            top + TEXT_LINE,
            h - TEXT_LINE,
            u.color_map,
            u.range,
            bar,
        );
    }
    Ok(c.pixmap)
}
