//! Triangles' fragments [`LANES`] at a time, for a program that never discards
//! ([`Program::DISCARDS`]).
//!
//! A triangle is rasterized [`LANES`] pixels of a row at a time
//! ([`Triangle::rasterize_lanes`]): coverage, depth, the perspective-correct weights and
//! the varyings are computed over the row's lanes, and the depth test passes or fails
//! each. A passing fragment writes its depth at once, as the one-lane tail does after
//! its fragment stage (which, never discarding, always returns a colour), and joins a
//! queue; a full queue runs the program's [`Program::fragment_lanes`] on [`LANES`]
//! fragments, of one triangle or of several, and writes their colours and ids in the
//! order they joined; a row whose [`LANES`] fragments all pass is shaded where it is,
//! after the queue is emptied. That order is the one-lane order, so blending reads what it
//! would have read, and every depth test sees the depths it would have seen; the
//! queue is emptied before anything else draws into the band. Every lane goes through
//! the operations of the one-lane tail in `draw.rs` in the same order, so the bytes
//! and the counts are the same ([`crate::lanes`]).

// Lane loops index several fixed-size arrays by the lane number: that is the shape
// the vectoriser turns into one instruction per operation.
#![allow(clippy::needless_range_loop)]

use super::draw::Band;
use super::geometry::WindowVertex;
use super::{
    DepthFunc, FragmentLanes, FragmentOutLanes, MAX_VARYINGS, Program, State, VaryingLanes,
};
use crate::lanes::{F32s, LANES, Mask};
use crate::raster::{Triangle, blend};

/// Fragments that passed the depth test, waiting for the fragment stage.
#[derive(Default)]
pub(super) struct Queue {
    len: usize,
    /// Each fragment's index in the band's planes.
    index: [usize; LANES],
    fragments: FragmentLanes,
    varyings: VaryingLanes,
}

impl Queue {
    /// Runs the fragment stage on the waiting fragments and writes them in order.
    #[inline(always)]
    pub(super) fn flush<P: Program>(&mut self, program: &P, state: &State, buf: &mut Band<'_>) {
        if self.len == 0 {
            return;
        }
        let mut active = Mask::default();
        for a in &mut active.0[..self.len] {
            *a = true;
        }
        let out = program.fragment_lanes(&self.varyings, &self.fragments, active);
        write(state, buf, &out, &self.index, self.len);
        self.len = 0;
    }
}

/// Writes the first `len` lanes of `out` at `index` in the band, in lane order.
#[inline(always)]
fn write(
    state: &State,
    buf: &mut Band<'_>,
    out: &FragmentOutLanes,
    index: &[usize; LANES],
    len: usize,
) {
    if state.blend {
        for k in 0..len {
            // A program that declares it never discards keeps every lane.
            let Some(o) = out.lane(k) else { continue };
            let i = index[k];
            buf.color[i] = blend::blend_src_over(o.color, buf.color[i]);
            buf.ids[i] = o.id;
        }
    } else {
        // `blend::resolve` without blending, channel by channel over the lanes.
        let rgba = [
            blend::to_unorm8_lanes(out.color[0]),
            blend::to_unorm8_lanes(out.color[1]),
            blend::to_unorm8_lanes(out.color[2]),
            blend::to_unorm8_lanes(out.color[3]),
        ];
        for k in 0..len {
            if !out.kept.0[k] {
                continue;
            }
            let i = index[k];
            buf.color[i] = [rgba[0][k], rgba[1][k], rgba[2][k], rgba[3][k]];
            buf.ids[i] = out.id[k];
        }
    }
}

/// Rasterizes one triangle into `buf`, its fragments' colours through `queue`; returns
/// the fragment-stage calls (counted at the depth test, as the one-lane tail counts
/// them).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(super) fn shade_triangle<P: Program>(
    program: &P,
    state: &State,
    tri: &Triangle,
    v: [&WindowVertex; 3],
    front_facing: bool,
    primitive_id: u32,
    buf: &mut Band<'_>,
    queue: &mut Queue,
) -> u64 {
    let rect = buf.rect;
    let width = rect.width() as usize;
    let color_write = state.color_write;
    let mut shaded = 0u64;
    // Inlined by force: a closure is a function of its own, and one left out of line
    // would be compiled without the caller's instruction set.
    tri.rasterize_lanes(
        rect,
        #[inline(always)]
        |x0, y, covered, w| {
            // The one-lane tail's arithmetic (draw.rs), lane by lane: window depth linear
            // in screen space, the attribute weights a/w_a, b/w_b, c/w_c normalised by
            // their sum.
            let z = w[0] * v[0].z + w[1] * v[1].z + w[2] * v[2].z;
            let i0 = (y - rect.y0) as usize * width + (x0 - rect.x0) as usize;
            let n = ((rect.x1 - x0) as usize).min(LANES);
            let mut pass = covered;
            if state.depth_test {
                // Eight depths where the row has them (one vector compare), else the
                // lanes there are.
                let mut held = [f32::NAN; LANES];
                match buf.depth.get(i0..i0 + LANES) {
                    Some(d) => held.copy_from_slice(d),
                    None => held[..n].copy_from_slice(&buf.depth[i0..i0 + n]),
                }
                // One loop per function, so that each is a vector compare.
                match state.depth_func {
                    DepthFunc::Less => {
                        for k in 0..LANES {
                            pass.0[k] &= z.0[k] < held[k];
                        }
                    }
                    DepthFunc::LessEqual => {
                        for k in 0..LANES {
                            pass.0[k] &= z.0[k] <= held[k];
                        }
                    }
                }
            }
            if !pass.any() {
                return;
            }
            shaded += u64::from(pass.count());
            let q = [w[0] * v[0].inv_w, w[1] * v[1].inv_w, w[2] * v[2].inv_w];
            let s = q[0] + q[1] + q[2];
            let r = 1.0 / s;
            let p = [q[0] * r, q[1] * r, q[2] * r];
            let mut varyings = [F32s::splat(0.0); MAX_VARYINGS];
            for (j, out) in varyings.iter_mut().enumerate().take(P::VARYINGS) {
                let mut acc = p[0] * v[0].varyings.0[j];
                acc = acc + p[1] * v[1].varyings.0[j];
                acc = acc + p[2] * v[2].varyings.0[j];
                *out = acc;
            }
            if color_write && pass.count() == LANES as u32 {
                // A whole row of lanes passes: shaded where it is, after what waits.
                queue.flush(program, state, buf);
                if state.depth_test && state.depth_write {
                    buf.depth[i0..i0 + LANES].copy_from_slice(&z.0);
                }
                let fragments = FragmentLanes {
                    x: std::array::from_fn(|k| x0 + k as u32),
                    y: [y; LANES],
                    z,
                    inv_w: s,
                    front_facing: Mask([front_facing; LANES]),
                    primitive_id: [primitive_id; LANES],
                };
                let out = program.fragment_lanes(&VaryingLanes(varyings), &fragments, pass);
                write(state, buf, &out, &std::array::from_fn(|k| i0 + k), LANES);
                return;
            }
            for k in 0..n {
                if !pass.0[k] {
                    continue;
                }
                let i = i0 + k;
                if state.depth_test && state.depth_write {
                    buf.depth[i] = z.0[k];
                }
                if !state.color_write {
                    continue;
                }
                let slot = queue.len;
                queue.index[slot] = i;
                let f = &mut queue.fragments;
                f.x[slot] = x0 + k as u32;
                f.y[slot] = y;
                f.z.0[slot] = z.0[k];
                f.inv_w.0[slot] = s.0[k];
                f.front_facing.0[slot] = front_facing;
                f.primitive_id[slot] = primitive_id;
                for (q, v) in queue.varyings.0.iter_mut().zip(&varyings).take(P::VARYINGS) {
                    q.0[slot] = v.0[k];
                }
                queue.len += 1;
                if queue.len == LANES {
                    queue.flush(program, state, buf);
                }
            }
        },
    );
    shaded
}
