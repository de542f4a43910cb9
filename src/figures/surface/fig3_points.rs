//! Fig. 3: the survey's points against the surface fitted to them (paper section 3.2):
//! the lidar surface alone, with every point, and with only the points farther from it
//! than a threshold, which is how a user finds where the fit misses the data. The points
//! are the DEM's own cell centres, every 8th each way (`golden/surfaces/lidar-points.xyz`,
//! written by `dunetess lr dem-points`), coloured by their error on a diverging map.

use std::path::Path;

use tiny_skia::Pixmap;

use super::{FIG2_TOLERANCE_PX, fig2, panel};
use crate::figures::CanvasSize;
use crate::layers::Layers;
use crate::render;
use crate::surface::points::{PointsSettings, PointsView, prepare_cloud};
use crate::terrain::xyz::parse_xyz;

/// The DEM's cell centres the surface approximates, every 8th cell each way.
const LIDAR_POINTS: &str = include_str!("../../../golden/surfaces/lidar-points.xyz");

/// The threshold of the right picture, in metres.
pub const FIG3_THRESHOLD_M: f32 = 0.4;

/// Which picture of the three.
#[derive(Clone, Copy)]
enum Panel {
    Surface,
    AllPoints,
    Beyond,
}

fn render_panel(which: Panel) -> Result<Pixmap, CanvasSize> {
    let f = fig2();
    let layer = f.layer(FIG2_TOLERANCE_PX);
    let scene = &f.scene;
    let threshold = match which {
        Panel::Beyond => FIG3_THRESHOLD_M,
        _ => 0.0,
    };
    let table: toml::Table = toml::from_str(&format!(
        "file = \"lidar-points.xyz\"\nsize_px = 3\nthreshold = {threshold}\nrange = 1.0\n"
    ))
    .expect("the built-in points table parses");
    let path = Path::new("<surface figures: fig. 3>");
    let settings = PointsSettings::from_table(&table, path).expect("valid points settings");
    let cloud = parse_xyz(LIDAR_POINTS.as_bytes(), Path::new("lidar-points.xyz"))
        .expect("the embedded points read");
    let view = PointsView {
        view: scene.camera.view(),
        proj: scene.camera.projection(scene.aspect()),
        viewport: [scene.image.width, scene.image.height],
    };
    let points =
        prepare_cloud(&settings, &cloud, &f.surface, &view).expect("the points lie on the surface");
    let shown = (0..points.points.len())
        .filter(|&i| points.shown(i) == Some(true))
        .count();
    let fb = render::render(
        scene,
        Layers {
            surface: Some(&layer),
            points: match which {
                Panel::Surface => None,
                _ => Some(&points),
            },
            ..Layers::default()
        },
    )
    .framebuffer;
    let (title, sub) = match which {
        Panel::Surface => (
            "(a) the lr b-spline surface".to_string(),
            format!(
                "{} elements fitted to a 1 m lidar dem",
                f.buffers.num_elements()
            ),
        ),
        Panel::AllPoints => (
            "(b) with every survey point".to_string(),
            format!("{shown} points, colour: height - surface, -1 m to +1 m"),
        ),
        Panel::Beyond => (
            format!("(c) only points more than {FIG3_THRESHOLD_M} m off"),
            format!("{shown} of {} points", points.points.len()),
        ),
    };
    panel(&fb, &title, &sub)
}

pub(super) fn surface() -> Result<Pixmap, CanvasSize> {
    render_panel(Panel::Surface)
}

pub(super) fn all_points() -> Result<Pixmap, CanvasSize> {
    render_panel(Panel::AllPoints)
}

pub(super) fn beyond() -> Result<Pixmap, CanvasSize> {
    render_panel(Panel::Beyond)
}
