//! Fig. 2, centre: the elements are drawn through render patches, outlined in green: the
//! patch grid of this view ([`crate::surface::PatchGrid`]'s lines), which does not follow
//! the elements. Each grid line is a curve on the surface.

use tiny_skia::Pixmap;

use super::{FIG2_TOLERANCE_PX, Overlay, fig2, outline_step, panel};
use crate::figures::CanvasSize;

/// The outline colour, the paper's green.
const GREEN: [f32; 4] = [0.0, 0.6, 0.1, 1.0];

/// Slack of the depth test, in pixel footprints (see [`Overlay`]).
const SLACK_PX: f64 = 4.0;

pub(super) fn render() -> Result<Pixmap, CanvasSize> {
    let f = fig2();
    let layer = f.layer(FIG2_TOLERANCE_PX);
    let mut fb = f.render(&layer);
    let eval = f.evaluator();
    let overlay = Overlay::of_layer(&layer);
    let step = outline_step(f.buffers.domain);
    let g = &layer.grid;
    let (gu, gv) = (&g.gu, &g.gv);
    let (v0, v1) = (f64::from(gv[0]), f64::from(gv[gv.len() - 1]));
    let (u0, u1) = (f64::from(gu[0]), f64::from(gu[gu.len() - 1]));
    for &u in gu {
        let pts = overlay.curve(&eval, [f64::from(u), v0], [f64::from(u), v1], step);
        overlay.polyline(&mut fb, &pts, GREEN, SLACK_PX);
    }
    for &v in gv {
        let pts = overlay.curve(&eval, [u0, f64::from(v)], [u1, f64::from(v)], step);
        overlay.polyline(&mut fb, &pts, GREEN, SLACK_PX);
    }
    let title = "(b) the render patches of this view";
    let sub = format!(
        "{} x {} patches, tolerance {} px",
        g.n[0], g.n[1], FIG2_TOLERANCE_PX
    );
    panel(&fb, title, &sub)
}
