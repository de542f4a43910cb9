//! Fig. 2, right: the triangles the program emits at an exaggerated tolerance, a
//! wireframe over the surface they draw. Each patch's triangles come from the real
//! stages ([`crate::surface::mesh::tessellate`] with the edge pass's levels); two patches
//! take the same level on the edge they share, so their vertices there coincide and
//! the mesh is watertight, with no T-junction.

use std::collections::BTreeSet;

use tiny_skia::Pixmap;

use super::{FIG2_COARSE_TOLERANCE_PX, Overlay, fig2, panel};
use crate::figures::CanvasSize;
use crate::surface::mesh::{PatchMesh, tessellate};
use crate::surface::{PatchGrid, edge_pass};

/// The wireframe colour: dark enough to read on every grey.
const WIRE_DARK: [f32; 4] = [0.05, 0.05, 0.1, 1.0];

/// Slack of the depth test, in pixel footprints: the lines lie on the drawn triangles
/// themselves, so only rounding separates them.
const SLACK_PX: f64 = 1.0;

pub(super) fn render() -> Result<Pixmap, CanvasSize> {
    let f = fig2();
    let layer = f.layer(FIG2_COARSE_TOLERANCE_PX);
    let mut fb = f.render(&layer);
    let overlay = Overlay::of_layer(&layer);
    let levels = edge_pass::run(&layer.grid.edges, &layer.uniforms);
    let meshes = tessellate(&layer, &levels);
    let mut triangles = 0usize;
    for m in &meshes {
        triangles += m.triangles.len();
        let w: Vec<_> = m.clip.iter().map(|&c| overlay.clip(c)).collect();
        // Each edge of the patch once, in a fixed order.
        let mut edges = BTreeSet::new();
        for t in &m.triangles {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                edges.insert((a.min(b), a.max(b)));
            }
        }
        for (a, b) in edges {
            if let (Some(pa), Some(pb)) = (w[a as usize], w[b as usize]) {
                overlay.polyline(&mut fb, &[pa, pb], WIRE_DARK, SLACK_PX);
            }
        }
    }
    let title = format!(
        "(c) the triangles at a tolerance of {} px",
        FIG2_COARSE_TOLERANCE_PX
    );
    let open = open_sides(&meshes, layer.grid.n);
    let sub = if open == 0 {
        format!(
            "{triangles} triangles in {} patches, no t-junction",
            meshes.len()
        )
    } else {
        format!("{triangles} triangles, {open} shared sides whose vertices differ")
    };
    panel(&fb, &title, &sub)
}

/// The sides shared by two drawn patches on which the two do not have the same vertices
/// (the parameters' bits): a T-junction, a crack, on each. The figure says how many, so
/// that its caption is checked every time it is drawn.
fn open_sides(meshes: &[PatchMesh], n: [u32; 2]) -> usize {
    let mut sides: std::collections::BTreeMap<u32, Vec<Vec<[u32; 2]>>> = Default::default();
    for m in meshes {
        let edges = PatchGrid::patch_edges(n, m.patch % n[0], m.patch / n[0]);
        for (side, &e) in edges.iter().enumerate() {
            let mut on: Vec<[u32; 2]> = m
                .coords
                .iter()
                .zip(&m.uv)
                .filter(|(c, _)| match side {
                    0 => c[0] == 0.0,
                    1 => c[1] == 0.0,
                    2 => c[0] == 1.0,
                    _ => c[1] == 1.0,
                })
                .map(|(_, uv)| uv.map(f32::to_bits))
                .collect();
            on.sort_unstable();
            sides.entry(e).or_default().push(on);
        }
    }
    sides
        .values()
        .filter(|v| v.len() == 2 && v[0] != v[1])
        .count()
}
