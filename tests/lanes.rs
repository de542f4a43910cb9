//! The lane code draws what the one-lane code draws, byte for byte: every golden scene
//! and 20 random views per program (glyphs, the surface with its overlays, the points),
//! with the one-lane code (`DUNETESS_LANES=1`) and with the lanes on each instruction
//! set this processor runs; colour, depth bits, ids and the pipeline's counts must all
//! be the same.

use std::path::{Path, PathBuf};

use dunetess::lanes::{Isa, Width, with_width};
use dunetess::layers;
use dunetess::render::{self, CpuFrame};
use dunetess::scene::Scene;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Random views per program.
const VIEWS: usize = 20;

fn golden(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("golden/scenes")
        .join(format!("{name}.toml"))
}

fn draw(scene: &Scene, width: Width) -> CpuFrame {
    let prepared = layers::prepare(scene).unwrap();
    with_width(width, || render::render(scene, prepared.layers()))
}

/// Every width against the one-lane frame; the first difference is named.
fn assert_same_every_width(scene: &Scene, what: &str) {
    let one = draw(scene, Width::One);
    let fb = &one.framebuffer;
    for isa in Isa::all_available() {
        let lanes = draw(scene, Width::Lanes(isa));
        let lf = &lanes.framebuffer;
        let first = |a: &[u8], b: &[u8]| a.iter().zip(b).position(|(x, y)| x != y);
        if let Some(i) = first(&fb.color().concat(), &lf.color().concat()) {
            let px = i / 4;
            panic!(
                "{what}, {isa:?}: colour differs first at pixel ({}, {}): {:?} against {:?}",
                px % fb.width() as usize,
                px / fb.width() as usize,
                fb.color()[px],
                lf.color()[px]
            );
        }
        let bits = |d: &[f32]| d.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        assert!(
            bits(fb.depth()) == bits(lf.depth()),
            "{what}, {isa:?}: depth differs"
        );
        assert!(fb.ids() == lf.ids(), "{what}, {isa:?}: ids differ");
        assert_eq!(one.stats, lanes.stats, "{what}, {isa:?}: counts differ");
    }
}

#[test]
fn every_golden_is_drawn_the_same_by_the_lanes_and_one_lane() {
    let mut names: Vec<PathBuf> = std::fs::read_dir(golden("x").parent().unwrap())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    names.sort();
    assert!(names.len() >= 13, "the golden scenes are there");
    for path in names {
        let scene = Scene::load(&path).unwrap();
        assert_same_every_width(&scene, &path.display().to_string());
    }
}

/// `path`'s scene with its camera moved: the eye turned about the target by up to 70
/// degrees, raised or lowered, nearer or farther, and the target shifted by up to a
/// tenth of the distance, so that views no golden covers (grazing, close, from the
/// side) are drawn.
fn random_view(path: &Path, rng: &mut ChaCha8Rng, k: usize) -> Scene {
    let text = std::fs::read_to_string(path).unwrap();
    let base = Scene::parse(&text, path).unwrap();
    let eye = glam::Vec3::from(base.camera.eye);
    let target = glam::Vec3::from(base.camera.target);
    let d = eye - target;
    let distance = d.length();
    let azimuth = d.y.atan2(d.x) + rng.random_range(-70f32..70.0).to_radians();
    let flat = (d.x * d.x + d.y * d.y).sqrt();
    let elevation = (d.z.atan2(flat) + rng.random_range(-25f32..25.0).to_radians())
        .clamp(4f32.to_radians(), 85f32.to_radians());
    let r = distance * rng.random_range(0.4f32..1.6);
    let shift = distance * 0.1;
    let t = [
        target.x + rng.random_range(-shift..shift),
        target.y + rng.random_range(-shift..shift),
        target.z,
    ];
    let e = [
        t[0] + r * elevation.cos() * azimuth.cos(),
        t[1] + r * elevation.cos() * azimuth.sin(),
        t[2] + r * elevation.sin(),
    ];
    let fmt = |v: [f32; 3]| format!("[{}, {}, {}]", v[0], v[1], v[2]);
    let mut out = String::new();
    let mut in_camera = false;
    for line in text.lines() {
        if line.starts_with('[') {
            in_camera = line.trim() == "[camera]";
        }
        if in_camera && line.starts_with("eye") {
            out.push_str(&format!("eye = {}\n", fmt(e)));
        } else if in_camera && line.starts_with("target") {
            out.push_str(&format!("target = {}\n", fmt(t)));
        } else {
            out.push_str(line);
            out.push('\n');
        }
    }
    Scene::parse(&out, path).unwrap_or_else(|err| panic!("view {k}: {err}\n{out}"))
}

fn random_views_of(program: &str, scenes: &[&str], seed: u64) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    for k in 0..VIEWS {
        let path = golden(scenes[rng.random_range(0..scenes.len())]);
        let scene = random_view(&path, &mut rng, k);
        let c = &scene.camera;
        let what = format!(
            "{program} view {k} of {} (eye {:?}, target {:?})",
            path.display(),
            c.eye,
            c.target
        );
        assert_same_every_width(&scene, &what);
    }
}

#[test]
fn random_glyph_views_are_drawn_the_same_by_the_lanes_and_one_lane() {
    random_views_of(
        "glyphs",
        &[
            "dunes",
            "opacity",
            "saturation",
            "seabed",
            "vortex",
            "points",
            "uniform",
        ],
        26,
    );
}

#[test]
fn random_surface_views_are_drawn_the_same_by_the_lanes_and_one_lane() {
    random_views_of("surface", &["surface-dunes", "surface-overlay"], 27);
}

#[test]
fn random_points_views_are_drawn_the_same_by_the_lanes_and_one_lane() {
    random_views_of("points", &["surface-lidar"], 28);
}
