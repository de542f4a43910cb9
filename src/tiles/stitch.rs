//! Joining neighbouring tiles to C0 or C1, the way GoTools' LR surface stitching does it
//! for a regular grid of surfaces: first make the spline spaces along every shared
//! border the same on both sides, then average the coefficients that decide the
//! border's values (C0) and its cross derivative (C1), corners shared by several tiles
//! last.
//!
//! The method, for a border at `x = X` between a tile `L` on the left and `R` on the
//! right (a border at `y = Y` is the same with the directions swapped); `d` is the
//! degree across the border, `d + 1` the order:
//!
//! 1. **Strips.** On each side of every grid line, a full-length mesh line is inserted at
//!    the element edge nearest the border over all the tiles on that side (`X - w1`),
//!    and for C1 a second at the next edge (`X - w1 - w2`). No other line then runs
//!    inside those one or two columns, in any tile along the grid line, so near the
//!    border each tile is a tensor product in its two columns, and a corner where four
//!    tiles meet is a tensor product too.
//! 2. **Spaces.** Every mesh line along the border that crosses the first column of
//!    either side is inserted into both, across both columns. Then the functions with
//!    `d + 1` knots at `X` (row 0: their value at `X`) and those with `d` knots at `X`
//!    (row 1: with row 0, their cross derivative at `X`) have the same knots along the
//!    border on both sides, in matching pairs. Refinement leaves each surface as it was.
//! 3. **Coefficients.** The surface is `sum w_i c_i B_i`; with `e = w c`, the border's
//!    trace is `sum e0_i N_i(y)` and its cross derivative `sum s_i N_i(y)` with
//!    `s = d (e0 - e1) / h` on the left (`h` the first column's width) and
//!    `s = d (e1 - e0) / h` on the right. C0 sets both sides' `e0` to their mean; C1
//!    also sets both sides' `s` to their mean, moving each side's `e1` (`e1 = e0 -/+ s h
//!    / d`). Only the one or two functions next to the border move.
//! 4. **Corners.** Where tiles meet at a grid point, each tile's 2 x 2 block of
//!    functions at the corner (1 x 1 for C0) gives a value, two slopes and a twist;
//!    their means are written back into every tile's block, so the corner satisfies
//!    both borders' conditions at once.
//!
//! The result is checked, not trusted: the report gives, for each border, the largest
//! jump in height and in gradient at 1,000 points along it before and after, and for
//! each tile the share of its points within the tolerance before and after.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

use serde::Serialize;

use super::plan::Plan;
use super::{Grid, TileId, TilesError, io_err, write_json};
use crate::lr::{BasisFunction, Dir, Evaluator, LrSurface, MeshLine};
use crate::terrain::georef::{Georef, read_lr, write_lr};
use crate::terrain::read_points;

/// Points sampled along every border for the report.
pub const BORDER_SAMPLES: usize = 1000;

/// How smooth the join is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Continuity {
    /// Heights agree.
    C0,
    /// Heights and gradients agree.
    C1,
}

/// Which side of a grid line a tile lies on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
enum Side {
    /// Left of (below) the line: the line is the tile's upper edge.
    Low,
    /// Right of (above) the line.
    High,
}

/// A shared border: tiles `low` and `high` meet at grid line `k` of direction `dir`
/// (0: a line of constant x).
#[derive(Clone, Copy, Debug)]
struct Border {
    dir: usize,
    k: i64,
    low: TileId,
    high: TileId,
}

/// The largest differences across a border.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Jump {
    /// Largest |height difference|.
    pub height: f64,
    /// Largest |gradient difference| (either component).
    pub gradient: f64,
}

/// One border of the report.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BorderReport {
    /// The two tiles, west/south first.
    pub between: [String; 2],
    /// `x` for a border of constant x, `y` for one of constant y.
    pub constant: &'static str,
    /// The border's coordinate in the CRS.
    pub at: f64,
    /// Points sampled along it.
    pub samples: usize,
    /// The fitted tiles' jumps.
    pub before: Jump,
    /// The stitched tiles' jumps.
    pub after: Jump,
}

/// One tile of the report.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TileReport {
    /// `I_J`.
    pub tile: String,
    /// Its points in its own square (spikes included).
    pub points: usize,
    /// Share of them within the tolerance of the fitted tile.
    pub within_before: f64,
    /// Share within the tolerance of the stitched tile.
    pub within_after: f64,
    /// Basis functions before and after.
    pub functions: [usize; 2],
}

/// `stitched/report.json`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StitchReport {
    /// The plan stitched.
    pub plan: String,
    /// C0 or C1.
    pub continuity: Continuity,
    /// The fit's tolerance.
    pub tolerance: f64,
    /// Lowest and highest point height of the tiles, for the jumps' scale.
    pub height_range: [f64; 2],
    /// Corners shared by two or more joined tiles.
    pub corners: usize,
    /// Every shared border.
    pub borders: Vec<BorderReport>,
    /// Every tile.
    pub tiles: Vec<TileReport>,
}

/// Each tile's evaluator.
type Evaluators = BTreeMap<TileId, Evaluator>;

/// Stitches the fitted tiles of the plan in `dir` into `DIR/stitched/`, with the report.
/// Every tile must be fitted ([`super::fit::done`]).
pub fn stitch(dir: &Path, plan: &Plan, continuity: Continuity) -> Result<StitchReport, TilesError> {
    let mut unfinished = Vec::new();
    for t in &plan.tiles {
        if let Err(why) = super::fit::done(dir, plan, t) {
            unfinished.push((t.id, why));
        }
    }
    if !unfinished.is_empty() {
        return Err(TilesError::Unfinished(unfinished));
    }
    let mut fitted = BTreeMap::new();
    for t in &plan.tiles {
        let path = super::fit::files(dir, t.id).lr;
        let text = std::fs::read_to_string(&path).map_err(io_err(&path))?;
        let (s, _) = read_lr(&text).map_err(|source| TilesError::Surface { path, source })?;
        fitted.insert(t.id, s);
    }
    let mut stitched = fitted.clone();
    let corners = stitch_surfaces(&plan.grid, &mut stitched, continuity)?;

    // One evaluator per tile and state, built side by side (each is the tile's own
    // Bezier extraction, so the order they are built in changes nothing).
    let evaluators = |set: &BTreeMap<TileId, LrSurface>| -> Result<Evaluators, TilesError> {
        use rayon::prelude::*;
        set.par_iter()
            .map(|(id, s)| {
                Evaluator::new(s)
                    .map(|e| (*id, e))
                    .map_err(|e| stitch_err(id.name(), e.to_string()))
            })
            .collect()
    };
    let (before, after) = (evaluators(&fitted)?, evaluators(&stitched)?);
    let mut borders = Vec::new();
    for b in find_borders(&stitched) {
        let at = plan.grid.edge(b.dir, b.k);
        let (o0, o1) = along(&stitched[&b.low].domain(), 1 - b.dir);
        borders.push(BorderReport {
            between: [b.low.name(), b.high.name()],
            constant: if b.dir == 0 { "x" } else { "y" },
            at: plan.grid.origin[b.dir] + at,
            samples: BORDER_SAMPLES,
            before: jump(&before[&b.low], &before[&b.high], b.dir, at, (o0, o1)),
            after: jump(&after[&b.low], &after[&b.high], b.dir, at, (o0, o1)),
        });
    }
    let mut tiles = Vec::new();
    let mut range = [f64::INFINITY, f64::NEG_INFINITY];
    for t in &plan.tiles {
        let cloud = read_points(&dir.join(&t.file), None)?.reframed(plan.grid.origin);
        let sq = plan.grid.local_square(t.id);
        let inside: Vec<[f64; 3]> = cloud
            .relative()
            .iter()
            .copied()
            .filter(|p| sq[0] <= p[0] && p[0] <= sq[1] && sq[2] <= p[1] && p[1] <= sq[3])
            .collect();
        for p in &inside {
            range = [range[0].min(p[2]), range[1].max(p[2])];
        }
        let share = |eval: &Evaluator| -> f64 {
            use rayon::prelude::*;
            let within = inside
                .par_iter()
                .filter(|p| {
                    let mut h = [0.0];
                    eval.evaluate_into(p[0], p[1], 0, &mut h)
                        && (h[0] - p[2]).abs() <= plan.fit.tolerance
                })
                .count();
            within as f64 / inside.len().max(1) as f64
        };
        tiles.push(TileReport {
            tile: t.id.name(),
            points: inside.len(),
            within_before: share(&before[&t.id]),
            within_after: share(&after[&t.id]),
            functions: [fitted[&t.id].num_basis(), stitched[&t.id].num_basis()],
        });
    }
    let report = StitchReport {
        plan: plan.id(),
        continuity,
        tolerance: plan.fit.tolerance,
        height_range: [
            range[0] + plan.grid.origin[2],
            range[1] + plan.grid.origin[2],
        ],
        corners,
        borders,
        tiles,
    };
    write_stitched(dir, plan, &stitched, &report)?;
    Ok(report)
}

/// Writes the stitched tiles and the report into a fresh folder, then puts it in place
/// of `stitched/`: a reader sees the old set or the new one, never a mixture.
fn write_stitched(
    dir: &Path,
    plan: &Plan,
    tiles: &BTreeMap<TileId, LrSurface>,
    report: &StitchReport,
) -> Result<(), TilesError> {
    let out = dir.join("stitched");
    let tmp = dir.join(format!(".stitched.{}.tmp", std::process::id()));
    let _ = std::fs::remove_dir_all(&tmp);
    let written = (|| {
        std::fs::create_dir_all(&tmp).map_err(io_err(&tmp))?;
        let georef = Georef {
            origin: plan.grid.origin,
            crs: plan.crs.clone(),
        };
        for (id, s) in tiles {
            let path = tmp.join(format!("{}.lr", id.name()));
            std::fs::write(&path, write_lr(s, &georef)).map_err(io_err(&path))?;
        }
        write_json(&tmp.join("report.json"), report)?;
        if out.exists() {
            std::fs::remove_dir_all(&out).map_err(io_err(&out))?;
        }
        std::fs::rename(&tmp, &out).map_err(io_err(&out))
    })();
    if written.is_err() {
        let _ = std::fs::remove_dir_all(&tmp);
    }
    written
}

fn stitch_err(between: String, why: String) -> TilesError {
    TilesError::Stitch { between, why }
}

/// The shared borders of a set of tiles, west-east borders first.
fn find_borders(tiles: &BTreeMap<TileId, LrSurface>) -> Vec<Border> {
    let mut out = Vec::new();
    for dir in 0..2 {
        for &low in tiles.keys() {
            let high = if dir == 0 {
                TileId {
                    i: low.i + 1,
                    ..low
                }
            } else {
                TileId {
                    j: low.j + 1,
                    ..low
                }
            };
            if tiles.contains_key(&high) {
                let k = if dir == 0 { high.i } else { high.j };
                out.push(Border { dir, k, low, high });
            }
        }
    }
    out
}

fn along(rect: &[f64; 4], d: usize) -> (f64, f64) {
    (rect[2 * d], rect[2 * d + 1])
}

/// The element edge nearest the line at `from` (direction `d`) on `side`, over the
/// elements with an edge on it.
fn next_line(s: &LrSurface, d: usize, from: f64, side: Side) -> Option<f64> {
    let mut best: Option<f64> = None;
    for e in s.elements() {
        let (lo, hi) = along(&e.rect, d);
        let cand = match side {
            Side::Low if hi == from => lo,
            Side::High if lo == from => hi,
            _ => continue,
        };
        best = Some(match (best, side) {
            (None, _) => cand,
            (Some(b), Side::Low) => b.max(cand),
            (Some(b), Side::High) => b.min(cand),
        });
    }
    best
}

fn dir_of(d: usize) -> Dir {
    if d == 0 { Dir::U } else { Dir::V }
}

/// A line of constant parameter `d` at `value`, from `start` to `stop` in the other.
fn line(d: usize, value: f64, start: f64, stop: f64, multiplicity: u32) -> MeshLine {
    if d == 0 {
        MeshLine::const_u(value, start, stop, multiplicity)
    } else {
        MeshLine::const_v(value, start, stop, multiplicity)
    }
}

fn insert(s: &mut LrSurface, l: MeshLine, tile: TileId) -> Result<(), TilesError> {
    s.insert_line(l)
        .map_err(|e| stitch_err(tile.name(), format!("refining: {e}")))
}

/// Stitches `tiles` in place (see the module docs); returns the number of corners
/// joined.
pub fn stitch_surfaces(
    grid: &Grid,
    tiles: &mut BTreeMap<TileId, LrSurface>,
    continuity: Continuity,
) -> Result<usize, TilesError> {
    if let Some((id, s)) = tiles.iter().find(|(_, s)| s.dim() != 1) {
        return Err(stitch_err(
            id.name(),
            format!("dimension {}: tiles are height fields", s.dim()),
        ));
    }
    let borders = find_borders(tiles);
    let lines: BTreeSet<(usize, i64)> = borders.iter().map(|b| (b.dir, b.k)).collect();
    let side_tiles = |tiles: &BTreeMap<TileId, LrSurface>, d: usize, k: i64, side: Side| {
        let want = if side == Side::Low { k - 1 } else { k };
        tiles
            .keys()
            .copied()
            .filter(|t| (if d == 0 { t.i } else { t.j }) == want)
            .collect::<Vec<_>>()
    };
    // 1. Strips: one column (C0) or two (C1) on each side of every grid line.
    let columns = match continuity {
        Continuity::C0 => 1,
        Continuity::C1 => 2,
    };
    let mut strips: BTreeMap<(usize, i64, Side), Vec<f64>> = BTreeMap::new();
    for _ in 0..columns {
        let mut inserts = Vec::new();
        for &(d, k) in &lines {
            let at = grid.edge(d, k);
            for side in [Side::Low, Side::High] {
                let key = (d, k, side);
                let from = strips
                    .get(&key)
                    .and_then(|v| v.last())
                    .copied()
                    .unwrap_or(at);
                let members = side_tiles(tiles, d, k, side);
                let nearest = members
                    .iter()
                    .filter_map(|t| next_line(&tiles[t], d, from, side))
                    .reduce(|a, b| {
                        if side == Side::Low {
                            a.max(b)
                        } else {
                            a.min(b)
                        }
                    });
                if let Some(pos) = nearest {
                    strips.entry(key).or_default().push(pos);
                    inserts.extend(members.into_iter().map(|t| (t, d, pos)));
                }
            }
        }
        for (t, d, pos) in inserts {
            let s = tiles.get_mut(&t).expect("a member");
            let dom = s.domain();
            let (lo, hi) = along(&dom, d);
            if lo < pos && pos < hi {
                let (o0, o1) = along(&dom, 1 - d);
                insert(s, line(d, pos, o0, o1, 1), t)?;
            }
        }
    }
    let strip = |d: usize, k: i64, side: Side, col: usize, s: &LrSurface| -> f64 {
        strips
            .get(&(d, k, side))
            .and_then(|v| v.get(col.min(v.len().saturating_sub(1))).copied())
            .unwrap_or_else(|| {
                let (lo, hi) = along(&s.domain(), d);
                if side == Side::Low { lo } else { hi }
            })
    };
    // 2. Spaces: the lines along each border crossing either side's first column, in
    // both sides across their whole strip.
    for b in &borders {
        let at = grid.edge(b.dir, b.k);
        let e = 1 - b.dir;
        let mut wanted: BTreeMap<u64, (f64, u32)> = BTreeMap::new();
        for (t, side) in [(b.low, Side::Low), (b.high, Side::High)] {
            let s = &tiles[&t];
            let inner = strip(b.dir, b.k, side, 0, s);
            let (lo, hi) = if side == Side::Low {
                (inner, at)
            } else {
                (at, inner)
            };
            for l in s.lines() {
                if l.const_dir == dir_of(e) && l.start <= lo && l.stop >= hi {
                    let w = wanted.entry(l.value.to_bits()).or_insert((l.value, 0));
                    w.1 = w.1.max(l.multiplicity);
                }
            }
        }
        for (t, side) in [(b.low, Side::Low), (b.high, Side::High)] {
            let outer = strip(b.dir, b.k, side, columns - 1, &tiles[&t]);
            let (lo, hi) = if side == Side::Low {
                (outer, at)
            } else {
                (at, outer)
            };
            let s = tiles.get_mut(&t).expect("a border tile");
            let (e0, e1) = along(&s.domain(), e);
            for &(v, m) in wanted.values() {
                if e0 < v && v < e1 {
                    insert(s, line(e, v, lo, hi, m), t)?;
                }
            }
        }
    }
    // 3. Coefficients, border by border.
    for b in &borders {
        average_border(tiles, grid, b, continuity)?;
    }
    // 4. Corners.
    average_corners(tiles, grid, continuity)
}

/// Where function `f` sits against the line `at` of direction `d` from `side`: its row
/// (0: `order` knots at `at`, 1: `order - 1`) and the first knot inside (`a`), or
/// `None` when it is neither.
fn row_of(f: &BasisFunction, d: usize, at: f64, side: Side) -> Option<(usize, f64)> {
    let k = if d == 0 { &f.knots_u } else { &f.knots_v };
    let p = k.len() - 1;
    let count = k.iter().filter(|&&x| x == at).count();
    let row = p.checked_sub(count)?;
    if row > 1 || count == 0 {
        return None;
    }
    match side {
        Side::Low if k[p] == at => Some((row, k[row])),
        Side::High if k[0] == at => Some((row, k[count])),
        _ => None,
    }
}

/// The functions of row 0 and 1 against a border, by their knots along it.
type Rows = BTreeMap<Vec<u64>, [Option<(u32, f64, f64)>; 2]>;

fn rows(s: &LrSurface, d: usize, at: f64, side: Side, count: usize) -> Result<Rows, String> {
    let mut out: Rows = BTreeMap::new();
    for (id, f) in s.basis() {
        if let Some((row, a)) = row_of(f, d, at, side).filter(|r| r.0 < count) {
            let other = if d == 0 { &f.knots_v } else { &f.knots_u };
            let key: Vec<u64> = other.iter().map(|x| x.to_bits()).collect();
            let slot = &mut out.entry(key).or_default()[row];
            if slot.is_some() {
                return Err(format!("two functions of row {row} share their knots"));
            }
            *slot = Some((id, a, f.weight * f.coef[0]));
        }
    }
    Ok(out)
}

fn set_e(s: &mut LrSurface, id: u32, e: f64) -> Result<(), String> {
    let w = s.basis_function(id).ok_or("a function vanished")?.weight;
    s.set_coefficient(id, &[e / w]).map_err(|e| e.to_string())
}

fn average_border(
    tiles: &mut BTreeMap<TileId, LrSurface>,
    grid: &Grid,
    b: &Border,
    continuity: Continuity,
) -> Result<(), TilesError> {
    let at = grid.edge(b.dir, b.k);
    let between = format!("{} | {}", b.low.name(), b.high.name());
    let fail = |why: String| stitch_err(between.clone(), why);
    let count = match continuity {
        Continuity::C0 => 1,
        Continuity::C1 => 2,
    };
    let low = rows(&tiles[&b.low], b.dir, at, Side::Low, count).map_err(&fail)?;
    let high = rows(&tiles[&b.high], b.dir, at, Side::High, count).map_err(&fail)?;
    if low.keys().ne(high.keys()) {
        return Err(fail(format!(
            "the spline spaces along the border differ after refinement ({} and {} \
             functions)",
            low.len(),
            high.len()
        )));
    }
    let deg = [
        (tiles[&b.low].order()[b.dir] - 1) as f64,
        (tiles[&b.high].order()[b.dir] - 1) as f64,
    ];
    let mut moves: Vec<(TileId, u32, f64)> = Vec::new();
    for (key, l) in &low {
        let h = &high[key];
        let (Some((l0, la, le0)), Some((h0, ha, he0))) = (l[0], h[0]) else {
            return Err(fail(
                "a border function has no partner across the border".into(),
            ));
        };
        let m = 0.5 * (le0 + he0);
        moves.push((b.low, l0, m));
        moves.push((b.high, h0, m));
        if continuity == Continuity::C1 {
            let (Some((l1, la1, le1)), Some((h1, ha1, he1))) = (l[1], h[1]) else {
                return Err(fail("a border function has no second row for C1".into()));
            };
            if la != la1 || ha != ha1 {
                return Err(fail(
                    "the first column is not uniform along the border".into(),
                ));
            }
            let (hl, hh) = (at - la, ha - at);
            let sl = deg[0] * (le0 - le1) / hl;
            let sh = deg[1] * (he1 - he0) / hh;
            let s = 0.5 * (sl + sh);
            moves.push((b.low, l1, m - s * hl / deg[0]));
            moves.push((b.high, h1, m + s * hh / deg[1]));
        }
    }
    for (t, id, e) in moves {
        set_e(tiles.get_mut(&t).expect("a border tile"), id, e).map_err(&fail)?;
    }
    Ok(())
}

fn average_corners(
    tiles: &mut BTreeMap<TileId, LrSurface>,
    grid: &Grid,
    continuity: Continuity,
) -> Result<usize, TilesError> {
    let borders = find_borders(tiles);
    // Grid points on a shared border's ends.
    let mut points: BTreeSet<(i64, i64)> = BTreeSet::new();
    for b in &borders {
        let (i, j) = (b.high.i, b.high.j);
        if b.dir == 0 {
            points.insert((i, j));
            points.insert((i, j + 1));
        } else {
            points.insert((i, j));
            points.insert((i + 1, j));
        }
    }
    let joined = |a: TileId, c: TileId| {
        borders
            .iter()
            .any(|b| (b.low == a && b.high == c) || (b.low == c && b.high == a))
    };
    let rows = match continuity {
        Continuity::C0 => 1,
        Continuity::C1 => 2,
    };
    let mut corners = 0;
    for (k, l) in points {
        let (x, y) = (grid.edge(0, k), grid.edge(1, l));
        let quads: Vec<(TileId, Side, Side)> = [
            (k - 1, l - 1, Side::Low, Side::Low),
            (k, l - 1, Side::High, Side::Low),
            (k - 1, l, Side::Low, Side::High),
            (k, l, Side::High, Side::High),
        ]
        .into_iter()
        .map(|(i, j, sx, sy)| (TileId { i, j }, sx, sy))
        .filter(|(t, _, _)| tiles.contains_key(t))
        .collect();
        let members: Vec<_> = quads
            .iter()
            .copied()
            .filter(|(t, _, _)| quads.iter().any(|(o, _, _)| joined(*t, *o)))
            .collect();
        if members.len() < 2 {
            continue;
        }
        let name = format!("corner ({x}, {y}) of {}", members[0].0.name());
        let fail = |why: &str| stitch_err(name.clone(), why.to_string());
        // Per tile: the block's ids, the widths, the signs and [m, gx, gy, gxy].
        let mut blocks = Vec::new();
        for &(t, sx, sy) in &members {
            let s = &tiles[&t];
            let mut ids = [[None; 2]; 2];
            let mut widths = [0.0f64; 2];
            for (id, f) in s.basis() {
                let (Some((rx, ax)), Some((ry, ay))) = (row_of(f, 0, x, sx), row_of(f, 1, y, sy))
                else {
                    continue;
                };
                if rx >= rows || ry >= rows {
                    continue;
                }
                if ids[rx][ry].is_some() {
                    return Err(fail("two functions share a corner slot"));
                }
                ids[rx][ry] = Some((id, f.weight * f.coef[0]));
                if rx == 0 && ry == 0 {
                    widths = [(x - ax).abs(), (y - ay).abs()];
                }
            }
            let e = |i: usize, j: usize| ids[i][j].map(|(_, e)| e);
            let sign = |s: Side| if s == Side::Low { -1.0 } else { 1.0 };
            let deg = [(s.order()[0] - 1) as f64, (s.order()[1] - 1) as f64];
            let dx = sign(sx) * widths[0] / deg[0];
            let dy = sign(sy) * widths[1] / deg[1];
            let e00 = e(0, 0).ok_or_else(|| fail("no corner function"))?;
            let taylor = if rows == 2 {
                let (Some(e10), Some(e01), Some(e11)) = (e(1, 0), e(0, 1), e(1, 1)) else {
                    return Err(fail("the corner block is not a tensor product"));
                };
                [
                    e00,
                    (e10 - e00) / dx,
                    (e01 - e00) / dy,
                    (e11 - e10 - e01 + e00) / (dx * dy),
                ]
            } else {
                [e00, 0.0, 0.0, 0.0]
            };
            blocks.push((t, ids, dx, dy, taylor));
        }
        let n = blocks.len() as f64;
        let mean: [f64; 4] =
            std::array::from_fn(|q| blocks.iter().map(|b| b.4[q]).sum::<f64>() / n);
        for (t, ids, dx, dy, _) in blocks {
            let s = tiles.get_mut(&t).expect("a corner tile");
            for (rx, col) in ids.iter().enumerate().take(rows) {
                for (ry, slot) in col.iter().enumerate().take(rows) {
                    let (id, _) = slot.expect("checked above");
                    let (fx, fy) = (rx as f64 * dx, ry as f64 * dy);
                    let e = mean[0] + mean[1] * fx + mean[2] * fy + mean[3] * fx * fy;
                    set_e(s, id, e).map_err(|w| fail(&w))?;
                }
            }
        }
        corners += 1;
    }
    Ok(corners)
}

/// The largest jump in height and gradient between `low` and `high` at
/// [`BORDER_SAMPLES`] points along their border at `at` (direction `d`), which runs from
/// `o0` to `o1`.
fn jump(el: &Evaluator, eh: &Evaluator, d: usize, at: f64, (o0, o1): (f64, f64)) -> Jump {
    let mut out = Jump::default();
    let (mut a, mut b) = ([0.0; 3], [0.0; 3]);
    for n in 0..BORDER_SAMPLES {
        let t = o0 + (n as f64 + 0.5) / BORDER_SAMPLES as f64 * (o1 - o0);
        let (u, v) = if d == 0 { (at, t) } else { (t, at) };
        if el.evaluate_into(u, v, 1, &mut a) && eh.evaluate_into(u, v, 1, &mut b) {
            out.height = out.height.max((a[0] - b[0]).abs());
            out.gradient = out
                .gradient
                .max((a[1] - b[1]).abs())
                .max((a[2] - b[2]).abs());
        }
    }
    out
}
