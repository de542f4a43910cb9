//! The points layer: its settings, the errors against known surfaces, the threshold,
//! and the CPU oracle against the GPU path over random cameras.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use dunetess::color::ColorMap;
use dunetess::gpu::context_or_skip;
use dunetess::gpu::glyph::GpuImage;
use dunetess::gpu::points::render_points;
use dunetess::lr::LrSurface;
use dunetess::pipeline::draw;
use dunetess::raster::Framebuffer;
use dunetess::scene::Scene;
use dunetess::surface::points::{
    POINT_ID_BASE, PointsError, PointsLayer, PointsLayerError, PointsRange, PointsSettings,
    PointsView, prepare, prepare_cloud, prepare_scene,
};
use dunetess::terrain::PointCloud;
use glam::{Mat4, Vec3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

const BACKGROUND: [u8; 4] = [20, 24, 32, 255];

/// A fresh directory for one test's files.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("dunetess-points-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// z = x²/10 + y/2 on [0, 10]², exactly: a biquadratic Bezier patch whose Bernstein
/// coefficients are those of x²/10 ([0, 0, 10] in x) plus those of y/2 ([0, 2.5, 5] in
/// y), the basis being a partition of unity.
fn quadratic() -> LrSurface {
    let k = [0.0, 0.0, 0.0, 10.0, 10.0, 10.0];
    let ax = [0.0, 0.0, 10.0];
    let by = [0.0, 2.5, 5.0];
    let coefs: Vec<f64> = (0..3)
        .flat_map(|j| (0..3).map(move |i| ax[i] + by[j]))
        .collect();
    LrSurface::from_tensor([3, 3], &k, &k, &coefs, 1).unwrap()
}

fn height(x: f64, y: f64) -> f64 {
    x * x / 10.0 + y / 2.0
}

/// The plane z = 1 + x/4 - y/8 over `[x0, x1] x [y0, y1]`, bilinear.
fn plane(x0: f64, x1: f64, y0: f64, y1: f64) -> LrSurface {
    let f = |x: f64, y: f64| 1.0 + x / 4.0 - y / 8.0;
    let coefs = [f(x0, y0), f(x1, y0), f(x0, y1), f(x1, y1)];
    LrSurface::from_tensor([2, 2], &[x0, x0, x1, x1], &[y0, y0, y1, y1], &coefs, 1).unwrap()
}

fn top_view(w: u32, h: u32) -> PointsView {
    PointsView {
        view: Mat4::look_at_rh(Vec3::new(5.0, 5.0, 30.0), Vec3::new(5.0, 5.0, 0.0), Vec3::Y),
        proj: Mat4::orthographic_rh_gl(-5.5, 5.5, -5.5, 5.5, 1.0, 60.0),
        viewport: [w, h],
    }
}

fn settings(text: &str) -> Result<PointsSettings, PointsError> {
    let table: toml::Table = toml::from_str(text).unwrap();
    PointsSettings::from_table(&table, Path::new("scene.toml"))
}

#[test]
fn settings_defaults_and_errors_name_the_key() {
    let s = settings("file = \"p.laz\"").unwrap();
    assert_eq!(s.size_px, 3.0);
    assert_eq!(s.threshold, 0.0);
    assert_eq!(s.opacity, 1.0);
    assert_eq!(s.range, PointsRange::Auto);
    assert_eq!(s.color_map, ColorMap::Coolwarm);
    assert_eq!(s.origin, [0.0; 3]);
    assert_eq!(s.classes, None);

    let e = settings("file = \"p.laz\"\nsize = 3").unwrap_err();
    assert!(matches!(e, PointsError::Settings { .. }));
    let msg = e.to_string();
    assert!(msg.starts_with("scene.toml: points: "), "{msg}");
    assert!(msg.contains("unknown field `size`"), "{msg}");

    let e = settings("size_px = 3").unwrap_err();
    assert_eq!(
        e.to_string(),
        "scene.toml: points: missing 'file' (e.g. file = \"survey.laz\")"
    );
    for (text, key) in [
        ("size_px = 0.5", "size_px"),
        ("size_px = 65", "size_px"),
        ("threshold = -1", "threshold"),
        ("opacity = 1.5", "opacity"),
        ("origin = [0, nan, 0]", "origin"),
    ] {
        let e = settings(&format!("file = \"p\"\n{text}")).unwrap_err();
        assert!(matches!(e, PointsError::Value { .. }), "{text}: {e}");
        assert!(
            e.to_string().contains(&format!("points setting `{key}`")),
            "{e}"
        );
    }
    let e = settings("file = \"p\"\nrange = [2, 1]").unwrap_err();
    assert!(
        e.to_string()
            .contains("range [2, 1]: expected finite min <= max"),
        "{e}"
    );
    let e = settings("file = \"p\"\nrange = -0.5").unwrap_err();
    assert!(
        e.to_string().contains("expected a finite half-width"),
        "{e}"
    );
    let e = settings("file = \"p\"\ncolor_map = \"jet\"").unwrap_err();
    assert!(e.to_string().contains("jet"), "{e}");
    let e = settings("file = \"p\"\nclasses = [2, 300]").unwrap_err();
    assert!(matches!(e, PointsError::Settings { .. }), "{e}");
}

/// Points in UTM-sized file coordinates with known offsets from the quadratic surface,
/// placed in the surface's frame by `origin`; two lie outside its domain.
#[test]
fn errors_against_a_quadratic_surface_are_the_offsets() {
    let dir = scratch("quadratic");
    let origin = [500_000.0, 6_500_000.0, 100.0];
    let mut text = String::from("easting northing height\n");
    let mut expected = Vec::new();
    for i in 0..50 {
        let x = 0.2 * f64::from(i) + 0.05;
        let y = 9.9 - 0.19 * f64::from(i);
        let off = 0.01 * f64::from(i) - 0.25;
        expected.push(off);
        text += &format!(
            "{} {} {}\n",
            origin[0] + x,
            origin[1] + y,
            origin[2] + height(x, y) + off
        );
    }
    text += &format!("{} {} 0\n", origin[0] + 10.5, origin[1] + 5.0);
    text += &format!("{} {} 0\n", origin[0] + 5.0, origin[1] - 0.5);
    std::fs::write(dir.join("pts.xyz"), text).unwrap();
    let scene = dir.join("scene.toml");
    let table: toml::Table = toml::from_str(&format!(
        "file = \"pts.xyz\"\norigin = [{}, {}, {}]",
        origin[0], origin[1], origin[2]
    ))
    .unwrap();
    let layer = prepare(&table, &scene, &quadratic(), &top_view(64, 64)).unwrap();
    assert_eq!(layer.points.len(), 50);
    assert_eq!(layer.dropped, 2);
    assert_eq!(layer.source_index, (0..50).collect::<Vec<u32>>());
    let mut max = 0.0f32;
    for (p, off) in layer.points.iter().zip(&expected) {
        // f64 all the way; the coordinates' decimal forms and the f32 rounding of the
        // error bound the difference.
        assert!(
            (f64::from(p.error) - off).abs() < 1e-6,
            "{} vs {off}",
            p.error
        );
        max = max.max(p.error.abs());
    }
    assert_eq!(layer.uniforms.range.min, -max);
    assert_eq!(layer.uniforms.range.max, max);
    let p = layer.points[10].position;
    assert!((p - Vec3::new(2.05, 8.0, (height(2.05, 8.0) - 0.15) as f32)).length() < 1e-5);

    // The wrong frame: nothing in the domain, and the error says so.
    let table: toml::Table = toml::from_str("file = \"pts.xyz\"").unwrap();
    let e = prepare(&table, &scene, &quadratic(), &top_view(64, 64)).unwrap_err();
    assert!(
        matches!(
            e,
            PointsError::Layer {
                source: PointsLayerError::OutsideDomain { points: 52, .. },
                ..
            }
        ),
        "{e}"
    );
    assert!(
        e.to_string().contains("is `origin` the surface's frame?"),
        "{e}"
    );
    // A missing file names the scene and the file.
    let table: toml::Table = toml::from_str("file = \"nope.laz\"").unwrap();
    let e = prepare(&table, &scene, &quadratic(), &top_view(64, 64)).unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.contains("scene.toml: points: ") && msg.contains("nope.laz"),
        "{msg}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn errors_against_a_plane_and_the_given_ranges() {
    let surface = plane(0.0, 10.0, 0.0, 10.0);
    let pts: Vec<[f64; 3]> = (0..20)
        .map(|i| {
            let (x, y) = (0.5 * f64::from(i), 10.0 - 0.5 * f64::from(i));
            [
                x,
                y,
                1.0 + x / 4.0 - y / 8.0 + if i % 2 == 0 { 0.5 } else { -0.25 },
            ]
        })
        .collect();
    let cloud = PointCloud::from_absolute(&pts, None, None).unwrap();
    let mut s = PointsSettings {
        file: "unused".into(),
        ..PointsSettings::default()
    };
    let l = prepare_cloud(&s, &cloud, &surface, &top_view(32, 32)).unwrap();
    for (i, p) in l.points.iter().enumerate() {
        let want = if i % 2 == 0 { 0.5 } else { -0.25 };
        assert!((p.error - want).abs() < 1e-6, "{i}: {}", p.error);
    }
    assert!((l.uniforms.range.max - 0.5).abs() < 1e-6);
    s.range = PointsRange::Symmetric(2.0);
    let l = prepare_cloud(&s, &cloud, &surface, &top_view(32, 32)).unwrap();
    assert_eq!((l.uniforms.range.min, l.uniforms.range.max), (-2.0, 2.0));
    s.range = PointsRange::Fixed {
        min: -1.0,
        max: 3.0,
    };
    let l = prepare_cloud(&s, &cloud, &surface, &top_view(32, 32)).unwrap();
    assert_eq!((l.uniforms.range.min, l.uniforms.range.max), (-1.0, 3.0));
    let rgb = LrSurface::from_tensor(
        [2, 2],
        &[0.0, 0.0, 1.0, 1.0],
        &[0.0, 0.0, 1.0, 1.0],
        &[0.0; 12],
        3,
    )
    .unwrap();
    let e = prepare_cloud(&s, &cloud, &rgb, &top_view(32, 32)).unwrap_err();
    assert!(
        matches!(e, PointsLayerError::NotHeightField { dim: 3 }),
        "{e}"
    );
}

fn cpu(layer: &PointsLayer) -> Framebuffer {
    let [w, h] = layer.uniforms.viewport.map(|v| v as u32);
    let mut fb = Framebuffer::new(w, h, BACKGROUND).unwrap();
    let program = layer.program();
    draw(&mut fb, &layer.state(), &layer.draw(&program));
    fb
}

/// A 10 x 10 grid of points a pixel-safe distance apart seen from above, errors from
/// -0.9 to 1.08: the ids in the picture are exactly the points at or above the
/// threshold.
#[test]
fn threshold_keeps_exactly_the_points_at_or_above_it() {
    let surface = quadratic();
    let mut pts = Vec::new();
    for j in 0..10 {
        for i in 0..10 {
            let (x, y) = (0.5 + f64::from(i), 0.5 + f64::from(j));
            let off = 0.02 * f64::from(j * 10 + i) - 0.9;
            pts.push([x, y, height(x, y) + off]);
        }
    }
    let cloud = PointCloud::from_absolute(&pts, None, None).unwrap();
    for threshold in [0.0f32, 0.3, 0.5, 1.0, 2.0] {
        let s = PointsSettings {
            file: "unused".into(),
            threshold,
            ..PointsSettings::default()
        };
        let layer = prepare_cloud(&s, &cloud, &surface, &top_view(200, 200)).unwrap();
        let want: BTreeSet<usize> = (0..layer.points.len())
            .filter(|&i| layer.points[i].error.abs() >= threshold)
            .collect();
        for i in 0..layer.points.len() {
            assert_eq!(layer.shown(i), Some(want.contains(&i)));
        }
        let fb = cpu(&layer);
        let seen: BTreeSet<usize> = fb
            .ids()
            .iter()
            .filter(|&&id| id != 0)
            .map(|&id| layer.point_of_id(id).expect("a point id"))
            .collect();
        assert_eq!(seen, want, "threshold {threshold}");
        // Each point is a 3 x 3 square.
        let covered = fb.ids().iter().filter(|&&id| id != 0).count();
        assert_eq!(covered, 9 * want.len(), "threshold {threshold}");
        assert!(fb.ids().iter().all(|&id| id == 0 || id > POINT_ID_BASE));
    }
}

/// A random view of random points around the quadratic surface, as a scene file: the
/// scene's camera, image size and `[points]` table.
fn random_scene(rng: &mut ChaCha8Rng, dir: &Path, k: usize) -> Scene {
    let n = rng.random_range(200..3000);
    let origin = [1000.0, 2000.0, 50.0];
    let mut text = String::new();
    for _ in 0..n {
        let x: f64 = rng.random_range(-0.5..10.5);
        let y: f64 = rng.random_range(-0.5..10.5);
        let off: f64 = rng.random_range(-1.0..1.0);
        text += &format!(
            "{:.4},{:.4},{:.4}\n",
            origin[0] + x,
            origin[1] + y,
            origin[2] + height(x.clamp(0.0, 10.0), y.clamp(0.0, 10.0)) + off
        );
    }
    let file = format!("points-{k}.csv");
    std::fs::write(dir.join(&file), text).unwrap();
    let azimuth: f32 = rng.random_range(0.0..std::f32::consts::TAU);
    let elevation: f32 = rng.random_range(10f32..85.0).to_radians();
    let distance: f32 = rng.random_range(8.0..30.0);
    let target = [
        rng.random_range(3.0..7.0f32),
        rng.random_range(3.0..7.0f32),
        5.0,
    ];
    let eye = [
        target[0] + distance * elevation.cos() * azimuth.cos(),
        target[1] + distance * elevation.cos() * azimuth.sin(),
        target[2] + distance * elevation.sin(),
    ];
    let size = [1.0, 2.0, 3.0, 4.0, 5.0][rng.random_range(0..5)];
    let threshold = [0.0, 0.0, 0.25, 0.6][rng.random_range(0..4)];
    let maps = ["coolwarm", "viridis", "turbo"];
    let opacity = [1.0, 1.0, 0.5][rng.random_range(0..3)];
    let text = format!(
        "[image]\nwidth = 160\nheight = 120\n\n\
         [camera]\neye = [{}, {}, {}]\ntarget = [{}, {}, {}]\nfov_y = {}\n\n\
         [points]\nfile = \"{file}\"\norigin = [{}, {}, {}]\nsize_px = {size}\n\
         threshold = {threshold}\nopacity = {opacity}\ncolor_map = \"{}\"\n",
        eye[0],
        eye[1],
        eye[2],
        target[0],
        target[1],
        target[2],
        rng.random_range(30.0..70.0f32),
        origin[0],
        origin[1],
        origin[2],
        maps[rng.random_range(0..maps.len())],
    );
    let path = dir.join(format!("scene-{k}.toml"));
    Scene::parse(&text, &path).unwrap()
}

/// How the two paths' pictures of one layer agree.
#[derive(Debug, Default)]
struct Agreement {
    /// Pixels either path covered.
    covered: usize,
    /// Covered by one path only.
    one_path_only: usize,
    /// Covered by both with different ids.
    id_mismatch: usize,
    /// The largest channel difference over pixels both cover with the same id, in 1/255.
    max_channel_diff: u8,
}

fn measure(fb: &Framebuffer, img: &GpuImage) -> Agreement {
    let mut a = Agreement::default();
    for i in 0..fb.ids().len() {
        let (c, g) = (fb.ids()[i], img.ids[i]);
        if c == 0 && g == 0 {
            assert_eq!(img.color[i], BACKGROUND);
            continue;
        }
        a.covered += 1;
        if (c == 0) != (g == 0) {
            a.one_path_only += 1;
            continue;
        }
        if c != g {
            a.id_mismatch += 1;
            continue;
        }
        let d = fb.color()[i]
            .iter()
            .zip(img.color[i])
            .map(|(x, y)| x.abs_diff(y))
            .max()
            .unwrap_or(0);
        a.max_channel_diff = a.max_channel_diff.max(d);
    }
    a
}

/// The oracle and the GPU path draw the same pixels, ids and colours for points layers
/// over random cameras, sizes, thresholds, maps and opacities.
#[test]
fn points_cpu_and_gpu_agree_over_random_cameras() {
    let Some(ctx) = context_or_skip("points_cpu_and_gpu_agree_over_random_cameras") else {
        return;
    };
    let dir = scratch("random");
    let surface = quadratic();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let (mut covered, mut moved) = (0, 0);
    for k in 0..12 {
        let scene = random_scene(&mut rng, &dir, k);
        let layer = prepare_scene(&scene, &surface).unwrap().unwrap();
        let fb = cpu(&layer);
        let img = render_points(&ctx, BACKGROUND, &layer).unwrap();
        let a = measure(&fb, &img);
        println!(
            "view {k}: {} points, {} dropped, size {}, opacity {}, {a:?} ({})",
            layer.points.len(),
            layer.dropped,
            layer.uniforms.size_px,
            layer.uniforms.opacity,
            ctx.renderer()
        );
        assert!(a.covered > 100, "view {k}: {a:?}");
        assert!(a.max_channel_diff <= 1, "view {k}: colours differ: {a:?}");
        covered += a.covered;
        moved += a.one_path_only + a.id_mismatch;
    }
    // Pixels covered by one path only, or by different points. Both paths snap to the
    // same n.8 grid with the same rule for a point's square (checked at pixel edges and
    // centres for sizes 1 to 4), but llvmpipe's viewport transform may round a window
    // coordinate an ulp away from the oracle's `x / w * half + half`, which moves a point
    // by a pixel when that ulp crosses a snapping tie. Measured on llvmpipe (Mesa
    // 22.3.6, LLVM 15.0.6): 2 pixels of 51,536 (one size-1 point in view 1, revealing the
    // point under it), so a bound of one per thousand leaves room for another driver's
    // rounding without letting a wrong rule through (a rule off by a row would move
    // every point).
    println!("moved: {moved} of {covered} covered pixels");
    assert!(
        moved * 1000 <= covered,
        "{moved} of {covered} pixels covered differently"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A real survey: the Norwegian tile against a plane over its extent, in the frame of
/// the tile's corner, with ground and water only, half transparent.
#[test]
fn norway_survey_against_a_plane_on_both_paths() {
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/norway-32-1-472-150-76.laz");
    let scene_path = file.with_file_name("scene.toml");
    let surface = plane(0.0, 800.0, 0.0, 28.0);
    // From above, the 800 m x 28 m strip filling a 512 x 40 picture.
    let view = PointsView {
        view: Mat4::look_at_rh(
            Vec3::new(400.0, 14.0, 1000.0),
            Vec3::new(400.0, 14.0, 0.0),
            Vec3::Y,
        ),
        proj: Mat4::orthographic_rh_gl(-410.0, 410.0, -16.0, 16.0, 10.0, 2000.0),
        viewport: [512, 40],
    };
    for opacity in [1.0, 0.6] {
        let table: toml::Table = toml::from_str(&format!(
            "file = \"norway-32-1-472-150-76.laz\"\norigin = [326400, 6724172, 0]\n\
             classes = [2, 9]\nsize_px = 2\nopacity = {opacity}"
        ))
        .unwrap();
        let layer = prepare(&table, &scene_path, &surface, &view).unwrap();
        assert_eq!(layer.points.len() + layer.dropped, 1_980);
        assert_eq!(layer.state().blend, opacity < 1.0);
        let fb = cpu(&layer);
        let covered = fb.ids().iter().filter(|&&id| id != 0).count();
        assert!(covered > 1000, "{covered}");
        let Some(ctx) = context_or_skip("norway_survey_against_a_plane_on_both_paths") else {
            return;
        };
        let img = render_points(&ctx, BACKGROUND, &layer).unwrap();
        let a = measure(&fb, &img);
        println!(
            "norway, opacity {opacity}: {} points, {} dropped, {a:?} ({})",
            layer.points.len(),
            layer.dropped,
            ctx.renderer()
        );
        assert_eq!(a.one_path_only, 0, "{a:?}");
        assert_eq!(a.id_mismatch, 0, "{a:?}");
        assert!(a.max_channel_diff <= 1, "{a:?}");
    }
}
