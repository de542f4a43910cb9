//! The sub-pixel match around a whole-pixel one: the NCC on windows of epoch 2
//! interpolated at sub-pixel shifts, climbing on grids of finer and finer steps (1/2,
//! 1/4, 1/10, 1/20 px by default), then a least-squares match with an affine window
//! that starts from the grid's answer.
//!
//! Why the climb is organised as it is: the grid positions of every step are points of
//! one lattice of 1/200 px around the whole-pixel match, kept as integers, so a
//! position reached twice is the same number both times. A position evaluated before
//! (by an earlier climb of the same step, or by a coarser step) cannot beat the best
//! match found, which has already been compared with it, so it is not evaluated again:
//! the result is the one of evaluating every neighbour of every climb, for about 70% of
//! the windows (5.7 a climb instead of 8 on the pairs of
//! `benches/correlation_compare.py`). The neighbours of a climb are evaluated as one
//! block, so they share their 3 horizontal interpolation passes
//! ([`Window::ncc_block`]): the interpolation's weights are computed once per axis
//! instead of once per sample, and a tap row is filtered once for the 3 rows of
//! centres instead of once per window.

use super::image::Image;
use super::ncc::{Scratch, Window};

/// The lattice every grid position lies on, in pixels: each step below is a whole
/// number of it.
const UNIT: f64 = 0.005;

/// The oversampling steps, coarsest first: pixels and lattice units.
const STEPS: [(f64, i32); 6] = [
    (0.5, 100),
    (0.25, 50),
    (0.1, 20),
    (0.05, 10),
    (0.025, 5),
    (0.01, 2),
];

/// Buffers a node's refinement reuses from one node to the next.
#[derive(Default)]
pub(crate) struct Refiner {
    scratch: Scratch,
    /// Lattice positions evaluated for the current node.
    seen: Vec<[i32; 2]>,
}

impl Refiner {
    /// Sub-pixel match around the whole-pixel one at `(x0, y0)`: the NCC on
    /// interpolated windows, climbing on grids of steps 1/2, 1/4, 1/10, 1/20 px (down to
    /// `finest`), then least-squares matching from there, kept when it converges within
    /// a few steps of the grid's answer; `None` where the interpolated windows touch
    /// nodata.
    pub(crate) fn refine(
        &mut self,
        w: &Window,
        b: &Image,
        x0: f64,
        y0: f64,
        finest: f64,
    ) -> Option<Refined> {
        let at = |k: [i32; 2]| (x0 + f64::from(k[0]) * UNIT, y0 + f64::from(k[1]) * UNIT);
        let mut best = w.ncc_at(b, x0, y0, &mut self.scratch)?;
        let mut k = [0i32; 2];
        self.seen.clear();
        self.seen.push(k);
        let mut last = 1.0;
        for (s, units) in STEPS {
            if s < finest * (1.0 - 1e-9) {
                break;
            }
            last = s;
            // Climb: a peak can lie more than one step away from the coarser grid's
            // answer.
            for _ in 0..4 {
                let pos = |i: usize, j: usize| {
                    [k[0] + (i as i32 - 1) * units, k[1] + (j as i32 - 1) * units]
                };
                let seen = &self.seen;
                let want = |i: usize, j: usize| !seen.contains(&pos(i, j));
                let xs: [f64; 3] = std::array::from_fn(|i| at(pos(i, 1)).0);
                let ys: [f64; 3] = std::array::from_fn(|j| at(pos(1, j)).1);
                let mut out = [None; 9];
                w.ncc_block(b, &xs, &ys, want, &mut out, &mut self.scratch);
                let mut moved = None;
                for j in 0..3 {
                    for i in 0..3 {
                        if !want(i, j) {
                            continue;
                        }
                        if let Some(c) = out[j * 3 + i]
                            && c > best
                        {
                            best = c;
                            moved = Some(pos(i, j));
                        }
                    }
                }
                for n in 0..9 {
                    let p = pos(n % 3, n / 3);
                    if !self.seen.contains(&p) {
                        self.seen.push(p);
                    }
                }
                match moved {
                    Some(p) => k = p,
                    None => break,
                }
            }
        }
        let (x, y) = at(k);
        if (x - x0).abs() > 1.0 || (y - y0).abs() > 1.0 {
            // Walked off the whole-pixel peak: the interpolated surface has its maximum
            // elsewhere, so keep the whole-pixel match's neighbourhood honest.
            return Some(Refined::grid(x, y, best, None));
        }
        let (mut lx, mut ly, mut m) = (x, y, [0.0f64; 4]);
        let mut converged = false;
        for _ in 0..10 {
            let Some(s) = w.least_squares_step(b, lx, ly, m).map(|s| s.delta) else {
                break;
            };
            lx += s[0];
            ly += s[1];
            for (m, s) in m.iter_mut().zip(&s[2..]) {
                *m += s;
            }
            if s[0].abs() < 1e-4 && s[1].abs() < 1e-4 {
                converged = true;
                break;
            }
        }
        // Kept when it stays near the grid's answer: the grid is measured on translated
        // windows, so it may differ from the affine match by the stretch over the
        // window, but not by more than a few of its steps.
        let near = 5.0 * last;
        let small = m.iter().all(|v| v.abs() < 0.2);
        if converged
            && small
            && (lx - x).abs() <= near
            && (ly - y).abs() <= near
            && let Some(c) = w.ncc_at(b, lx, ly, &mut self.scratch)
        {
            return Some(Refined {
                x: lx,
                y: ly,
                ncc: c,
                m,
                disagreement: Some([0.0; 2]),
            });
        }
        let disagreement = converged.then_some([lx - x, ly - y]);
        Some(Refined::grid(x, y, best, disagreement))
    }
}

/// A refined match.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Refined {
    /// The centre in epoch 2's pixels.
    pub x: f64,
    pub y: f64,
    /// Its NCC.
    pub ncc: f64,
    /// The window's affine part there (zero for the grid's answer).
    pub m: [f64; 4],
    /// How far the least-squares match lies from this one: zero where it is this one,
    /// `None` where it did not converge.
    pub disagreement: Option<[f64; 2]>,
}

impl Refined {
    fn grid(x: f64, y: f64, ncc: f64, disagreement: Option<[f64; 2]>) -> Refined {
        Refined {
            x,
            y,
            ncc,
            m: [0.0; 4],
            disagreement,
        }
    }
}
