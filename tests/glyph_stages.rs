//! The glyph program stage by stage: what GL's control and evaluation stages emit against
//! the CPU twins, on random views that no golden covers, and the stage comparison's own
//! sensitivity (it must see one flipped bit).
//!
//! The views test needs OpenGL; it skips loudly without it (see `gpu::context_or_skip`).
//! Its table (`cargo test --release --test glyph_stages -- --nocapture`) is the one
//! docs/glyphs.md reports.

use dunetess::check::{self, IdAgreement, compare_stages};
use dunetess::glyph::{self, GlyphLayer};
use dunetess::gpu::context_or_skip;
use dunetess::gpu::glyph::batches;
use dunetess::gpu::glyph_stages::capture_glyph_stages;
use dunetess::layers::Layers;
use dunetess::render;
use dunetess::scene::Scene;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

const VIEWS: usize = 48;

/// A random view as a scene file: camera (perspective or orthographic, high or grazing,
/// near or far, sometimes inside the field), field, spacing mode, LOD, colour.
fn random_scene(rng: &mut ChaCha8Rng, k: usize) -> Scene {
    let fields = ["uniform", "vortex", "dunes", "zero", "huge"];
    let field = fields[rng.random_range(0..fields.len())];
    let modes = ["default", "power_of_two", "whole_fraction"];
    let mode = modes[rng.random_range(0..modes.len())];
    let maps = ["viridis", "magma", "inferno", "plasma", "cividis", "turbo"];
    let map = maps[rng.random_range(0..maps.len())];
    let color = if field == "dunes" && rng.random_bool(0.5) {
        "{ channel = \"correlation\" }"
    } else {
        "\"length\""
    };
    let orthographic = rng.random_bool(0.25);
    let azimuth: f32 = rng.random_range(0.0..std::f32::consts::TAU);
    // Elevation from grazing (3 degrees) to straight down (almost: up must differ).
    let elevation: f32 = rng.random_range(3f32..85.0).to_radians();
    let distance: f32 = rng.random_range(3.0..30.0);
    let target = [
        rng.random_range(-6.0..6.0),
        rng.random_range(-6.0..6.0),
        0.0,
    ];
    let eye = [
        target[0] + distance * elevation.cos() * azimuth.cos(),
        target[1] + distance * elevation.cos() * azimuth.sin(),
        distance * elevation.sin(),
    ];
    let fmt = |v: [f32; 3]| format!("[{}, {}, {}]", v[0], v[1], v[2]);
    let projection = if orthographic {
        format!(
            "projection = \"orthographic\"\nheight = {}",
            rng.random_range(4.0..24.0f32)
        )
    } else {
        format!("fov_y = {}", rng.random_range(25.0..80.0f32))
    };
    let text = format!(
        "[image]\nwidth = 200\nheight = 150\n\n\
         [camera]\neye = {}\ntarget = {}\n{projection}\n\n\
         [glyphs]\nfield = {{ analytic = \"{field}\", size = [40, 40], rect = [-8.0, -8.0, 8.0, 8.0] }}\n\
         spacing_mode = \"{mode}\"\ngoal_spacing = {}\nlod_factor = {}\nlength_scale = {}\n\
         color_source = {color}\ncolor_map = \"{map}\"\n",
        fmt(eye),
        fmt(target),
        rng.random_range(12.0..48.0f32),
        rng.random_range(0.75..16.0f32),
        rng.random_range(0.5..2.0f32),
    );
    Scene::parse(&text, std::path::Path::new(&format!("<random view {k}>")))
        .unwrap_or_else(|e| panic!("view {k}: {e}\n{text}"))
}

#[test]
fn random_views_agree_stage_by_stage() {
    let Some(ctx) = context_or_skip("glyph_stages::random_views_agree_stage_by_stage") else {
        return;
    };
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    let mut rows = Vec::new();
    let mut failures = Vec::new();
    for k in 0..VIEWS {
        let scene = random_scene(&mut rng, k);
        let outcome = check::run(&ctx, &scene, false).expect("both paths run");
        let s = outcome.stages.expect("every view has a glyph layer");
        let r = &outcome.comparison.report;
        // Levels are bit for bit on every view, and nothing else may come back either:
        // llvmpipe runs the twins' arithmetic exactly (see docs/glyphs.md).
        if s.levels.mismatched != 0 || s.vertices.exact != s.vertices.vertices {
            failures.push(format!("view {k}:\n{s}"));
        }
        // With the geometry bit-exact, coverage agrees but for a pixel or two where
        // glyphs cross the near plane (the clipper's new vertices are computed in a
        // different f32 order). Which glyph is in front may differ where glyphs overlap
        // at equal depth (coincident neighbouring tails: z-fighting, decided by each
        // path's depth interpolation); that is measured here, not bounded.
        if outcome.ids.coverage_mismatched > 2 {
            failures.push(format!("view {k}: {}", outcome.ids));
        }
        // Those z-fighting pixels, and isolated shading differences, are all the
        // position-tolerant comparison may find: measured at most 336 of 30,000.
        if r.tolerant.a_unmatched.max(r.tolerant.b_unmatched) > 400 {
            failures.push(format!("view {k}: {}", r));
        }
        let covered = outcome.ids.covered.max(1);
        let glyph_exact = 1.0 - (r.exact.total - r.exact.matching) as f64 / covered as f64;
        rows.push((
            k,
            s.levels.patches,
            s.vertices.vertices,
            glyph_exact,
            r.tolerant.a_unmatched.max(r.tolerant.b_unmatched),
            outcome.ids.mismatched,
        ));
    }
    eprintln!(
        "view  patches  vertices  exact share of glyph pixels  tolerant mismatch  unequal ids"
    );
    for (k, p, v, e, t, i) in &rows {
        eprintln!("{k:>4} {p:>8} {v:>9} {:>27.4}% {t:>18} {i:>12}", 100.0 * e);
    }
    let shares: Vec<f64> = rows.iter().map(|r| r.3).collect();
    let worst_tolerant = rows.iter().map(|r| r.4).max().unwrap_or(0);
    let with_unequal_ids = rows.iter().filter(|r| r.5 > 0).count();
    eprintln!(
        "{VIEWS} views: exact share of glyph pixels {:.4}% to {:.4}%, tolerant mismatch at most {worst_tolerant} px, {with_unequal_ids} views with unequal ids",
        100.0 * shares.iter().cloned().fold(f64::INFINITY, f64::min),
        100.0 * shares.iter().cloned().fold(0.0, f64::max),
    );
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// A layer of enough glyphs at a fine LOD that the GPU path draws it in several batches.
fn batched_layer() -> (Scene, GlyphLayer) {
    let text = "[image]\nwidth = 320\nheight = 240\n\n[camera]\neye = [0.0, -9.0, 11.0]\n\n\
        [glyphs]\nfield = { analytic = \"vortex\", size = [48, 48], rect = [-8.0, -8.0, 8.0, 8.0] }\n\
        goal_spacing = 10.0\nlod_factor = 1.0\n";
    let scene = Scene::parse(text, std::path::Path::new("<batched>")).unwrap();
    let layer = glyph::prepare(&scene).unwrap().unwrap();
    (scene, layer)
}

#[test]
fn ids_and_levels_hold_across_batched_draws() {
    let Some(ctx) = context_or_skip("glyph_stages::ids_and_levels_hold_across_batched_draws")
    else {
        return;
    };
    let (scene, layer) = batched_layer();
    let b = batches(&layer);
    assert!(
        b.len() >= 3,
        "only {} batches for {} glyphs",
        b.len(),
        layer.instances.len()
    );
    let cpu = render::render(&scene, Layers::glyphs(Some(&layer)));
    let gpu = dunetess::gpu::scene::render(&ctx, &scene, Layers::glyphs(Some(&layer))).unwrap();
    // Every glyph's id, not just the first batch's: the instance index comes from an
    // attribute that honours the base instance.
    let ids = IdAgreement::of(cpu.framebuffer.ids(), gpu.ids());
    assert_eq!(ids.mismatched, 0, "{ids}");
    let drawn: std::collections::BTreeSet<u32> = gpu.ids().iter().copied().collect();
    let last_batch = b.last().unwrap().start as u32 + 1;
    assert!(
        drawn.iter().any(|&id| id > last_batch),
        "no id from the last batch on screen"
    );
    let s = compare_stages(&layer, &capture_glyph_stages(&ctx, &layer).unwrap());
    assert_eq!(s.levels.mismatched, 0, "{s}");
    assert_eq!(s.vertices.stray, 0, "{s}");
}

#[test]
fn the_stage_comparison_sees_one_flipped_bit() {
    // Built from the CPU twins alone (no GL): the capture the GPU should have produced.
    let (_, layer) = batched_layer();
    let patches = layer.instances.len() * 10;
    let levels: Vec<[f32; 6]> = (0..patches)
        .map(|p| check::stages::cpu_levels(&layer, p))
        .collect();
    let vertex = dunetess::gpu::glyph_stages::CapturedVertex {
        position: [0.0; 4],
        eye: [0.0; 3],
        normal: [0.0; 3],
        color_t: 0.0,
        certainty: 1.0,
        tess_coord: [0.25, 0.5],
        patch: 3,
    };
    let patch_vertices: Vec<_> = std::iter::repeat_n(vertex, 1).collect();
    let mut capture = dunetess::gpu::glyph_stages::StageCapture {
        levels,
        vertices: patch_vertices,
    };
    // Make the one vertex what the twin computes, then check a bit of it and of a level.
    let twin = {
        let s = compare_stages(&layer, &capture);
        assert_eq!(s.levels.mismatched, 0, "{s}");
        s
    };
    assert_eq!(twin.vertices.vertices, 1);
    let exact_position = expected_position(&layer, &capture.vertices[0]);
    capture.vertices[0].position = exact_position;
    let s = compare_stages(&layer, &capture);
    assert_eq!(s.vertices.position.max, 0, "{s}");
    capture.vertices[0].position[1] = f32::from_bits(exact_position[1].to_bits() + 1);
    capture.levels[17][2] = f32::from_bits(capture.levels[17][2].to_bits() ^ 1);
    let s = compare_stages(&layer, &capture);
    assert_eq!(s.vertices.position.max, 1, "{s}");
    assert_eq!(s.levels.mismatched, 1, "{s}");
    assert_eq!(s.levels.first.map(|f| f.0), Some(17), "{s}");
}

/// The clip position the CPU twin gives `v`'s patch at `v`'s tessellation coordinate.
fn expected_position(
    layer: &GlyphLayer,
    v: &dunetess::gpu::glyph_stages::CapturedVertex,
) -> [f32; 4] {
    use dunetess::glyph::geometry::CUBE;
    let instance = (v.patch / 10) as usize;
    let part = (v.patch % 10) as usize;
    let vs: Vec<_> = (0..4)
        .map(|k| {
            dunetess::glyph::vertex::vertex(
                glam::Vec3::from(CUBE[part * 4 + k]),
                &layer.instances[instance],
                &layer.uniforms,
                instance as u32,
            )
        })
        .collect();
    let patch = dunetess::glyph::control::control(&vs, part as u32, &layer.uniforms).patch;
    let [u, w] = v.tess_coord;
    dunetess::glyph::evaluate::evaluate(&vs, &patch, [u, w, 0.0], &layer.uniforms)
        .0
        .to_array()
}

#[test]
fn ulps_count_representable_steps() {
    use dunetess::check::stages::ulps;
    assert_eq!(ulps(1.0, 1.0), 0);
    assert_eq!(ulps(0.0, -0.0), 0);
    assert_eq!(ulps(1.0, f32::from_bits(1.0f32.to_bits() + 3)), 3);
    // Across zero: the smallest subnormals on either side are two steps apart.
    assert_eq!(ulps(f32::from_bits(1), -f32::from_bits(1)), 2);
    assert_eq!(ulps(f32::NAN, 1.0), u32::MAX);
}
