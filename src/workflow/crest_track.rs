//! Crest lines traced per epoch and tracked across epochs: `crests.geojson`, with a
//! crest id kept from epoch to epoch and the migration of each crest normal to it.
//!
//! Why lines and ids: a geologist follows a dune by its crest. The crest cells of
//! [`super::crests`] show where crests are; to say how far *this* crest moved, the cells
//! are joined into lines and each line of an epoch is matched to the line it was in the
//! epoch before.
//!
//! - **Tracing.** The crest cells are grouped into 8-connected components (at least
//!   [`MIN_CELLS`] cells); each component is ordered along its principal axis and binned
//!   a cell long; in each bin, cells more than [`BRANCH_CELLS`] cells apart across the
//!   axis are separate branches (a fork), each branch's mean a vertex, joined to the line
//!   it continues: the component's centrelines. A line that misses more than
//!   [`GAP_BINS`] bins ends.
//! - **Tracking.** Each line of the epoch before is moved by the measured displacement
//!   of that interval (at the field's node nearest each vertex: the full vector where
//!   valid, else the across-crest component along its normal, which is the part that
//!   moves a crest line). Each vertex of a line of the later epoch votes for the moved
//!   line nearest it within [`MATCH_CELLS`] cells; the two lines are one crest where the
//!   votes are at least [`MIN_VOTE_SHARE`] of the shorter line's vertices (and
//!   [`MIN_VOTES`]). Crests are the sets so joined (a union-find over every line of
//!   every epoch), so a crest traced in two pieces in one epoch and whole in the next is
//!   one crest, and so are the branches of a fork; a crest's id is numbered by its
//!   first line. One epoch can hold several lines of one crest (its pieces).
//! - **Migration.** For a tracked line, the median over its vertices of the distance to
//!   the line it came from (unmoved), signed positive in the direction the crest was
//!   predicted to move (east, or north, where nothing moved it): the migration normal
//!   to the crest between the two epochs.
//!
//! Deterministic: fixed orders everywhere (components seeded row by row, lines matched
//! in order, ties to the lower index).

use geojson::{Feature, FeatureCollection, Geometry, GeometryValue, JsonObject};
use serde_json::json;

use crate::field::Dem;

/// Version of the method, part of the `crests` stage's key.
pub const VERSION: u32 = 1;

/// The fewest crest cells a traced line is made from.
pub const MIN_CELLS: usize = 8;

/// The most empty bins inside one line.
pub const GAP_BINS: usize = 3;

/// Cells of a bin more than this many cells apart across the line are two branches.
pub const BRANCH_CELLS: f64 = 3.0;

/// The farthest a vertex is from a moved line to vote for it, in DEM cells.
pub const MATCH_CELLS: f64 = 4.0;

/// The least share of the shorter line's vertices that must vote for a line before
/// for the two to be one crest.
pub const MIN_VOTE_SHARE: f64 = 0.3;

/// The fewest votes that make two lines one crest.
pub const MIN_VOTES: usize = 3;

/// One crest line of one epoch.
#[derive(Clone, Debug, PartialEq)]
pub struct CrestLine {
    /// The epoch, from 1.
    pub epoch: usize,
    /// The crest's id, the same for the lines of one crest in every epoch.
    pub id: usize,
    /// The vertices, world `(x, y)`.
    pub points: Vec<[f64; 2]>,
    /// Its migration normal to it since the epoch before, metres (`None` for a crest
    /// first seen in this epoch).
    pub migration_m: Option<f64>,
}

impl CrestLine {
    /// The line's length, metres.
    #[must_use]
    pub fn length(&self) -> f64 {
        polyline_length(&self.points)
    }
}

/// The length of a polyline.
#[must_use]
pub fn polyline_length(points: &[[f64; 2]]) -> f64 {
    points
        .windows(2)
        .map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]))
        .sum()
}

/// The crest lines of `dem` (see the module docs).
#[must_use]
pub fn trace(dem: &Dem) -> Vec<Vec<[f64; 2]>> {
    let (w, h) = (dem.width(), dem.height());
    let mask = super::crests::mask(dem);
    let mut seen = vec![false; w * h];
    let mut lines = Vec::new();
    let bin = dem.geo().cell_width;
    for seed in 0..w * h {
        if !mask[seed] || seen[seed] {
            continue;
        }
        // The component, breadth first in a fixed neighbour order.
        let mut cells = vec![seed];
        seen[seed] = true;
        let mut at = 0;
        while at < cells.len() {
            let (c, r) = ((cells[at] % w) as isize, (cells[at] / w) as isize);
            at += 1;
            for (dc, dr) in [
                (-1, -1),
                (0, -1),
                (1, -1),
                (-1, 0),
                (1, 0),
                (-1, 1),
                (0, 1),
                (1, 1),
            ] {
                let (nc, nr) = (c + dc, r + dr);
                if nc < 0 || nr < 0 || nc >= w as isize || nr >= h as isize {
                    continue;
                }
                let n = nr as usize * w + nc as usize;
                if mask[n] && !seen[n] {
                    seen[n] = true;
                    cells.push(n);
                }
            }
        }
        if cells.len() < MIN_CELLS {
            continue;
        }
        cells.sort_unstable();
        let points: Vec<[f64; 2]> = cells
            .iter()
            .map(|&i| dem.cell_centre(i % w, i / w))
            .collect();
        lines.extend(centrelines(&points, bin));
    }
    lines
}

/// The centreline of a component's cell centres, split at gaps.
fn centrelines(points: &[[f64; 2]], bin: f64) -> Vec<Vec<[f64; 2]>> {
    let n = points.len() as f64;
    let mean = points
        .iter()
        .fold([0.0, 0.0], |a, p| [a[0] + p[0], a[1] + p[1]])
        .map(|v| v / n);
    let mut m = [0.0f64; 3];
    for p in points {
        let (dx, dy) = (p[0] - mean[0], p[1] - mean[1]);
        m[0] += dx * dx;
        m[1] += dx * dy;
        m[2] += dy * dy;
    }
    let (_, _, angle) = crate::correlate::precision::eigen(m);
    let u = [libm::cos(angle), libm::sin(angle)];
    let along = |p: &[f64; 2]| (p[0] - mean[0]) * u[0] + (p[1] - mean[1]) * u[1];
    let lo = points.iter().map(along).fold(f64::INFINITY, f64::min);
    let bins = ((points.iter().map(along).fold(f64::NEG_INFINITY, f64::max) - lo) / bin).floor()
        as usize
        + 1;
    let across = |p: &[f64; 2]| -(p[0] - mean[0]) * u[1] + (p[1] - mean[1]) * u[0];
    // Each bin's cells, by their offset across the axis.
    let mut members: Vec<Vec<(f64, [f64; 2])>> = vec![Vec::new(); bins];
    for p in points {
        let k = (((along(p) - lo) / bin).floor() as usize).min(bins - 1);
        members[k].push((across(p), *p));
    }
    // Lines followed bin by bin: a bin's cells split into runs where consecutive
    // offsets are more than [`BRANCH_CELLS`] cells apart (the branches of a fork, two
    // crests side by side), each run's mean a vertex, joined to the open line whose last
    // vertex is nearest across the axis.
    let mut open: Vec<(usize, Vec<[f64; 2]>, f64)> = Vec::new();
    let mut done: Vec<Vec<[f64; 2]>> = Vec::new();
    for (k, cells) in members.iter_mut().enumerate() {
        cells.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut runs: Vec<(f64, [f64; 2])> = Vec::new();
        let mut start = 0;
        for i in 0..cells.len() {
            let last = i + 1 == cells.len();
            if last || cells[i + 1].0 - cells[i].0 > BRANCH_CELLS * bin {
                let run = &cells[start..=i];
                let n = run.len() as f64;
                let sum = run.iter().fold((0.0, [0.0, 0.0]), |a, c| {
                    (a.0 + c.0, [a.1[0] + c.1[0], a.1[1] + c.1[1]])
                });
                runs.push((sum.0 / n, [sum.1[0] / n, sum.1[1] / n]));
                start = i + 1;
            }
        }
        // Lines that missed too many bins are finished.
        let (keep, finished): (Vec<_>, Vec<_>) = open
            .into_iter()
            .partition(|(last, _, _)| k - last <= GAP_BINS + 1);
        done.extend(finished.into_iter().map(|(_, l, _)| l));
        open = keep;
        let mut used = vec![false; open.len()];
        for (off, vertex) in runs {
            let best = open
                .iter()
                .enumerate()
                .filter(|(i, (_, _, o))| !used[*i] && (o - off).abs() <= BRANCH_CELLS * bin)
                .min_by(|a, b| (a.1.2 - off).abs().total_cmp(&(b.1.2 - off).abs()))
                .map(|(i, _)| i);
            match best {
                Some(i) => {
                    used[i] = true;
                    open[i].0 = k;
                    open[i].1.push(vertex);
                    open[i].2 = off;
                }
                None => {
                    open.push((k, vec![vertex], off));
                    used.push(true);
                }
            }
        }
    }
    done.extend(open.into_iter().map(|(_, l, _)| l));
    done.retain(|l| l.len() >= 3);
    done
}

/// The nearest point of polyline `line` to `p`, with the segment's unit direction.
fn nearest_on(line: &[[f64; 2]], p: [f64; 2]) -> Option<([f64; 2], [f64; 2], f64)> {
    let mut best: Option<([f64; 2], [f64; 2], f64)> = None;
    for s in line.windows(2) {
        let (a, b) = (s[0], s[1]);
        let d = [b[0] - a[0], b[1] - a[1]];
        let len2 = d[0] * d[0] + d[1] * d[1];
        if len2 == 0.0 {
            continue;
        }
        let t = (((p[0] - a[0]) * d[0] + (p[1] - a[1]) * d[1]) / len2).clamp(0.0, 1.0);
        let q = [a[0] + t * d[0], a[1] + t * d[1]];
        let dist = (p[0] - q[0]).hypot(p[1] - q[1]);
        if best.is_none_or(|b| dist < b.2) {
            let len = len2.sqrt();
            best = Some((q, [d[0] / len, d[1] / len], dist));
        }
    }
    best
}

/// The index of the line of `lines` nearest `p` within `radius`, and the distance.
#[must_use]
pub fn nearest_line(lines: &[Vec<[f64; 2]>], p: [f64; 2], radius: f64) -> Option<(usize, f64)> {
    let mut best: Option<(usize, f64)> = None;
    for (i, l) in lines.iter().enumerate() {
        if let Some((_, _, d)) = nearest_on(l, p)
            && d <= radius
            && best.is_none_or(|b| d < b.1)
        {
            best = Some((i, d));
        }
    }
    best
}

/// A traced line while tracking: its epoch, vertices and migration.
type Traced<'a> = (usize, &'a Vec<[f64; 2]>, Option<f64>);

/// Tracks `lines[e]` (the lines of epoch `e + 1`) across the epochs; `shift(e, p)` is
/// the displacement measured at world `p` from epoch `e + 1` to `e + 2`, and `cell` the
/// DEM's cell size.
pub fn track(
    lines: &[Vec<Vec<[f64; 2]>>],
    shift: &dyn Fn(usize, [f64; 2]) -> [f64; 2],
    cell: f64,
) -> Vec<CrestLine> {
    let radius = MATCH_CELLS * cell;
    // Every line of every epoch, in order, with the union-find parent of its crest.
    let mut all: Vec<Traced<'_>> = Vec::new();
    let mut parent: Vec<usize> = Vec::new();
    let mut previous: Vec<usize> = Vec::new();
    for (e, epoch_lines) in lines.iter().enumerate() {
        let moved: Vec<Vec<[f64; 2]>> = previous
            .iter()
            .map(|&i| {
                all[i]
                    .1
                    .iter()
                    .map(|&p| {
                        let d = shift(e - 1, p);
                        [p[0] + d[0], p[1] + d[1]]
                    })
                    .collect()
            })
            .collect();
        let mut current = Vec::with_capacity(epoch_lines.len());
        for line in epoch_lines {
            let mut votes = vec![0usize; moved.len()];
            for &p in line {
                if let Some((i, _)) = nearest_line(&moved, p, radius) {
                    votes[i] += 1;
                }
            }
            // Every line before that this one continues (or a piece of which it is).
            let matched: Vec<usize> = votes
                .iter()
                .enumerate()
                .filter(|&(i, &v)| {
                    let shorter = line.len().min(all[previous[i]].1.len());
                    v >= MIN_VOTES && v as f64 >= MIN_VOTE_SHARE * shorter as f64
                })
                .map(|(i, _)| previous[i])
                .collect();
            let index = all.len();
            parent.push(index);
            for &m in &matched {
                union(&mut parent, index, m);
            }
            let from: Vec<&[[f64; 2]]> = matched.iter().map(|&m| all[m].1.as_slice()).collect();
            let migration_m = if from.is_empty() {
                None
            } else {
                migration(&from, line, &|p| shift(e - 1, p))
            };
            all.push((e + 1, line, migration_m));
            current.push(index);
        }
        previous = current;
    }
    // Ids numbered by each crest's first line.
    let mut ids = vec![usize::MAX; all.len()];
    let mut next = 0;
    let mut out = Vec::with_capacity(all.len());
    for (i, &(epoch, points, migration_m)) in all.iter().enumerate() {
        let root = find(&mut parent, i);
        if ids[root] == usize::MAX {
            ids[root] = next;
            next += 1;
        }
        out.push(CrestLine {
            epoch,
            id: ids[root],
            points: points.clone(),
            migration_m,
        });
    }
    out
}

/// The root of `i`'s set, halving the path on the way.
fn find(parent: &mut [usize], mut i: usize) -> usize {
    while parent[i] != i {
        parent[i] = parent[parent[i]];
        i = parent[i];
    }
    i
}

/// Joins the sets of `a` and `b` under the older root (the lower index), so ids follow
/// the first line of a crest.
fn union(parent: &mut [usize], a: usize, b: usize) {
    let (ra, rb) = (find(parent, a), find(parent, b));
    let (lo, hi) = (ra.min(rb), ra.max(rb));
    parent[hi] = lo;
}

/// The median signed distance from the vertices of `to` to the nearest of the lines
/// `from`, positive
/// along the predicted shift (east, or north, where the shift is zero).
fn migration(
    from: &[&[[f64; 2]]],
    to: &[[f64; 2]],
    shift: &dyn Fn([f64; 2]) -> [f64; 2],
) -> Option<f64> {
    let mut d: Vec<f64> = to
        .iter()
        .filter_map(|&p| {
            let (q, dir, dist) = from
                .iter()
                .filter_map(|l| nearest_on(l, p))
                .min_by(|a, b| a.2.total_cmp(&b.2))?;
            let normal = [-dir[1], dir[0]];
            let s = shift(q);
            let ahead = s[0] * normal[0] + s[1] * normal[1];
            let side = (p[0] - q[0]) * normal[0] + (p[1] - q[1]) * normal[1];
            // With no shift to go by, the normal pointing east (or north) is positive.
            let sign = match ahead.partial_cmp(&0.0) {
                Some(std::cmp::Ordering::Greater) => 1.0,
                Some(std::cmp::Ordering::Less) => -1.0,
                _ if normal[0] > 0.0 || (normal[0] == 0.0 && normal[1] > 0.0) => 1.0,
                _ => -1.0,
            };
            // A vertex past the ends of `from` is not across from it.
            (side.abs() >= 0.999 * dist).then_some(sign * side)
        })
        .collect();
    crate::numeric::median(&mut d)
}

/// The crest lines as GeoJSON: one LineString feature per line, with `epoch`, `date`
/// (where known), `crest` (the id), `length_m` and `migration_m` (and
/// `migration_m_per_yr` where dated) as properties.
#[must_use]
pub fn to_geojson(
    lines: &[CrestLine],
    dates: Option<&[chrono::NaiveDate]>,
    crs: Option<&str>,
) -> String {
    let features = lines
        .iter()
        .map(|l| {
            let mut p = JsonObject::new();
            p.insert("epoch".into(), json!(l.epoch));
            if let Some(d) = dates {
                p.insert("date".into(), json!(d[l.epoch - 1].to_string()));
            }
            p.insert("crest".into(), json!(l.id));
            p.insert("length_m".into(), json!(l.length()));
            p.insert("migration_m".into(), json!(l.migration_m));
            if let (Some(d), Some(m)) = (dates, l.migration_m) {
                let years = crate::terrain::dates::years_between(d[l.epoch - 2], d[l.epoch - 1]);
                p.insert("migration_m_per_yr".into(), json!(m / years));
            }
            Feature {
                geometry: Some(Geometry::new(GeometryValue::LineString {
                    coordinates: l.points.iter().map(|q| vec![q[0], q[1]].into()).collect(),
                })),
                properties: Some(p),
                ..Feature::default()
            }
        })
        .collect();
    let crs_member = crs.map(|c| JsonObject::from_iter([("crs_name".to_string(), json!(c))]));
    let collection = FeatureCollection {
        bbox: None,
        features,
        foreign_members: crs_member,
    };
    let mut text = serde_json::to_string_pretty(&collection).unwrap_or_default();
    text.push('\n');
    text
}

/// The figures of a tracking: lines per epoch, crests, and the share of each epoch's
/// crest length that continues a crest of the epoch before, with its median migration.
#[must_use]
pub fn summary(lines: &[CrestLine], epochs: usize) -> serde_json::Value {
    let per_epoch: Vec<_> = (1..=epochs)
        .map(|e| {
            let of: Vec<&CrestLine> = lines.iter().filter(|l| l.epoch == e).collect();
            let length: f64 = of.iter().map(|l| l.length()).sum();
            let tracked: f64 = of
                .iter()
                .filter(|l| l.migration_m.is_some())
                .map(|l| l.length())
                .sum();
            let mut m: Vec<f64> = of.iter().filter_map(|l| l.migration_m).collect();
            json!({
                "epoch": e,
                "lines": of.len(),
                "length_m": length,
                "tracked_share": (e > 1 && length > 0.0).then(|| tracked / length),
                "median_migration_m": crate::numeric::median(&mut m),
            })
        })
        .collect();
    let mut ids: Vec<usize> = lines.iter().map(|l| l.id).collect();
    ids.sort_unstable();
    ids.dedup();
    json!({ "crests": ids.len(), "epochs": per_epoch })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Straight crests every 100 m along x from x = 50 m, moved `shift` east.
    fn dem(shift: f64) -> Dem {
        crate::workflow::crests::tests::straight_crests(shift, 0.5)
    }

    /// Each straight crest is one line along y near its x; tracked over three epochs,
    /// each crest keeps its id and migrates 6 m; with the shift unknown (zero) the
    /// crests still match (6 m is within the match radius) and the migration is
    /// measured the same.
    #[test]
    fn straight_crests_are_traced_tracked_and_migrate_by_their_shift() {
        let dems = [dem(0.0), dem(6.0), dem(12.0)];
        let lines: Vec<_> = dems.iter().map(trace).collect();
        for (e, l) in lines.iter().enumerate() {
            assert!(l.len() == 4, "epoch {e}: {} lines", l.len());
            for line in l {
                let x = line[0][0];
                assert!(line.iter().all(|p| (p[0] - x).abs() < 4.0), "not straight");
                assert!(polyline_length(line) > 150.0, "short line");
            }
        }
        for shift in [[6.0, 0.0], [0.0, 0.0]] {
            let tracked = track(&lines, &|_, _| shift, 2.0);
            for l in tracked.iter().filter(|l| l.epoch > 1) {
                let m = l.migration_m.expect("every crest continues");
                assert!((m - 6.0).abs() < 1.0, "migration {m}");
                let first = tracked
                    .iter()
                    .find(|f| f.epoch == 1 && f.id == l.id)
                    .expect("the id is an epoch-1 crest's");
                let moved = first.points[0][0] + 6.0 * (l.epoch - 1) as f64;
                assert!((l.points[0][0] - moved).abs() < 4.0);
            }
        }
        // Shifted half a wavelength, every crest would sit between two: none matches.
        let far = track(&lines[..2], &|_, _| [-50.0, 0.0], 2.0);
        assert!(
            far.iter()
                .filter(|l| l.epoch == 2)
                .all(|l| l.migration_m.is_none())
        );
        let text = to_geojson(
            &track(&lines, &|_, _| [6.0, 0.0], 2.0),
            None,
            Some("EPSG:32630"),
        );
        let parsed: geojson::FeatureCollection = text
            .parse::<geojson::GeoJson>()
            .unwrap()
            .try_into()
            .unwrap();
        assert_eq!(
            parsed.features.len(),
            lines.iter().map(Vec::len).sum::<usize>()
        );
    }
}
