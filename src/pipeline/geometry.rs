//! The geometry half of a draw, one patch at a time: vertex stage, control stage,
//! primitive generator, evaluation stage, primitive assembly, clipping, perspective
//! divide, viewport transform and rasterizer set-up.
//!
//! Patches are independent of each other, so they are processed in parallel; each
//! appends its window vertices and primitives to a [`Geometry`] buffer, which a draw
//! fills with a run of consecutive patches and reuses from one batch to the next.

use super::clip::{ClipPlanes, ClipVertex, MAX_CLIPPED, point_inside};
use super::{Draw, PolygonMode, Program, State, Stats, Varyings};
use crate::raster::{FillRule, Line, LineTies, MAX_WINDOW_COORD, Point, Rect, Triangle};
use crate::tess::{Mode, PrimitiveKind, TessCache, TessParams};

/// A vertex after the perspective divide and the viewport transform.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct WindowVertex {
    pub x: f32,
    pub y: f32,
    /// Window depth, `z_ndc * 0.5 + 0.5`.
    pub z: f32,
    /// `1 / w_clip`: the perspective-correction weight and `gl_FragCoord.w`.
    pub inv_w: f32,
    pub varyings: Varyings,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Shape {
    Triangle(Triangle),
    Line(Line),
    Point(Point),
}

/// A primitive ready for rasterization: its set-up and its vertices (indices into its
/// buffer's [`Geometry::vertices`]; a line uses two, a point one).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Primitive {
    pub shape: Shape,
    pub vertices: [u32; 3],
    pub front_facing: bool,
    pub primitive_id: u32,
    /// The covered pixels' bounds, within the framebuffer.
    pub bounds: Rect,
}

/// The geometry of a run of patches, in submission order.
#[derive(Debug, Default)]
pub(crate) struct Geometry {
    pub vertices: Vec<WindowVertex>,
    pub primitives: Vec<Primitive>,
    pub stats: Stats,
}

impl Geometry {
    /// Empties it and keeps its memory.
    pub fn clear(&mut self) {
        self.vertices.clear();
        self.primitives.clear();
        self.stats = Stats::default();
    }
}

/// What every patch of a draw shares: fixed-function state and the viewport.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Fixed {
    pub planes: ClipPlanes,
    /// Half the viewport's width and height: GL 4.6 section 13.8.1's `p_x / 2`,
    /// `p_y / 2`, and also `o_x`, `o_y` since the viewport starts at the origin.
    pub half: [f32; 2],
    pub screen: Rect,
    pub fill_rule: FillRule,
    pub cull_back: bool,
    pub point_size: f32,
    pub polygon_mode: PolygonMode,
}

impl Fixed {
    pub fn new(state: &State, width: u32, height: u32) -> Fixed {
        let half = [width as f32 * 0.5, height as f32 * 0.5];
        // The guard band reaches MAX_WINDOW_COORD / 2 pixels beyond the viewport's
        // centre, so with viewports up to MAX_IMAGE_SIDE = MAX_WINDOW_COORD / 2 every
        // window coordinate stays within MAX_WINDOW_COORD.
        let band = MAX_WINDOW_COORD * 0.5;
        let planes = ClipPlanes {
            gx: band / half[0].max(0.5),
            gy: band / half[1].max(0.5),
        };
        Fixed {
            planes,
            half,
            screen: Rect::new(0, 0, width, height),
            fill_rule: state.fill_rule,
            cull_back: state.cull_back,
            point_size: state.point_size,
            polygon_mode: state.polygon_mode,
        }
    }

    /// Perspective divide (GL 4.6 section 13.8) and viewport transform (section
    /// 13.8.1, `glViewport(0, 0, w, h)`, `glDepthRange(0, 1)`).
    #[inline]
    fn window(&self, v: &ClipVertex) -> WindowVertex {
        let inv_w = 1.0 / v.pos.w;
        let ndc = [v.pos.x * inv_w, v.pos.y * inv_w, v.pos.z * inv_w];
        WindowVertex {
            x: ndc[0] * self.half[0] + self.half[0],
            y: ndc[1] * self.half[1] + self.half[1],
            z: ndc[2] * 0.5 + 0.5,
            inv_w,
            varyings: v.varyings,
        }
    }
}

/// One worker's reusable state for the geometry stages: the primitive generator's memo
/// and buffers that every patch needs only while it is processed.
pub(crate) struct Scratch<V> {
    pub cache: TessCache,
    vertices: Vec<V>,
    clip: Vec<ClipVertex>,
    outcodes: Vec<u8>,
    polygon: Vec<ClipVertex>,
}

impl<V> Scratch<V> {
    pub fn new() -> Scratch<V> {
        Scratch {
            cache: TessCache::new(),
            vertices: Vec::new(),
            clip: Vec::new(),
            outcodes: Vec::new(),
            polygon: Vec::with_capacity(MAX_CLIPPED),
        }
    }
}

/// Runs one patch (`patch` within `instance`) through the geometry stages and appends
/// what it yields to `out`.
pub(crate) fn patch_geometry<P: Program>(
    draw: &Draw<'_, P>,
    fixed: &Fixed,
    scratch: &mut Scratch<P::Vertex>,
    instance: u32,
    patch: u32,
    out: &mut Geometry,
) {
    let program = draw.program;
    let n = program.patch_vertices() as u32;
    let Scratch {
        cache,
        vertices,
        clip,
        outcodes,
        polygon,
    } = scratch;
    vertices.clear();
    vertices
        .extend((patch * n..(patch + 1) * n).map(|id| program.vertex(draw.input, instance, id)));
    let control = program.control(vertices, patch);
    let layout = program.layout();
    let params = TessParams {
        domain: layout.domain,
        spacing: layout.spacing,
        order: layout.order,
        point_mode: layout.point_mode,
        outer: control.outer,
        inner: control.inner,
    };
    // The primitive generator discards the patch itself when a relevant outer level is
    // <= 0 or NaN (GL 4.6 section 11.2.2).
    let tess = cache.get(&params, Mode::D3d11);
    clip.clear();
    clip.extend(tess.coords.iter().map(|&uvw| {
        let (pos, varyings) = program.evaluate(vertices, &control.patch, uvw);
        ClipVertex { pos, varyings }
    }));
    // The primitive generator's indices count from this patch's first vertex.
    let base = out.vertices.len() as u32;
    out.vertices.extend(clip.iter().map(|v| fixed.window(v)));
    out.stats.patches += 1;
    outcodes.clear();
    outcodes.extend(clip.iter().map(|v| fixed.planes.outcode(v.pos)));
    match tess.kind {
        PrimitiveKind::Triangles => {
            for t in tess.indices.chunks_exact(3) {
                out.stats.triangles_in += 1;
                let local = [t[0], t[1], t[2]];
                let codes = local.map(|i| outcodes[i as usize]);
                if codes[0] & codes[1] & codes[2] != 0 {
                    continue;
                }
                let idx = local.map(|i| base + i);
                if codes[0] | codes[1] | codes[2] == 0 {
                    out.stats.triangles_clipped += 1;
                    push_triangle(out, fixed, idx, patch);
                    continue;
                }
                let tri = local.map(|i| clip[i as usize]);
                fixed.planes.clip_triangle(tri, codes, polygon);
                if polygon.is_empty() {
                    continue;
                }
                // Keep the original vertices where clipping left them, so that their
                // window coordinates are shared with the unclipped neighbours.
                let mut ids = [0u32; MAX_CLIPPED];
                for (k, v) in polygon.iter().enumerate() {
                    ids[k] = match tri.iter().position(|t| t == v) {
                        Some(j) => idx[j],
                        None => {
                            out.vertices.push(fixed.window(v));
                            out.vertices.len() as u32 - 1
                        }
                    };
                }
                let ids = &ids[..polygon.len()];
                // A fan around the first vertex, in the triangle's winding.
                for k in 1..ids.len() - 1 {
                    out.stats.triangles_clipped += 1;
                    push_triangle(out, fixed, [ids[0], ids[k], ids[k + 1]], patch);
                }
            }
        }
        PrimitiveKind::Lines => {
            for l in tess.indices.chunks_exact(2) {
                out.stats.lines_in += 1;
                let (a, b) = (l[0] as usize, l[1] as usize);
                if outcodes[a] & outcodes[b] != 0 {
                    continue;
                }
                let ends = if outcodes[a] | outcodes[b] == 0 {
                    [base + l[0], base + l[1]]
                } else {
                    let Some((ca, cb)) = fixed.planes.clip_line(clip[a], clip[b]) else {
                        continue;
                    };
                    let mut ends = [base + l[0], base + l[1]];
                    for (end, (v, orig)) in ends.iter_mut().zip([(ca, a), (cb, b)]) {
                        if v != clip[orig] {
                            out.vertices.push(fixed.window(&v));
                            *end = out.vertices.len() as u32 - 1;
                        }
                    }
                    ends
                };
                let (wa, wb) = (
                    &out.vertices[ends[0] as usize],
                    &out.vertices[ends[1] as usize],
                );
                if let Some(line) =
                    Line::setup_with([wa.x, wa.y], [wb.x, wb.y], LineTies::LowerLeft)
                {
                    let bounds = line.bounds().intersect(&fixed.screen);
                    if !bounds.is_empty() {
                        out.primitives.push(Primitive {
                            shape: Shape::Line(line),
                            vertices: [ends[0], ends[1], ends[1]],
                            front_facing: true,
                            primitive_id: patch,
                            bounds,
                        });
                    }
                }
            }
        }
        PrimitiveKind::Points => {
            for &i in &tess.indices {
                out.stats.points_in += 1;
                if !point_inside(clip[i as usize].pos) {
                    continue;
                }
                let i = base + i;
                let w = &out.vertices[i as usize];
                if let Some(point) = Point::setup([w.x, w.y], fixed.point_size) {
                    let bounds = point.bounds().intersect(&fixed.screen);
                    if !bounds.is_empty() {
                        out.primitives.push(Primitive {
                            shape: Shape::Point(point),
                            vertices: [i, i, i],
                            front_facing: true,
                            primitive_id: patch,
                            bounds,
                        });
                    }
                }
            }
        }
    }
}

/// Sets up a triangle of window vertices, applying face culling (GL 4.6 section
/// 14.6.1: the facing is the sign of the window-space area, counter-clockwise front),
/// as its area or, in [`PolygonMode::Line`], as its three edges.
fn push_triangle(out: &mut Geometry, fixed: &Fixed, idx: [u32; 3], patch: u32) {
    let p = idx.map(|i| {
        let v = &out.vertices[i as usize];
        [v.x, v.y]
    });
    if fixed.polygon_mode == PolygonMode::Line {
        push_edges(out, fixed, p, idx, patch);
        return;
    }
    // A culled back face is known from the snapped area alone.
    let Some(tri) = Triangle::setup_culled(p, fixed.fill_rule, fixed.cull_back) else {
        return;
    };
    let bounds = tri.bounds().intersect(&fixed.screen);
    if bounds.is_empty() {
        return;
    }
    out.stats.triangles_rasterized += 1;
    out.primitives.push(Primitive {
        shape: Shape::Triangle(tri),
        vertices: idx,
        front_facing: tri.counter_clockwise(),
        primitive_id: patch,
        bounds,
    });
}

/// A triangle in [`PolygonMode::Line`]: its three edges as lines.
fn push_edges(out: &mut Geometry, fixed: &Fixed, p: [[f32; 2]; 3], idx: [u32; 3], patch: u32) {
    // A zero-area triangle has no facing to cull by; GL draws its edges all the same.
    let front_facing = Triangle::setup(p, fixed.fill_rule).is_none_or(|t| t.counter_clockwise());
    if fixed.cull_back && !front_facing {
        return;
    }
    let mut any = false;
    for k in 0..3 {
        let (a, b) = (idx[k], idx[(k + 1) % 3]);
        let Some(line) = Line::setup_with(p[k], p[(k + 1) % 3], LineTies::LowerLeft) else {
            continue;
        };
        let bounds = line.bounds().intersect(&fixed.screen);
        if bounds.is_empty() {
            continue;
        }
        any = true;
        out.primitives.push(Primitive {
            shape: Shape::Line(line),
            vertices: [a, b, b],
            front_facing,
            primitive_id: patch,
            bounds,
        });
    }
    out.stats.triangles_rasterized += u64::from(any);
}
