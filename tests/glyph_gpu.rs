//! The glyph program on the GPU path (`render_glyphs`) and against the CPU oracle drawing
//! the same layer through `pipeline::draw`.

use dunetess::field::Field;
use dunetess::glyph::{ColorSource, GlyphLayer, GlyphParams, SpacingMode, place};
use dunetess::gpu::context_or_skip;
use dunetess::gpu::glyph::{GpuImage, render_glyphs};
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

/// How the two paths' pictures of one layer agree over its glyph pixels: the pixels that
/// either path covers (the oracle's id buffer or the GPU's depth buffer says so, or the
/// colour is not the background in either image). The background, equal by
/// construction, would otherwise dilute every share.
#[derive(Debug)]
struct Agreement {
    glyph_pixels: usize,
    /// Covered by one path only.
    cpu_only: usize,
    gpu_only: usize,
    /// Glyph pixels of exactly the same colour.
    exact: usize,
    /// Glyph pixels with a colour channel more than 2/255 apart.
    outliers: usize,
    /// The largest difference of one colour channel over the glyph pixels, in 1/255.
    max_channel_diff: u8,
    /// The largest depth difference over pixels both paths cover.
    max_depth_diff: f32,
}

impl Agreement {
    fn measure(fb: &Framebuffer, img: &GpuImage) -> Self {
        let mut a = Agreement {
            glyph_pixels: 0,
            cpu_only: 0,
            gpu_only: 0,
            exact: 0,
            outliers: 0,
            max_channel_diff: 0,
            max_depth_diff: 0.0,
        };
        for i in 0..fb.color().len() {
            let cpu = fb.ids()[i] != 0 || fb.color()[i] != BACKGROUND;
            let gpu = img.depth[i] < 1.0 || img.color[i] != BACKGROUND;
            if !(cpu || gpu) {
                continue;
            }
            a.glyph_pixels += 1;
            a.cpu_only += usize::from(cpu && !gpu);
            a.gpu_only += usize::from(gpu && !cpu);
            a.exact += usize::from(fb.color()[i] == img.color[i]);
            let diff = fb.color()[i]
                .iter()
                .zip(img.color[i])
                .map(|(a, b)| a.abs_diff(b))
                .max()
                .unwrap_or(0);
            a.outliers += usize::from(diff > 2);
            a.max_channel_diff = a.max_channel_diff.max(diff);
            if cpu && gpu {
                a.max_depth_diff = a.max_depth_diff.max((fb.depth()[i] - img.depth[i]).abs());
            }
        }
        a
    }

    fn exact_share(&self) -> f64 {
        self.exact as f64 / self.glyph_pixels.max(1) as f64
    }

    /// Glyph pixels covered by one path only, per thousand glyph pixels.
    fn coverage_mismatch_per_mille(&self) -> f64 {
        (self.cpu_only + self.gpu_only) as f64 * 1e3 / self.glyph_pixels.max(1) as f64
    }
}

/// Glyph pixels, per thousand, that one path may cover and the other not. Measured 0 on
/// every scene here on llvmpipe (Mesa 22.3.6, LLVM 15.0.6): both rasterizers snap to the
/// same n.8 grid with the same top-left rule. The bound leaves room for the few pixel
/// centres that a vertex computed in another order can land on the other side of, as on
/// the golden `frustum` scene.
const MAX_COVERAGE_MISMATCH_PER_MILLE: f64 = 1.0;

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

/// The two paths agree on the glyph pixels of three scenes: the same pixels covered,
/// nearly all of them the same colour, and the rest within llvmpipe's shading steps.
#[test]
fn glyph_cpu_and_gpu_renders_agree() {
    let Some(ctx) = context_or_skip("glyph_cpu_and_gpu_renders_agree") else {
        return;
    };
    let (w, h) = (256, 192);
    // Each scene's least share of glyph pixels of exactly the same colour. Measured on
    // llvmpipe (Mesa 22.3.6, LLVM 15.0.6): uniform 0.9763, vortex 0.9687, dunes 0.9565;
    // the bounds sit half a point to a point below. (Uniform measured 0.9846 with one
    // world spacing for the view; with the local-scale placement its 29 glyphs are
    // placed differently, every unequal pixel is 1/255 off and the coverage is equal, so
    // its bound moved from 0.98 to 0.97, the same margin below the new measurement.) What bounds them is llvmpipe's
    // shading: its JIT evaluates the same f32 expressions with vector instructions and
    // its own inversesqrt, so a lit pixel may come out 1/255 or 2/255 off.
    let scenes = [
        ("uniform", GlyphParams::default(), 0.97),
        (
            "vortex",
            GlyphParams {
                spacing_mode: SpacingMode::PowerOfTwo,
                goal_spacing: 24.0,
                lod_factor: 2.0,
                ..GlyphParams::default()
            },
            0.96,
        ),
        (
            "dunes",
            GlyphParams {
                goal_spacing: 20.0,
                length_scale: 3.0,
                color_source: ColorSource::Channel("correlation".into()),
                ..GlyphParams::default()
            },
            0.95,
        ),
    ];
    for (name, params, min_exact) in scenes {
        let l = layer(name, w, h, &params);
        let fb = cpu(&l, w, h);
        let img = render_glyphs(&ctx, w, h, BACKGROUND, &l).unwrap();
        let a = Agreement::measure(&fb, &img);
        println!(
            "{name}: {} glyphs, exact share of glyph pixels {:.4}, {a:?} ({})",
            l.instances.len(),
            a.exact_share(),
            ctx.renderer()
        );
        assert!(a.glyph_pixels > 1000, "{name}: {a:?}");
        assert!(
            a.coverage_mismatch_per_mille() <= MAX_COVERAGE_MISMATCH_PER_MILLE,
            "{name}: the paths cover different pixels: {a:?}"
        );
        assert!(
            a.exact_share() >= min_exact,
            "{name}: {:.4} of glyph pixels equal, expected at least {min_exact}: {a:?}",
            a.exact_share()
        );
        // Measured 0, 1 and 2 such pixels: silhouette pixels, where the surface is seen
        // edge-on and the diffuse term changes so steeply with the normal that
        // llvmpipe's rounding moves it by far more than a step.
        assert!(
            a.outliers <= 4,
            "{name}: {} glyph pixels more than 2/255 apart: {a:?}",
            a.outliers
        );
    }
}

/// Glyphs crossing the near plane and the frustum's sides: the oracle clips them and
/// draws finite pixels; the GPU path, where there is one, clips them alike: it covers
/// the same pixels, in the same colours.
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
        .filter(|g| (g.center - Vec3::new(50.0, 40.0, 3.0)).length() < 2.0 + 3.0 * g.size)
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
    let a = Agreement::measure(&fb, &img);
    println!(
        "near plane: {} glyphs, exact share of glyph pixels {:.4}, {a:?} ({})",
        l.instances.len(),
        a.exact_share(),
        ctx.renderer()
    );
    assert!(
        a.coverage_mismatch_per_mille() <= MAX_COVERAGE_MISMATCH_PER_MILLE,
        "the paths clip to different pixels: {a:?}"
    );
    // Measured on llvmpipe (Mesa 22.3.6, LLVM 15.0.6): 0.9957 equal, none more than
    // 1/255 apart. Clipped vertices are new vertices with interpolated varyings, so a
    // wrong clip shows as whole runs of pixels off, far below this bound.
    assert!(a.exact_share() >= 0.99, "{a:?}");
    assert!(a.max_channel_diff <= 2, "{a:?}");
}
