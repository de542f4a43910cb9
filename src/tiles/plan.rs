//! The plan: the fixed grid over the surveys, and each tile's points binned into a LAZ
//! file of its own, streamed so that memory does not grow with the survey's size.
//!
//! - Pass 0 reads only the headers: the bounds give the number of tiles, refused above
//!   [`MAX_TILES`] before anything is written; CRSs that disagree are refused.
//! - Pass 1 streams every point (one chunk in memory at a time) and counts, per tile,
//!   the points in its widened square and in its own square.
//! - Pass 2 streams the points again and writes them to the tiles' files, at most
//!   [`MAX_OPEN`] files open at once (more tiles take more passes): memory is one chunk
//!   and one LAZ chunk buffer per open file, whatever the number of points.
//! - A tile with no point in its own square is left out. A tile with fewer points there
//!   than [`FitSettings::min_points`] is binned but listed as sparse, not fitted: its
//!   surface would be the smoothing's guess over most of the square.
//!
//! The overlap's default is one element of the initial mesh: the spike test of a point
//! near the border then sees its neighbours across it, and the stitch measures each
//! tile against the points just past its border.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::{
    FitSettings, Grid, MAX_TILES, PLAN_FILE, PLAN_VERSION, TileId, TilesError, digest, digest_file,
    io_err, write_json,
};
use crate::terrain::las::{LasStream, stream_las};

/// Tile files open at once while binning.
pub const MAX_OPEN: usize = 128;

/// How to plan.
#[derive(Clone, Debug, PartialEq)]
pub struct PlanOptions {
    /// The tile side, in CRS units.
    pub tile_size: f64,
    /// How far each tile's points reach past its square; one initial element if `None`.
    pub overlap: Option<f64>,
    /// Only points of these ASPRS classes.
    pub classes: Option<Vec<u8>>,
    /// How every tile is to be fitted.
    pub fit: FitSettings,
}

/// One input file of the survey.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SurveyFile {
    /// As given.
    pub path: String,
    /// Points it holds.
    pub points: u64,
    /// Its length in bytes.
    pub bytes: u64,
}

/// One tile of the plan.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Tile {
    /// Its grid index.
    pub id: TileId,
    /// Its own square in the CRS, `[xmin, xmax, ymin, ymax]`.
    pub extent: [f64; 4],
    /// Points in its file (its square widened by the overlap).
    pub points: u64,
    /// Points in its own square.
    pub inside: u64,
    /// Its point file, relative to the tiles folder.
    pub file: String,
    /// The point file's SHA-256.
    pub sha256: String,
}

/// `plan.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Plan {
    /// [`PLAN_VERSION`].
    pub version: u32,
    /// The grid and the local frame.
    pub grid: Grid,
    /// The surveys' CRS, where known.
    pub crs: Option<String>,
    /// The survey date of the first file's header, `YYYY-MM-DD`, where set.
    pub date: Option<String>,
    /// The inputs, in the order given.
    pub surveys: Vec<SurveyFile>,
    /// The class filter, where one was given.
    pub classes: Option<Vec<u8>>,
    /// Points binned (after the class filter), each counted once.
    pub points: u64,
    /// How every tile is fitted.
    pub fit: FitSettings,
    /// Fewest points in a tile's own square for it to be fitted.
    pub min_points: u64,
    /// The tiles to fit, south to north then west to east: index K is the K-th.
    pub tiles: Vec<Tile>,
    /// Tiles with too few points to fit: binned, not fitted.
    pub sparse: Vec<Tile>,
}

impl Plan {
    /// Reads `DIR/plan.json`.
    pub fn read(dir: &Path) -> Result<Plan, TilesError> {
        let path = dir.join(PLAN_FILE);
        let text = std::fs::read_to_string(&path).map_err(|e| TilesError::Plan {
            path: path.clone(),
            why: if e.kind() == std::io::ErrorKind::NotFound {
                "no plan here; make one with `dunetess tiles plan`".into()
            } else {
                e.to_string()
            },
        })?;
        let plan: Plan = serde_json::from_str(&text).map_err(|e| TilesError::Plan {
            path: path.clone(),
            why: format!("line {}, column {}: {e}", e.line(), e.column()),
        })?;
        if plan.version != PLAN_VERSION {
            return Err(TilesError::Plan {
                path,
                why: format!(
                    "version {}; this dunetess reads version {PLAN_VERSION}",
                    plan.version
                ),
            });
        }
        Ok(plan)
    }

    /// The plan's identity: the digest of everything a fit depends on (the grid, the
    /// settings and every tile's file), recorded in each fit so that fits of another
    /// plan are never stitched together.
    #[must_use]
    pub fn id(&self) -> String {
        let key = serde_json::json!({
            "grid": self.grid,
            "fit": self.fit,
            "tiles": self.tiles,
        });
        digest(key.to_string().as_bytes())
    }

    /// The tile with grid index `id`, and its index K.
    #[must_use]
    pub fn find(&self, id: TileId) -> Option<(usize, &Tile)> {
        self.tiles.iter().enumerate().find(|(_, t)| t.id == id)
    }
}

/// Tile counts while binning: points in the widened square, and in the own square.
#[derive(Clone, Copy, Default)]
struct Counts {
    points: u64,
    inside: u64,
}

/// The tiles whose widened square holds `(x, y)`: at most four, since the overlap is
/// under half a tile.
fn tiles_of(x: f64, y: f64, size: f64, overlap: f64, mut f: impl FnMut(TileId, bool)) {
    let own = TileId {
        i: (x / size).floor() as i64,
        j: (y / size).floor() as i64,
    };
    let i0 = ((x - overlap) / size).floor() as i64;
    let i1 = ((x + overlap) / size).floor() as i64;
    let j0 = ((y - overlap) / size).floor() as i64;
    let j1 = ((y + overlap) / size).floor() as i64;
    for j in j0..=j1 {
        for i in i0..=i1 {
            let t = TileId { i, j };
            f(t, t == own);
        }
    }
}

fn check_options(o: &PlanOptions) -> Result<f64, TilesError> {
    let size = o.tile_size;
    if !(size.is_finite() && size > 0.0) {
        return Err(TilesError::Setting {
            field: "--tile-size",
            why: format!("{size}: expected a finite length greater than 0"),
        });
    }
    let overlap = o
        .overlap
        .unwrap_or(size / o.fit.initial_elements.max(1) as f64);
    if !(overlap.is_finite() && overlap >= 0.0 && overlap < size / 2.0) {
        return Err(TilesError::Setting {
            field: "--overlap",
            why: format!("{overlap}: expected at least 0 and less than half the tile size"),
        });
    }
    let f = &o.fit;
    if !(f.tolerance.is_finite() && f.tolerance > 0.0) {
        return Err(TilesError::Setting {
            field: "--tolerance",
            why: format!("{}: expected a finite height greater than 0", f.tolerance),
        });
    }
    Ok(overlap)
}

/// Plans the tiles of the surveys `inputs` (LAS or LAZ files of one survey) into the
/// folder `dir`: the tiles' point files, then `plan.json`. On failure the files this
/// call wrote are removed.
pub fn plan(inputs: &[PathBuf], options: &PlanOptions, dir: &Path) -> Result<Plan, TilesError> {
    let overlap = check_options(options)?;
    let size = options.tile_size;
    if inputs.is_empty() {
        return Err(TilesError::Setting {
            field: "SURVEY",
            why: "no survey given".into(),
        });
    }
    // Pass 0: headers.
    let mut headers = Vec::with_capacity(inputs.len());
    for p in inputs {
        headers.push(stream_las(p, |_, _| ControlFlow::Break(()))?);
    }
    check_crs(inputs, &headers)?;
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for h in &headers {
        let b = h.header.bounds();
        lo = [lo[0].min(b.min.x), lo[1].min(b.min.y)];
        hi = [hi[0].max(b.max.x), hi[1].max(b.max.y)];
    }
    let span = |k: usize| ((hi[k] / size).floor() - (lo[k] / size).floor() + 1.0).max(1.0);
    let tiles_estimate = span(0) * span(1);
    // NaN (an unbounded header) counts as too many.
    if tiles_estimate.is_nan() || tiles_estimate > MAX_TILES as f64 {
        return Err(TilesError::TooManyTiles {
            size,
            width: hi[0] - lo[0],
            height: hi[1] - lo[1],
            tiles: if tiles_estimate.is_finite() {
                tiles_estimate as u64
            } else {
                u64::MAX
            },
        });
    }
    let keep = |c: u8| options.classes.as_ref().is_none_or(|k| k.contains(&c));

    // Pass 1: counts.
    let mut counts: BTreeMap<TileId, Counts> = BTreeMap::new();
    let mut total = 0u64;
    let mut zmin = f64::INFINITY;
    let mut max_class = 0u8;
    let mut surveys = Vec::with_capacity(inputs.len());
    for p in inputs {
        let mut n = 0u64;
        let s = stream_las(p, |xyz, class| {
            for (q, &c) in xyz.iter().zip(class) {
                if !keep(c) {
                    continue;
                }
                n += 1;
                zmin = zmin.min(q[2]);
                max_class = max_class.max(c);
                tiles_of(q[0], q[1], size, overlap, |t, own| {
                    let e = counts.entry(t).or_default();
                    e.points += 1;
                    e.inside += u64::from(own);
                });
            }
            ControlFlow::Continue(())
        })?;
        total += n;
        let bytes = std::fs::metadata(p).map_err(io_err(p))?.len();
        surveys.push(SurveyFile {
            path: p.display().to_string(),
            points: s.points,
            bytes,
        });
    }
    // Tiles with nothing in their own square are left out, even where the overlap of a
    // neighbour reaches into them.
    counts.retain(|_, c| c.inside > 0);
    let Some(first) = counts.keys().fold(None, |m: Option<TileId>, t| {
        Some(m.map_or(*t, |m| TileId {
            i: m.i.min(t.i),
            j: m.j.min(t.j),
        }))
    }) else {
        return Err(TilesError::Setting {
            field: "SURVEY",
            why: "no point to plan (after the class filter)".into(),
        });
    };
    let grid = Grid {
        size,
        overlap,
        origin: [first.i as f64 * size, first.j as f64 * size, zmin.floor()],
        first,
    };
    let min_points = options.fit.min_points();

    // Pass 2: the files.
    let points_dir = dir.join("points");
    std::fs::create_dir_all(&points_dir).map_err(io_err(&points_dir))?;
    let mut order: Vec<TileId> = counts.keys().copied().collect();
    order.sort_by_key(|t| (t.j, t.i));
    let template = tile_header(&headers[0], max_class)?;
    let mut written: Vec<PathBuf> = Vec::new();
    let result = (|| {
        for batch in order.chunks(MAX_OPEN) {
            write_batch(
                inputs,
                batch,
                &grid,
                &template,
                &points_dir,
                &keep,
                &mut written,
            )?;
        }
        let mut tiles = Vec::new();
        let mut sparse = Vec::new();
        for &id in &order {
            let c = counts[&id];
            let file = format!("points/{}.laz", id.name());
            let sha256 = digest_file(&dir.join(&file))?;
            let t = Tile {
                id,
                extent: grid.square(id),
                points: c.points,
                inside: c.inside,
                file,
                sha256,
            };
            if c.inside >= min_points {
                tiles.push(t);
            } else {
                sparse.push(t);
            }
        }
        let plan = Plan {
            version: PLAN_VERSION,
            grid,
            crs: headers[0].crs.clone(),
            date: headers[0].header.date().map(|d| d.to_string()),
            surveys,
            classes: options.classes.clone(),
            points: total,
            fit: options.fit.clone(),
            min_points,
            tiles,
            sparse,
        };
        write_json(&dir.join(PLAN_FILE), &plan)?;
        Ok(plan)
    })();
    if result.is_err() {
        for p in &written {
            let _ = std::fs::remove_file(p);
        }
    }
    result
}

fn check_crs(inputs: &[PathBuf], headers: &[LasStream]) -> Result<(), TilesError> {
    let first = &headers[0].crs;
    for (p, h) in inputs.iter().zip(headers).skip(1) {
        if let (Some(a), Some(b)) = (first, &h.crs)
            && a != b
        {
            return Err(TilesError::Mismatch {
                path: p.clone(),
                why: format!(
                    "CRS {b} differs from {}'s {a}; one plan holds one CRS",
                    inputs[0].display()
                ),
            });
        }
    }
    Ok(())
}

/// The header of every tile file: the first survey's scale and offset (so coordinates
/// are copied exactly), its CRS records and date; point format 0, or 6 where a class
/// needs more than format 0's five bits or the CRS is WKT (LAS 1.4 only).
fn tile_header(first: &LasStream, max_class: u8) -> Result<las::Header, TilesError> {
    let h = &first.header;
    let wide = max_class > 31 || h.has_wkt_crs();
    let mut b = if wide {
        las::Builder::from((1, 4))
    } else {
        las::Builder::from((1, 2))
    };
    let las_err = |source| TilesError::Las {
        path: PathBuf::from("tile header"),
        source,
    };
    b.point_format = las::point::Format::new(if wide { 6 } else { 0 }).map_err(las_err)?;
    b.point_format.is_compressed = true;
    b.generating_software = "dunetess tiles plan".into();
    b.date = h.date();
    b.transforms = *h.transforms();
    b.has_wkt_crs = h.has_wkt_crs();
    for v in h.all_vlrs() {
        if v.user_id == "LASF_Projection" {
            b.vlrs.push(v.clone());
        }
    }
    b.into_header().map_err(las_err)
}

type TileWriter = las::Writer<BufWriter<File>>;

/// Writes the files of the tiles in `batch`, streaming every input once.
fn write_batch(
    inputs: &[PathBuf],
    batch: &[TileId],
    grid: &Grid,
    template: &las::Header,
    points_dir: &Path,
    keep: &impl Fn(u8) -> bool,
    written: &mut Vec<PathBuf>,
) -> Result<(), TilesError> {
    let mut writers: BTreeMap<TileId, (PathBuf, PathBuf, TileWriter)> = BTreeMap::new();
    let cleanup = |writers: BTreeMap<TileId, (PathBuf, PathBuf, TileWriter)>| {
        for (_, (tmp, _, w)) in writers {
            drop(w);
            let _ = std::fs::remove_file(tmp);
        }
    };
    for &t in batch {
        let path = points_dir.join(format!("{}.laz", t.name()));
        let tmp = crate::atomic_file::temp_path(&path);
        let file = match File::create(&tmp) {
            Ok(f) => f,
            Err(e) => {
                cleanup(writers);
                return Err(io_err(&tmp)(e));
            }
        };
        match las::Writer::new(BufWriter::new(file), template.clone()) {
            Ok(w) => {
                writers.insert(t, (tmp, path, w));
            }
            Err(source) => {
                cleanup(writers);
                return Err(TilesError::Las { path, source });
            }
        }
    }
    let wide = template.point_format().to_u8().unwrap_or(0) >= 6;
    let mut failure: Option<TilesError> = None;
    for p in inputs {
        let streamed = stream_las(p, |xyz, class| {
            for (q, &c) in xyz.iter().zip(class) {
                if !keep(c) {
                    continue;
                }
                let mut stop = false;
                tiles_of(q[0], q[1], grid.size, grid.overlap, |t, _| {
                    if stop {
                        return;
                    }
                    if let Some((_, path, w)) = writers.get_mut(&t) {
                        let point = las::Point {
                            x: q[0],
                            y: q[1],
                            z: q[2],
                            return_number: 1,
                            number_of_returns: 1,
                            classification: las::point::Classification::new(c)
                                .unwrap_or(las::point::Classification::CreatedNeverClassified),
                            gps_time: wide.then_some(0.0),
                            ..Default::default()
                        };
                        if let Err(source) = w.write_point(point) {
                            failure = Some(TilesError::Las {
                                path: path.clone(),
                                source,
                            });
                            stop = true;
                        }
                    }
                });
                if stop {
                    return ControlFlow::Break(());
                }
            }
            ControlFlow::Continue(())
        });
        if let Err(e) = streamed {
            cleanup(writers);
            return Err(e.into());
        }
        if let Some(e) = failure.take() {
            cleanup(writers);
            return Err(e);
        }
    }
    let mut pending = writers.into_iter();
    while let Some((_, (tmp, path, w))) = pending.next() {
        let finished = w
            .into_inner()
            .map_err(|source| TilesError::Las {
                path: path.clone(),
                source,
            })
            .and_then(|buf| {
                let file = buf.into_inner().map_err(|e| io_err(&tmp)(e.into_error()))?;
                file.sync_all().map_err(io_err(&tmp))
            })
            .and_then(|()| std::fs::rename(&tmp, &path).map_err(io_err(&path)));
        if let Err(e) = finished {
            let _ = std::fs::remove_file(&tmp);
            cleanup(pending.collect());
            return Err(e);
        }
        written.push(path);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_point_near_a_corner_belongs_to_four_tiles_and_owns_one() {
        let mut seen = Vec::new();
        tiles_of(99.5, 199.8, 100.0, 1.0, |t, own| seen.push((t, own)));
        let owned: Vec<_> = seen.iter().filter(|(_, o)| *o).collect();
        assert_eq!(seen.len(), 4, "{seen:?}");
        assert_eq!(owned.len(), 1);
        assert_eq!(owned[0].0, TileId { i: 0, j: 1 });
    }

    #[test]
    fn a_point_inside_belongs_to_its_tile_only() {
        let mut seen = Vec::new();
        tiles_of(50.0, 150.0, 100.0, 10.0, |t, own| seen.push((t, own)));
        assert_eq!(seen, vec![(TileId { i: 0, j: 1 }, true)]);
    }
}
