//! Fig. 2, left: the surface consists of LR elements of different sizes, outlined in
//! black. Each element's four sides are curves on the surface.

use tiny_skia::Pixmap;

use super::{FIG2_TOLERANCE_PX, Overlay, fig2, outline_step, panel};
use crate::figures::CanvasSize;

/// The outline colour.
const BLACK: [f32; 4] = [0.0, 0.0, 0.0, 1.0];

/// Slack of the depth test, in pixel footprints (see [`Overlay`]).
const SLACK_PX: f64 = 4.0;

pub(super) fn render() -> Result<Pixmap, CanvasSize> {
    let f = fig2();
    let layer = f.layer(FIG2_TOLERANCE_PX);
    let mut fb = f.render(&layer);
    let eval = f.evaluator();
    let overlay = Overlay::of_layer(&layer);
    let step = outline_step(f.buffers.domain);
    // A side shared by two elements is drawn twice, opaque and unblended: the same
    // pixels either way.
    for &[u0, u1, v0, v1] in &f.buffers.rects {
        for (a, b) in [
            ([u0, v0], [u1, v0]),
            ([u1, v0], [u1, v1]),
            ([u1, v1], [u0, v1]),
            ([u0, v1], [u0, v0]),
        ] {
            let pts = overlay.curve(&eval, a, b, step);
            overlay.polyline(&mut fb, &pts, BLACK, SLACK_PX);
        }
    }
    let title = "(a) the elements of the lr b-spline surface";
    let sub = format!(
        "{} elements, lidar dem 400 x 400 m",
        f.buffers.num_elements()
    );
    panel(&fb, title, &sub)
}
