//! A draw call: geometry in parallel per run of patches, then rasterization and fragment
//! shading in parallel per band of screen rows.
//!
//! Determinism (DESIGN.md): the patches' geometry is collected in submission order
//! (instance by instance, patch by patch, primitives in the generator's emission
//! order). Every band then walks the primitives overlapping it in that order and owns
//! its pixels exclusively, so the blending and depth order of every pixel is the
//! submission order whatever the number of threads or the order in which bands run; a
//! fragment's inputs depend only on its primitive and its pixel. The only sums across
//! threads are the integer counters of [`Stats`].
//!
//! Fragment-stage calls follow an early depth test. This gives the same pixels as GL's
//! late test because a fragment stage here has no side effects and cannot write depth;
//! it saves shading hidden fragments.

use glam::Vec4;
use rayon::prelude::*;

use std::sync::Mutex;

use super::geometry::{Fixed, Geometry, Scratch, Shape, WindowVertex, patch_geometry};
use super::lanes::Queue;
use super::{DepthFunc, Draw, Fragment, MAX_VARYINGS, Program, State, Varyings};
use crate::lanes::{self, Isa, Width};
use crate::raster::{Framebuffer, Rect, blend};

/// The rows of a band: the unit of the fragment work. A band is a contiguous run of
/// every plane of the framebuffer, so it is shaded in place; a band this low keeps two
/// threads busy (34 bands at 1080p) while a small primitive rarely spans two.
pub const BAND: u32 = 32;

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

/// Patches per geometry job. The jobs' boundaries are fixed by the patch count alone,
/// never by the threads, and each job's primitives are kept in submission order.
const CHUNK: u64 = 64;

/// The most jobs in a batch.
const BATCH: usize = 128;

/// The patches of the largest batch: a draw with more streams through in several.
pub const BATCH_PATCHES: u64 = BATCH as u64 * CHUNK;

/// Vertices and primitives a batch aims to hold at most. The patches' output varies
/// from a few triangles to the 8,192 of tessellation level 64, so a batch's job count
/// follows the output per job of the batch before: a draw of heavy patches streams
/// through in small batches and one of light patches in batches of [`BATCH`] jobs. A
/// batch then holds about this many, at most the first batch's [`FIRST_BATCH`] jobs of
/// level-64 patches, whatever the draw's size.
const BUDGET: usize = 1 << 19;

/// The jobs of a draw's first batch, when nothing is known of its patches' output; the
/// next batches grow by at most [`GROWTH`] times.
const FIRST_BATCH: usize = 2;
const GROWTH: usize = 4;

/// One geometry job's output and its primitives sorted by band.
#[derive(Default)]
struct Chunk {
    geometry: Geometry,
    /// `(band, primitive)` for every band a primitive's bounds overlap, sorted: a
    /// band's primitives are a contiguous run, in submission order.
    bins: Vec<(u32, u32)>,
}

impl Chunk {
    /// The primitives of band `b`, in submission order.
    fn band(&self, b: u32) -> &[(u32, u32)] {
        match (self.bins.first(), self.bins.last()) {
            (Some(first), Some(last)) if first.0 <= b && b <= last.0 => {
                let a = self.bins.partition_point(|e| e.0 < b);
                let n = self.bins[a..].partition_point(|e| e.0 == b);
                &self.bins[a..a + n]
            }
            _ => &[],
        }
    }
}

/// A band's rows of the three planes, written in place.
pub(super) struct Band<'a> {
    pub(super) rect: Rect,
    pub(super) color: &'a mut [[u8; 4]],
    pub(super) depth: &'a mut [f32],
    pub(super) ids: &'a mut [u32],
}

/// Runs one draw into the whole framebuffer (`glViewport(0, 0, fb.width, fb.height)`,
/// `glDepthRange(0, 1)`) and returns what it did. Work is spread over the current rayon
/// thread pool; the bytes written do not depend on its size.
///
/// The patches stream through in batches: a batch's geometry is made in parallel (jobs
/// of [`CHUNK`] patches, each binning its own primitives to bands), then every band
/// rasterizes the batch's primitives in order, and the next batch reuses the buffers.
/// A band's pixels see the primitives in submission order, batch after batch, so the
/// result is that of one pass over the whole draw.
pub fn draw<P: Program>(fb: &mut Framebuffer, state: &State, draw: &Draw<'_, P>) -> Stats {
    let n = draw.program.patch_vertices() as u32;
    if n == 0 {
        return Stats::default();
    }
    let per_instance = u64::from(draw.vertices / n);
    let total = u64::from(draw.instances) * per_instance;
    let fixed = Fixed::new(state, fb.width(), fb.height());
    // Read on the calling thread, where a test's override is set; the bands may run on
    // any worker.
    let lane_width = lanes::width();
    let (width, height) = (fb.width(), fb.height());
    let pixels = (width * BAND) as usize;
    let (color, depth, ids) = fb.planes_mut();
    let mut bands: Vec<Band<'_>> = color
        .chunks_mut(pixels)
        .zip(depth.chunks_mut(pixels))
        .zip(ids.chunks_mut(pixels))
        .enumerate()
        .map(|(b, ((color, depth), ids))| Band {
            rect: Rect::new(
                0,
                b as u32 * BAND,
                width,
                ((b as u32 + 1) * BAND).min(height),
            ),
            color,
            depth,
            ids,
        })
        .collect();
    // Patches of one draw share few distinct level sets (a glyph's sides, say): each
    // worker keeps one memo of the primitive generator for the whole draw. Which worker
    // runs a job changes only what the memo holds, never what it returns.
    let scratch: Vec<Mutex<Scratch<P::Vertex>>> = (0..rayon::current_num_threads())
        .map(|_| Mutex::new(Scratch::new()))
        .collect();
    let mut chunks = CHUNKS
        .lock()
        .map(|mut c| std::mem::take(&mut *c))
        .unwrap_or_default();
    let mut stats = Stats::default();
    let mut first = 0u64;
    let mut next_jobs = FIRST_BATCH;
    while first < total {
        let jobs = (total - first).div_ceil(CHUNK).min(next_jobs as u64) as usize;
        if chunks.len() < jobs {
            chunks.resize_with(jobs, Chunk::default);
        }
        let batch = &mut chunks[..jobs];
        batch.par_iter_mut().enumerate().for_each(|(j, chunk)| {
            let from = first + j as u64 * CHUNK;
            let to = (from + CHUNK).min(total);
            let worker = rayon::current_thread_index().unwrap_or(0) % scratch.len();
            let mut scratch = scratch[worker].lock().unwrap_or_else(|e| e.into_inner());
            chunk.geometry.clear();
            for k in from..to {
                let (instance, patch) = ((k / per_instance) as u32, (k % per_instance) as u32);
                patch_geometry(
                    draw,
                    &fixed,
                    &mut scratch,
                    instance,
                    patch,
                    &mut chunk.geometry,
                );
            }
            drop(scratch);
            chunk.bins.clear();
            for (k, prim) in chunk.geometry.primitives.iter().enumerate() {
                let b = prim.bounds;
                for band in b.y0 / BAND..=(b.y1 - 1) / BAND {
                    chunk.bins.push((band, k as u32));
                }
            }
            chunk.bins.sort_unstable();
        });
        first += jobs as u64 * CHUNK;
        let mut held = 0;
        for chunk in batch.iter() {
            stats += chunk.geometry.stats;
            held += chunk.geometry.vertices.len() + chunk.geometry.primitives.len();
        }
        // The batch sizes change where the memory goes, never the pixels: every band
        // sees the primitives in submission order however the patches are batched.
        let per_job = (held / jobs).max(1);
        next_jobs = (BUDGET / per_job).clamp(1, (jobs * GROWTH).min(BATCH));
        let batch = &*batch;
        stats.fragments_shaded += bands
            .par_iter_mut()
            .enumerate()
            .map(|(b, band)| {
                let b = b as u32;
                match lane_width {
                    Width::One => shade_batch(draw, state, batch, b, band, false),
                    Width::Lanes(Isa::Baseline) => shade_batch(draw, state, batch, b, band, true),
                    // SAFETY (both): `lanes::width` names only instruction sets the
                    // processor reports.
                    #[cfg(target_arch = "x86_64")]
                    Width::Lanes(Isa::Avx2) => unsafe {
                        shade_batch_avx2(draw, state, batch, b, band)
                    },
                    #[cfg(target_arch = "x86_64")]
                    Width::Lanes(Isa::Avx512) => unsafe {
                        shade_batch_avx512(draw, state, batch, b, band)
                    },
                    #[cfg(not(target_arch = "x86_64"))]
                    Width::Lanes(_) => shade_batch(draw, state, batch, b, band, true),
                }
            })
            .sum::<u64>();
    }
    // The buffers go back for the next draw, so that a frame's draws do not ask the
    // system for fresh (zeroed) pages each time.
    if let Ok(mut pool) = CHUNKS.lock() {
        *pool = chunks;
    }
    stats
}

/// Band `b`'s share of a batch: its primitives of every job, in submission order.
#[inline(always)]
fn shade_batch<P: Program>(
    draw: &Draw<'_, P>,
    state: &State,
    batch: &[Chunk],
    b: u32,
    band: &mut Band<'_>,
    lanes: bool,
) -> u64 {
    let mut shaded = 0;
    for chunk in batch {
        shaded += shade_band(draw, state, &chunk.geometry, chunk.band(b), band, lanes);
    }
    shaded
}

/// Defines `$name`: [`shade_batch`] with the lanes, compiled with `$features`. Everything
/// it calls down to the fragment programs is `#[inline(always)]`, so the whole band loop
/// is generated again for that instruction set.
macro_rules! shade_batch_for {
    ($name:ident, $features:literal, $doc:literal) => {
        #[doc = $doc]
        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = $features)]
        fn $name<P: Program>(
            draw: &Draw<'_, P>,
            state: &State,
            batch: &[Chunk],
            b: u32,
            band: &mut Band<'_>,
        ) -> u64 {
            shade_batch(draw, state, batch, b, band, true)
        }
    };
}

shade_batch_for!(
    shade_batch_avx2,
    "avx2,avx,sse4.2,popcnt",
    "[`shade_batch`] with the lanes on AVX2."
);
shade_batch_for!(
    shade_batch_avx512,
    "avx512f,avx512bw,avx512dq,avx512vl,avx2,avx,sse4.2,popcnt",
    "[`shade_batch`] with the lanes on AVX-512."
);

/// The geometry buffers between draws (at most [`BATCH`] jobs, holding about
/// [`BUDGET`] vertices and primitives).
static CHUNKS: Mutex<Vec<Chunk>> = Mutex::new(Vec::new());

/// Rasterizes and shades a band's primitives of one geometry job in submission order
/// (`bin` holds `(band, primitive)` pairs); returns the number of fragment-stage calls.
/// With `lanes`, triangles go through [`super::lanes::shade_triangle`]; lines and points
/// always go one pixel at a time. Inlined into [`lanes::run`]'s clone for the
/// instruction set.
#[inline(always)]
fn shade_band<P: Program>(
    draw: &Draw<'_, P>,
    state: &State,
    geometry: &Geometry,
    bin: &[(u32, u32)],
    buf: &mut Band<'_>,
    lanes: bool,
) -> u64 {
    let program = draw.program;
    let rect = buf.rect;
    let width = rect.width() as usize;
    let mut shaded = 0u64;
    // The per-fragment tail: depth test (GL 4.6 section 17.3.4, GL_LESS), the
    // fragment stage, blending (section 17.3.6) and the writes.
    let emit = |buf: &mut Band<'_>,
                shaded: &mut u64,
                x: u32,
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
        *shaded += 1;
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
    // Lanes only for a program that never discards (see `super::lanes`).
    let lanes = lanes && !P::DISCARDS;
    let mut queue = Queue::default();
    for &(_, k) in bin {
        let prim = &geometry.primitives[k as usize];
        let v = prim.vertices.map(|i| &geometry.vertices[i as usize]);
        if lanes && let Shape::Triangle(tri) = &prim.shape {
            shaded += super::lanes::shade_triangle(
                program,
                state,
                tri,
                v,
                prim.front_facing,
                prim.primitive_id,
                buf,
                &mut queue,
            );
            continue;
        }
        // What waits in the queue is written before anything else draws.
        queue.flush(program, state, buf);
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
                let varyings = interpolate(&[v[0], v[1], v[2]], &p, P::VARYINGS);
                emit(
                    buf,
                    &mut shaded,
                    x,
                    y,
                    z,
                    &varyings,
                    s,
                    prim.front_facing,
                    prim.primitive_id,
                );
            }),
            Shape::Line(line) => line.rasterize(rect, |x, y, t| {
                // GL 4.6 section 14.5.1, eq. 14.5 (attributes) and 14.6 (depth).
                let w = [1.0 - t, t];
                let z = w[0] * v[0].z + w[1] * v[1].z;
                let q = [w[0] * v[0].inv_w, w[1] * v[1].inv_w];
                let s = q[0] + q[1];
                let r = 1.0 / s;
                let p = [q[0] * r, q[1] * r];
                let varyings = interpolate(&[v[0], v[1]], &p, P::VARYINGS);
                emit(
                    buf,
                    &mut shaded,
                    x,
                    y,
                    z,
                    &varyings,
                    s,
                    prim.front_facing,
                    prim.primitive_id,
                );
            }),
            Shape::Point(point) => point.rasterize(rect, |x, y| {
                // GL 4.6 section 14.4: every fragment of a point takes the vertex's values.
                emit(
                    buf,
                    &mut shaded,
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
    queue.flush(program, state, buf);
    shaded
}

/// The first `used` varyings interpolated with the weights `p`; the others are 0.
#[inline]
fn interpolate<const N: usize>(v: &[&WindowVertex; N], p: &[f32; N], used: usize) -> Varyings {
    let mut out = [0.0f32; MAX_VARYINGS];
    for (k, o) in out.iter_mut().enumerate().take(used) {
        let mut acc = p[0] * v[0].varyings.0[k];
        for j in 1..N {
            acc += p[j] * v[j].varyings.0[k];
        }
        *o = acc;
    }
    Varyings(out)
}
