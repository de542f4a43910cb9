//! Semi-global aggregation of the matching costs: the regularisation happens inside the
//! matching, as MicMac does it, not as a filter on a finished field.
//!
//! Each node holds a cost per candidate offset (`1 - NCC`). Along each of 8 directions
//! the cost of a candidate becomes its own cost plus the cheapest way to reach it from
//! the previous node on the path: the same displacement for free, a displacement one
//! step away (in either axis or both) for `p1`, any other for `p2`. The 8 path costs are
//! summed and the best candidate of the sum is the node's match. Candidates are offsets
//! around each node's own prior (the displacement carried from the coarser level), so
//! two neighbours' candidates are compared by their absolute displacements.
//!
//! Determinism: each path is computed in its own order, rows (or the path's independent
//! lines) run in parallel without sharing sums, and the 8 directions are added in a
//! fixed order.

use rayon::prelude::*;

/// The cost of a candidate that could not be evaluated (out of range, nodata): worse
/// than any `1 - NCC` in `[0, 2]`.
pub(crate) const UNAVAILABLE: f32 = 3.0;

/// The 8 directions `(dx, dy)` in the order their costs are added.
const DIRECTIONS: [(isize, isize); 8] = [
    (1, 0),
    (-1, 0),
    (0, 1),
    (0, -1),
    (1, 1),
    (-1, -1),
    (1, -1),
    (-1, 1),
];

/// The costs of one level: `nx * ny` nodes, each with `(2r+1)^2` candidates (offset
/// `(ox, oy)` at index `(oy + r) * (2r + 1) + ox + r`) around its prior.
pub(crate) struct Volume<'a> {
    pub nx: usize,
    pub ny: usize,
    pub r: isize,
    pub priors: &'a [[i32; 2]],
    pub costs: &'a [f32],
    /// Nodes with data; a path restarts after a node without.
    pub active: &'a [bool],
}

impl Volume<'_> {
    fn labels(&self) -> usize {
        let s = (2 * self.r + 1) as usize;
        s * s
    }

    /// The sum over the 8 directions of the path costs, per node and candidate.
    pub fn aggregate(&self, p1: f32, p2: f32) -> Vec<f32> {
        let nl = self.labels();
        let mut total = vec![0.0f32; self.nx * self.ny * nl];
        // One buffer for the 8 paths: each overwrites every node's costs.
        let mut path = vec![0.0f32; self.nx * self.ny * nl];
        for &(dx, dy) in &DIRECTIONS {
            self.direction(dx, dy, p1, p2, &mut path);
            total
                .par_chunks_mut(nl * self.nx)
                .zip(path.par_chunks(nl * self.nx))
                .for_each(|(t, p)| t.iter_mut().zip(p).for_each(|(t, p)| *t += *p));
        }
        total
    }

    /// The path costs along `(dx, dy)`, into `out` (every node's costs are written).
    fn direction(&self, dx: isize, dy: isize, p1: f32, p2: f32, out: &mut [f32]) {
        let nl = self.labels();
        let (nx, ny) = (self.nx, self.ny);
        if dy == 0 {
            // Each row is a set of independent paths.
            out.par_chunks_mut(nx * nl)
                .enumerate()
                .for_each(|(l, row)| {
                    let order: Vec<usize> = if dx > 0 {
                        (0..nx).collect()
                    } else {
                        (0..nx).rev().collect()
                    };
                    let mut prev: Option<(usize, Vec<f32>)> = None;
                    for k in order {
                        let n = l * nx + k;
                        let mut cur = vec![0.0f32; nl];
                        let q = prev.as_ref().map(|(qn, lq)| (*qn, lq.as_slice()));
                        self.step(n, q, &mut cur, p1, p2);
                        row[k * nl..(k + 1) * nl].copy_from_slice(&cur);
                        prev = Some((n, cur));
                    }
                });
            return;
        }
        let rows: Vec<usize> = if dy > 0 {
            (0..ny).collect()
        } else {
            (0..ny).rev().collect()
        };
        let mut prev_row: Option<Vec<f32>> = None;
        for &l in &rows {
            let lp = l as isize - dy;
            let row: Vec<f32> = (0..nx)
                .into_par_iter()
                .flat_map_iter(|k| {
                    let n = l * nx + k;
                    let kp = k as isize - dx;
                    let mut cur = vec![0.0f32; nl];
                    let q = match &prev_row {
                        Some(pr) if kp >= 0 && (kp as usize) < nx => {
                            let kp = kp as usize;
                            Some((lp as usize * nx + kp, &pr[kp * nl..(kp + 1) * nl]))
                        }
                        _ => None,
                    };
                    self.step(n, q, &mut cur, p1, p2);
                    cur
                })
                .collect();
            out[l * nx * nl..(l + 1) * nx * nl].copy_from_slice(&row);
            prev_row = Some(row);
        }
    }

    /// The path cost at node `n` from the previous node's path cost `q = (node, costs)`.
    fn step(&self, n: usize, q: Option<(usize, &[f32])>, out: &mut [f32], p1: f32, p2: f32) {
        let nl = self.labels();
        let own = &self.costs[n * nl..(n + 1) * nl];
        if !self.active[n] {
            out.fill(0.0);
            return;
        }
        let Some((qn, lq)) = q.filter(|&(qn, _)| self.active[qn]) else {
            out.copy_from_slice(own);
            return;
        };
        let r = self.r;
        let side = 2 * r + 1;
        let mq = lq.iter().copied().fold(f32::INFINITY, f32::min);
        let (pn, pq) = (self.priors[n], self.priors[qn]);
        let (sx, sy) = ((pn[0] - pq[0]) as isize, (pn[1] - pq[1]) as isize);
        for oy in -r..=r {
            for ox in -r..=r {
                // The same absolute displacement, as an offset around q's prior.
                let (qx, qy) = (ox + sx, oy + sy);
                let mut best = mq + p2;
                for ey in -1..=1 {
                    for ex in -1..=1 {
                        let (x, y) = (qx + ex, qy + ey);
                        if x < -r || x > r || y < -r || y > r {
                            continue;
                        }
                        let pen = if ex == 0 && ey == 0 { 0.0 } else { p1 };
                        best = best.min(lq[((y + r) * side + x + r) as usize] + pen);
                    }
                }
                let i = ((oy + r) * side + ox + r) as usize;
                out[i] = own[i] + best - mq;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_lone_outlier_takes_its_neighbours_displacement() {
        // 5x5 nodes, r = 1: every node prefers offset (1, 0) except the centre, which
        // slightly prefers (-1, 0).
        let (nx, ny, r) = (5, 5, 1);
        let mut costs = vec![0.5f32; nx * ny * 9];
        for n in 0..nx * ny {
            costs[n * 9 + 5] = 0.0;
        }
        costs[12 * 9 + 3] = 0.0;
        costs[12 * 9 + 5] = 0.05;
        let priors = vec![[0, 0]; nx * ny];
        let active = vec![true; nx * ny];
        let v = Volume {
            nx,
            ny,
            r,
            priors: &priors,
            costs: &costs,
            active: &active,
        };
        let s = v.aggregate(0.02, 0.2);
        let mid = &s[12 * 9..13 * 9];
        let arg = (0..9).min_by(|&a, &b| mid[a].total_cmp(&mid[b])).unwrap();
        assert_eq!(arg, 5, "{mid:?}");
    }
}
