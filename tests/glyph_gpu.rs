//! The glyph program on the GPU path (`render_glyphs`) and against the CPU oracle drawing
//! the same layer through `pipeline::draw`.

use dunetess::field::Field;
use dunetess::glyph::{ColorSource, GlyphLayer, GlyphParams, SpacingMode, place};
use dunetess::gpu::context_or_skip;
use dunetess::gpu::glyph::render_glyphs;
use dunetess::pipeline::{State, draw};
use dunetess::raster::Framebuffer;
use glam::{Mat4, Vec3};

const BACKGROUND: [u8; 4] = [20, 24, 32, 255];

fn layer(name: &str, w: u32, h: u32, params: &GlyphParams) -> GlyphLayer {
    let field = Field::analytic(name, 48, 48, [0.0, 0.0, 100.0, 100.0]).unwrap();
    let view = Mat4::look_at_rh(
        Vec3::new(50.0, -10.0, 90.0),
        Vec3::new(50.0, 45.0, 0.0),
        Vec3::Z,
    );
    let proj = Mat4::perspective_rh_gl(55f32.to_radians(), w as f32 / h as f32, 1.0, 500.0);
    place(&field, params, view, proj, [w, h]).unwrap()
}

fn cpu(layer: &GlyphLayer, w: u32, h: u32) -> Framebuffer {
    let mut fb = Framebuffer::new(w, h, BACKGROUND).unwrap();
    let program = layer.program();
    draw(&mut fb, &State::default(), &layer.draw(&program));
    fb
}

#[test]
fn glyph_gpu_render_draws_shaded_glyphs() {
    let Some(ctx) = context_or_skip("glyph_gpu_render_draws_shaded_glyphs") else {
        return;
    };
    let (w, h) = (160, 120);
    let l = layer("vortex", w, h, &GlyphParams::default());
    assert!(!l.instances.is_empty());
    let img = render_glyphs(&ctx, w, h, BACKGROUND, &l).unwrap();
    let drawn = img.color.iter().filter(|&&c| c != BACKGROUND).count();
    assert!(drawn > 500, "{drawn} glyph pixels on {}", ctx.renderer());
    assert!(img.depth.iter().any(|&d| d < 1.0));
    let distinct: std::collections::HashSet<_> = img.color.iter().collect();
    assert!(distinct.len() > 20, "shading and colour mapping vary");
}

/// Exact-pixel agreement of the two paths on three scenes, printed; the bound is loose
/// while the comparison scenes and tolerances are set by the golden tests.
#[test]
fn glyph_cpu_and_gpu_renders_agree() {
    let Some(ctx) = context_or_skip("glyph_cpu_and_gpu_renders_agree") else {
        return;
    };
    let (w, h) = (256, 192);
    let scenes = [
        ("uniform", GlyphParams::default()),
        (
            "vortex",
            GlyphParams {
                spacing_mode: SpacingMode::PowerOfTwo,
                goal_spacing: 24.0,
                lod_factor: 2.0,
                ..GlyphParams::default()
            },
        ),
        (
            "dunes",
            GlyphParams {
                goal_spacing: 20.0,
                length_scale: 3.0,
                color_source: ColorSource::Channel("correlation".into()),
                ..GlyphParams::default()
            },
        ),
    ];
    for (name, params) in scenes {
        let l = layer(name, w, h, &params);
        let fb = cpu(&l, w, h);
        let img = render_glyphs(&ctx, w, h, BACKGROUND, &l).unwrap();
        let n = (w * h) as usize;
        let equal = (0..n).filter(|&i| fb.color()[i] == img.color[i]).count();
        let near = (0..n)
            .filter(|&i| {
                fb.color()[i]
                    .iter()
                    .zip(img.color[i])
                    .all(|(a, b)| a.abs_diff(b) <= 2)
            })
            .count();
        let cov_cpu = fb.color().iter().filter(|&&c| c != BACKGROUND).count();
        let cov_gpu = img.color.iter().filter(|&&c| c != BACKGROUND).count();
        let depth_equal = (0..n).filter(|&i| fb.depth()[i] == img.depth[i]).count();
        let covered = (0..n).filter(|&i| fb.color()[i] != BACKGROUND || img.color[i] != BACKGROUND);
        let (mut cov, mut cov_equal) = (0usize, 0usize);
        for i in covered {
            cov += 1;
            cov_equal += usize::from(fb.color()[i] == img.color[i]);
        }
        println!(
            "{name}: {} glyphs, exact {:.4} (of glyph pixels {:.4}), within 2/255 {:.4}, depth exact {:.4}, coverage cpu {cov_cpu} gpu {cov_gpu} ({})",
            l.instances.len(),
            equal as f64 / n as f64,
            cov_equal as f64 / cov.max(1) as f64,
            near as f64 / n as f64,
            depth_equal as f64 / n as f64,
            ctx.renderer()
        );
        assert!(cov_cpu > 0 && cov_gpu > 0);
        assert!(
            equal as f64 / n as f64 > 0.9,
            "{name}: {equal}/{n} pixels equal"
        );
    }
}

/// Glyphs crossing the near plane and the frustum's sides: the oracle clips them and
/// draws finite pixels; the GPU path, where there is one, covers the same pixels.
#[test]
fn glyphs_crossing_the_near_plane_render_on_both_paths() {
    let (w, h) = (128, 96);
    let field = Field::analytic("uniform", 16, 16, [0.0, 0.0, 100.0, 100.0]).unwrap();
    let view = Mat4::look_at_rh(
        Vec3::new(50.0, 40.0, 3.0),
        Vec3::new(50.0, 60.0, 0.0),
        Vec3::Z,
    );
    let proj = Mat4::perspective_rh_gl(70f32.to_radians(), w as f32 / h as f32, 2.0, 300.0);
    let params = GlyphParams {
        goal_spacing: 30.0,
        global_scale: 3.0,
        ..GlyphParams::default()
    };
    let l = place(&field, &params, view, proj, [w, h]).unwrap();
    let near = l
        .instances
        .iter()
        .filter(|g| (g.center - Vec3::new(50.0, 40.0, 3.0)).length() < 2.0 + 3.0 * l.uniforms.size)
        .count();
    assert!(near > 0, "some glyph reaches the near plane");
    let fb = cpu(&l, w, h);
    assert!(fb.depth().iter().all(|d| (0.0..=1.0).contains(d)));
    let cov_cpu = fb.color().iter().filter(|&&c| c != BACKGROUND).count();
    assert!(cov_cpu > 0);
    let Some(ctx) = context_or_skip("glyphs_crossing_the_near_plane_render_on_both_paths") else {
        return;
    };
    let img = render_glyphs(&ctx, w, h, BACKGROUND, &l).unwrap();
    let cov_gpu = img.color.iter().filter(|&&c| c != BACKGROUND).count();
    let n = (w * h) as usize;
    let equal = (0..n).filter(|&i| fb.color()[i] == img.color[i]).count();
    println!(
        "near plane: {} glyphs, coverage cpu {cov_cpu} gpu {cov_gpu}, exact {:.4}",
        l.instances.len(),
        equal as f64 / n as f64
    );
    assert!(
        cov_gpu.abs_diff(cov_cpu) * 50 < cov_cpu,
        "coverage {cov_cpu} vs {cov_gpu}"
    );
}
