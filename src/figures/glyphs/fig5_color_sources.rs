//! Fig. 5: the colour sources, the same glyphs coloured by their length and by another
//! channel of the field.

use tiny_skia::Pixmap;

use super::dune_field::{dunes_scene, render_scene};
use super::{COLORBAR_ROOM, MARGIN, TEXT, TEXT_LINE, canvas, colorbar, paste};
use crate::figures::CanvasSize;
use crate::figures::draw::{GREY, INK};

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
    let (w, h) = (by_length.image.width as f32, by_length.image.height as f32);
    let top = MARGIN + TEXT_LINE;
    let cw = MARGIN + 2.0 * (w + MARGIN + COLORBAR_ROOM);
    let ch = top + h + MARGIN + TEXT_LINE;
    let mut c = canvas(cw as u32, ch as u32)?;
    let panels = [
        (&by_length, "(a) colour by length", "length"),
        (&by_channel, "(b) colour by correlation", "correlation"),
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
