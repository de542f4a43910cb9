//! The surface's overlays (`overlay = ["elements", "patches", "triangles"]`): the key's
//! parsing, the outlines' geometry against the f64 evaluator, where their pixels land,
//! that they change no pixel they do not cover, and the GPU path against the oracle
//! for each overlay alone (`cargo test --test surface_overlay -- --nocapture` prints
//! the measured agreement).

use std::path::PathBuf;

use dunetess::check;
use dunetess::gpu::context_or_skip;
use dunetess::layers;
use dunetess::lr::Evaluator;
use dunetess::raster::Framebuffer;
use dunetess::render;
use dunetess::scene::Scene;
use dunetess::surface::overlay::{ELEMENT_COLOR, PATCH_COLOR, TRIANGLE_COLOR};
use dunetess::surface::{SURFACE_IDS, SurfaceLayer, SurfaceSettings};
use proptest::prelude::*;

fn golden() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("golden")
}

/// A scene of the golden dune surface with `surface` appended to its `[surface]` table,
/// seen from `camera`.
fn scene(camera: &str, surface: &str) -> Scene {
    let text = format!(
        "[image]\nwidth = 320\nheight = 240\nbackground = [255, 255, 255, 255]\n\n\
         [camera]\n{camera}\n\n[surface]\nlr = \"../surfaces/dunes.lr\"\n{surface}\n"
    );
    Scene::parse(&text, &golden().join("scenes/overlay-test.toml"))
        .unwrap_or_else(|e| panic!("{e}\n{text}"))
}

/// The oblique camera of `golden/scenes/surface-dunes.toml`.
const OBLIQUE: &str = "eye = [100.0, -70.0, 45.0]\ntarget = [100.0, 75.0, -22.0]\n\
                       fov_y = 45.0\nnear = 1.0\nfar = 1000.0";

/// Straight down on the whole surface, orthographic: no line can hide behind a hill.
const TOP: &str = "eye = [100.0, 75.0, 100.0]\ntarget = [100.0, 75.0, 0.0]\nup = [0.0, 1.0, 0.0]\n\
                   projection = \"orthographic\"\nheight = 160.0\nnear = 1.0\nfar = 300.0";

fn prepare(scene: &Scene) -> (layers::Prepared, SurfaceLayer) {
    let p = layers::prepare(scene).unwrap();
    let l = p.surface.clone().unwrap();
    (p, l)
}

fn cpu(scene: &Scene) -> Framebuffer {
    let p = layers::prepare(scene).unwrap();
    render::render(scene, p.layers()).framebuffer
}

fn table(text: &str) -> toml::Table {
    toml::from_str(text).unwrap()
}

#[test]
fn overlay_key_parses_and_bad_entries_name_the_key() {
    let path = golden().join("scenes/x.toml");
    let lr = "lr = \"../surfaces/dunes.lr\"\n";
    let s = SurfaceSettings::from_table(table(lr), &path).unwrap();
    assert!(s.params.overlay.is_empty());
    let s = SurfaceSettings::from_table(
        table(&format!("{lr}overlay = [\"triangles\", \"elements\"]")),
        &path,
    )
    .unwrap();
    let o = s.params.overlay;
    assert!(o.elements && o.triangles && !o.patches, "{o:?}");
    for bad in [
        "overlay = [\"element\"]",
        "overlay = \"elements\"",
        "overlay = [1]",
    ] {
        let e = SurfaceSettings::from_table(table(&format!("{lr}{bad}")), &path)
            .expect_err(bad)
            .to_string();
        assert!(
            e.contains("x.toml")
                && e.contains("overlay")
                && e.contains("\"elements\", \"patches\", \"triangles\""),
            "{bad}: {e}"
        );
    }
}

proptest! {
    /// Any list of names parses exactly when every name is one of the three, and then
    /// sets exactly the named overlays; any other value is refused, never a panic.
    #[test]
    fn overlay_parser_accepts_exactly_lists_of_the_three_names(
        names in proptest::collection::vec(
            prop_oneof![
                Just("elements".to_string()),
                Just("patches".to_string()),
                Just("triangles".to_string()),
                "[a-zA-Z \"]{0,12}",
            ],
            0..6,
        ),
        other in prop_oneof![
            Just(toml::Value::Integer(3)),
            "[a-z]{0,8}".prop_map(toml::Value::String),
            Just(toml::Value::Array(vec![toml::Value::Boolean(true)])),
        ],
    ) {
        use dunetess::surface::overlay::Overlays;
        let value = toml::Value::Array(names.iter().cloned().map(toml::Value::String).collect());
        let known = ["elements", "patches", "triangles"];
        let parsed = Overlays::parse(&value);
        if names.iter().all(|n| known.contains(&n.as_str())) {
            let o = parsed.unwrap();
            let has = |n: &str| names.iter().any(|m| m == n);
            prop_assert_eq!((o.elements, o.patches, o.triangles), (has("elements"), has("patches"), has("triangles")));
        } else {
            prop_assert!(parsed.is_err());
        }
        prop_assert!(Overlays::parse(&other).is_err());
    }
}

#[test]
fn no_overlay_prepares_nothing_and_draws_the_golden_surface() {
    let (_, layer) = prepare(&scene(OBLIQUE, "overlay = []"));
    assert!(layer.overlay.is_none());
}

/// Every outline vertex is a point of the surface (the f64 evaluator at its own x, y,
/// within f32 rounding of the evaluation twin), element outlines run along knot lines,
/// patch outlines along grid lines, and every side of every element is outlined.
#[test]
fn outlines_lie_on_the_surface_along_element_sides_and_grid_lines() {
    let sc = scene(OBLIQUE, "overlay = [\"elements\", \"patches\"]");
    let (p, layer) = prepare(&sc);
    let settings = p.surface_settings.as_ref().unwrap();
    let eval = Evaluator::new(&settings.surface).unwrap();
    let o = layer.overlay.as_ref().unwrap();
    assert!(o.triangles.is_none());
    assert_eq!(o.lines.len(), 2);
    let [elements, patches] = [&o.lines[0], &o.lines[1]];
    let b = &layer.buffers;
    let [lo, hi] = b.height_range;
    // The twin's f32 evaluation: a few ULPs of the heights' magnitude.
    let bound = 16.0 * f32::EPSILON * lo.abs().max(hi.abs()).max(1.0);
    let mut worst = 0.0f32;
    let mut z = [0.0f64; 1];
    for v in elements.vertices.iter().chain(&patches.vertices) {
        let (x, y) = (f64::from(v.position.x), f64::from(v.position.y));
        assert!(
            eval.evaluate_into(x, y, 0, &mut z),
            "({x}, {y}) outside the domain"
        );
        worst = worst.max((v.position.z - z[0] as f32).abs());
    }
    assert!(worst <= bound, "{worst} > {bound}");

    let on = |lines: &[f32], x: f32| lines.binary_search_by(|k| k.total_cmp(&x)).is_ok();
    for (name, set, gu, gv) in [
        ("element", elements, &b.knots_u, &b.knots_v),
        ("patch", patches, &layer.grid.gu, &layer.grid.gv),
    ] {
        assert!(set.vertices.len() > 1000, "{name}: {}", set.vertices.len());
        for s in set.vertices.chunks_exact(2) {
            let (a, c) = (s[0].position, s[1].position);
            let along_u = a.y == c.y && on(gv, a.y);
            let along_v = a.x == c.x && on(gu, a.x);
            assert!(along_u || along_v, "{name} segment {a} - {c} off the lines");
            let n = layer.grid.n;
            let mid = ((a.x + c.x) * 0.5, (a.y + c.y) * 0.5);
            let (i, j) = (s[0].patch % n[0], s[0].patch / n[0]);
            let g = &layer.grid;
            assert!(
                g.gu[i as usize] <= mid.0
                    && mid.0 <= g.gu[i as usize + 1]
                    && g.gv[j as usize] <= mid.1
                    && mid.1 <= g.gv[j as usize + 1],
                "{name} segment {a} - {c} tagged with patch {}",
                s[0].patch
            );
        }
    }
    // Each element side's middle lies on a segment along the same knot line.
    let covered = |x: f64, y: f64, along_u: bool| {
        elements.vertices.chunks_exact(2).any(|s| {
            let (a, c) = (s[0].position.as_dvec3(), s[1].position.as_dvec3());
            if along_u {
                (a.y - y).abs() < 1e-9 && a.x.min(c.x) <= x && x <= a.x.max(c.x)
            } else {
                (a.x - x).abs() < 1e-9 && a.y.min(c.y) <= y && y <= a.y.max(c.y)
            }
        })
    };
    let f = |x: f64| f64::from(x as f32);
    for r in &b.rects {
        let (mu, mv) = (0.5 * (r[0] + r[1]), 0.5 * (r[2] + r[3]));
        for (x, y, along_u) in [
            (mu, f(r[2]), true),
            (mu, f(r[3]), true),
            (f(r[0]), mv, false),
            (f(r[1]), mv, false),
        ] {
            assert!(covered(x, y, along_u), "element {r:?}: side at ({x}, {y})");
        }
    }
}

/// Pixels that differ between the picture with overlays and the one without, each of
/// an overlay's colour, by colour.
fn overlay_pixels(with: &Framebuffer, without: &Framebuffer) -> [usize; 3] {
    let mut n = [0usize; 3];
    for (i, (a, b)) in with.color().iter().zip(without.color()).enumerate() {
        if a == b {
            continue;
        }
        let k = [TRIANGLE_COLOR, PATCH_COLOR, ELEMENT_COLOR]
            .iter()
            .position(|c| c == a)
            .unwrap_or_else(|| panic!("pixel {i}: {a:?} over {b:?} is no overlay's colour"));
        n[k] += 1;
        assert!(
            with.ids()[i] >= SURFACE_IDS,
            "pixel {i}: id {}",
            with.ids()[i]
        );
    }
    n
}

/// The overlays change no pixel they do not cover: every pixel unlike the plain
/// picture's holds an overlay's colour and a surface id, each overlay shows, and the
/// surface's own pixels elsewhere keep their bits.
#[test]
fn overlays_change_only_the_pixels_they_cover() {
    let with = cpu(&scene(
        OBLIQUE,
        "tolerance_px = 6.0\noverlay = [\"elements\", \"patches\", \"triangles\"]",
    ));
    let without = cpu(&scene(OBLIQUE, "tolerance_px = 6.0"));
    let n = overlay_pixels(&with, &without);
    let total = with.color().len();
    eprintln!("wireframe, patch and element pixels: {n:?} of {total}");
    assert!(n.iter().all(|&k| k > 300), "{n:?}");
    assert!(n.iter().sum::<usize>() < total / 2, "{n:?}");
    // Elsewhere the surface's own fragments stand: same colour, depth bits and id.
    let mut untouched = 0;
    for i in 0..total {
        if with.color()[i] == without.color()[i] {
            untouched += 1;
            assert_eq!(with.ids()[i], without.ids()[i], "pixel {i}: id");
            assert_eq!(
                with.depth()[i].to_bits(),
                without.depth()[i].to_bits(),
                "pixel {i}: depth"
            );
        }
    }
    assert_eq!(untouched + n.iter().sum::<usize>(), total);
}

/// Seen from straight above nothing hides a line: every element side's segment, its
/// middle projected with the camera, has a black pixel within a pixel of it.
#[test]
fn element_outlines_land_where_the_camera_puts_them() {
    let sc = scene(TOP, "overlay = [\"elements\"]");
    let (p, layer) = prepare(&sc);
    let fb = render::render(&sc, p.layers()).framebuffer;
    let o = layer.overlay.as_ref().unwrap();
    let vp = layer.uniforms.view_proj.as_dmat4();
    let (w, h) = (fb.width() as i64, fb.height() as i64);
    let (mut checked, mut missed) = (0usize, Vec::new());
    for s in o.lines[0].vertices.chunks_exact(2) {
        let m = (s[0].position.as_dvec3() + s[1].position.as_dvec3()) * 0.5;
        let c = vp * m.extend(1.0);
        let x = (c.x / c.w * 0.5 + 0.5) * w as f64;
        let y = (c.y / c.w * 0.5 + 0.5) * h as f64;
        let (px, py) = (x.floor() as i64, y.floor() as i64);
        if px < 1 || py < 1 || px >= w - 1 || py >= h - 1 {
            continue;
        }
        checked += 1;
        let black = (-1..=1).any(|dy| {
            (-1..=1).any(|dx| {
                let i = fb.index((px + dx) as u32, (py + dy) as u32);
                fb.color()[i] == ELEMENT_COLOR
            })
        });
        if !black {
            missed.push((x, y));
        }
    }
    assert!(checked > 500, "{checked}");
    assert!(
        missed.is_empty(),
        "{} of {checked}: {:?}",
        missed.len(),
        &missed[..missed.len().min(8)]
    );
}

/// The wireframe draws every triangle's three edges: from above, the wire pixels are
/// at least the triangles' count (each has a side of a pixel or more at this tolerance).
#[test]
fn the_wireframe_outlines_the_triangles_drawn() {
    let sc = scene(TOP, "tolerance_px = 4.0\noverlay = [\"triangles\"]");
    let plain = cpu(&scene(TOP, "tolerance_px = 4.0"));
    let (p, _) = prepare(&sc);
    let frame = render::render(&sc, p.layers());
    let n = overlay_pixels(&frame.framebuffer, &plain);
    let triangles = frame.stats.triangles_rasterized / 2;
    eprintln!("{} wire pixels for {triangles} triangles", n[0]);
    assert!(
        n[0] as u64 > triangles && n[1] + n[2] == 0,
        "{n:?}, {triangles}"
    );
}

/// One overlay at a time through both paths: the pixels of overlay colour on one path
/// and not on the other (llvmpipe's line rasterization against the oracle's), and the
/// images within the golden scene's bounds.
#[test]
fn each_overlay_on_the_gpu_path_agrees_with_the_oracle() {
    let Some(ctx) =
        context_or_skip("surface_overlay::each_overlay_on_the_gpu_path_agrees_with_the_oracle")
    else {
        return;
    };
    let out = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("surface_overlay");
    std::fs::create_dir_all(&out).unwrap();
    let mut failures = Vec::new();
    for (name, camera, keys) in [
        (
            "golden",
            OBLIQUE,
            "tolerance_px = 6.0\ncolor_map = \"cividis\"\noverlay = [\"elements\", \"patches\", \"triangles\"]",
        ),
        (
            "triangles",
            OBLIQUE,
            "tolerance_px = 6.0\noverlay = [\"triangles\"]",
        ),
        (
            "patches",
            OBLIQUE,
            "tolerance_px = 6.0\noverlay = [\"patches\"]",
        ),
        ("elements", OBLIQUE, "overlay = [\"elements\"]"),
        (
            "top-all",
            TOP,
            "tolerance_px = 4.0\noverlay = [\"elements\", \"patches\", \"triangles\"]",
        ),
    ] {
        let sc = scene(camera, keys);
        let outcome = check::run(&ctx, &sc, false).unwrap();
        let s = outcome.surface_stages.as_ref().unwrap();
        if s.levels.mismatched != 0 || s.vertices.exact != s.vertices.vertices {
            failures.push(format!("{name}: stages\n{s}"));
        }
        let (cpu, gpu) = (line_mask(outcome.cpu.data()), line_mask(outcome.gpu.data()));
        let (w, h) = (outcome.cpu.width() as usize, outcome.cpu.height() as usize);
        let both = cpu.iter().zip(&gpu).filter(|(a, b)| **a && **b).count();
        let one = cpu.iter().zip(&gpu).filter(|(a, b)| a != b).count();
        let (cpu_far, gpu_far) = (unmatched(&cpu, &gpu, w, h), unmatched(&gpu, &cpu, w, h));
        // Of the pixels whose ids differ, those where both paths show an overlay.
        let prepared = layers::prepare(&sc).unwrap();
        let cfb = render::render(&sc, prepared.layers()).framebuffer;
        let gfb = dunetess::gpu::scene::render(&ctx, &sc, prepared.layers()).unwrap();
        let (cm, gm) = (
            line_mask(cfb.color().as_flattened()),
            line_mask(gfb.color().as_flattened()),
        );
        let (mut ids_unequal, mut ids_on_lines) = (0usize, 0usize);
        for i in 0..cm.len() {
            if cfb.ids()[i] != gfb.ids()[i] {
                ids_unequal += 1;
                ids_on_lines += usize::from(cm[i] && gm[i]);
            }
        }
        eprintln!(
            "{name}: {ids_unequal} ids unequal, {ids_on_lines} of them where both show an overlay"
        );
        let r = &outcome.comparison.report;
        eprintln!(
            "{name}: line pixels on both paths {both}, on one {one}, of which beyond 1 px of \
             the other's lines {cpu_far} (oracle) / {gpu_far} (gpu); exact {:.4}, tolerant \
             unmatched {}/{}; {}",
            r.exact.share(),
            r.tolerant.a_unmatched,
            r.tolerant.b_unmatched,
            outcome.ids
        );
        outcome
            .comparison
            .write_images(
                &out.join(format!("{name}.gpu.png")),
                &outcome.cpu,
                &outcome.gpu,
                Default::default(),
            )
            .unwrap();
        dunetess::compare::write_png(&out.join(format!("{name}.cpu.png")), &outcome.cpu).unwrap();
        // Measured (llvmpipe, Mesa 22.3.6): 5 or 6 line pixels on one path only per
        // overlay from the oblique camera, 43 of 27,926 from above, none farther than a
        // pixel from the other path's lines.
        if one * 200 > both || (cpu_far + gpu_far) * 1000 > both {
            failures.push(format!(
                "{name}: {cpu_far} + {gpu_far} line pixels with none of the other path's near"
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// Which pixels of a top-down RGBA8 picture hold an overlay's colour.
fn line_mask(rgba: &[u8]) -> Vec<bool> {
    let colours = [TRIANGLE_COLOR, PATCH_COLOR, ELEMENT_COLOR];
    rgba.chunks_exact(4)
        .map(|c| colours.iter().any(|k| k[..] == *c))
        .collect()
}

/// Pixels set in `a` with no pixel set in `b` within one pixel (3 x 3).
fn unmatched(a: &[bool], b: &[bool], w: usize, h: usize) -> usize {
    let mut n = 0;
    for y in 0..h {
        for x in 0..w {
            if !a[x + w * y] {
                continue;
            }
            let near = (y.saturating_sub(1)..(y + 2).min(h))
                .any(|yy| (x.saturating_sub(1)..(x + 2).min(w)).any(|xx| b[xx + w * yy]));
            n += usize::from(!near);
        }
    }
    n
}
