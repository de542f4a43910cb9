//! The LR surface program on the GPU path against the CPU twins, stage by stage, then
//! ids and images, on locally refined surfaces (biquadratic and bicubic, with T-joints)
//! seen from random cameras; and the crack-freedom of the GPU's tessellation where
//! patches meet.
//!
//! The tests need OpenGL; they skip loudly without it (see `gpu::context_or_skip`). The
//! table (`cargo test --release --test surface_gpu -- --nocapture`) reports the measured
//! agreement per view.

use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use dunetess::check::{self, surface_stages::compare_surface_stages};
use dunetess::compare::DiffStyle;
use dunetess::gpu::context_or_skip;
use dunetess::gpu::surface::{PATCHES_PER_DRAW, batches};
use dunetess::gpu::surface_stages::{SurfaceStages, capture_surface_stages};
use dunetess::layers;
use dunetess::lr::{LrSurface, RefineOptions};
use dunetess::scene::Scene;
use dunetess::surface::{SURFACE_IDS, SurfaceLayer};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

const VIEWS: usize = 24;
/// The parameter domain: world x and y of the height field.
const DOMAIN: [f64; 4] = [0.0, 40.0, 0.0, 30.0];

/// Asymmetric dune crests running across x, their line bent along y, on a gentle slope.
fn dune(x: f64, y: f64) -> f64 {
    let phase = 0.35 * x + 0.8 * (0.12 * y).sin();
    let crest = phase.sin() + 0.3 * (2.0 * phase).sin();
    1.6 * crest + 0.4 * (0.09 * x - 0.13 * y).cos() + 0.03 * y
}

/// An open knot vector of `cells` equal cells on `[a, b]` for `order`.
fn knots(order: usize, cells: usize, a: f64, b: f64) -> Vec<f64> {
    let mut k = vec![a; order];
    k.extend((1..cells).map(|i| a + (b - a) * i as f64 / cells as f64));
    k.extend(std::iter::repeat_n(b, order));
    k
}

/// A tensor-product surface of `order` interpolating [`dune`] at the Greville points
/// (close enough to the function for a picture), then refined on a few elements so
/// that its mesh has T-joints.
fn refined_surface(order: usize) -> LrSurface {
    let ku = knots(order, 8, DOMAIN[0], DOMAIN[1]);
    let kv = knots(order, 6, DOMAIN[2], DOMAIN[3]);
    let greville =
        |k: &[f64], i: usize| k[i + 1..i + order].iter().sum::<f64>() / (order - 1) as f64;
    let (nu, nv) = (ku.len() - order, kv.len() - order);
    let mut coefs = Vec::with_capacity(nu * nv);
    for j in 0..nv {
        for i in 0..nu {
            coefs.push(dune(greville(&ku, i), greville(&kv, j)));
        }
    }
    let mut s = LrSurface::from_tensor([order, order], &ku, &kv, &coefs, 1).unwrap();
    let opts = RefineOptions::default();
    s.refine_elements(&[9, 10, 20, 27], &opts).unwrap();
    // Once more inside the refined region: elements of three sizes meet.
    let small = s
        .elements()
        .iter()
        .position(|e| e.rect[1] - e.rect[0] < 40.0 / 8.0 - 1e-9)
        .unwrap();
    s.refine_elements(&[small], &opts).unwrap();
    s
}

/// A biquadratic surface with a crease (a double knot: C0) and a C1 line (a simple
/// knot among the uniform ones) in each direction, and ridges along the creases that
/// only the double knots let it follow: the patch grid must put a line on each crease.
fn creased_surface() -> LrSurface {
    let knots = |a: f64, b: f64, crease: f64| -> Vec<f64> {
        let mut k = knots(3, 8, a, b);
        k.extend([crease, crease]);
        k.sort_by(f64::total_cmp);
        k
    };
    let (ku, kv) = (
        knots(DOMAIN[0], DOMAIN[1], 22.5),
        knots(DOMAIN[2], DOMAIN[3], 13.0),
    );
    let greville = |k: &[f64], i: usize| (k[i + 1] + k[i + 2]) / 2.0;
    let (nu, nv) = (ku.len() - 3, kv.len() - 3);
    let mut coefs = Vec::with_capacity(nu * nv);
    for j in 0..nv {
        for i in 0..nu {
            let (x, y) = (greville(&ku, i), greville(&kv, j));
            coefs.push(dune(x, y) - 0.3 * (x - 22.5).abs() - 0.2 * (y - 13.0).abs());
        }
    }
    LrSurface::from_tensor([3, 3], &ku, &kv, &coefs, 1).unwrap()
}

/// The surfaces, written once per test run as `.lr` files into a directory of this
/// test's (once: the tests run in parallel and read them).
/// A name ending in `/` is a tile set: the biquadratic surface cut into 3 x 3 tiles off
/// its knots (as a tile's fit is cut back to its square), drawn as one surface.
fn surface_files() -> (PathBuf, [String; 4]) {
    static WRITTEN: OnceLock<(PathBuf, [String; 4])> = OnceLock::new();
    WRITTEN
        .get_or_init(|| {
            let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("surface_gpu");
            std::fs::create_dir_all(&dir).unwrap();
            let names = ["dune_o3.lr", "dune_o4.lr", "dune_c0.lr", "dune_tiles/"].map(String::from);
            let surfaces = [refined_surface(3), refined_surface(4), creased_surface()];
            for (s, name) in surfaces.iter().zip(&names) {
                std::fs::write(dir.join(name), dunetess::lr::io::write(s)).unwrap();
            }
            let tiles = dir.join(&names[3]);
            std::fs::create_dir_all(&tiles).unwrap();
            let whole = refined_surface(3);
            let (us, vs) = ([0.0, 13.7, 27.1, 40.0], [0.0, 11.3, 19.9, 30.0]);
            for j in 0..3 {
                for i in 0..3 {
                    let t = whole
                        .restricted([us[i], us[i + 1], vs[j], vs[j + 1]])
                        .unwrap();
                    let file = tiles.join(format!("{i}_{j}.lr"));
                    std::fs::write(file, dunetess::lr::io::write(&t)).unwrap();
                }
            }
            (dir, names)
        })
        .clone()
}

/// A random view of surface `lr` as a scene file in `dir`: perspective or orthographic,
/// high or grazing, far or close, some with the eye inside the surface's box.
fn random_scene(rng: &mut ChaCha8Rng, k: usize, dir: &Path, lr: &str) -> Scene {
    let target = [
        rng.random_range(5.0..35.0f32),
        rng.random_range(4.0..26.0f32),
        rng.random_range(-1.0..1.0f32),
    ];
    let kind = k % 4;
    // 0: overview; 1: grazing; 2: close; 3: the eye inside the box of the surface.
    let (elevation, distance): (f32, f32) = match kind {
        0 => (rng.random_range(25f32..80.0), rng.random_range(25.0..60.0)),
        1 => (rng.random_range(2f32..8.0), rng.random_range(15.0..45.0)),
        2 => (rng.random_range(10f32..60.0), rng.random_range(2.0..6.0)),
        _ => (rng.random_range(1f32..6.0), rng.random_range(4.0..12.0)),
    };
    let azimuth: f32 = rng.random_range(0.0..std::f32::consts::TAU);
    let e = elevation.to_radians();
    let eye = [
        target[0] + distance * e.cos() * azimuth.cos(),
        target[1] + distance * e.cos() * azimuth.sin(),
        target[2] + distance * e.sin(),
    ];
    let fmt = |v: [f32; 3]| format!("[{}, {}, {}]", v[0], v[1], v[2]);
    let orthographic = kind != 3 && rng.random_bool(0.3);
    let projection = if orthographic {
        format!(
            "projection = \"orthographic\"\nheight = {}",
            rng.random_range(6.0..40.0f32)
        )
    } else {
        format!(
            "fov_y = {}\nnear = {}",
            rng.random_range(30.0..75.0f32),
            rng.random_range(0.05..0.5f32)
        )
    };
    let color_by = if rng.random_bool(0.3) {
        "slope"
    } else {
        "height"
    };
    let maps = ["viridis", "magma", "cividis", "turbo"];
    let map = maps[rng.random_range(0..maps.len())];
    let patches = if rng.random_bool(0.3) {
        format!(
            "patches = [{}, {}]\n",
            rng.random_range(1..12u32),
            rng.random_range(1..12u32)
        )
    } else {
        String::new()
    };
    let key = if lr.ends_with('/') { "tiles" } else { "lr" };
    let text = format!(
        "[image]\nwidth = 200\nheight = 150\n\n\
         [camera]\neye = {}\ntarget = {}\n{projection}\n\n\
         [surface]\n{key} = \"{lr}\"\ntolerance_px = {}\ncolor_by = \"{color_by}\"\n\
         color_map = \"{map}\"\n{patches}",
        fmt(eye),
        fmt(target),
        rng.random_range(0.3..2.0f32),
    );
    Scene::parse(&text, &dir.join(format!("view{k}.toml")))
        .unwrap_or_else(|e| panic!("view {k}: {e}\n{text}"))
}

/// What the crack check found in one capture.
#[derive(Debug, Default)]
struct SharedEdges {
    /// Distinct parameters on interior grid lines met by two or more patches.
    shared: usize,
    /// Of them, those whose clip positions differ in any bit between patches.
    unequal: usize,
    /// Pairs of drawn neighbouring patches compared side by side.
    sides: usize,
    /// Of them, pairs whose vertices along the common side differ as sets.
    cracked: usize,
}

/// A parameter `(u, v)` as bits.
type Parameter = (u32, u32);

/// Groups the captured vertices on interior grid lines by their parameter's bits: every
/// patch that emits a vertex there must emit the same position bits, and two drawn
/// neighbours must emit the same vertices along the side they share.
fn shared_edges(layer: &SurfaceLayer, capture: &SurfaceStages) -> SharedEdges {
    let g = &layer.grid;
    let [nu, nv] = g.n;
    let col: HashMap<u32, u32> = (1..nu).map(|i| (g.gu[i as usize].to_bits(), i)).collect();
    let row: HashMap<u32, u32> = (1..nv).map(|j| (g.gv[j as usize].to_bits(), j)).collect();
    let mut at: HashMap<Parameter, Vec<(u32, [u32; 4])>> = HashMap::new();
    // (patch, side) -> parameters on that side: 0 left (u = gu[i]), 1 bottom, 2 right, 3 top.
    let mut sides: HashMap<(u32, u32), HashSet<Parameter>> = HashMap::new();
    for v in &capture.vertices {
        let key = (v.uv[0].to_bits(), v.uv[1].to_bits());
        let (i, j) = (v.patch % nu, v.patch / nu);
        let on_col = col.get(&key.0).copied();
        let on_row = row.get(&key.1).copied();
        if on_col.is_none() && on_row.is_none() {
            continue;
        }
        at.entry(key)
            .or_default()
            .push((v.patch, v.position.map(f32::to_bits)));
        if let Some(c) = on_col {
            if c == i {
                sides.entry((v.patch, 0)).or_default().insert(key);
            } else if c == i + 1 {
                sides.entry((v.patch, 2)).or_default().insert(key);
            }
        }
        if let Some(r) = on_row {
            if r == j {
                sides.entry((v.patch, 1)).or_default().insert(key);
            } else if r == j + 1 {
                sides.entry((v.patch, 3)).or_default().insert(key);
            }
        }
    }
    let mut out = SharedEdges::default();
    for list in at.values() {
        let patches: HashSet<u32> = list.iter().map(|x| x.0).collect();
        if patches.len() < 2 {
            continue;
        }
        out.shared += 1;
        out.unequal += usize::from(list.iter().any(|x| x.1 != list[0].1));
    }
    let drawn = |p: u32| capture.levels[p as usize][..4].iter().all(|&l| l > 0.0);
    for j in 0..nv {
        for i in 0..nu {
            let p = i + nu * j;
            for (q, side, other) in [(p + 1, 2, 0), (p + nu, 3, 1)] {
                let neighbour = if side == 2 { i + 1 < nu } else { j + 1 < nv };
                if !neighbour || !drawn(p) || !drawn(q) {
                    continue;
                }
                out.sides += 1;
                let a = sides.get(&(p, side));
                let b = sides.get(&(q, other));
                out.cracked += usize::from(a != b);
            }
        }
    }
    out
}

/// Every view: edge and patch levels bit for bit, every evaluation output bit for bit,
/// shared sides crack-free in the GPU's own capture, the same id on every pixel both
/// paths cover, and the pictures within the bounds stated below.
#[test]
fn random_views_agree_stage_by_stage() {
    let Some(ctx) = context_or_skip("surface_gpu::random_views_agree_stage_by_stage") else {
        return;
    };
    let (dir, names) = surface_files();
    let mut rng = ChaCha8Rng::seed_from_u64(17);
    let mut failures = Vec::new();
    let mut rows = Vec::new();
    let (mut all_vertices, mut all_exact, mut max_ulps) = (0usize, 0usize, 0u32);
    let (mut all_shared, mut all_sides) = (0usize, 0usize);
    for k in 0..VIEWS {
        let scene = random_scene(&mut rng, k, &dir, &names[k % names.len()]);
        let prepared = layers::prepare(&scene).unwrap();
        let layer = prepared.surface.as_ref().expect("every view has a surface");
        let capture = capture_surface_stages(&ctx, layer).expect("the capture runs");
        let s = compare_surface_stages(layer, &capture);
        let v = &s.vertices;
        if s.edges.mismatched != 0 || s.levels.mismatched != 0 || v.exact != v.vertices {
            failures.push(format!("view {k}:\n{s}"));
        }
        if v.stray != 0 {
            failures.push(format!("view {k}: {} stray vertices", v.stray));
        }
        all_vertices += v.vertices;
        all_exact += v.exact;
        max_ulps = max_ulps
            .max(v.position.max)
            .max(v.eye.max)
            .max(v.normal.max)
            .max(v.color.max)
            .max(v.parameter.max);
        let shared = shared_edges(layer, &capture);
        if shared.unequal != 0 || shared.cracked != 0 {
            failures.push(format!("view {k}: shared sides differ: {shared:?}"));
        }
        all_shared += shared.shared;
        all_sides += shared.sides;

        let outcome = check::run(&ctx, &scene, false).expect("both paths run");
        let ids = outcome.ids;
        let swapped = swapped_ids(&ctx, &scene);
        if swapped.unequal > SWAPPED_IDS_MAX || swapped.not_neighbours != 0 {
            failures.push(format!("view {k}: {ids}: {swapped:?}"));
        }
        // Coverage: the vertices are bit-exact and both rasterizers snap to the same
        // n.8 grid with the same fill rule, so only triangles the near plane cuts can
        // differ (the clipper's new vertices are computed in each path's own order).
        if ids.coverage_mismatched > COVERAGE_MISMATCH_MAX {
            failures.push(format!("view {k}: coverage: {ids}"));
        }
        let r = &outcome.comparison.report;
        let tolerant = r.tolerant.a_unmatched.max(r.tolerant.b_unmatched);
        let covered = ids.covered.max(1);
        let surface_exact = 1.0 - (r.exact.total - r.exact.matching) as f64 / covered as f64;
        if surface_exact < SURFACE_EXACT_MIN
            || tolerant > TOLERANT_MISMATCH_MAX
            || r.threshold.max_diff > MAX_CHANNEL_DIFF
        {
            failures.push(format!("view {k}: images: {r}"));
        }
        let out = dir.join(format!("view{k}.gpu.png"));
        dunetess::compare::write_png(&dir.join(format!("view{k}.cpu.png")), &outcome.cpu).unwrap();
        outcome
            .comparison
            .write_images(&out, &outcome.cpu, &outcome.gpu, DiffStyle::default())
            .unwrap();
        rows.push((
            k,
            layer.grid.n,
            batches(layer).len(),
            s.levels.culled,
            v.vertices,
            ids.covered,
            ids.coverage_mismatched,
            swapped.unequal,
            surface_exact,
            r.threshold.max_diff,
            tolerant,
        ));
    }
    eprintln!(
        "view  grid      batches  culled  vertices  covered  one-path  swapped  exact share of surface pixels  max diff  tolerant"
    );
    for (k, n, b, c, v, cov, one, sw, e, d, t) in &rows {
        eprintln!(
            "{k:>4}  {:>3}x{:<4} {b:>7} {c:>7} {v:>9} {cov:>8} {one:>9} {sw:>8} {:>30.4}% {d:>9} {t:>9}",
            n[0],
            n[1],
            100.0 * e
        );
    }
    eprintln!(
        "{VIEWS} views on {}: {all_vertices} vertices, {:.4}% bit-exact in every output, max {max_ulps} ULP",
        ctx.renderer(),
        100.0 * all_exact as f64 / all_vertices.max(1) as f64
    );
    assert!(all_vertices > 10_000, "{all_vertices} vertices in all");
    // The crack check saw shared vertices and neighbouring sides (none would make its
    // zero counts of differences mean nothing).
    assert!(
        all_shared > 1_000 && all_sides > 100,
        "the crack check compared {all_shared} shared parameters and {all_sides} sides"
    );
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// Pixels both paths cover with different ids, and how many of those show two patches
/// that are not grid neighbours (or something other than two patches).
#[derive(Debug, Default)]
struct Swapped {
    unequal: usize,
    not_neighbours: usize,
    /// The largest depth difference at those pixels.
    max_depth_diff: f32,
}

/// Renders `scene` on both paths and classifies the pixels both cover whose ids differ.
fn swapped_ids(ctx: &dunetess::gpu::GlContext, scene: &Scene) -> Swapped {
    let prepared = layers::prepare(scene).unwrap();
    let n = prepared.surface.as_ref().map_or(1, |l| l.grid.n[0]);
    let cpu = dunetess::render::render(scene, prepared.layers()).framebuffer;
    let gpu = dunetess::gpu::scene::render(ctx, scene, prepared.layers()).unwrap();
    let mut out = Swapped::default();
    for i in 0..cpu.ids().len() {
        let (a, b) = (cpu.ids()[i], gpu.ids()[i]);
        if a == b || a == 0 || b == 0 {
            continue;
        }
        out.unequal += 1;
        out.max_depth_diff = out
            .max_depth_diff
            .max((cpu.depth()[i] - gpu.depth()[i]).abs());
        let neighbours = a >= SURFACE_IDS && b >= SURFACE_IDS && {
            let (pa, pb) = (a - SURFACE_IDS, b - SURFACE_IDS);
            (pa % n).abs_diff(pb % n) <= 1 && (pa / n).abs_diff(pb / n) <= 1
        };
        out.not_neighbours += usize::from(!neighbours);
    }
    out
}

/// Pixels per view that both paths cover with neighbouring patches' ids swapped.
/// Measured 0 on 21 views and 1 on three of 24 (llvmpipe, Mesa 22.3.6, LLVM 15.0.6),
/// each within 6 px of the image's left side, on the side two patches share. The
/// vertices are bit-exact, but llvmpipe snaps `x - 0.5` to the sub-pixel grid
/// (lp_setup_tri.c, half-pixel centres) where the oracle snaps `x` and adds the half
/// pixel in fixed point; for a window coordinate within about half a pixel of 0 that
/// f32 subtraction rounds, a vertex can land one 1/256 px step away, and the shared
/// side passes on the other side of a pixel centre. The union of the two patches
/// covers the same pixels either way, and coverage is measured equal.
const SWAPPED_IDS_MAX: usize = 3;
/// Pixels per view that one path covers and the other does not.
const COVERAGE_MISMATCH_MAX: usize = 8;
/// The least share of covered pixels of exactly the same colour. With the geometry,
/// coverage and ids equal, only the fragment stage differs: llvmpipe interpolates the
/// varyings with its own (vectorised, fused) plane arithmetic, so a shading value lands
/// one 1/255 step away on some pixels. Measured 96.08% to 99.96% per view, the lowest
/// on views of a few hundred pixels (steep grazing slopes shade most steeply), every
/// difference 1/255 and none left by the position-tolerant comparison.
const SURFACE_EXACT_MIN: f64 = 0.95;
/// The largest difference of one colour channel, in 1/255 (measured 1).
const MAX_CHANNEL_DIFF: u8 = 2;
/// Pixels the position-tolerant comparison (threshold 1/255) may leave unmatched, per
/// view (measured 0).
const TOLERANT_MISMATCH_MAX: u64 = 4;

/// A view whose patches the GPU path draws in several batches: every batch's patches
/// carry their own ids (`gl_PrimitiveID` restarts per draw) and levels.
#[test]
fn ids_and_levels_hold_across_batched_draws() {
    let Some(ctx) = context_or_skip("surface_gpu::ids_and_levels_hold_across_batched_draws") else {
        return;
    };
    let (dir, names) = surface_files();
    let text = format!(
        "[image]\nwidth = 400\nheight = 300\n\n[camera]\neye = [20.0, -12.0, 22.0]\n\
         target = [20.0, 15.0, 0.0]\n\n[surface]\nlr = \"{}\"\ntolerance_px = 0.02\n",
        names[1]
    );
    let scene = Scene::parse(&text, &dir.join("batched.toml")).unwrap();
    let prepared = layers::prepare(&scene).unwrap();
    let layer = prepared.surface.as_ref().unwrap();
    let b = batches(layer);
    assert!(b.len() >= 3, "only {} batches", b.len());
    let outcome = check::run(&ctx, &scene, false).unwrap();
    let s = outcome.surface_stages.as_ref().unwrap();
    assert_eq!(s.edges.mismatched, 0, "{s}");
    assert_eq!(s.levels.mismatched, 0, "{s}");
    assert_eq!(s.vertices.stray, 0, "{s}");
    let swapped = swapped_ids(&ctx, &scene);
    assert!(
        swapped.unequal <= SWAPPED_IDS_MAX && swapped.not_neighbours == 0,
        "{}: {swapped:?}",
        outcome.ids
    );
    let gpu = dunetess::gpu::scene::render(&ctx, &scene, prepared.layers()).unwrap();
    let last = SURFACE_IDS + b.last().unwrap().start as u32;
    assert!(
        gpu.ids().iter().any(|&id| id >= last),
        "no id from the last batch on screen"
    );
}

/// A surface of 3,500 patches with few vertices each, so only the patch cap splits the
/// draws: llvmpipe numbers `gl_PrimitiveID` from 0 again every 4,096 patch vertices of
/// one draw, and without the cap the later patches took the levels and ids of earlier
/// ones. Every patch's levels and every vertex must be bit-exact, and the ids on screen
/// must reach the last batch.
#[test]
fn ids_and_levels_hold_for_thousands_of_patches() {
    let Some(ctx) = context_or_skip("surface_gpu::ids_and_levels_hold_for_thousands_of_patches")
    else {
        return;
    };
    let (dir, names) = surface_files();
    let text = format!(
        "[image]\nwidth = 400\nheight = 300\n\n[camera]\neye = [20.0, -6.0, 40.0]\n\
         target = [20.0, 15.0, 0.0]\n\n[surface]\nlr = \"{}\"\ntolerance_px = 4.0\n\
         patches = [70, 50]\n",
        names[0]
    );
    let scene = Scene::parse(&text, &dir.join("many-patches.toml")).unwrap();
    let prepared = layers::prepare(&scene).unwrap();
    let layer = prepared.surface.as_ref().unwrap();
    assert_eq!(layer.num_patches(), 3500);
    let b = batches(layer);
    assert!(b.len() >= 4, "{} batches", b.len());
    assert!(
        b.iter().all(|r| r.len() <= PATCHES_PER_DRAW),
        "a batch of more than {PATCHES_PER_DRAW} patches: {b:?}"
    );
    let capture = capture_surface_stages(&ctx, layer).expect("the capture runs");
    let s = compare_surface_stages(layer, &capture);
    assert_eq!(s.edges.mismatched, 0, "{s}");
    assert_eq!(s.levels.mismatched, 0, "{s}");
    assert_eq!(s.vertices.stray, 0, "{s}");
    assert_eq!(s.vertices.exact, s.vertices.vertices, "{s}");
    assert!(s.vertices.vertices > 3500, "{s}");
    let swapped = swapped_ids(&ctx, &scene);
    assert!(
        swapped.unequal <= SWAPPED_IDS_MAX && swapped.not_neighbours == 0,
        "{swapped:?}"
    );
    let gpu = dunetess::gpu::scene::render(&ctx, &scene, prepared.layers()).unwrap();
    let last = SURFACE_IDS + b.last().unwrap().start as u32;
    assert!(
        gpu.ids().iter().any(|&id| id >= last),
        "no id from the last batch on screen"
    );
}

/// The surface and the glyphs in one scene compose through one depth buffer on both
/// paths alike.
#[test]
fn surface_and_glyphs_compose_in_one_framebuffer() {
    let Some(ctx) = context_or_skip("surface_gpu::surface_and_glyphs_compose_in_one_framebuffer")
    else {
        return;
    };
    let (dir, names) = surface_files();
    let text = format!(
        "[image]\nwidth = 240\nheight = 180\n\n[camera]\neye = [20.0, -10.0, 25.0]\n\
         target = [20.0, 15.0, 0.0]\n\n[surface]\nlr = \"{}\"\n\n\
         [glyphs]\nfield = {{ analytic = \"vortex\", size = [32, 32], rect = [2.0, 2.0, 38.0, 28.0] }}\n\
         goal_spacing = 24.0\nglobal_scale = 3.0\n",
        names[0]
    );
    let scene = Scene::parse(&text, &dir.join("composed.toml")).unwrap();
    let outcome = check::run(&ctx, &scene, false).unwrap();
    let s = outcome.surface_stages.as_ref().unwrap();
    let g = outcome.stages.as_ref().unwrap();
    assert_eq!(s.levels.mismatched + g.levels.mismatched, 0, "{s}{g}");
    assert_eq!(s.vertices.exact, s.vertices.vertices, "{s}");
    // Where a glyph pierces the surface both are at the same depth, up to rounding, and
    // each path's depth interpolation decides which is in front: measured 5 such pixels
    // (llvmpipe, Mesa 22.3.6, LLVM 15.0.6), their depths within 6e-8 on the two paths.
    let swapped = swapped_ids(&ctx, &scene);
    assert!(
        swapped.unequal <= 12 && swapped.max_depth_diff < 1e-6,
        "{}: {swapped:?}",
        outcome.ids
    );
    let gpu = dunetess::gpu::scene::render(&ctx, &scene, layers::prepare(&scene).unwrap().layers())
        .unwrap();
    let surface = gpu.ids().iter().filter(|&&id| id >= SURFACE_IDS).count();
    let glyphs = gpu
        .ids()
        .iter()
        .filter(|&&id| id > 0 && id < SURFACE_IDS)
        .count();
    assert!(
        surface > 1000 && glyphs > 100,
        "{surface} surface and {glyphs} glyph pixels"
    );
}

/// A surface of dimension 3 (x, y, z as coefficients, here a tilted sheet that folds
/// over in x) through both paths: every stage bit for bit, as for height fields.
#[test]
fn a_space_surface_agrees_stage_by_stage() {
    let Some(ctx) = context_or_skip("surface_gpu::a_space_surface_agrees_stage_by_stage") else {
        return;
    };
    let p = 4;
    let k = knots(p, 6, 0.0, 1.0);
    let n = k.len() - p;
    let g = |i: usize| k[i + 1..i + p].iter().sum::<f64>() / (p - 1) as f64;
    let mut c = Vec::new();
    for j in 0..n {
        for i in 0..n {
            let (u, v) = (g(i), g(j));
            let a = std::f64::consts::PI * u;
            c.extend([10.0 * a.cos(), 20.0 * v, 10.0 * a.sin() + 3.0 * v * u]);
        }
    }
    let mut s = LrSurface::from_tensor([p, p], &k, &k, &c, 3).unwrap();
    s.refine_elements(&[3, 8, 20], &Default::default()).unwrap();
    let dir = std::env::temp_dir().join(format!("dunetess-space-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("sheet.lr"), dunetess::lr::io::write(&s)).unwrap();
    let text = "[image]\nwidth = 200\nheight = 150\n[camera]\neye = [25, -30, 25]\ntarget = [0, 10, 4]\nnear = 0.5\nfar = 200\n[surface]\nlr = \"sheet.lr\"\n";
    let scene = Scene::parse(text, &dir.join("scene.toml")).unwrap();
    let prepared = layers::prepare(&scene).unwrap();
    let layer = prepared.surface.as_ref().unwrap();
    let capture = capture_surface_stages(&ctx, layer).expect("the capture runs");
    let r = compare_surface_stages(layer, &capture);
    println!("{r}");
    assert_eq!(r.edges.mismatched, 0, "{r}");
    assert_eq!(r.levels.mismatched, 0, "{r}");
    assert!(r.vertices.vertices > 1000, "{r}");
    assert_eq!(r.vertices.exact, r.vertices.vertices, "{r}");
    let _ = std::fs::remove_dir_all(&dir);
}
