//! One pyramid level: the cost volume around each node's prior, its semi-global
//! aggregation, the choice of a whole-pixel match, its sub-pixel refinement and the
//! node's verdict (valid or the reason it is not); then the priors it hands to the
//! next finer level.

use rayon::prelude::*;

use super::image::Image;
use super::ncc::{BoxSums, Window};
use super::sgm::{UNAVAILABLE, Volume};
use super::subpixel::Refiner;
use super::{CorrelateOptions, Reason};

/// Why a candidate has no cost.
const OK: u8 = 0;
const OUT_OF_RANGE: u8 = 1;
const NO_DATA: u8 = 2;

/// What one level is asked to do.
pub(crate) struct LevelTask<'a> {
    pub a: &'a Image,
    pub b: &'a Image,
    pub step: usize,
    /// Candidate offsets `-r..=r` around each prior.
    pub r: isize,
    /// Largest absolute displacement evaluated, in this level's pixels.
    pub limit: i32,
    /// Whole-pixel priors per node, this level's pixels.
    pub priors: Vec<[i32; 2]>,
    /// Nodes whose prior came from an ambiguous coarser match.
    pub inherited_ambiguity: Vec<bool>,
    /// The finest sub-pixel step of the oversampling.
    pub finest: f64,
    /// Any candidate touching nodata makes the node nodata (the finest level: a match
    /// whose true position is a hole would otherwise be taken elsewhere); coarser levels
    /// only look at the best match's neighbours, to keep more nodes to steer by.
    pub strict_nodata: bool,
    /// Where set (the finest level), a match whose spread ([`spread`]) exceeds this many
    /// pixels is [`Reason::LowTexture`]: the window does not pin it in every direction.
    pub max_spread: Option<f64>,
    /// The fewest cells valid in both epochs a match is scored on.
    pub min_count: usize,
}

/// A level's outcome, per node (row-major, row 0 at the top).
pub(crate) struct LevelResult {
    pub nx: usize,
    pub ny: usize,
    pub step: usize,
    /// The matched displacement in this level's pixels (NaN where none was found).
    pub d: Vec<[f64; 2]>,
    pub correlation: Vec<f64>,
    pub reason: Vec<Reason>,
}

/// The node grid of a `w x h` image with nodes every `step` pixels.
pub(crate) fn nodes(w: usize, h: usize, step: usize) -> (usize, usize) {
    (w / step, h / step)
}

/// Pixel position of node `k` along an axis.
pub(crate) fn node_pixel(k: usize, step: usize) -> isize {
    (k * step + step / 2) as isize
}

pub(crate) fn run(task: &LevelTask, opts: &CorrelateOptions) -> LevelResult {
    let (nx, ny) = nodes(task.a.w, task.a.h, task.step);
    let hw = (opts.window / 2) as isize;
    let r = task.r;
    let side = (2 * r + 1) as usize;
    let nl = side * side;

    let boxes = BoxSums::of(task.b, hw);
    // The cost volume, a row of nodes at a time.
    struct NodeCosts {
        window: Option<Window>,
        ncc: Vec<f32>,
        kind: Vec<u8>,
    }
    let per_node: Vec<NodeCosts> = (0..nx * ny)
        .into_par_iter()
        .map(|n| {
            let (k, l) = (n % nx, n / nx);
            let (cx, cy) = (node_pixel(k, task.step), node_pixel(l, task.step));
            let window = Window::at(task.a, cx, cy, hw, task.min_count);
            let mut ncc = vec![f32::NAN; nl];
            let mut kind = vec![NO_DATA; nl];
            if let Some(w) = &window {
                let p = task.priors[n];
                for oy in -r..=r {
                    for ox in -r..=r {
                        let i = ((oy + r) as usize) * side + (ox + r) as usize;
                        let (dx, dy) = (p[0] as isize + ox, p[1] as isize + oy);
                        if dx.abs() > task.limit as isize || dy.abs() > task.limit as isize {
                            kind[i] = OUT_OF_RANGE;
                            continue;
                        }
                        if let Some(c) = w.ncc_whole(task.b, &boxes, cx + dx, cy + dy) {
                            ncc[i] = c as f32;
                            kind[i] = OK;
                        }
                    }
                }
            }
            NodeCosts { window, ncc, kind }
        })
        .collect();

    let costs: Vec<f32> = per_node
        .iter()
        .flat_map(|c| {
            c.ncc
                .iter()
                .map(|&v| if v.is_nan() { UNAVAILABLE } else { 1.0 - v })
        })
        .collect();
    let active: Vec<bool> = per_node
        .iter()
        .map(|c| c.window.is_some() && c.kind.contains(&OK))
        .collect();
    let total = Volume {
        nx,
        ny,
        r,
        priors: &task.priors,
        costs: &costs,
        active: &active,
    }
    .aggregate(opts.p1, opts.p2);

    let verdicts: Vec<([f64; 2], f64, Reason)> = (0..nx * ny)
        .into_par_iter()
        .map_init(Refiner::default, |refiner, n| {
            let c = &per_node[n];
            let none = ([f64::NAN; 2], f64::NAN, Reason::Nodata);
            let Some(w) = c.window.as_ref().filter(|_| active[n]) else {
                return none;
            };
            let s = &total[n * nl..(n + 1) * nl];
            let best = (0..nl)
                .filter(|&i| c.kind[i] == OK)
                .min_by(|&i, &j| s[i].total_cmp(&s[j]).then(i.cmp(&j)))
                .expect("an active node has an available candidate");
            let (bx, by) = ((best % side) as isize - r, (best / side) as isize - r);
            // The neighbours the refinement needs: at the edge of the candidates or the
            // range, the true match may lie beyond it.
            let mut border = false;
            let mut hole = false;
            for ey in -1..=1 {
                for ex in -1..=1 {
                    let (x, y) = (bx + ex, by + ey);
                    if x < -r || x > r || y < -r || y > r {
                        border = true;
                        continue;
                    }
                    match c.kind[((y + r) as usize) * side + (x + r) as usize] {
                        OUT_OF_RANGE => border = true,
                        NO_DATA => hole = true,
                        _ => {}
                    }
                }
            }
            let p = task.priors[n];
            let (k, l) = (n % nx, n / nx);
            let (cx, cy) = (node_pixel(k, task.step), node_pixel(l, task.step));
            let (ix, iy) = (p[0] as isize + bx, p[1] as isize + by);
            let whole = [ix as f64, iy as f64];
            if hole || (task.strict_nodata && c.kind.contains(&NO_DATA)) {
                return ([f64::NAN; 2], f64::from(c.ncc[best]), Reason::Nodata);
            }
            let refined = if border {
                None
            } else {
                refiner.refine(
                    w,
                    task.b,
                    cx as f64 + whole[0],
                    cy as f64 + whole[1],
                    task.finest,
                )
            };
            let (d, corr) = match refined {
                Some((x, y, corr)) => ([x - cx as f64, y - cy as f64], corr),
                None => (whole, f64::from(c.ncc[best])),
            };
            // The peak's breadth is judged where the refinement ended, to the nearest
            // pixel.
            let spread_px = match (task.max_spread, refined) {
                (Some(_), Some((x, y, corr))) => Some(
                    w.peak_curvature(
                        task.b,
                        &boxes,
                        libm::round(x) as isize,
                        libm::round(y) as isize,
                    )
                    .map(|k| spread(corr, k)),
                ),
                _ => None,
            };
            let ambiguous = second_peak(&c.ncc, side, best)
                .is_some_and(|c2| f64::from(c2) >= f64::from(c.ncc[best]) - opts.ambiguity);
            // An ambiguity inherited from the coarser level explains a match on the
            // border here (the prior was one of two peaks, or between them).
            let reason = if w.texture < opts.min_texture {
                Reason::LowTexture
            } else if task.inherited_ambiguity[n] {
                Reason::Ambiguous
            } else if border {
                Reason::SearchBorder
            } else if refined.is_none() {
                Reason::Nodata
            } else if ambiguous {
                Reason::Ambiguous
            } else if corr < opts.min_correlation {
                Reason::LowCorrelation
            } else if spread_px == Some(None) {
                // The peak's neighbourhood reaches nodata or the grid's edge.
                Reason::Nodata
            } else if let (Some(Some(s)), Some(max)) = (spread_px, task.max_spread)
                && s > max
            {
                Reason::LowTexture
            } else {
                Reason::Valid
            };
            (d, corr, reason)
        })
        .collect();

    LevelResult {
        nx,
        ny,
        step: task.step,
        d: verdicts.iter().map(|v| v.0).collect(),
        correlation: verdicts.iter().map(|v| v.1).collect(),
        reason: verdicts.iter().map(|v| v.2).collect(),
    }
}

/// How far, in pixels, the match is free to move along the NCC peak's flattest
/// direction: `sqrt((1 - ncc) / k)`, `k` that direction's curvature
/// ([`Window::peak_curvature`]), the distance at which the fitted peak has fallen by
/// half the NCC's shortfall from 1. The shortfall measures what the noise does to the
/// NCC (two windows of the same seabed with independent noise correlate at about
/// `1 - noise variance / texture variance`), so a peak that falls by less than that
/// over a few pixels is placed along that direction by the noise, not by the seabed:
/// a ridge along straight crests, a broad peak on a quadratic flank. Infinite for a
/// peak that does not fall in some direction.
fn spread(ncc: f64, k: f64) -> f64 {
    if k > 0.0 {
        ((1.0 - ncc).max(0.0) / k).sqrt()
    } else {
        f64::INFINITY
    }
}

/// The highest local maximum of the NCC at least two candidates away from `best`.
fn second_peak(ncc: &[f32], side: usize, best: usize) -> Option<f32> {
    let (bx, by) = ((best % side) as isize, (best / side) as isize);
    let s = side as isize;
    let mut out: Option<f32> = None;
    for y in 0..s {
        for x in 0..s {
            if (x - bx).abs() < 2 && (y - by).abs() < 2 {
                continue;
            }
            let v = ncc[(y * s + x) as usize];
            if v.is_nan() {
                continue;
            }
            let mut peak = true;
            for ey in -1..=1 {
                for ex in -1..=1 {
                    let (u, w) = (x + ex, y + ey);
                    if (ex, ey) == (0, 0) || u < 0 || w < 0 || u >= s || w >= s {
                        continue;
                    }
                    let n = ncc[(w * s + u) as usize];
                    if n > v {
                        peak = false;
                    }
                }
            }
            if peak && out.is_none_or(|o| v > o) {
                out = Some(v);
            }
        }
    }
    out
}

/// The whole-pixel priors of the next finer level (pixel positions doubled), from the
/// coarse level's matches: bilinear between the coarse nodes around each fine node,
/// over the valid ones (else those with any match), else the median of the valid.
/// Returns the priors and which of them drew on an ambiguous coarse match.
pub(crate) fn carry(
    coarse: &LevelResult,
    fine_w: usize,
    fine_h: usize,
    fine_step: usize,
) -> (Vec<[i32; 2]>, Vec<bool>) {
    let (nx, ny) = nodes(fine_w, fine_h, fine_step);
    let fallback = {
        let mut xs: Vec<f64> = Vec::new();
        let mut ys: Vec<f64> = Vec::new();
        for (d, r) in coarse.d.iter().zip(&coarse.reason) {
            if *r == Reason::Valid {
                xs.push(d[0]);
                ys.push(d[1]);
            }
        }
        [
            median(&mut xs).unwrap_or(0.0),
            median(&mut ys).unwrap_or(0.0),
        ]
    };
    let mut priors = Vec::with_capacity(nx * ny);
    let mut ambiguous = Vec::with_capacity(nx * ny);
    let cs = coarse.step as f64;
    let idx = |p: isize, n: usize| {
        // Fine pixel -> coarse pixel -> continuous coarse node index.
        let c = (p as f64 + 0.5) * 0.5 - 0.5;
        crate::numeric::tap((c - (coarse.step / 2) as f64) / cs, n)
    };
    for l in 0..ny {
        for k in 0..nx {
            let (i, fx) = idx(node_pixel(k, fine_step), coarse.nx);
            let (j, fy) = idx(node_pixel(l, fine_step), coarse.ny);
            let i1 = (i + 1).min(coarse.nx - 1);
            let j1 = (j + 1).min(coarse.ny - 1);
            let taps = [
                (i, j, (1.0 - fx) * (1.0 - fy)),
                (i1, j, fx * (1.0 - fy)),
                (i, j1, (1.0 - fx) * fy),
                (i1, j1, fx * fy),
            ];
            let mut amb = false;
            let mut pick = |want: &dyn Fn(Reason) -> bool| {
                let (mut sx, mut sy, mut sw) = (0.0, 0.0, 0.0);
                for &(a, b, wgt) in &taps {
                    let n = b * coarse.nx + a;
                    if wgt > 0.0 && want(coarse.reason[n]) {
                        sx += wgt * coarse.d[n][0];
                        sy += wgt * coarse.d[n][1];
                        sw += wgt;
                    }
                    if wgt > 0.0 && coarse.reason[n] == Reason::Ambiguous {
                        amb = true;
                    }
                }
                (sw > 0.0).then(|| [sx / sw, sy / sw])
            };
            let d = pick(&|r| r == Reason::Valid)
                .or_else(|| pick(&|r| r != Reason::Nodata))
                .unwrap_or(fallback);
            priors.push([
                libm::round(2.0 * d[0]) as i32,
                libm::round(2.0 * d[1]) as i32,
            ]);
            ambiguous.push(amb);
        }
    }
    (priors, ambiguous)
}

/// The arithmetic median of `v` (sorted in place), `None` when empty.
pub(crate) fn median(v: &mut [f64]) -> Option<f64> {
    crate::numeric::median(v)
}
