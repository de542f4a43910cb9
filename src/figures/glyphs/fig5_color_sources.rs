//! Fig. 5: the colour sources, the same glyphs coloured by their length and by another
//! channel of the field.

use tiny_skia::Pixmap;

use super::dune_field::dunes_scene;
use super::panels_with_colorbars;
use crate::figures::CanvasSize;

/// Fig. 5: the same glyphs coloured by their length and by the field's correlation
/// channel, each with its colour bar.
pub(super) fn render() -> Result<Pixmap, CanvasSize> {
    let by_length = dunes_scene();
    let mut by_channel = dunes_scene();
    if let Some(g) = by_channel.glyphs.as_mut() {
        let channel = toml::Table::from_iter([("channel".to_string(), "correlation".into())]);
        g.insert("color_source".into(), channel.into());
        g.insert("color_map".into(), "plasma".into());
    }
    panels_with_colorbars(&[
        (&by_length, "(a) colour by length", "length"),
        (&by_channel, "(b) colour by correlation", "correlation"),
    ])
}
