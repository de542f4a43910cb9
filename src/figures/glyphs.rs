//! Figures of the arrow glyphs, for `docs/glyphs.md`: the paper's Figs. 4-9 (section
//! 3.3), each drawn by the CPU oracle.
//!
//! Every shaded glyph in these figures comes out of [`pipeline::draw`] running either the
//! real [`GlyphProgram`] or, where a figure shows an intermediate construction step
//! (Fig. 7 steps 1-5) or a rejected alternative (Fig. 9's paper normal), a small variant
//! program defined here that reuses the real vertex and control stages and changes only
//! what the figure is about. Wireframes are the primitive generator's triangles as the
//! stages produce them ([`tessellate_glyph`]), projected like the pipeline projects them
//! and drawn with the raster module's lines, depth-tested against the shaded picture so
//! that hidden edges stay hidden.
//!
//! Conventions: a framebuffer's row 0 is its bottom row (window coordinates); panels
//! are flipped when pasted onto the figure canvas, whose y runs down.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use glam::{Mat4, Vec2, Vec3, Vec4};
use tiny_skia::{IntSize, Pixmap, PixmapPaint, Transform};

use super::draw::{self, ACCENT, Canvas, GREY, INK, Px, Rgba, WIRE};
use super::{CanvasSize, FigureError, Render, create_dir};
use crate::color::{ColorMap, Range, colorbar_rgba8, to_u8};
use crate::glyph::evaluate::{CONE_NORMAL, bilinear, evaluate, surface};
use crate::glyph::geometry::{CUBE, PATCHES_PER_GLYPH, VERTICES_PER_GLYPH, is_cap, is_head};
use crate::glyph::program::LAYOUT;
use crate::glyph::transform::{mat_vec, mat3_vec, rotate, to_world};
use crate::glyph::{
    GlyphInstance, GlyphLayer, GlyphPatch, GlyphUniforms, GlyphVertex, control, shading, vertex,
};
use crate::pipeline::{
    self, Draw, Fragment, FragmentOut, MAX_VARYINGS, PatchControl, Program, State, TessLayout,
    Varyings,
};
use crate::raster::{Framebuffer, Line};
use crate::scene::Scene;
use crate::tess::{self, Mode, TessParams, Tessellation};

/// Writes Figs. 4-9 into `dir` (created if missing) and returns the written paths in a
/// fixed order. The bytes are the same on every run.
///
/// # Panics
/// Only if one of the built-in scenes below fails to parse or place, which the tests
/// exercise.
pub fn write_glyph_figures(dir: &Path) -> Result<Vec<PathBuf>, FigureError> {
    create_dir(dir)?;
    let figures: [(&str, Render); 6] = [
        ("glyphs-fig4-static-interactive-zoom.png", fig4),
        ("glyphs-fig5-color-by-length-and-channel.png", fig5),
        ("glyphs-fig6-tessellation-low-mid-high.png", fig6),
        ("glyphs-fig7-generation-steps.png", fig7),
        ("glyphs-fig8-cap-vs-side.png", fig8),
        ("glyphs-fig9-cone-normal.png", fig9),
    ];
    super::write_each(dir, &figures)
}

// ---------------------------------------------------------------------------------------
// Layout shared by the figures.

pub(super) const MARGIN: f32 = 16.0;
/// Labels at twice the font's size.
pub(super) const TEXT: u32 = 2;
pub(super) const TEXT_LINE: f32 = (draw::LINE_HEIGHT * TEXT) as f32 + 2.0;
const BACKGROUND: [u8; 4] = [255, 255, 255, 255];
/// The wireframe drawn over shaded glyphs: dark enough to read on every viridis colour.
const WIRE_DARK: [f32; 4] = [0.05, 0.05, 0.1, 1.0];
const WIRE_CAP: [f32; 4] = [0.92, 0.47, 0.0, 1.0];
const WIRE_SIDE: [f32; 4] = [0.12, 0.31, 0.78, 1.0];
const COLORBAR_WIDTH: f32 = 18.0;
/// Room a vertical colour bar takes with its labels and a title of up to 11 letters.
const COLORBAR_ROOM: f32 = 12.0 * 12.0;

pub(super) fn canvas(width: u32, height: u32) -> Result<Canvas, CanvasSize> {
    Canvas::new(width, height).ok_or((width, height))
}

/// Pastes a framebuffer with its top-left corner at (x, y), rows flipped to the canvas's
/// y-down order. Framebuffers here are opaque, so straight and premultiplied alpha agree.
fn paste(c: &mut Canvas, fb: &Framebuffer, x: f32, y: f32) {
    paste_rgba(c, fb.to_rgba8_top_down(), fb.width(), fb.height(), x, y);
}

fn paste_rgba(c: &mut Canvas, data: Vec<u8>, w: u32, h: u32, x: f32, y: f32) {
    let Some(size) = IntSize::from_wh(w, h) else {
        return;
    };
    if let Some(pm) = Pixmap::from_vec(data, size) {
        c.pixmap.draw_pixmap(
            x as i32,
            y as i32,
            pm.as_ref(),
            &PixmapPaint::default(),
            Transform::identity(),
            None,
        );
    }
}

/// A vertical colour bar at (x, y), `h` tall, with the range's ends labelled and a
/// title above it.
fn colorbar(c: &mut Canvas, x: f32, y: f32, h: f32, map: ColorMap, range: Range, title: &str) {
    let (w, hh) = (COLORBAR_WIDTH as u32, h as u32);
    paste_rgba(c, colorbar_rgba8(map, w, hh, false), w, hh, x, y);
    c.outline(
        &[(x, y), (x + w as f32, y), (x + w as f32, y + h), (x, y + h)],
        INK,
        1.0,
    );
    let lx = x + COLORBAR_WIDTH + 6.0;
    c.text(lx, y, TEXT, &label(range.max), INK);
    c.text(lx, y + h - 14.0, TEXT, &label(range.min), INK);
    c.text(x - 4.0, y - TEXT_LINE, TEXT, title, INK);
}

pub(super) fn label(v: f32) -> String {
    if v.abs() >= 100.0 {
        format!("{v:.0}")
    } else {
        format!("{v:.2}")
    }
}

/// Window position (x, y in pixels, y up; z the window depth) of a clip-space point,
/// as the pipeline's viewport transform computes it; `None` behind the eye.
pub(super) fn window(u: &GlyphUniforms, clip: Vec4) -> Option<Vec3> {
    if clip.w.is_nan() || clip.w <= 0.0 {
        return None;
    }
    let inv = 1.0 / clip.w;
    let (hx, hy) = (u.viewport[0] * 0.5, u.viewport[1] * 0.5);
    Some(Vec3::new(
        clip.x * inv * hx + hx,
        clip.y * inv * hy + hy,
        clip.z * inv * 0.5 + 0.5,
    ))
}

/// World point to window, through the layer's camera.
pub(super) fn world_to_window(u: &GlyphUniforms, p: Vec3) -> Option<Vec3> {
    window(u, mat_vec(&u.proj, mat_vec(&u.view, p.extend(1.0))))
}

/// A window position to the canvas position of a panel at (x, y) that is `h` tall.
fn on_canvas(p: Vec3, x: f32, y: f32, h: f32) -> Px {
    (x + p.x, y + h - p.y)
}

// ---------------------------------------------------------------------------------------
// The stages run by hand, for wireframes and measurements.

/// One patch of one glyph as the stages leave it: the vertex stage's outputs, the
/// control stage's levels and the primitive generator's points and triangles.
pub(super) struct TessPatch {
    pub part: u32,
    pub verts: [GlyphVertex; 4],
    pub control: PatchControl<GlyphPatch>,
    pub tess: Tessellation,
}

/// Runs the vertex and control stages and the primitive generator on the 10 patches of
/// `inst` (instance number `index`), as [`pipeline::draw`] does, keeping the patches the
/// control stage did not cull. `levels` replaces the control stage's levels of every
/// live patch (Fig. 7's untessellated steps).
pub(super) fn tessellate_glyph(
    inst: &GlyphInstance,
    index: u32,
    u: &GlyphUniforms,
    levels: Option<([f32; 4], [f32; 2])>,
) -> Vec<TessPatch> {
    (0..PATCHES_PER_GLYPH)
        .filter_map(|part| {
            let verts: [GlyphVertex; 4] = std::array::from_fn(|k| {
                vertex::vertex(Vec3::from(CUBE[part as usize * 4 + k]), inst, u, index)
            });
            let mut c = control::control(&verts, part, u);
            if c.outer.iter().all(|&l| l <= 0.0) {
                return None;
            }
            if let Some((outer, inner)) = levels {
                c.outer = outer;
                c.inner = inner;
            }
            let tess = tess::tessellate(
                &TessParams {
                    domain: LAYOUT.domain,
                    spacing: LAYOUT.spacing,
                    order: LAYOUT.order,
                    point_mode: false,
                    outer: c.outer,
                    inner: c.inner,
                },
                Mode::D3d11,
            );
            Some(TessPatch {
                part,
                verts,
                control: c,
                tess,
            })
        })
        .collect()
}

/// The corners of a patch's cube face, in local coordinates.
pub(super) fn corners(p: &TessPatch) -> [Vec3; 4] {
    p.verts.map(|v| v.local)
}

/// The distinct triangle edges of a patch, each end mapped through `pos` (a tess
/// coordinate to a window position); edges with an end behind the eye are left out.
fn patch_edges(p: &TessPatch, pos: impl Fn([f32; 3]) -> Option<Vec3>) -> Vec<(Vec3, Vec3)> {
    let w: Vec<Option<Vec3>> = p.tess.coords.iter().map(|&c| pos(c)).collect();
    let mut set = BTreeSet::new();
    for t in p.tess.indices.chunks_exact(3) {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            set.insert((a.min(b), a.max(b)));
        }
    }
    set.into_iter()
        .filter_map(|(a, b)| Some((w[a as usize]?, w[b as usize]?)))
        .collect()
}

/// The real evaluation stage's window position at a tess coordinate.
fn real_position(p: &TessPatch, u: &GlyphUniforms, c: [f32; 3]) -> Option<Vec3> {
    window(u, evaluate(&p.verts, &p.control.patch, c, u).0)
}

/// Draws segments given in window coordinates into `fb`, each pixel only where the
/// line is not behind the surface already drawn there (window depth plus `bias`),
/// blended by the colour's alpha.
fn draw_wire(fb: &mut Framebuffer, segments: &[(Vec3, Vec3)], rgba: [f32; 4], bias: f32) {
    let rect = fb.rect();
    for &(a, b) in segments {
        let Some(line) = Line::setup([a.x, a.y], [b.x, b.y]) else {
            continue;
        };
        line.rasterize(rect, |x, y, t| {
            let z = a.z + (b.z - a.z) * t;
            let i = fb.index(x, y);
            if z <= fb.depth()[i] + bias {
                fb.put_color(x, y, rgba, true);
            }
        });
    }
}

// ---------------------------------------------------------------------------------------
// One glyph close up (Figs. 6-9).

/// A camera on a single glyph.
#[derive(Clone, Copy)]
struct Shot {
    eye: Vec3,
    target: Vec3,
    up: Vec3,
    fov_deg: f32,
    width: u32,
    height: u32,
}

/// The glyph of the close-up figures: at the origin, pointing along +y, tail 1.5 head
/// heights long, one world unit per glyph unit.
fn close_up_glyph() -> GlyphInstance {
    GlyphInstance {
        center: Vec3::ZERO,
        dir_and_scale: Vec2::new(0.0, 1.5),
        color_value: 0.55,
    }
}

/// A one-glyph layer seen through `shot`: the uniforms `place` would compute, written
/// out so that the glyph's size and position are exact.
fn close_up_layer(shot: Shot, lod_factor: f32) -> GlyphLayer {
    let aspect = shot.width as f32 / shot.height as f32;
    GlyphLayer {
        instances: vec![close_up_glyph()],
        uniforms: GlyphUniforms {
            view: Mat4::look_at_rh(shot.eye, shot.target, shot.up),
            proj: Mat4::perspective_rh_gl(shot.fov_deg.to_radians(), aspect, 0.5, 40.0),
            viewport: [shot.width as f32, shot.height as f32],
            lod_factor,
            size: 1.0,
            max_length: 8.0,
            range: Range { min: 0.0, max: 1.0 },
            color_map: ColorMap::Viridis,
        },
        spacing: 4.0,
    }
}

/// Depth slack of the wireframes of close-ups (near 0.5, far 40, the glyph about 7
/// units away): roughly 0.05 world units.
const CLOSE_UP_BIAS: f32 = 5e-4;

fn render_program<P: Program<Input = Vec<GlyphInstance>>>(
    program: &P,
    layer: &GlyphLayer,
) -> (Framebuffer, pipeline::Stats) {
    let [w, h] = layer.uniforms.viewport;
    let mut fb = Framebuffer::new(w as u32, h as u32, BACKGROUND).unwrap();
    let stats = pipeline::draw(
        &mut fb,
        &State::default(),
        &Draw {
            program,
            input: &layer.instances,
            vertices: VERTICES_PER_GLYPH,
            instances: layer.instances.len() as u32,
        },
    );
    (fb, stats)
}

/// The real program's picture of a layer.
fn render_real(layer: &GlyphLayer) -> (Framebuffer, pipeline::Stats) {
    render_program(&layer.program(), layer)
}

/// Line segments in window coordinates.
type Segments = Vec<(Vec3, Vec3)>;

/// The real wireframe of every glyph of a layer, split into cap and side edges.
fn real_wire(layer: &GlyphLayer) -> (Segments, Segments) {
    let u = &layer.uniforms;
    let (mut caps, mut sides) = (Vec::new(), Vec::new());
    for (i, inst) in layer.instances.iter().enumerate() {
        for p in tessellate_glyph(inst, i as u32, u, None) {
            let e = patch_edges(&p, |c| real_position(&p, u, c));
            if is_cap(p.part) {
                &mut caps
            } else {
                &mut sides
            }
            .extend(e);
        }
    }
    (caps, sides)
}

// ---------------------------------------------------------------------------------------
// Figs. 4 and 5: a dune field.

/// The dune field seen obliquely through an orthographic camera (its scale is the same
/// everywhere, so halving the view's height zooms in by exactly two); power-of-two
/// spacing.
const DUNES_SCENE: &str = r#"
[image]
width = 420
height = 315

[camera]
projection = "orthographic"
eye = [0.0, -60.0, 75.0]
target = [0.0, 3.0, 0.0]
height = 64.0
near = 1.0
far = 400.0

[glyphs]
field = { analytic = "dunes", size = [96, 96], rect = [-48.0, -48.0, 48.0, 48.0] }
spacing_mode = "power_of_two"
goal_spacing = 22.0
length_scale = 2.5
lod_factor = 3.0
"#;

fn dunes_scene() -> Scene {
    Scene::parse(DUNES_SCENE, Path::new("<glyph figures: dunes>"))
        .expect("the built-in dunes scene parses")
}

fn prepare(scene: &Scene) -> GlyphLayer {
    crate::glyph::prepare(scene)
        .expect("the built-in scenes place")
        .expect("the built-in scenes have a glyph layer")
}

/// The world rectangle of the scene's glyph field.
fn field_rect(scene: &Scene) -> [f32; 4] {
    crate::glyph::GlyphSettings::from_scene(scene)
        .expect("the built-in scenes' glyphs load")
        .map_or([0.0; 4], |g| g.field.rect())
}

fn render_scene(scene: &Scene) -> (Framebuffer, GlyphLayer) {
    let layer = prepare(scene);
    let mut fb = Framebuffer::new(scene.image.width, scene.image.height, BACKGROUND).unwrap();
    let program = layer.program();
    pipeline::draw(&mut fb, &State::default(), &layer.draw(&program));
    (fb, layer)
}

/// The point of the plane z = 0 seen at window position (x, y), if the ray meets it in
/// front of the eye.
fn ground_point(inv_view_proj: &Mat4, u: &GlyphUniforms, x: f32, y: f32) -> Option<Vec2> {
    let ndc = Vec2::new(x / u.viewport[0] * 2.0 - 1.0, y / u.viewport[1] * 2.0 - 1.0);
    let a = *inv_view_proj * Vec4::new(ndc.x, ndc.y, -1.0, 1.0);
    let b = *inv_view_proj * Vec4::new(ndc.x, ndc.y, 1.0, 1.0);
    let (a, b) = (a.truncate() / a.w, b.truncate() / b.w);
    if (a.z > 0.0) == (b.z > 0.0) || a.z == b.z {
        return None;
    }
    let t = a.z / (a.z - b.z);
    Some((a + (b - a) * t).truncate())
}

/// The static image of Fig. 4 (a): every pixel shows the colour-mapped |d| of the field
/// cell its ray meets on the ground (nearest cell, as a DEM is drawn), light grey on
/// nodata, the background off the field.
fn static_image(scene: &Scene, layer: &GlyphLayer) -> Framebuffer {
    let g = crate::glyph::GlyphSettings::from_scene(scene)
        .expect("the dunes scene's glyphs load")
        .expect("the dunes scene has glyphs");
    let field = &g.field;
    let u = &layer.uniforms;
    let inv = (u.proj * u.view).inverse();
    let [x0, y0, x1, y1] = field.rect();
    let (fw, fh) = (field.width(), field.height());
    let mut fb = Framebuffer::new(scene.image.width, scene.image.height, BACKGROUND).unwrap();
    for py in 0..fb.height() {
        for px in 0..fb.width() {
            let Some(p) = ground_point(&inv, u, px as f32 + 0.5, py as f32 + 0.5) else {
                continue;
            };
            if !(p.x >= x0 && p.x < x1 && p.y >= y0 && p.y < y1) {
                continue;
            }
            let i = (((p.x - x0) / (x1 - x0) * fw as f32) as usize).min(fw - 1);
            let j = (((p.y - y0) / (y1 - y0) * fh as f32) as usize).min(fh - 1);
            let k = j * fw + i;
            let m = crate::glyph::placement::length(field.dx()[k], field.dy()[k]);
            let rgba = if m.is_finite() {
                let c = u.color_map.sample(u.range.normalize(m));
                [to_u8(c[0]), to_u8(c[1]), to_u8(c[2]), 255]
            } else {
                [215, 215, 220, 255]
            };
            let idx = fb.index(px, py);
            fb.color_mut()[idx] = rgba;
        }
    }
    fb
}

/// Fig. 4: a static image, interactive glyphs over the same view, and a view zoomed in
/// by two in which every glyph of the middle panel stays and new ones appear between.
fn fig4() -> Result<Pixmap, CanvasSize> {
    let scene = dunes_scene();
    let (glyphs, layer) = render_scene(&scene);
    let still = static_image(&scene, &layer);
    // 2.5 times closer, centred near a nodata hole: the power of two closest to the goal
    // doubles the glyphs per axis, so every glyph of (b) stays and they all grow by 1.25.
    let mut zoom = scene.clone();
    let shift = Vec3::new(-11.0, 10.0, 0.0);
    zoom.camera.eye = (Vec3::from(scene.camera.eye) + shift).to_array();
    zoom.camera.target = (Vec3::from(scene.camera.target) + shift).to_array();
    zoom.camera.height = scene.camera.height * 0.4;
    let (zoomed, zoom_layer) = render_scene(&zoom);

    let (w, h) = (scene.image.width as f32, scene.image.height as f32);
    let top = MARGIN + 2.0 * TEXT_LINE;
    let cw = MARGIN + 3.0 * (w + MARGIN) + COLORBAR_ROOM;
    let ch = top + h + MARGIN + TEXT_LINE;
    let mut c = canvas(cw as u32, ch as u32)?;
    let xs = [MARGIN, MARGIN + w + MARGIN, MARGIN + 2.0 * (w + MARGIN)];
    paste(&mut c, &still, xs[0], top);
    paste(&mut c, &glyphs, xs[1], top);
    paste(&mut c, &zoomed, xs[2], top);
    for x in xs {
        c.outline(
            &[(x, top), (x + w, top), (x + w, top + h), (x, top + h)],
            GREY,
            1.0,
        );
    }
    let n = |l: &GlyphLayer| {
        let [x0, _, x1, _] = field_rect(&scene);
        ((x1 - x0) / l.spacing).round() as u32
    };
    c.text(xs[0], MARGIN, TEXT, "(a) static image of the length", INK);
    c.text(
        xs[0],
        MARGIN + TEXT_LINE,
        TEXT,
        "one colour per field cell",
        INK,
    );
    c.text(xs[1], MARGIN, TEXT, "(b) interactive glyphs", INK);
    let sub_b = format!(
        "{} glyphs, {} per field width",
        layer.instances.len(),
        n(&layer)
    );
    c.text(xs[1], MARGIN + TEXT_LINE, TEXT, &sub_b, INK);
    c.text(xs[2], MARGIN, TEXT, "(c) zoomed in by 2.5", INK);
    let sub_c = format!("{} per field width; dots: (b)", n(&zoom_layer));
    c.text(xs[2], MARGIN + TEXT_LINE, TEXT, &sub_c, INK);

    // (b): where (c) looks, the ground under its viewport's corners.
    let zu = &zoom_layer.uniforms;
    let zinv = (zu.proj * zu.view).inverse();
    let (zw, zh) = (zu.viewport[0], zu.viewport[1]);
    let footprint: Option<Vec<Px>> = [(0.0, 0.0), (zw, 0.0), (zw, zh), (0.0, zh)]
        .iter()
        .map(|&(x, y)| {
            let g = ground_point(&zinv, zu, x, y)?;
            let p = world_to_window(&layer.uniforms, g.extend(0.0))?;
            Some(on_canvas(p, xs[1], top, h))
        })
        .collect();
    if let Some(f) = footprint {
        c.outline(&f, ACCENT, 2.0);
    }
    // (c): the glyphs of (b), which stay where they were.
    for inst in &layer.instances {
        if let Some(p) = world_to_window(zu, inst.center)
            && p.x >= 2.0
            && p.x <= w - 2.0
            && p.y >= 2.0
            && p.y <= h - 2.0
        {
            let q = on_canvas(p, xs[2], top, h);
            c.dot(q, 3.5, Rgba(255, 255, 255, 255));
            c.dot(q, 2.2, INK);
        }
    }
    let u = &layer.uniforms;
    colorbar(
        &mut c,
        xs[2] + w + MARGIN + 4.0,
        top + TEXT_LINE,
        h - TEXT_LINE,
        u.color_map,
        u.range,
        "length",
    );
    Ok(c.pixmap)
}

/// Fig. 5: the same glyphs coloured by their length and by the field's correlation
/// channel, each with its colour bar.
fn fig5() -> Result<Pixmap, CanvasSize> {
    let by_length = dunes_scene();
    let mut by_channel = dunes_scene();
    if let Some(g) = by_channel.glyphs.as_mut() {
        let channel = toml::Table::from_iter([("channel".to_string(), "correlation".into())]);
        g.insert("color_source".into(), channel.into());
        g.insert("color_map".into(), "plasma".into());
    }
    let (w, h) = (by_length.image.width as f32, by_length.image.height as f32);
    let top = MARGIN + TEXT_LINE;
    let cw = MARGIN + 2.0 * (w + MARGIN + COLORBAR_ROOM);
    let ch = top + h + MARGIN + TEXT_LINE;
    let mut c = canvas(cw as u32, ch as u32)?;
    let panels = [
        (&by_length, "(a) colour by length", "length"),
        (&by_channel, "(b) colour by correlation", "correlation"),
    ];
    for (k, (scene, title, bar)) in panels.into_iter().enumerate() {
        let x = MARGIN + k as f32 * (w + MARGIN + COLORBAR_ROOM);
        let (fb, layer) = render_scene(scene);
        paste(&mut c, &fb, x, top);
        c.outline(
            &[(x, top), (x + w, top), (x + w, top + h), (x, top + h)],
            GREY,
            1.0,
        );
        c.text(x, MARGIN, TEXT, title, INK);
        let u = &layer.uniforms;
        colorbar(
            &mut c,
            x + w + 10.0,
            top + TEXT_LINE,
            h - TEXT_LINE,
            u.color_map,
            u.range,
            bar,
        );
    }
    Ok(c.pixmap)
}

// ---------------------------------------------------------------------------------------
// Fig. 6: one glyph at three LOD factors.

const OBLIQUE: Shot = Shot {
    eye: Vec3::new(4.4, 2.6, 3.2),
    target: Vec3::new(0.0, -0.3, 0.0),
    up: Vec3::Z,
    fov_deg: 30.0,
    width: 300,
    height: 300,
};

/// The LOD factors of Fig. 6: coarse, middle, fine.
pub const FIG6_LOD_FACTORS: [f32; 3] = [24.0, 8.0, 2.0];

/// Fig. 6: the glyph shaded (top row) and with its triangles (bottom row) at three LOD
/// factors.
fn fig6() -> Result<Pixmap, CanvasSize> {
    let (w, h) = (OBLIQUE.width as f32, OBLIQUE.height as f32);
    let top = MARGIN + 2.0 * TEXT_LINE;
    let cw = MARGIN + 3.0 * (w + MARGIN);
    let ch = top + 2.0 * h + 2.0 * MARGIN;
    let mut c = canvas(cw as u32, ch as u32)?;
    let names = ["low", "middle", "high"];
    for (k, lod) in FIG6_LOD_FACTORS.into_iter().enumerate() {
        let layer = close_up_layer(OBLIQUE, lod);
        let (shaded, stats) = render_real(&layer);
        let mut wired = shaded.clone();
        let (caps, sides) = real_wire(&layer);
        draw_wire(&mut wired, &caps, WIRE_DARK, CLOSE_UP_BIAS);
        draw_wire(&mut wired, &sides, WIRE_DARK, CLOSE_UP_BIAS);
        let x = MARGIN + k as f32 * (w + MARGIN);
        for (row, fb) in [&shaded, &wired].into_iter().enumerate() {
            let y = top + row as f32 * (h + MARGIN);
            paste(&mut c, fb, x, y);
            c.outline(&[(x, y), (x + w, y), (x + w, y + h), (x, y + h)], GREY, 1.0);
        }
        let title = format!(
            "({}) {}: lod {} px",
            (b'a' + k as u8) as char,
            names[k],
            lod
        );
        c.text(x, MARGIN, TEXT, &title, INK);
        let sub = format!("{} triangles", stats.triangles_in);
        c.text(x, MARGIN + TEXT_LINE, TEXT, &sub, INK);
    }
    Ok(c.pixmap)
}

// ---------------------------------------------------------------------------------------
// Fig. 7: the generation steps.

/// Fig. 7's intermediate constructions (steps 1-5; step 6 is the real program).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Step {
    /// Two unit cubes, open at the top, untessellated.
    Cubes,
    /// The tail scaled by 1/2 in x and z and by the length in y.
    TailScaled,
    /// Tessellated with the control stage's levels, still flat.
    Tessellated,
    /// Projected onto the unit cylinder (caps blended), not tapered.
    Cylinders,
    /// The head tapered: the real evaluation's positions and normals.
    Tapered,
}

/// The levels of an untessellated patch: one quad, two triangles.
const UNTESSELLATED: ([f32; 4], [f32; 2]) = ([1.0; 4], [1.0; 2]);

/// A step's local position and normal at (u, v) of `part`, and whether the tail's
/// scale applies. An illustration of the construction, not the program: only
/// [`Step::Tapered`] is the real evaluation ([`surface`]).
fn step_surface(step: Step, c: [Vec3; 4], part: u32, u: f32, v: f32) -> (Vec3, Vec3, bool) {
    let p = bilinear(c, u, v);
    let (cap, head) = (is_cap(part), is_head(part));
    match step {
        Step::Cubes | Step::TailScaled | Step::Tessellated => {
            let n = (c[1] - c[0]).cross(c[3] - c[0]).normalize_or_zero();
            (p, n, step != Step::Cubes)
        }
        Step::Cylinders => {
            // The real evaluation with the taper left out.
            let (local, n) = surface(p, u, v, cap, false);
            (local, n, true)
        }
        Step::Tapered => {
            let (local, n) = surface(p, u, v, cap, head);
            (local, n, true)
        }
    }
}

fn step_world(step: Step, verts: &[GlyphVertex], part: u32, c: [f32; 3]) -> (Vec3, Vec3) {
    let g = &verts[0];
    let head = is_head(part);
    let corners = [
        verts[0].local,
        verts[1].local,
        verts[2].local,
        verts[3].local,
    ];
    let (local, n, tail_scale) = step_surface(step, corners, part, c[0], c[1]);
    // Without the tail's scale the tail cube is drawn like the head cube.
    let world = to_world(local, head || !tail_scale, g.length, 1.0, g.dir, g.center);
    (world, rotate(n, g.dir))
}

/// Fig. 7's steps 1-5 as a program: the real vertex and control stages (levels forced
/// to 1 before tessellation), [`step_surface`] as the evaluation, and a Lambert-shaded
/// head in green and tail in red as in the paper's figure.
struct StepProgram {
    step: Step,
    uniforms: GlyphUniforms,
}

const HEAD_GREEN: [f32; 3] = [0.30, 0.72, 0.33];
const TAIL_RED: [f32; 3] = [0.86, 0.30, 0.27];

impl Program for StepProgram {
    type Input = Vec<GlyphInstance>;
    type Vertex = GlyphVertex;
    type Patch = GlyphPatch;

    fn patch_vertices(&self) -> usize {
        4
    }

    fn layout(&self) -> TessLayout {
        LAYOUT
    }

    fn vertex(&self, input: &Vec<GlyphInstance>, instance: u32, v: u32) -> GlyphVertex {
        let local = Vec3::from(CUBE[(v % VERTICES_PER_GLYPH) as usize]);
        vertex::vertex(local, &input[instance as usize], &self.uniforms, instance)
    }

    fn control(&self, v: &[GlyphVertex], primitive_id: u32) -> PatchControl<GlyphPatch> {
        let mut c = control::control(v, primitive_id, &self.uniforms);
        let live = c.outer.iter().any(|&l| l > 0.0);
        if live && matches!(self.step, Step::Cubes | Step::TailScaled) {
            (c.outer, c.inner) = UNTESSELLATED;
        }
        c
    }

    fn evaluate(&self, v: &[GlyphVertex], patch: &GlyphPatch, tc: [f32; 3]) -> (Vec4, Varyings) {
        let part = patch.primitive_id % PATCHES_PER_GLYPH;
        let (world, nw) = step_world(self.step, v, part, tc);
        let u = &self.uniforms;
        let eye = mat_vec(&u.view, world.extend(1.0));
        let ne = mat3_vec(&u.view, nw);
        let mut out = [0.0; MAX_VARYINGS];
        let head = if is_head(part) { 1.0 } else { 0.0 };
        out[..7].copy_from_slice(&[eye.x, eye.y, eye.z, ne.x, ne.y, ne.z, head]);
        (mat_vec(&u.proj, eye), Varyings(out))
    }

    fn fragment(&self, v: &Varyings, _f: &Fragment) -> Option<FragmentOut> {
        let [ex, ey, ez, nx, ny, nz, head, ..] = v.0;
        let e = Vec3::new(ex, ey, ez).normalize_or_zero();
        let n = Vec3::new(nx, ny, nz).normalize_or_zero();
        // Both facings lit: the open cubes show their insides.
        let nl = n.dot(-e).abs();
        let base = if head > 0.5 { HEAD_GREEN } else { TAIL_RED };
        let light = shading::AMBIENT + shading::DIFFUSE * nl;
        let c = base.map(|b| (b * light).clamp(0.0, 1.0));
        Some(FragmentOut {
            color: [c[0], c[1], c[2], 1.0],
            id: 1,
        })
    }
}

const STEPS_SHOT: Shot = Shot {
    eye: Vec3::new(3.4, 2.3, 4.4),
    target: Vec3::new(0.0, -0.3, 0.0),
    up: Vec3::Y,
    fov_deg: 40.0,
    width: 260,
    height: 260,
};

/// The LOD factor of Fig. 7's tessellated steps: coarse enough to count the segments.
const STEPS_LOD: f32 = 14.0;

fn fig7() -> Result<Pixmap, CanvasSize> {
    let (w, h) = (STEPS_SHOT.width as f32, STEPS_SHOT.height as f32);
    let row = 2.0 * TEXT_LINE + h + MARGIN;
    let cw = MARGIN + 3.0 * (w + MARGIN);
    let ch = MARGIN + 2.0 * row;
    let mut c = canvas(cw as u32, ch as u32)?;
    let layer = close_up_layer(STEPS_SHOT, STEPS_LOD);
    let u = layer.uniforms;
    let titles = [
        ("1 two open cubes", "head 0-4 green, tail 5-9 red"),
        ("2 tail scaled", "x, z by 1/2, y by the length"),
        ("3 tessellated", "levels from the screen size"),
        ("4 onto cylinders", "x-z normalised, caps blended"),
        ("5 head tapered", "normals for shading"),
        ("6 shaded", "phong, colour-mapped"),
    ];
    let steps = [
        Step::Cubes,
        Step::TailScaled,
        Step::Tessellated,
        Step::Cylinders,
        Step::Tapered,
    ];
    for (k, (title, sub)) in titles.iter().enumerate() {
        let x = MARGIN + (k % 3) as f32 * (w + MARGIN);
        let y = MARGIN + (k / 3) as f32 * row;
        let top = y + 2.0 * TEXT_LINE;
        let fb = match steps.get(k) {
            Some(&step) => {
                let program = StepProgram { step, uniforms: u };
                let (mut fb, _) = render_program(&program, &layer);
                let forced = matches!(step, Step::Cubes | Step::TailScaled);
                let patches =
                    tessellate_glyph(&layer.instances[0], 0, &u, forced.then_some(UNTESSELLATED));
                let mut wire = Vec::new();
                let mut normals = Vec::new();
                for p in &patches {
                    let pos = |tc: [f32; 3]| {
                        world_to_window(&u, step_world(step, &p.verts, p.part, tc).0)
                    };
                    if forced {
                        // The patch outlines, without the diagonal of the two triangles.
                        let q = [
                            [0.0, 0.0, 0.0],
                            [1.0, 0.0, 0.0],
                            [1.0, 1.0, 0.0],
                            [0.0, 1.0, 0.0],
                        ];
                        for i in 0..4 {
                            if let (Some(a), Some(b)) = (pos(q[i]), pos(q[(i + 1) % 4])) {
                                wire.push((a, b));
                            }
                        }
                    } else {
                        wire.extend(patch_edges(p, pos));
                    }
                    if step == Step::Tapered && !is_cap(p.part) {
                        // At the rim and mid-height only: the apex would be a tangle.
                        for &tc in p.tess.coords.iter().filter(|t| t[1] == 0.0 || t[1] == 0.5) {
                            let (wp, n) = step_world(step, &p.verts, p.part, tc);
                            let toward = STEPS_SHOT.eye - wp;
                            if n.dot(toward) > 0.0
                                && let (Some(a), Some(b)) = (
                                    world_to_window(&u, wp),
                                    world_to_window(&u, wp + n.normalize_or_zero() * 0.3),
                                )
                            {
                                normals.push((a, b));
                            }
                        }
                    }
                }
                draw_wire(&mut fb, &wire, [0.05, 0.05, 0.1, 1.0], CLOSE_UP_BIAS);
                // Normals start on the surface and leave it: test only their base.
                let rect = fb.rect();
                for &(a, b) in &normals {
                    let (ax, ay) = (a.x as u32, a.y as u32);
                    if ax >= fb.width() || ay >= fb.height() {
                        continue;
                    }
                    if a.z > fb.depth()[fb.index(ax, ay)] + CLOSE_UP_BIAS {
                        continue;
                    }
                    if let Some(line) = Line::setup([a.x, a.y], [b.x, b.y]) {
                        line.rasterize(rect, |x, y, _| {
                            fb.put_color(x, y, [0.1, 0.1, 0.9, 1.0], false)
                        });
                    }
                }
                fb
            }
            None => {
                let (mut fb, _) = render_real(&layer);
                let (caps, sides) = real_wire(&layer);
                let faint = [0.0, 0.0, 0.0, 0.18];
                let rect_wire: Vec<_> = caps.into_iter().chain(sides).collect();
                // Faint, so the shading reads first.
                let rect = fb.rect();
                for &(a, b) in &rect_wire {
                    let Some(line) = Line::setup([a.x, a.y], [b.x, b.y]) else {
                        continue;
                    };
                    line.rasterize(rect, |px, py, t| {
                        let z = a.z + (b.z - a.z) * t;
                        let i = fb.index(px, py);
                        if z <= fb.depth()[i] + CLOSE_UP_BIAS {
                            fb.put_color(px, py, faint, true);
                        }
                    });
                }
                fb
            }
        };
        paste(&mut c, &fb, x, top);
        c.outline(
            &[(x, top), (x + w, top), (x + w, top + h), (x, top + h)],
            GREY,
            1.0,
        );
        c.text(x, y, TEXT, title, INK);
        c.text(x, y + TEXT_LINE, 1, sub, INK);
    }
    Ok(c.pixmap)
}

// ---------------------------------------------------------------------------------------
// Fig. 8: cap against side tessellation.

const BEHIND: Shot = Shot {
    eye: Vec3::new(1.3, -7.0, 1.8),
    target: Vec3::new(0.0, -0.5, 0.0),
    up: Vec3::Z,
    fov_deg: 30.0,
    width: 300,
    height: 300,
};

const SIDE: Shot = Shot {
    eye: Vec3::new(6.5, -0.6, 1.4),
    target: Vec3::new(0.0, -0.25, 0.0),
    up: Vec3::Z,
    fov_deg: 30.0,
    width: 300,
    height: 300,
};

const FIG8_LOD: f32 = 12.0;

/// One patch's (u, v) domain with its triangles, in a `side`-pixel square at (x, y),
/// u to the right and v up.
fn domain(c: &mut Canvas, x: f32, y: f32, side: f32, t: &Tessellation, color: Rgba) {
    let at = |p: [f32; 3]| (x + p[0] * side, y + side - p[1] * side);
    let mut segs = Vec::new();
    for tri in t.indices.chunks_exact(3) {
        for k in 0..3 {
            let (a, b) = (tri[k] as usize, tri[(k + 1) % 3] as usize);
            segs.push((at(t.coords[a]), at(t.coords[b])));
        }
    }
    c.segments(&segs, color, 1.0);
}

fn levels_text(c: &PatchControl<GlyphPatch>) -> (String, String) {
    let f = |v: &[f32]| {
        v.iter()
            .map(|l| format!("{}", l.ceil()))
            .collect::<Vec<_>>()
            .join(" ")
    };
    (
        format!("outer {}", f(&c.outer)),
        format!("inner {}", f(&c.inner)),
    )
}

fn fig8() -> Result<Pixmap, CanvasSize> {
    let (w, h) = (BEHIND.width as f32, BEHIND.height as f32);
    let dside = 200.0;
    let top = MARGIN + 2.0 * TEXT_LINE;
    let cw = MARGIN + 2.0 * (w + MARGIN) + 2.0 * (dside + 5.0 * MARGIN);
    let ch = top + h + MARGIN;
    let mut c = canvas(cw as u32, ch as u32)?;
    let shots = [(BEHIND, "(a) from behind"), (SIDE, "(b) from the side")];
    for (k, (shot, title)) in shots.into_iter().enumerate() {
        let layer = close_up_layer(shot, FIG8_LOD);
        let (mut fb, _) = render_real(&layer);
        let (caps, sides) = real_wire(&layer);
        draw_wire(&mut fb, &sides, WIRE_SIDE, CLOSE_UP_BIAS);
        draw_wire(&mut fb, &caps, WIRE_CAP, CLOSE_UP_BIAS);
        let x = MARGIN + k as f32 * (w + MARGIN);
        paste(&mut c, &fb, x, top);
        c.outline(
            &[(x, top), (x + w, top), (x + w, top + h), (x, top + h)],
            GREY,
            1.0,
        );
        c.text(x, MARGIN, TEXT, title, INK);
    }
    c.text(
        MARGIN,
        MARGIN + TEXT_LINE,
        TEXT,
        "orange: caps, blue: sides",
        INK,
    );
    // The (u, v) domains of the tail's cap and one tail side as the control stage
    // levels them in view (a).
    let layer = close_up_layer(BEHIND, FIG8_LOD);
    let patches = tessellate_glyph(&layer.instances[0], 0, &layer.uniforms, None);
    let cap = patches.iter().find(|p| p.part == 5);
    let side = patches.iter().find(|p| p.part == 6);
    let x0 = MARGIN + 2.0 * (w + MARGIN) + MARGIN;
    for (k, (p, name, color)) in [
        (cap, "(c) tail cap domain", ACCENT),
        (side, "(d) tail side domain", WIRE),
    ]
    .into_iter()
    .enumerate()
    {
        let x = x0 + k as f32 * (dside + 5.0 * MARGIN);
        c.text(x, MARGIN, TEXT, name, INK);
        let Some(p) = p else { continue };
        let y = top + 2.0 * TEXT_LINE;
        domain(&mut c, x, y, dside, &p.tess, color);
        let (o, i) = levels_text(&p.control);
        c.text(x, top, TEXT, &o, INK);
        c.text(x, top + TEXT_LINE, TEXT, &i, INK);
        c.text(x, y + dside + 6.0, 1, "u to the right, v up", INK);
    }
    Ok(c.pixmap)
}

// ---------------------------------------------------------------------------------------
// Fig. 9: the cone normal.

/// The paper's cone normal (section 3.3.2): y = 0.5/sqrt(1.25), the x-z direction scaled
/// by 1.25/sqrt(1.25).
pub const PAPER_CONE_Y: f32 = 0.447_213_6;
pub const PAPER_CONE_XZ: f32 = 1.118_034;

/// The angle in degrees between the paper's cone normal and the exact normal of the cone
/// as built (apex one unit above a unit-radius base: 45 degrees), and the paper normal's
/// length.
#[must_use]
pub fn paper_normal_error() -> (f32, f32) {
    let paper = Vec2::new(PAPER_CONE_XZ, PAPER_CONE_Y);
    let exact = Vec2::new(CONE_NORMAL, CONE_NORMAL);
    let cos = paper.dot(exact) / (paper.length() * exact.length());
    (libm::acosf(cos.min(1.0)).to_degrees(), paper.length())
}

/// The real program with the head's side normals replaced by the paper's.
struct PaperNormalProgram {
    real: crate::glyph::GlyphProgram,
}

impl Program for PaperNormalProgram {
    type Input = Vec<GlyphInstance>;
    type Vertex = GlyphVertex;
    type Patch = GlyphPatch;

    fn patch_vertices(&self) -> usize {
        self.real.patch_vertices()
    }

    fn layout(&self) -> TessLayout {
        self.real.layout()
    }

    fn vertex(&self, input: &Vec<GlyphInstance>, instance: u32, v: u32) -> GlyphVertex {
        self.real.vertex(input, instance, v)
    }

    fn control(&self, v: &[GlyphVertex], primitive_id: u32) -> PatchControl<GlyphPatch> {
        self.real.control(v, primitive_id)
    }

    fn evaluate(&self, v: &[GlyphVertex], patch: &GlyphPatch, tc: [f32; 3]) -> (Vec4, Varyings) {
        let (pos, mut out) = self.real.evaluate(v, patch, tc);
        let part = patch.primitive_id % PATCHES_PER_GLYPH;
        if is_head(part) && !is_cap(part) {
            let p = bilinear(
                [v[0].local, v[1].local, v[2].local, v[3].local],
                tc[0],
                tc[1],
            );
            let r = libm::sqrtf(p.x * p.x + p.z * p.z);
            if r > 0.0 {
                let n = Vec3::new(
                    p.x / r * PAPER_CONE_XZ,
                    PAPER_CONE_Y,
                    p.z / r * PAPER_CONE_XZ,
                );
                let u = &self.real.uniforms;
                let ne = mat3_vec(&u.view, rotate(n, v[0].dir));
                out.0[3..6].copy_from_slice(&[ne.x, ne.y, ne.z]);
            }
        }
        (pos, out)
    }

    fn fragment(&self, v: &Varyings, f: &Fragment) -> Option<FragmentOut> {
        self.real.fragment(v, f)
    }
}

const CONE_SHOT: Shot = Shot {
    eye: Vec3::new(5.2, 1.8, 2.6),
    target: Vec3::new(0.0, -0.2, 0.0),
    up: Vec3::Z,
    fov_deg: 36.0,
    width: 300,
    height: 300,
};

/// An arrow from `a` along `d` (canvas pixels).
fn arrow(c: &mut Canvas, a: Px, d: Px, color: Rgba) {
    let b = (a.0 + d.0, a.1 + d.1);
    c.line(a, b, color, 2.5);
    let len = (d.0 * d.0 + d.1 * d.1).sqrt().max(1e-6);
    let (ux, uy) = (d.0 / len, d.1 / len);
    let s = 9.0;
    let l = (b.0 - ux * s - uy * s * 0.5, b.1 - uy * s + ux * s * 0.5);
    let r = (b.0 - ux * s + uy * s * 0.5, b.1 - uy * s - ux * s * 0.5);
    c.polygon(&[b, l, r], color);
}

fn fig9() -> Result<Pixmap, CanvasSize> {
    let (w, h) = (CONE_SHOT.width as f32, CONE_SHOT.height as f32);
    let top = MARGIN + 2.0 * TEXT_LINE;
    let profile_w = 340.0;
    let cw = MARGIN + profile_w + MARGIN + 2.0 * (w + MARGIN);
    let ch = top + h + MARGIN + 4.0 * TEXT_LINE;
    let mut c = canvas(cw as u32, ch as u32)?;
    let (err, len) = paper_normal_error();

    // (a) the head's profile, r to the right and y (the glyph's axis) up.
    let scale = 120.0;
    let (ox, oy) = (MARGIN + profile_w * 0.5, top + h * 0.72);
    let at = |r: f32, y: f32| (ox + r * scale, oy - y * scale);
    c.polygon(
        &[at(-1.0, 0.0), at(0.0, 1.0), at(1.0, 0.0)],
        Rgba(200, 225, 200, 255),
    );
    c.polygon(
        &[at(-0.5, 0.0), at(0.5, 0.0), at(0.5, -0.6), at(-0.5, -0.6)],
        Rgba(235, 200, 195, 255),
    );
    c.outline(&[at(-1.0, 0.0), at(0.0, 1.0), at(1.0, 0.0)], INK, 1.5);
    c.line(at(0.0, -0.7), at(0.0, 1.25), GREY, 1.0);
    c.text(at(0.0, 1.25).0 + 4.0, at(0.0, 1.25).1, TEXT, "y", INK);
    c.text(at(1.0, 0.0).0 + 4.0, at(1.0, 0.0).1 - 20.0, TEXT, "r", INK);
    let exact = Vec2::new(CONE_NORMAL, CONE_NORMAL);
    let paper = Vec2::new(PAPER_CONE_XZ, PAPER_CONE_Y);
    let arrow_len = 0.55;
    for t in [0.2f32, 0.5, 0.8] {
        let base = at(1.0 - t, t);
        let d = |n: Vec2| (n.x * arrow_len * scale, -n.y * arrow_len * scale);
        arrow(&mut c, base, d(paper), ACCENT);
        arrow(&mut c, base, d(exact), WIRE);
    }
    c.text(MARGIN, MARGIN, TEXT, "(a) the cone as built", INK);
    c.text(
        MARGIN,
        MARGIN + TEXT_LINE,
        TEXT,
        "r = 1 - y, apex at y = 1",
        INK,
    );
    let ly = top + h + 4.0;
    c.text(MARGIN, ly, TEXT, "blue: exact, unit, 45.0 deg", WIRE);
    let paper_label = format!("orange: paper, length {len:.2}, {:.1} deg", 45.0 - err);
    c.text(MARGIN, ly + TEXT_LINE, TEXT, &paper_label, ACCENT);

    // (b), (c): the real program against the paper's normal, at a fine LOD so that only
    // the normals differ.
    let layer = close_up_layer(CONE_SHOT, 2.0);
    let (exact_fb, _) = render_real(&layer);
    let paper_program = PaperNormalProgram {
        real: layer.program(),
    };
    let (paper_fb, _) = render_program(&paper_program, &layer);
    let x1 = MARGIN + profile_w + MARGIN;
    let panels = [
        (&exact_fb, "(b) exact normal", "(what both paths use)"),
        (&paper_fb, "(c) the paper normal", ""),
    ];
    for (k, (fb, title, sub)) in panels.into_iter().enumerate() {
        let x = x1 + k as f32 * (w + MARGIN);
        paste(&mut c, fb, x, top);
        c.outline(
            &[(x, top), (x + w, top), (x + w, top + h), (x, top + h)],
            GREY,
            1.0,
        );
        c.text(x, MARGIN, TEXT, title, INK);
        c.text(x, MARGIN + TEXT_LINE, TEXT, sub, INK);
    }
    let e = format!("angular error {err:.1} deg");
    c.text(x1 + w + MARGIN, MARGIN + TEXT_LINE, TEXT, &e, INK);
    let note = "the fragment stage normalises the normal: only its direction counts";
    c.text(MARGIN, ly + 2.5 * TEXT_LINE, TEXT, note, INK);
    Ok(c.pixmap)
}
