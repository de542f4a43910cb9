//! A draw call: geometry in parallel per patch, then rasterization and fragment shading
//! in parallel per screen tile.
//!
//! Determinism (DESIGN.md): the patches' geometry is collected in submission order
//! (instance by instance, patch by patch, primitives in the generator's emission
//! order). Every tile then walks the primitives overlapping it in that order and owns
//! its pixels exclusively, so the blending and depth order of every pixel is the
//! submission order whatever the number of threads or the order in which tiles run; a
//! fragment's inputs depend only on its primitive and its pixel. The only sums across
//! threads are the integer counters of [`Stats`].
//!
//! Fragment-stage calls follow an early depth test. This gives the same pixels as GL's
//! late test because a fragment stage here has no side effects and cannot write depth;
//! it saves shading hidden fragments.

use glam::Vec4;
use rayon::prelude::*;

use super::geometry::{Fixed, PatchGeometry, Scratch, Shape, WindowVertex, patch_geometry};
use super::{DepthFunc, Draw, Fragment, MAX_VARYINGS, Program, State, Varyings};
use crate::raster::{Framebuffer, Rect, blend};

/// The side of a square screen tile, in pixels.
pub const TILE: u32 = 64;

/// What a draw did, counted exactly (the counts do not depend on threads).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Stats {
    /// Patches run through the control stage (including those the primitive generator
    /// discarded).
    pub patches: u64,
    /// Triangles emitted by the primitive generator.
    pub triangles_in: u64,
    /// Triangles after clipping: the unclipped ones, plus the pieces of the clipped
    /// ones, less those wholly outside.
    pub triangles_clipped: u64,
    /// Triangles handed to the rasterizer: after clipping, less zero-area ones, culled
    /// back faces and those covering no pixel centre of the framebuffer.
    pub triangles_rasterized: u64,
    /// Line segments emitted by the primitive generator (isolines).
    pub lines_in: u64,
    /// Points emitted by the primitive generator (point mode).
    pub points_in: u64,
    /// Fragment-stage calls: covered pixels that passed the depth test.
    pub fragments_shaded: u64,
}

impl std::ops::AddAssign for Stats {
    fn add_assign(&mut self, o: Stats) {
        self.patches += o.patches;
        self.triangles_in += o.triangles_in;
        self.triangles_clipped += o.triangles_clipped;
        self.triangles_rasterized += o.triangles_rasterized;
        self.lines_in += o.lines_in;
        self.points_in += o.points_in;
        self.fragments_shaded += o.fragments_shaded;
    }
}

/// Runs one draw into the whole framebuffer (`glViewport(0, 0, fb.width, fb.height)`,
/// `glDepthRange(0, 1)`) and returns what it did. Work is spread over the current rayon
/// thread pool; the bytes written do not depend on its size.
pub fn draw<P: Program>(fb: &mut Framebuffer, state: &State, draw: &Draw<'_, P>) -> Stats {
    let n = draw.program.patch_vertices() as u32;
    if n == 0 {
        return Stats::default();
    }
    let per_instance = draw.vertices / n;
    let fixed = Fixed::new(state, fb.width(), fb.height());
    // Patches of one draw share few distinct level sets (a glyph's sides, say): each
    // worker keeps its own memo of the primitive generator.
    let patches: Vec<PatchGeometry> = (0..draw.instances as u64 * per_instance as u64)
        .into_par_iter()
        .map_init(Scratch::new, |scratch, k| {
            let (instance, patch) = (
                (k / per_instance as u64) as u32,
                (k % per_instance as u64) as u32,
            );
            patch_geometry(draw, &fixed, scratch, instance, patch)
        })
        .collect();
    let mut stats = Stats::default();
    for p in &patches {
        stats += p.stats;
    }

    // Binning, in submission order.
    let tiles_x = fb.width().div_ceil(TILE);
    let tiles_y = fb.height().div_ceil(TILE);
    let mut bins: Vec<Vec<(u32, u32)>> = vec![Vec::new(); (tiles_x * tiles_y) as usize];
    for (pi, p) in patches.iter().enumerate() {
        for (k, prim) in p.primitives.iter().enumerate() {
            let b = prim.bounds;
            for ty in b.y0 / TILE..=(b.y1 - 1) / TILE {
                for tx in b.x0 / TILE..=(b.x1 - 1) / TILE {
                    bins[(ty * tiles_x + tx) as usize].push((pi as u32, k as u32));
                }
            }
        }
    }

    let fb_ref = &*fb;
    let tiles: Vec<(Rect, Option<TileBuffers>, u64)> = bins
        .par_iter()
        .enumerate()
        .map(|(t, bin)| {
            let (tx, ty) = (t as u32 % tiles_x, t as u32 / tiles_x);
            let rect = Rect::new(
                tx * TILE,
                ty * TILE,
                ((tx + 1) * TILE).min(fb_ref.width()),
                ((ty + 1) * TILE).min(fb_ref.height()),
            );
            // A tile no primitive touches keeps the framebuffer as it is: no copies.
            if bin.is_empty() {
                return (rect, None, 0);
            }
            let mut buf = TileBuffers::load(fb_ref, rect);
            let shaded = shade_tile(draw, state, &patches, bin, rect, &mut buf);
            (rect, Some(buf), shaded)
        })
        .collect();
    for (rect, buf, shaded) in tiles {
        stats.fragments_shaded += shaded;
        if let Some(buf) = buf {
            buf.store(fb, rect);
        }
    }
    stats
}

/// A tile's copy of the framebuffer planes.
struct TileBuffers {
    color: Vec<[u8; 4]>,
    depth: Vec<f32>,
    ids: Vec<u32>,
}

impl TileBuffers {
    fn load(fb: &Framebuffer, r: Rect) -> TileBuffers {
        let mut t = TileBuffers {
            color: Vec::with_capacity((r.width() * r.height()) as usize),
            depth: Vec::with_capacity((r.width() * r.height()) as usize),
            ids: Vec::with_capacity((r.width() * r.height()) as usize),
        };
        for y in r.y0..r.y1 {
            let (a, b) = (fb.index(r.x0, y), fb.index(r.x1 - 1, y) + 1);
            t.color.extend_from_slice(&fb.color()[a..b]);
            t.depth.extend_from_slice(&fb.depth()[a..b]);
            t.ids.extend_from_slice(&fb.ids()[a..b]);
        }
        t
    }

    fn store(&self, fb: &mut Framebuffer, r: Rect) {
        let w = r.width() as usize;
        for (row, y) in (r.y0..r.y1).enumerate() {
            let a = fb.index(r.x0, y);
            let s = row * w;
            fb.color_mut()[a..a + w].copy_from_slice(&self.color[s..s + w]);
            fb.depth_mut()[a..a + w].copy_from_slice(&self.depth[s..s + w]);
            fb.ids_mut()[a..a + w].copy_from_slice(&self.ids[s..s + w]);
        }
    }
}

/// Rasterizes and shades a tile's primitives in submission order; returns the number
/// of fragment-stage calls.
fn shade_tile<P: Program>(
    draw: &Draw<'_, P>,
    state: &State,
    patches: &[PatchGeometry],
    bin: &[(u32, u32)],
    rect: Rect,
    buf: &mut TileBuffers,
) -> u64 {
    let program = draw.program;
    let width = rect.width() as usize;
    let mut shaded = 0u64;
    // The per-fragment tail: depth test (GL 4.6 section 17.3.4, GL_LESS), the
    // fragment stage, blending (section 17.3.6) and the writes.
    let mut emit = |x: u32,
                    y: u32,
                    z: f32,
                    varyings: &Varyings,
                    inv_w: f32,
                    front_facing: bool,
                    primitive_id: u32| {
        let i = (y - rect.y0) as usize * width + (x - rect.x0) as usize;
        // NaN depth fails both functions, as any comparison with NaN does.
        if state.depth_test {
            let passes = match state.depth_func {
                DepthFunc::Less => z < buf.depth[i],
                DepthFunc::LessEqual => z <= buf.depth[i],
            };
            if !passes {
                return;
            }
        }
        shaded += 1;
        let fragment = Fragment {
            x,
            y,
            frag_coord: Vec4::new(x as f32 + 0.5, y as f32 + 0.5, z, inv_w),
            front_facing,
            primitive_id,
        };
        if let Some(out) = program.fragment(varyings, &fragment) {
            if state.color_write {
                buf.color[i] = blend::resolve(out.color, buf.color[i], state.blend);
                buf.ids[i] = out.id;
            }
            if state.depth_test && state.depth_write {
                buf.depth[i] = z;
            }
        }
    };
    for &(pi, k) in bin {
        let patch = &patches[pi as usize];
        let prim = &patch.primitives[k as usize];
        let v = prim.vertices.map(|i| &patch.vertices[i as usize]);
        match &prim.shape {
            Shape::Triangle(tri) => tri.rasterize(rect, |x, y, w| {
                // Window depth: linear in screen space (GL 4.6 section 14.6.1, eq. 14.10).
                let z = w[0] * v[0].z + w[1] * v[1].z + w[2] * v[2].z;
                // Attributes: perspective-correct (eq. 14.9), the weights a/w_a, b/w_b,
                // c/w_c normalised by their sum, which is also 1/w at the fragment.
                let q = [w[0] * v[0].inv_w, w[1] * v[1].inv_w, w[2] * v[2].inv_w];
                let s = q[0] + q[1] + q[2];
                let r = 1.0 / s;
                let p = [q[0] * r, q[1] * r, q[2] * r];
                let varyings = interpolate(&[v[0], v[1], v[2]], &p);
                emit(x, y, z, &varyings, s, prim.front_facing, prim.primitive_id);
            }),
            Shape::Line(line) => line.rasterize(rect, |x, y, t| {
                // GL 4.6 section 14.5.1, eq. 14.5 (attributes) and 14.6 (depth).
                let w = [1.0 - t, t];
                let z = w[0] * v[0].z + w[1] * v[1].z;
                let q = [w[0] * v[0].inv_w, w[1] * v[1].inv_w];
                let s = q[0] + q[1];
                let r = 1.0 / s;
                let p = [q[0] * r, q[1] * r];
                let varyings = interpolate(&[v[0], v[1]], &p);
                emit(x, y, z, &varyings, s, prim.front_facing, prim.primitive_id);
            }),
            Shape::Point(point) => point.rasterize(rect, |x, y| {
                // GL 4.6 section 14.4: every fragment of a point takes the vertex's values.
                emit(
                    x,
                    y,
                    v[0].z,
                    &v[0].varyings,
                    v[0].inv_w,
                    true,
                    prim.primitive_id,
                );
            }),
        }
    }
    shaded
}

#[inline]
fn interpolate<const N: usize>(v: &[&WindowVertex; N], p: &[f32; N]) -> Varyings {
    let mut out = [0.0f32; MAX_VARYINGS];
    for (k, o) in out.iter_mut().enumerate() {
        let mut acc = p[0] * v[0].varyings.0[k];
        for j in 1..N {
            acc += p[j] * v[j].varyings.0[k];
        }
        *o = acc;
    }
    Varyings(out)
}
