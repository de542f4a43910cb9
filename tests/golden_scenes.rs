//! The scenes of `golden/scenes/`: the oracle reproduces every golden bit for bit (colour
//! PNG, depth EXR, and the manifest's digests of both), one thread and many give the same
//! bytes, and the GPU path on llvmpipe agrees with the oracle within each scene's
//! `[check]` tolerances.
//!
//! `DUNETESS_BLESS=1 cargo test` rewrites the goldens (and the EXR field the dunes scene
//! reads); otherwise the tests only read them, and a missing golden fails.

use std::path::{Path, PathBuf};

use dunetess::check;
use dunetess::compare::read_png;
use dunetess::field::{Field, exr as exr_field};
use dunetess::gpu::context_or_skip;
use dunetess::layers;
use dunetess::raster::Framebuffer;
use dunetess::render;
use dunetess::scene::Scene;
use sha2::{Digest, Sha256};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("golden")
}

fn blessing() -> bool {
    std::env::var("DUNETESS_BLESS").is_ok_and(|v| v == "1")
}

fn scenes() -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(root().join("scenes"))
        .expect("golden/scenes")
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    v.sort();
    v
}

fn stem(p: &Path) -> String {
    p.file_stem().unwrap().to_string_lossy().into_owned()
}

fn hex(bytes: impl AsRef<[u8]>) -> String {
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// Digests of the raw colour bytes and depth bits (not of the encoded files, so an
/// encoder update cannot change them).
fn digests(fb: &Framebuffer) -> (String, String) {
    let depth: Vec<u8> = fb
        .depth()
        .iter()
        .flat_map(|d| d.to_bits().to_le_bytes())
        .collect();
    (hex(fb.color().concat()), hex(depth))
}

/// The dunes scene reads its field from an EXR file, written from the analytic field.
const DUNES_FIELD: (&str, usize, usize, [f32; 4]) = ("dunes", 64, 64, [-8.0, -8.0, 8.0, 8.0]);

fn dunes_field() -> Field {
    let (name, w, h, rect) = DUNES_FIELD;
    Field::analytic(name, w, h, rect).unwrap()
}

fn bless_field() {
    let f = dunes_field();
    let mut channels = vec![
        ("dx".to_string(), f.dx().to_vec()),
        ("dy".to_string(), f.dy().to_vec()),
    ];
    channels.extend(f.channels().iter().cloned());
    let out = exr_field::FieldChannels {
        width: f.width(),
        height: f.height(),
        channels,
    };
    exr_field::write(&root().join("fields/dunes.exr"), &out).unwrap();
}

fn render_cpu(scene: &Scene) -> Framebuffer {
    let prepared = layers::prepare(scene).unwrap();
    render::render(scene, prepared.layers()).framebuffer
}

fn read_manifest() -> Vec<(String, String, String)> {
    let path = root().join("manifest.txt");
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| {
        panic!(
            "{}: {e} (bless with DUNETESS_BLESS=1 cargo test)",
            path.display()
        )
    });
    text.lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .map(|l| {
            let f: Vec<&str> = l.split_whitespace().collect();
            assert_eq!(f.len(), 3, "manifest line '{l}'");
            (f[0].to_string(), f[1].to_string(), f[2].to_string())
        })
        .collect()
}

#[test]
fn oracle_reproduces_every_golden_bit_for_bit() {
    if blessing() {
        bless_field();
        let mut manifest = String::from(
            "# scene colour-sha256 depth-sha256 (raw RGBA8 bytes, bottom row first; f32 depth bits)\n",
        );
        // The surfaces' lines are comments this test does not make: keep them.
        if let Ok(old) = std::fs::read_to_string(root().join("manifest.txt")) {
            for l in old.lines().filter(|l| l.starts_with("# surface")) {
                manifest.push_str(l);
                manifest.push('\n');
            }
        }
        for path in scenes() {
            let scene = Scene::load(&path).unwrap();
            let fb = render_cpu(&scene);
            let name = stem(&path);
            fb.write_png(root().join(format!("images/{name}.png")))
                .unwrap();
            fb.write_depth_exr(root().join(format!("images/{name}-depth.exr")))
                .unwrap();
            let (c, d) = digests(&fb);
            manifest.push_str(&format!("{name} {c} {d}\n"));
        }
        std::fs::write(root().join("manifest.txt"), manifest).unwrap();
    }
    let manifest = read_manifest();
    let names: Vec<String> = scenes().iter().map(|p| stem(p)).collect();
    assert_eq!(
        manifest.iter().map(|m| m.0.clone()).collect::<Vec<_>>(),
        names,
        "manifest lists every scene"
    );
    for (path, (name, colour, depth)) in scenes().iter().zip(&manifest) {
        let scene = Scene::load(path).unwrap();
        let fb = render_cpu(&scene);
        assert_eq!(
            &digests(&fb),
            &(colour.clone(), depth.clone()),
            "{name}: digests differ from the manifest"
        );
        let golden = read_png(&root().join(format!("images/{name}.png"))).expect("golden PNG");
        assert_eq!(
            golden.data(),
            fb.to_rgba8_top_down().as_slice(),
            "{name}: colour differs from its PNG"
        );
        let exr = exr_field::read_channel(&root().join(format!("images/{name}-depth.exr")), "Z")
            .expect("golden depth");
        let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(
            bits(&exr),
            bits(fb.depth()),
            "{name}: depth differs from its EXR"
        );
    }
}

#[test]
fn exr_field_reads_back_the_analytic_field_exactly() {
    let from_file =
        exr_field::read(&root().join("fields/dunes.exr")).expect("golden/fields/dunes.exr");
    let f = dunes_field();
    let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!((from_file.width, from_file.height), (f.width(), f.height()));
    assert_eq!(bits(&from_file.channels[0].1), bits(f.dx()));
    assert_eq!(bits(&from_file.channels[1].1), bits(f.dy()));
    assert_eq!(
        bits(&from_file.channels[2].1),
        bits(f.channel("correlation").unwrap())
    );
}

#[test]
fn one_thread_and_many_threads_give_identical_bytes() {
    for path in scenes() {
        let scene = Scene::load(&path).unwrap();
        let run = |threads| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| render_cpu(&scene))
        };
        let (one, many) = (run(1), run(5));
        assert_eq!(one.color(), many.color(), "{}", path.display());
        assert_eq!(digests(&one), digests(&many), "{}", path.display());
        assert_eq!(one.ids(), many.ids(), "{}", path.display());
    }
}

#[test]
fn gpu_path_agrees_with_the_oracle_within_each_scenes_tolerances() {
    let Some(ctx) =
        context_or_skip("gpu_path_agrees_with_the_oracle_within_each_scenes_tolerances")
    else {
        return;
    };
    let out = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("golden-check");
    std::fs::create_dir_all(&out).unwrap();
    let mut failures = Vec::new();
    for path in scenes() {
        let scene = Scene::load(&path).unwrap();
        let outcome = check::run(&ctx, &scene, true).unwrap();
        let r = &outcome.comparison.report;
        let name = stem(&path);
        // Levels are held to bit equality on every golden: the scene must say so.
        assert_eq!(
            scene.check.tolerance.stages.level_mismatch_max,
            Some(0),
            "{name}: level_mismatch_max"
        );
        assert!(
            outcome.stages.is_some() || outcome.surface_stages.is_some(),
            "{name}: every golden has a glyph or a surface layer"
        );
        eprintln!("{name}:");
        if let Some(stages) = &outcome.stages {
            eprint!("{stages}");
        }
        if let Some(stages) = &outcome.surface_stages {
            eprint!("{stages}");
        }
        eprintln!("{}", outcome.ids);
        // Every comparison leaves the actual image and its differences to look at.
        outcome
            .comparison
            .write_images(
                &out.join(format!("{name}.gpu.png")),
                &outcome.cpu,
                &outcome.gpu,
                Default::default(),
            )
            .unwrap();
        eprintln!(
            "{name}: {:.4} of pixels exact, FLIP mean {:.6}, tolerant mismatches {}/{} on {}",
            r.exact.share(),
            r.flip.map_or(f32::NAN, |f| f.mean),
            r.tolerant.a_unmatched,
            r.tolerant.b_unmatched,
            ctx.renderer()
        );
        for f in outcome.failures {
            failures.push(format!("{name}: {f}"));
        }
    }
    assert!(
        failures.is_empty(),
        "beyond tolerance (images in {}):\n{}",
        out.display(),
        failures.join("\n")
    );
}
