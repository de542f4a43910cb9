//! One pyramid level: the cost volume around each node's prior, its semi-global
//! aggregation, the choice of a whole-pixel match, its sub-pixel refinement and the
//! node's verdict (valid or the reason it is not); then the priors it hands to the
//! next finer level.

use rayon::prelude::*;

use super::image::Image;
use super::ncc::{BoxSums, Window};
use super::precision::Ellipse;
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
    /// Nodes whose prior came from an ambiguous coarser match: their match around the
    /// prior is checked against the whole range's NCCs.
    pub inherited_ambiguity: Vec<bool>,
    /// The finest sub-pixel step of the oversampling.
    pub finest: f64,
    /// Any candidate with too little data makes the node nodata (the finest level: a
    /// match whose true position is in a hole or beyond the grid would otherwise be
    /// taken elsewhere, such as the other of two periodic peaks); coarser levels only
    /// look at the best match's neighbours, to keep more nodes to steer by.
    pub strict_nodata: bool,
    /// Where set (the finest level), a match whose standard deviation exceeds this many
    /// pixels along its error ellipse's major axis is [`Reason::AlongCrest`] (along the
    /// minor axis too, or with no precision: [`Reason::LowTexture`]).
    pub max_spread: Option<f64>,
    /// Where set (the finest level), a match whose error ellipse is a ridge at this
    /// many pixels and that is ambiguous only through maxima along that ridge is
    /// [`Reason::AlongCrest`] rather than [`Reason::Ambiguous`].
    pub ridge_spread: Option<f64>,
    /// Whether each refined match gets its covariance (the finest level).
    pub covariance: bool,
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
    /// The match's covariance `[xx, xy, yy]`, this level's px^2 (NaN where none was
    /// computed: levels above the finest, nodes without a refined match).
    pub cov: Vec<[f64; 3]>,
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
            let (ncc, kind) = match &window {
                Some(w) => candidates(w, task, &boxes, [cx, cy], task.priors[n], r),
                None => (vec![f32::NAN; nl], vec![NO_DATA; nl]),
            };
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

    let verdicts: Vec<([f64; 2], f64, Reason, [f64; 3])> = (0..nx * ny)
        .into_par_iter()
        .map_init(Refiner::default, |refiner, n| {
            let c = &per_node[n];
            let none = ([f64::NAN; 2], f64::NAN, Reason::Nodata, [f64::NAN; 3]);
            let Some(w) = c.window.as_ref().filter(|_| active[n]) else {
                return none;
            };
            let (k, l) = (n % nx, n / nx);
            let (cx, cy) = (node_pixel(k, task.step), node_pixel(l, task.step));
            let s = &total[n * nl..(n + 1) * nl];
            let best = (0..nl)
                .filter(|&i| c.kind[i] == OK)
                .min_by(|&i, &j| s[i].total_cmp(&s[j]).then(i.cmp(&j)))
                .expect("an active node has an available candidate");
            // A coarser level that found two peaks here may have steered this one to
            // the wrong one: the match around the prior is checked against the whole
            // range's NCCs. It stands if the best of the range is the same peak (the
            // range then also says whether it lies on the range's border); the range's
            // best replaces it if it scores clearly higher; else two peaks score alike
            // and the node is ambiguous. `told` is the ambiguity so decided.
            let ambiguous_on = |ncc: &[f32], r: isize, best: usize| {
                second_peak(ncc, (2 * r + 1) as usize, best)
                    .is_some_and(|c2| f64::from(c2) >= f64::from(ncc[best]) - opts.ambiguity)
            };
            let own;
            let (ncc, kind, r, p, best, told) =
                if task.inherited_ambiguity[n] && r < task.limit as isize {
                    let rr = task.limit as isize;
                    own = candidates(w, task, &boxes, [cx, cy], [0, 0], rr);
                    let top = (0..own.0.len())
                        .filter(|&i| own.1[i] == OK)
                        .max_by(|&i, &j| own.0[i].total_cmp(&own.0[j]).then(j.cmp(&i)))
                        .expect("the prior's own candidates are in the range");
                    let at = |i: usize, r: isize| {
                        let side = 2 * r + 1;
                        [i as isize % side - r, i as isize / side - r]
                    };
                    let ([tx, ty], [bx, by], pr) = (at(top, rr), at(best, r), task.priors[n]);
                    let same = (tx - (pr[0] as isize + bx)).abs() <= 1
                        && (ty - (pr[1] as isize + by)).abs() <= 1;
                    let clearly = f64::from(own.0[top]) > f64::from(c.ncc[best]) + opts.ambiguity;
                    if same {
                        // The regularised match is the range's best: another peak of
                        // the range makes it ambiguous only if it is as high within the
                        // NCC's noise (twice its shortfall from 1), since the
                        // neighbours' agreement already chose this one.
                        let peak = f64::from(own.0[top]);
                        let noise = (2.0 * (1.0 - peak)).max(0.1 * opts.ambiguity);
                        let rival = second_peak(&own.0, (2 * rr + 1) as usize, top)
                            .is_some_and(|c2| f64::from(c2) >= peak - noise);
                        // Decided once the match's precision is known: a rival on
                        // the match's own ridge is no rival (see `ambiguous` below).
                        let plain = rival || ambiguous_on(&c.ncc, r, best);
                        (
                            &own.0[..],
                            &own.1[..],
                            rr,
                            [0, 0],
                            top,
                            Told::Same { plain, noise },
                        )
                    } else if clearly {
                        (&own.0[..], &own.1[..], rr, [0, 0], top, Told::Open)
                    } else {
                        // The rival's offset from the prior's match, this level's
                        // pixels: on the match's own ridge it is the same peak.
                        let rival = [tx - (pr[0] as isize + bx), ty - (pr[1] as isize + by)];
                        (
                            &c.ncc[..],
                            &c.kind[..],
                            r,
                            pr,
                            best,
                            Told::Ambiguous { rival },
                        )
                    }
                } else {
                    (&c.ncc[..], &c.kind[..], r, task.priors[n], best, Told::Open)
                };
            let side = (2 * r + 1) as usize;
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
                    match kind[((y + r) as usize) * side + (x + r) as usize] {
                        OUT_OF_RANGE => border = true,
                        NO_DATA => hole = true,
                        _ => {}
                    }
                }
            }
            let (ix, iy) = (p[0] as isize + bx, p[1] as isize + by);
            let whole = [ix as f64, iy as f64];
            if hole || (task.strict_nodata && kind.contains(&NO_DATA)) {
                let nodata = Reason::Nodata;
                return ([f64::NAN; 2], f64::from(ncc[best]), nodata, [f64::NAN; 3]);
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
                Some(f) => ([f.x - cx as f64, f.y - cy as f64], f.ncc),
                None => (whole, f64::from(ncc[best])),
            };
            // The match's precision where the refinement ended: the least-squares
            // match's covariance there, widened along the distance to the
            // least-squares match where that converged elsewhere and the grid's answer
            // was kept (two estimates that far apart bound the error from below). One
            // that did not converge (it runs along a ridge) adds nothing: the
            // covariance has that direction free already.
            let cov = match (task.covariance, refined) {
                (true, Some(f)) => w.covariance(task.b, f.x, f.y, f.m).map(|[xx, xy, yy]| {
                    let [ex, ey] = f.disagreement.unwrap_or([0.0; 2]);
                    [xx + ex * ex, xy + ex * ey, yy + ey * ey]
                }),
                _ => None,
            };
            // A match the split leaves free along one direction is a ridge of the
            // NCC: its maxima along that direction are one peak.
            let ellipse = cov.map(Ellipse::of);
            let ridge = match (task.max_spread.or(task.ridge_spread), ellipse) {
                (Some(max), Some(e)) if e.major > max && e.minor <= max => {
                    Some([-e.normal[1], e.normal[0]])
                }
                _ => None,
            };
            // Off a ridge, the maxima anywhere; on one, only those off its line count
            // (within the ambiguity, or the whole range's noise where the range was
            // searched and agreed with the prior).
            let off_ridge = |margin: f64| {
                second_peak_off(ncc, side, best, ridge)
                    .is_some_and(|c2| f64::from(c2) >= f64::from(ncc[best]) - margin)
            };
            let (ambiguous, plain) = match (told, ridge) {
                (Told::Ambiguous { rival }, Some([rx, ry]))
                    if (rival[0] as f64 * ry - rival[1] as f64 * rx).abs() <= 1.5 =>
                {
                    (off_ridge(opts.ambiguity), true)
                }
                (Told::Ambiguous { .. }, _) => (true, true),
                (Told::Same { plain, .. }, None) => (plain, plain),
                (Told::Same { plain, noise }, Some(_)) => {
                    (off_ridge(noise.max(opts.ambiguity)), plain)
                }
                (Told::Open, None) => {
                    let a = ambiguous_on(ncc, r, best);
                    (a, a)
                }
                (Told::Open, Some(_)) => (off_ridge(opts.ambiguity), ambiguous_on(ncc, r, best)),
            };
            // Ambiguous only through maxima on its own ridge: the match is pinned
            // across the ridge and free along it.
            let only_along = ridge.is_some() && !ambiguous && plain;
            let reason = if w.texture < opts.min_texture {
                Reason::LowTexture
            } else if border {
                Reason::SearchBorder
            } else if refined.is_none() {
                Reason::Nodata
            } else if ambiguous {
                Reason::Ambiguous
            } else if corr < opts.min_correlation {
                Reason::LowCorrelation
            } else if let Some(max) = task.max_spread {
                match ellipse {
                    // The least-squares match did not converge or reaches nodata.
                    None => Reason::LowTexture,
                    Some(e) if e.minor > max => Reason::LowTexture,
                    Some(e) if e.major > max => Reason::AlongCrest,
                    Some(_) => Reason::Valid,
                }
            } else if only_along {
                Reason::AlongCrest
            } else {
                Reason::Valid
            };
            (d, corr, reason, cov.unwrap_or([f64::NAN; 3]))
        })
        .collect();

    LevelResult {
        nx,
        ny,
        step: task.step,
        d: verdicts.iter().map(|v| v.0).collect(),
        correlation: verdicts.iter().map(|v| v.1).collect(),
        reason: verdicts.iter().map(|v| v.2).collect(),
        cov: verdicts.iter().map(|v| v.3).collect(),
    }
}

/// What the check of an inherited ambiguity against the whole range decided.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Told {
    /// Not checked, or the range's best replaced the prior's: the node's own NCCs
    /// decide.
    Open,
    /// Two peaks of the range score alike and the prior's is not the best; `rival` is
    /// where the range's best lies from the prior's match.
    Ambiguous { rival: [isize; 2] },
    /// The prior's match is the range's best; `plain` is the verdict with every other
    /// maximum a rival, `noise` the NCC's noise a rival must be within.
    Same { plain: bool, noise: f64 },
}

/// The whole-pixel NCCs of node `(cx, cy)`'s window at the offsets `prior + (-r..=r)`
/// in both axes, row-major, with why each one that has none has none (beyond the
/// level's range, or too little data).
fn candidates(
    w: &Window,
    task: &LevelTask,
    boxes: &BoxSums,
    [cx, cy]: [isize; 2],
    prior: [i32; 2],
    r: isize,
) -> (Vec<f32>, Vec<u8>) {
    let side = (2 * r + 1) as usize;
    let mut ncc = vec![f32::NAN; side * side];
    let mut kind = vec![NO_DATA; side * side];
    for oy in -r..=r {
        for ox in -r..=r {
            let i = ((oy + r) as usize) * side + (ox + r) as usize;
            let (dx, dy) = (prior[0] as isize + ox, prior[1] as isize + oy);
            if dx.abs() > task.limit as isize || dy.abs() > task.limit as isize {
                kind[i] = OUT_OF_RANGE;
                continue;
            }
            if let Some(c) = w.ncc_whole(task.b, boxes, cx + dx, cy + dy) {
                ncc[i] = c as f32;
                kind[i] = OK;
            }
        }
    }
    (ncc, kind)
}

/// The highest local maximum of the NCC at least two candidates away from `best`.
fn second_peak(ncc: &[f32], side: usize, best: usize) -> Option<f32> {
    second_peak_off(ncc, side, best, None)
}

/// [`second_peak`] among the maxima off the line through `best` along the unit vector
/// `ridge` (more than 1.5 px from it), where given: the local maxima of a ridge are one
/// peak, not two.
fn second_peak_off(ncc: &[f32], side: usize, best: usize, ridge: Option<[f64; 2]>) -> Option<f32> {
    let (bx, by) = ((best % side) as isize, (best / side) as isize);
    let s = side as isize;
    let mut out: Option<f32> = None;
    for y in 0..s {
        for x in 0..s {
            if (x - bx).abs() < 2 && (y - by).abs() < 2 {
                continue;
            }
            if let Some([rx, ry]) = ridge {
                let (ox, oy) = ((x - bx) as f64, (y - by) as f64);
                if (ox * ry - oy * rx).abs() <= 1.5 {
                    continue;
                }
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
