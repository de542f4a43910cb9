//! Fig. 7: the glyph's construction step by step, from two open cubes to the shaded
//! arrow. Steps 1-5 are drawn by [`StepProgram`], a variant of the real program that
//! stops the construction early; step 6 is the real program.

use glam::{Vec3, Vec4};
use tiny_skia::Pixmap;

use super::close_up::{
    CLOSE_UP_BIAS, Shot, close_up_layer, draw_wire, real_wire, render_program, render_real,
};
use super::stages::{patch_edges, tessellate_glyph, world_to_window};
use super::{MARGIN, TEXT, TEXT_LINE, canvas, framed};
use crate::figures::CanvasSize;
use crate::figures::draw::INK;
use crate::glyph::evaluate::{bilinear, surface};
use crate::glyph::geometry::{CUBE, PATCHES_PER_GLYPH, VERTICES_PER_GLYPH, is_cap, is_head};
use crate::glyph::program::LAYOUT;
use crate::glyph::transform::{rotate, to_world};
use crate::glyph::{GlyphInstance, GlyphPatch, GlyphUniforms, GlyphVertex, control, vertex};
use crate::pipeline::{
    Fragment, FragmentOut, MAX_VARYINGS, PatchControl, Program, TessLayout, Varyings,
};
use crate::raster::Line;
use crate::stage_math::phong;
use crate::stage_math::transform::{mat_vec, mat3_vec};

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
    let world = to_world(
        local,
        head || !tail_scale,
        g.length,
        1.0,
        g.dir,
        g.tilt,
        g.center,
    );
    (world, rotate(n, g.dir, g.tilt))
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
        let light = phong::AMBIENT + phong::DIFFUSE * nl;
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

/// Fig. 7: steps 1-5 by [`StepProgram`], step 6 by the real program, in two rows of three.
pub(super) fn render() -> Result<Pixmap, CanvasSize> {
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
        framed(&mut c, &fb, x, top);
        c.text(x, y, TEXT, title, INK);
        c.text(x, y + TEXT_LINE, 1, sub, INK);
    }
    Ok(c.pixmap)
}
