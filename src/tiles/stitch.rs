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

/// Stitches the fitted tiles of the plan in `dir` into `DIR/stitched/`, with the report.
/// Every tile must be fitted ([`super::fit::done`]). A few tiles are in memory at a
/// time (one per thread), whatever the number of tiles: each pass reads the tiles it
/// needs again, and only small things (strip positions, lines along the borders, the
/// functions along the tiles' edges, the border traces) are kept between passes.
pub fn stitch(dir: &Path, plan: &Plan, continuity: Continuity) -> Result<StitchReport, TilesError> {
    use rayon::prelude::*;
    let mut unfinished = Vec::new();
    for t in &plan.tiles {
        if let Err(why) = super::fit::done(dir, plan, t) {
            unfinished.push((t.id, why));
        }
    }
    if !unfinished.is_empty() {
        return Err(TilesError::Unfinished(unfinished));
    }
    let load = |id: TileId| -> Result<LrSurface, TilesError> {
        let path = super::fit::files(dir, id).lr;
        let text = std::fs::read_to_string(&path).map_err(io_err(&path))?;
        let (s, _) = read_lr(&text).map_err(|source| TilesError::Surface { path, source })?;
        Ok(s)
    };
    let ids: BTreeSet<TileId> = plan.tiles.iter().map(|t| t.id).collect();
    let stitcher = Stitcher::new(&plan.grid, &ids, continuity, &load)?;
    let out = dir.join("stitched");
    let tmp = dir.join(format!(".stitched.{}.tmp", std::process::id()));
    let _ = std::fs::remove_dir_all(&tmp);
    std::fs::create_dir_all(&tmp).map_err(io_err(&tmp))?;
    let georef = Georef {
        origin: plan.grid.origin,
        crs: plan.crs.clone(),
    };
    let written = (|| -> Result<StitchReport, TilesError> {
        let per_tile: Vec<(TileReport, Traces, [f64; 2])> = plan
            .tiles
            .par_iter()
            .map(|t| {
                let fitted = load(t.id)?;
                let stitched = stitcher.stitched(t.id, fitted.clone())?;
                let path = tmp.join(format!("{}.lr", t.id.name()));
                std::fs::write(&path, write_lr(&stitched, &georef)).map_err(io_err(&path))?;
                let (before, after) = (evaluator(t.id, &fitted)?, evaluator(t.id, &stitched)?);
                let traces = Traces {
                    before: traces(&before, &fitted.domain()),
                    after: traces(&after, &stitched.domain()),
                };
                let cloud = read_points(&dir.join(&t.file), None)?.reframed(plan.grid.origin);
                let sq = plan.grid.local_square(t.id);
                let inside: Vec<[f64; 3]> = cloud
                    .relative()
                    .iter()
                    .copied()
                    .filter(|p| sq[0] <= p[0] && p[0] <= sq[1] && sq[2] <= p[1] && p[1] <= sq[3])
                    .collect();
                let range = inside
                    .iter()
                    .fold([f64::INFINITY, f64::NEG_INFINITY], |r, p| {
                        [r[0].min(p[2]), r[1].max(p[2])]
                    });
                let share = |eval: &Evaluator| -> f64 {
                    let mut h = [0.0];
                    let within = inside
                        .iter()
                        .filter(|p| {
                            eval.evaluate_into(p[0], p[1], 0, &mut h)
                                && (h[0] - p[2]).abs() <= plan.fit.tolerance
                        })
                        .count();
                    within as f64 / inside.len().max(1) as f64
                };
                let report = TileReport {
                    tile: t.id.name(),
                    points: inside.len(),
                    within_before: share(&before),
                    within_after: share(&after),
                    functions: [fitted.num_basis(), stitched.num_basis()],
                };
                Ok((report, traces, range))
            })
            .collect::<Result<_, TilesError>>()?;
        let index: BTreeMap<TileId, usize> = plan
            .tiles
            .iter()
            .enumerate()
            .map(|(k, t)| (t.id, k))
            .collect();
        let mut borders = Vec::new();
        for b in &stitcher.borders {
            let (lo, hi) = (&per_tile[index[&b.low]].1, &per_tile[index[&b.high]].1);
            // The low tile's upper side against the high tile's lower side.
            let (sl, sh) = (2 * b.dir + 1, 2 * b.dir);
            borders.push(BorderReport {
                between: [b.low.name(), b.high.name()],
                constant: if b.dir == 0 { "x" } else { "y" },
                at: plan.grid.origin[b.dir] + plan.grid.edge(b.dir, b.k),
                samples: BORDER_SAMPLES,
                before: jump(&lo.before[sl], &hi.before[sh]),
                after: jump(&lo.after[sl], &hi.after[sh]),
            });
        }
        let range = per_tile
            .iter()
            .fold([f64::INFINITY, f64::NEG_INFINITY], |r, t| {
                [r[0].min(t.2[0]), r[1].max(t.2[1])]
            });
        let report = StitchReport {
            plan: plan.id(),
            continuity,
            tolerance: plan.fit.tolerance,
            height_range: [
                range[0] + plan.grid.origin[2],
                range[1] + plan.grid.origin[2],
            ],
            corners: stitcher.corners,
            borders,
            tiles: per_tile.into_iter().map(|t| t.0).collect(),
        };
        write_json(&tmp.join("report.json"), &report)?;
        if out.exists() {
            std::fs::remove_dir_all(&out).map_err(io_err(&out))?;
        }
        std::fs::rename(&tmp, &out).map_err(io_err(&out))?;
        Ok(report)
    })();
    if written.is_err() {
        let _ = std::fs::remove_dir_all(&tmp);
    }
    written
}

fn evaluator(id: TileId, s: &LrSurface) -> Result<Evaluator, TilesError> {
    Evaluator::new(s).map_err(|e| stitch_err(id.name(), e.to_string()))
}

/// Value and gradient at [`BORDER_SAMPLES`] points along each side of a tile, for the
/// report's jumps: sides in the order x min, x max, y min, y max.
struct Traces {
    before: [Vec<[f64; 3]>; 4],
    after: [Vec<[f64; 3]>; 4],
}

fn traces(eval: &Evaluator, dom: &[f64; 4]) -> [Vec<[f64; 3]>; 4] {
    std::array::from_fn(|side| {
        let d = side / 2;
        let at = dom[side];
        let (o0, o1) = along(dom, 1 - d);
        (0..BORDER_SAMPLES)
            .map(|n| {
                let t = o0 + (n as f64 + 0.5) / BORDER_SAMPLES as f64 * (o1 - o0);
                let (u, v) = if d == 0 { (at, t) } else { (t, at) };
                let mut out = [f64::NAN; 3];
                if !eval.evaluate_into(u, v, 1, &mut out) {
                    out = [f64::NAN; 3];
                }
                out
            })
            .collect()
    })
}

fn stitch_err(between: String, why: String) -> TilesError {
    TilesError::Stitch { between, why }
}

/// The shared borders of a set of tiles, west-east borders first.
fn find_borders(tiles: &BTreeSet<TileId>) -> Vec<Border> {
    let mut out = Vec::new();
    for dir in 0..2 {
        for &low in tiles {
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
            if tiles.contains(&high) {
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
/// joined. The same passes as [`stitch`], on surfaces in memory.
pub fn stitch_surfaces(
    grid: &Grid,
    tiles: &mut BTreeMap<TileId, LrSurface>,
    continuity: Continuity,
) -> Result<usize, TilesError> {
    let ids: BTreeSet<TileId> = tiles.keys().copied().collect();
    let load = |id: TileId| Ok(tiles[&id].clone());
    let stitcher = Stitcher::new(grid, &ids, continuity, &load)?;
    let mut out = BTreeMap::new();
    for &id in &ids {
        out.insert(id, stitcher.stitched(id, load(id)?)?);
    }
    *tiles = out;
    Ok(stitcher.corners)
}

/// What the stitch of a tile set decided, kept between its passes: small next to the
/// tiles (strip positions, lines along borders, the coefficients of the functions at
/// the tiles' edges).
struct Stitcher<'a> {
    grid: &'a Grid,
    ids: &'a BTreeSet<TileId>,
    columns: usize,
    borders: Vec<Border>,
    lines: BTreeSet<(usize, i64)>,
    strips: BTreeMap<StripKey, Vec<f64>>,
    /// Per border, the lines along it that both sides get.
    wanted: Vec<BTreeMap<u64, (f64, u32)>>,
    /// Per tile, its edge functions with their stitched coefficients.
    rims: BTreeMap<TileId, Rim>,
    corners: usize,
}

type Load<'l> = dyn Fn(TileId) -> Result<LrSurface, TilesError> + Sync + 'l;

/// A strip's key: the direction and index of a grid line, and the side.
type StripKey = (usize, i64, Side);

/// A tile's lines along one of its borders (the border's index): values and
/// multiplicities.
type Crossing = (usize, Vec<(f64, u32)>);

impl<'a> Stitcher<'a> {
    /// Runs the passes that decide the stitch: strips, spaces, coefficients, corners.
    fn new(
        grid: &'a Grid,
        ids: &'a BTreeSet<TileId>,
        continuity: Continuity,
        load: &Load<'_>,
    ) -> Result<Stitcher<'a>, TilesError> {
        use rayon::prelude::*;
        let list: Vec<TileId> = ids.iter().copied().collect();
        let borders = find_borders(ids);
        let lines: BTreeSet<(usize, i64)> = borders.iter().map(|b| (b.dir, b.k)).collect();
        let columns = match continuity {
            Continuity::C0 => 1,
            Continuity::C1 => 2,
        };
        let mut st = Stitcher {
            grid,
            ids,
            columns,
            borders,
            lines,
            strips: BTreeMap::new(),
            wanted: Vec::new(),
            rims: BTreeMap::new(),
            corners: 0,
        };
        // 1. Strips, one column at a time: each tile with the columns so far offers its
        // nearest element edge to each grid line it lies on.
        for col in 0..columns {
            let offers: Vec<Vec<(StripKey, f64)>> = list
                .par_iter()
                .map(|&t| {
                    let mut s = load(t)?;
                    if s.dim() != 1 {
                        return Err(stitch_err(
                            t.name(),
                            format!("dimension {}: tiles are height fields", s.dim()),
                        ));
                    }
                    st.insert_strips(t, &mut s, col)?;
                    Ok(st.offers(t, &s))
                })
                .collect::<Result<_, TilesError>>()?;
            let mut best: BTreeMap<StripKey, f64> = BTreeMap::new();
            for (key, pos) in offers.into_iter().flatten() {
                let b = best.entry(key).or_insert(pos);
                *b = if key.2 == Side::Low {
                    b.max(pos)
                } else {
                    b.min(pos)
                };
            }
            for (key, pos) in best {
                st.strips.entry(key).or_default().push(pos);
            }
        }
        // 2. Spaces: the lines along each border crossing either side's first column.
        let crossing: Vec<Vec<Crossing>> = list
            .par_iter()
            .map(|&t| {
                let mut s = load(t)?;
                st.insert_strips(t, &mut s, columns)?;
                Ok(st.crossing(t, &s))
            })
            .collect::<Result<_, TilesError>>()?;
        st.wanted = vec![BTreeMap::new(); st.borders.len()];
        for (b, found) in crossing.into_iter().flatten() {
            for (v, m) in found {
                let w = st.wanted[b].entry(v.to_bits()).or_insert((v, 0));
                w.1 = w.1.max(m);
            }
        }
        // 3 and 4. Coefficients and corners, on each tile's edge functions.
        let rims: Vec<(TileId, Rim)> = list
            .par_iter()
            .map(|&t| {
                let s = st.spaced(t, load(t)?)?;
                Ok((t, Rim::of(&s)))
            })
            .collect::<Result<_, TilesError>>()?;
        st.rims = rims.into_iter().collect();
        for b in st.borders.clone() {
            average_border(&mut st.rims, grid, &b, continuity)?;
        }
        st.corners = average_corners(&mut st.rims, &st.borders, grid, continuity)?;
        Ok(st)
    }

    /// Whether `t` lies on `side` of grid line `k` of direction `d`.
    fn member(t: TileId, d: usize, k: i64, side: Side) -> bool {
        (if d == 0 { t.i } else { t.j }) == if side == Side::Low { k - 1 } else { k }
    }

    /// Inserts the strip lines of the first `upto` columns into tile `t`'s surface.
    fn insert_strips(&self, t: TileId, s: &mut LrSurface, upto: usize) -> Result<(), TilesError> {
        for col in 0..upto {
            for &(d, k) in &self.lines {
                for side in [Side::Low, Side::High] {
                    if !Self::member(t, d, k, side) {
                        continue;
                    }
                    let Some(&pos) = self.strips.get(&(d, k, side)).and_then(|v| v.get(col)) else {
                        continue;
                    };
                    let dom = s.domain();
                    let (lo, hi) = along(&dom, d);
                    if lo < pos && pos < hi {
                        let (o0, o1) = along(&dom, 1 - d);
                        insert(s, line(d, pos, o0, o1, 1), t)?;
                    }
                }
            }
        }
        Ok(())
    }

    /// Tile `t`'s offers for the next strip column: its nearest element edge beyond the
    /// columns so far, on each side of each grid line it lies on.
    fn offers(&self, t: TileId, s: &LrSurface) -> Vec<(StripKey, f64)> {
        let mut out = Vec::new();
        for &(d, k) in &self.lines {
            for side in [Side::Low, Side::High] {
                if !Self::member(t, d, k, side) {
                    continue;
                }
                let key = (d, k, side);
                let at = self.grid.edge(d, k);
                let from = self
                    .strips
                    .get(&key)
                    .and_then(|v| v.last())
                    .copied()
                    .unwrap_or(at);
                if let Some(pos) = next_line(s, d, from, side) {
                    out.push((key, pos));
                }
            }
        }
        out
    }

    /// The strip's column `col` on `side` of grid line `k`, or the tile's domain edge.
    fn strip(&self, d: usize, k: i64, side: Side, col: usize, s: &LrSurface) -> f64 {
        self.strips
            .get(&(d, k, side))
            .and_then(|v| v.get(col.min(v.len().saturating_sub(1))).copied())
            .unwrap_or_else(|| {
                let (lo, hi) = along(&s.domain(), d);
                if side == Side::Low { lo } else { hi }
            })
    }

    /// The borders of tile `t`, with their index and the side `t` is on.
    fn borders_of(&self, t: TileId) -> impl Iterator<Item = (usize, &Border, Side)> {
        self.borders.iter().enumerate().filter_map(move |(n, b)| {
            if b.low == t {
                Some((n, b, Side::Low))
            } else if b.high == t {
                Some((n, b, Side::High))
            } else {
                None
            }
        })
    }

    /// For each border of `t`: the lines along it crossing `t`'s first strip column.
    fn crossing(&self, t: TileId, s: &LrSurface) -> Vec<Crossing> {
        let mut out = Vec::new();
        for (n, b, side) in self.borders_of(t) {
            let at = self.grid.edge(b.dir, b.k);
            let inner = self.strip(b.dir, b.k, side, 0, s);
            let (lo, hi) = if side == Side::Low {
                (inner, at)
            } else {
                (at, inner)
            };
            let e = 1 - b.dir;
            let found = s
                .lines()
                .into_iter()
                .filter(|l| l.const_dir == dir_of(e) && l.start <= lo && l.stop >= hi)
                .map(|l| (l.value, l.multiplicity))
                .collect();
            out.push((n, found));
        }
        out
    }

    /// Tile `t`'s fitted surface with the strips and the lines of every border it has.
    fn spaced(&self, t: TileId, mut s: LrSurface) -> Result<LrSurface, TilesError> {
        self.insert_strips(t, &mut s, self.columns)?;
        for (n, b, side) in self.borders_of(t) {
            let at = self.grid.edge(b.dir, b.k);
            let e = 1 - b.dir;
            let outer = self.strip(b.dir, b.k, side, self.columns - 1, &s);
            let (lo, hi) = if side == Side::Low {
                (outer, at)
            } else {
                (at, outer)
            };
            let (e0, e1) = along(&s.domain(), e);
            for &(v, m) in self.wanted[n].values() {
                if e0 < v && v < e1 {
                    insert(&mut s, line(e, v, lo, hi, m), t)?;
                }
            }
        }
        Ok(s)
    }

    /// Tile `t` stitched, from its fitted surface `fitted`.
    fn stitched(&self, t: TileId, fitted: LrSurface) -> Result<LrSurface, TilesError> {
        debug_assert!(self.ids.contains(&t));
        let mut s = self.spaced(t, fitted)?;
        for (&id, f) in &self.rims[&t].funcs {
            s.set_coefficient(id, &f.coef)
                .map_err(|e| stitch_err(t.name(), e.to_string()))?;
        }
        Ok(s)
    }
}

/// A tile's functions along its edges (those with at least `order - 1` knots on one of
/// its domain's edges: the rows a stitch reads and moves), by id.
#[derive(Clone, Debug)]
struct Rim {
    order: [usize; 2],
    funcs: BTreeMap<u32, BasisFunction>,
}

impl Rim {
    fn of(s: &LrSurface) -> Rim {
        let dom = s.domain();
        let mut funcs = BTreeMap::new();
        for (id, f) in s.basis() {
            let near = |k: &[f64], lo: f64, hi: f64| {
                let p = k.len() - 1;
                let at = |x: f64| k.iter().filter(|&&v| v == x).count() + 1 >= p;
                at(lo) || at(hi)
            };
            if near(&f.knots_u, dom[0], dom[1]) || near(&f.knots_v, dom[2], dom[3]) {
                funcs.insert(id, f.clone());
            }
        }
        Rim {
            order: s.order(),
            funcs,
        }
    }

    fn basis(&self) -> impl Iterator<Item = (u32, &BasisFunction)> {
        self.funcs.iter().map(|(&id, f)| (id, f))
    }

    fn set_e(&mut self, id: u32, e: f64) -> Result<(), String> {
        let f = self.funcs.get_mut(&id).ok_or("a function vanished")?;
        f.coef = vec![e / f.weight];
        Ok(())
    }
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

fn rows(s: &Rim, d: usize, at: f64, side: Side, count: usize) -> Result<Rows, String> {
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

fn average_border(
    tiles: &mut BTreeMap<TileId, Rim>,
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
        (tiles[&b.low].order[b.dir] - 1) as f64,
        (tiles[&b.high].order[b.dir] - 1) as f64,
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
        tiles
            .get_mut(&t)
            .expect("a border tile")
            .set_e(id, e)
            .map_err(&fail)?;
    }
    Ok(())
}

fn average_corners(
    tiles: &mut BTreeMap<TileId, Rim>,
    borders: &[Border],
    grid: &Grid,
    continuity: Continuity,
) -> Result<usize, TilesError> {
    // Grid points on a shared border's ends.
    let mut points: BTreeSet<(i64, i64)> = BTreeSet::new();
    for b in borders {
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
            let deg = [(s.order[0] - 1) as f64, (s.order[1] - 1) as f64];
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
                    s.set_e(id, e).map_err(|w| fail(&w))?;
                }
            }
        }
        corners += 1;
    }
    Ok(corners)
}

/// The largest jump in height and gradient between two traces of one border.
fn jump(a: &[[f64; 3]], b: &[[f64; 3]]) -> Jump {
    let mut out = Jump::default();
    for (a, b) in a.iter().zip(b) {
        if a[0].is_finite() && b[0].is_finite() {
            out.height = out.height.max((a[0] - b[0]).abs());
            out.gradient = out
                .gradient
                .max((a[1] - b[1]).abs())
                .max((a[2] - b[2]).abs());
        }
    }
    out
}
