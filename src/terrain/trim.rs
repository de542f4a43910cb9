//! The outline of a survey: where the data is, as polygons with holes, so that a DEM
//! sampled from a fitted surface says "no data" where the surface only extrapolates.
//!
//! The outline is an alpha-shape-like concave hull: the Delaunay triangulation (spade)
//! of the points' `(x, y)`, keeping the triangles whose every edge is at most
//! `max_edge` long; the kept region's boundary is the outline. A gap in the data wider
//! than `max_edge` has no short triangles across it and becomes a hole.
//!
//! - Default `max_edge`: [`DEFAULT_SPACING_FACTOR`] times the
//!   [`DEFAULT_SPACING_QUANTILE`] quantile over the points of the distance to the
//!   nearest other point (read off the triangulation, whose edges include every point's
//!   nearest neighbour). A high quantile rather than the median: surveys are sampled
//!   unevenly (the clustered returns of airborne lidar, the dense nadir and sparse outer
//!   beams of a multibeam swath), and a limit drawn from the dense part cuts the sparse
//!   part away as if it were a gap. The 90th percentile still ignores the sparsest tenth
//!   (isolated returns, the edge of a swath); the factor is large enough that the
//!   longer edges of an ordinary sampling (the diagonals of a grid, the gaps between scan
//!   lines) are kept, and small enough that a gap of a few missed lines shows.
//! - Rings: outer rings counter-clockwise, holes clockwise (the right-hand rule of RFC
//!   7946), vertices in absolute coordinates (the cloud's `origin + relative`, which is
//!   the file's value itself for a projected survey).
//! - Pinch vertices (two rings meeting at a vertex, or a ring touching itself): the
//!   boundary is walked with the kept region on the left and, at each vertex, the walk
//!   leaves by the first boundary edge clockwise from the one it came in by. Each ring
//!   is then simple, and two rings touch at the pinch vertex without crossing.
//! - Order: each ring starts at its lowest vertex (by x, then y); outer rings are sorted
//!   by that vertex, and so are the holes of each. The output is a function of the
//!   distinct points alone, not of their order in the file.
//! - [`Extent::contains`] is exact: its predicates are the `robust` crate's adaptive
//!   orientation tests on the absolute coordinates. The extent is a closed set: a point
//!   on any ring (an outer ring or a hole's) is inside, as the kept triangles' edges
//!   and corners (the input points themselves) are part of the kept region.
//!
//! GeoJSON I/O of an [`Extent`] is in [`super::geojson`].

use spade::{DelaunayTriangulation, Point2, Triangulation};

use super::PointCloud;

/// The default `max_edge` is this many times the [`DEFAULT_SPACING_QUANTILE`] quantile
/// of the nearest-neighbour distances.
pub const DEFAULT_SPACING_FACTOR: f64 = 4.0;

/// The quantile of the nearest-neighbour distances the default `max_edge` is drawn from.
pub const DEFAULT_SPACING_QUANTILE: f64 = 0.9;

/// A ring of absolute `(x, y)` vertices, not repeating the first at the end.
pub type Ring = Vec<[f64; 2]>;

/// One polygon of an extent: an outer ring (counter-clockwise) and its holes
/// (clockwise).
#[derive(Clone, Debug, PartialEq)]
pub struct Polygon {
    /// The outer boundary.
    pub outer: Ring,
    /// The holes, each inside `outer`.
    pub holes: Vec<Ring>,
}

/// Where the data is: polygons with holes in absolute coordinates, and the CRS.
#[derive(Clone, Debug)]
pub struct Extent {
    polygons: Vec<Polygon>,
    crs: Option<String>,
    max_edge: Option<f64>,
    index: EdgeIndex,
}

impl PartialEq for Extent {
    fn eq(&self, other: &Extent) -> bool {
        self.polygons == other.polygons
            && self.crs == other.crs
            && self.max_edge.map(f64::to_bits) == other.max_edge.map(f64::to_bits)
    }
}

/// Why a point cloud has no outline.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum TrimError {
    /// Fewer than 3 distinct `(x, y)` positions.
    #[error("{distinct} distinct (x, y) positions: an outline needs at least 3")]
    TooFewPoints {
        /// Distinct positions found.
        distinct: usize,
    },
    /// Every point on one line: no triangle, no area.
    #[error("all {distinct} distinct (x, y) positions lie on one line: the data encloses no area")]
    Collinear {
        /// Distinct positions found.
        distinct: usize,
    },
    /// A `max_edge` that is not a finite positive length.
    #[error("max edge {0}: expected a finite length greater than 0")]
    MaxEdge(f64),
    /// No triangle is short enough.
    #[error(
        "max edge {max_edge}: no triangle has all its edges that short (the 90th \
         percentile of the nearest-neighbour distances is {spacing}); expected a larger --max-edge"
    )]
    NothingKept {
        /// The limit used.
        max_edge: f64,
        /// The 90th percentile of the nearest-neighbour distances.
        spacing: f64,
    },
    /// The triangulation refused a coordinate (too large for its exact predicates).
    #[error("triangulation: {0:?}")]
    Triangulation(spade::InsertionError),
}

/// Why polygons do not make an extent.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ExtentError {
    /// A ring with fewer than 3 vertices.
    #[error("polygon {polygon}, ring {ring}: {count} vertices; a ring needs at least 3")]
    ShortRing {
        /// The polygon, from 0.
        polygon: usize,
        /// The ring: 0 the outer one, then the holes.
        ring: usize,
        /// Vertices found.
        count: usize,
    },
    /// A vertex that is not finite.
    #[error("polygon {polygon}, ring {ring}: a vertex is not finite")]
    NonFinite {
        /// The polygon, from 0.
        polygon: usize,
        /// The ring: 0 the outer one, then the holes.
        ring: usize,
    },
    /// A ring that encloses no area.
    #[error("polygon {polygon}, ring {ring}: the ring encloses no area")]
    Degenerate {
        /// The polygon, from 0.
        polygon: usize,
        /// The ring: 0 the outer one, then the holes.
        ring: usize,
    },
}

impl Extent {
    /// An extent of `polygons` (absolute coordinates). Rings are turned to the
    /// right-hand rule (outer counter-clockwise, holes clockwise) whichever way they
    /// were given; `max_edge` records how a trimmed outline was made, where it was.
    pub fn new(
        mut polygons: Vec<Polygon>,
        crs: Option<String>,
        max_edge: Option<f64>,
    ) -> Result<Extent, ExtentError> {
        for (p, poly) in polygons.iter_mut().enumerate() {
            let rings = std::iter::once(&mut poly.outer).chain(poly.holes.iter_mut());
            for (r, ring) in rings.enumerate() {
                if ring.len() < 3 {
                    return Err(ExtentError::ShortRing {
                        polygon: p,
                        ring: r,
                        count: ring.len(),
                    });
                }
                if !ring.iter().flatten().all(|c| c.is_finite()) {
                    return Err(ExtentError::NonFinite {
                        polygon: p,
                        ring: r,
                    });
                }
                let area = signed_area(ring);
                if !(area.is_finite() && area != 0.0) {
                    return Err(ExtentError::Degenerate {
                        polygon: p,
                        ring: r,
                    });
                }
                if (area > 0.0) != (r == 0) {
                    ring.reverse();
                }
            }
        }
        let index = EdgeIndex::new(&polygons);
        Ok(Extent {
            polygons,
            crs,
            max_edge,
            index,
        })
    }

    /// The polygons.
    #[must_use]
    pub fn polygons(&self) -> &[Polygon] {
        &self.polygons
    }

    /// The CRS of the coordinates (`EPSG:N` or WKT), where known.
    #[must_use]
    pub fn crs(&self) -> Option<&str> {
        self.crs.as_deref()
    }

    /// The extent with its CRS replaced.
    #[must_use]
    pub fn with_crs(mut self, crs: Option<String>) -> Extent {
        self.crs = crs;
        self
    }

    /// The `max_edge` the outline was trimmed with, where known.
    #[must_use]
    pub fn max_edge(&self) -> Option<f64> {
        self.max_edge
    }

    /// The area enclosed: outer rings less their holes.
    #[must_use]
    pub fn area(&self) -> f64 {
        self.polygons
            .iter()
            .map(|p| signed_area(&p.outer) + p.holes.iter().map(|h| signed_area(h)).sum::<f64>())
            .sum()
    }

    /// The bounding box `[x0, y0, x1, y1]` of the outer rings.
    #[must_use]
    pub fn bounds(&self) -> [f64; 4] {
        let mut b = [
            f64::INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NEG_INFINITY,
        ];
        for v in self.polygons.iter().flat_map(|p| &p.outer) {
            b = [
                b[0].min(v[0]),
                b[1].min(v[1]),
                b[2].max(v[0]),
                b[3].max(v[1]),
            ];
        }
        b
    }

    /// Whether the absolute point `(x, y)` is in the extent: inside an outer ring and
    /// not strictly inside one of its holes; a point on any ring is inside (see the
    /// module docs). Exact for every finite input; false for NaN.
    #[must_use]
    pub fn contains(&self, x: f64, y: f64) -> bool {
        self.index.contains(&self.polygons, [x, y])
    }
}

/// The signed area, positive for a counter-clockwise ring: the shoelace sum about the
/// first vertex, which keeps the products small for coordinates far from zero.
fn signed_area(ring: &[[f64; 2]]) -> f64 {
    let Some(&[x0, y0]) = ring.first() else {
        return 0.0;
    };
    let mut s = 0.0;
    for w in ring.windows(2) {
        let (a, b) = (w[0], w[1]);
        s += (a[0] - x0) * (b[1] - y0) - (b[0] - x0) * (a[1] - y0);
    }
    0.5 * s
}

/// The outline of `cloud` with edges at most `max_edge` (the module docs' default
/// where `None`), in the cloud's CRS.
pub fn trim(cloud: &PointCloud, max_edge: Option<f64>) -> Result<Extent, TrimError> {
    if let Some(m) = max_edge
        && !(m.is_finite() && m > 0.0)
    {
        return Err(TrimError::MaxEdge(m));
    }
    let mut xy: Vec<[f64; 2]> = cloud.relative().iter().map(|p| [p[0], p[1]]).collect();
    xy.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    xy.dedup();
    let distinct = xy.len();
    if distinct < 3 {
        return Err(TrimError::TooFewPoints { distinct });
    }
    let points: Vec<Point2<f64>> = xy.iter().map(|p| Point2::new(p[0], p[1])).collect();
    let tri: DelaunayTriangulation<Point2<f64>> =
        DelaunayTriangulation::bulk_load(points).map_err(TrimError::Triangulation)?;
    if tri.num_inner_faces() == 0 {
        return Err(TrimError::Collinear { distinct });
    }
    let spacing = nearest_quantile(&tri, DEFAULT_SPACING_QUANTILE);
    let max_edge = max_edge.unwrap_or(DEFAULT_SPACING_FACTOR * spacing);
    let limit = max_edge * max_edge;
    let len2 = |e: spade::handles::DirectedEdgeHandle<'_, Point2<f64>, (), (), ()>| {
        let [a, b] = e.positions();
        let (dx, dy) = (a.x - b.x, a.y - b.y);
        dx * dx + dy * dy
    };
    // Per face (index 0 is the outer face, never kept).
    let mut kept = vec![false; tri.num_all_faces()];
    for f in tri.inner_faces() {
        kept[f.fix().index()] = f.adjacent_edges().iter().all(|&e| len2(e) <= limit);
    }
    if !kept.iter().any(|&k| k) {
        return Err(TrimError::NothingKept { max_edge, spacing });
    }
    let rings = trace_rings(&tri, &kept);
    let origin = cloud.origin();
    let absolute = |ring: Vec<[f64; 2]>| -> Ring {
        ring.into_iter()
            .map(|p| [origin[0] + p[0], origin[1] + p[1]])
            .collect()
    };
    // Orientation and nesting from the local coordinates, where the triangulation's
    // arithmetic was done.
    let (mut outers, mut holes): (Vec<(Ring, f64)>, Vec<Ring>) = (Vec::new(), Vec::new());
    for ring in rings {
        let area = signed_area(&ring);
        if area > 0.0 {
            outers.push((ring, area));
        } else {
            holes.push(ring);
        }
    }
    let mut polygons: Vec<(Ring, Vec<Ring>)> = outers
        .iter()
        .map(|(r, _)| (r.clone(), Vec::new()))
        .collect();
    for hole in holes {
        // The hole lies in the smallest outer ring around a point of it: the midpoint of
        // its first edge (on the hole, so inside the kept region's closure, and never on
        // another ring, as triangulation edges do not overlap).
        let (a, b) = (hole[0], hole[1]);
        let probe = [0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1])];
        let owner = outers
            .iter()
            .enumerate()
            .filter(|(_, (r, _))| outers.len() == 1 || ring_locate(r, probe) != Location::Outside)
            .min_by(|x, y| x.1.1.total_cmp(&y.1.1))
            .map_or(0, |(i, _)| i);
        polygons[owner].1.push(hole);
    }
    let mut polygons: Vec<Polygon> = polygons
        .into_iter()
        .map(|(outer, holes)| {
            let mut holes: Vec<Ring> = holes.into_iter().map(|h| canonical(absolute(h))).collect();
            holes.sort_by(|a, b| lex(&a[0], &b[0]));
            Polygon {
                outer: canonical(absolute(outer)),
                holes,
            }
        })
        .collect();
    polygons.sort_by(|a, b| lex(&a.outer[0], &b.outer[0]));
    // The rings were made by the rules Extent::new checks (at least 3 vertices, positive
    // area); were rounding to absolute coordinates to squash one, that is reported.
    Extent::new(polygons, cloud.crs().map(str::to_string), Some(max_edge))
        .map_err(|_| TrimError::NothingKept { max_edge, spacing })
}

fn lex(a: &[f64; 2], b: &[f64; 2]) -> std::cmp::Ordering {
    a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1]))
}

/// The ring rotated to start at its lowest vertex.
fn canonical(mut ring: Ring) -> Ring {
    let start = (0..ring.len())
        .min_by(|&i, &j| lex(&ring[i], &ring[j]))
        .unwrap_or(0);
    ring.rotate_left(start);
    ring
}

/// The percentile `q` ([`crate::numeric::percentile`], nearest rank: always one of the
/// distances) over the vertices of the shortest incident edge, the nearest-neighbour
/// distance.
fn nearest_quantile(tri: &DelaunayTriangulation<Point2<f64>>, q: f64) -> f64 {
    let mut d: Vec<f64> = tri
        .vertices()
        .map(|v| {
            let p = v.position();
            v.out_edges()
                .map(|e| {
                    let q = e.to().position();
                    libm::hypot(p.x - q.x, p.y - q.y)
                })
                .fold(f64::INFINITY, f64::min)
        })
        .collect();
    crate::numeric::percentile_of(&mut d, q).unwrap_or(f64::INFINITY)
}

/// The kept region's boundary as rings of local vertices, walked with the region on
/// the left (the module docs' pinch rule), started from the lowest unvisited boundary
/// edge so the walk is the same every run.
fn trace_rings(tri: &DelaunayTriangulation<Point2<f64>>, kept: &[bool]) -> Vec<Vec<[f64; 2]>> {
    let is_kept =
        |f: spade::handles::FaceHandle<'_, spade::handles::PossiblyOuterTag, _, _, _, _>| {
            !f.is_outer() && kept[f.fix().index()]
        };
    let boundary = |e: spade::handles::DirectedEdgeHandle<'_, Point2<f64>, (), (), ()>| {
        is_kept(e.face()) && !is_kept(e.rev().face())
    };
    let mut visited = vec![false; tri.num_directed_edges()];
    let mut rings = Vec::new();
    for start in tri.directed_edges() {
        if visited[start.fix().index()] || !boundary(start) {
            continue;
        }
        let mut ring = Vec::new();
        let mut e = start;
        // Each boundary edge is visited once, so no ring is longer than their count.
        for _ in 0..visited.len() {
            visited[e.fix().index()] = true;
            let p = e.from().position();
            ring.push([p.x, p.y]);
            // Turn clockwise about e's end, through kept triangles, to the next
            // boundary edge: the first candidate is the next edge of e's own triangle.
            let mut next = e.next();
            while !boundary(next) {
                next = next.cw();
            }
            e = next;
            if e == start {
                break;
            }
        }
        rings.push(ring);
    }
    rings
}

/// Where a point lies with respect to one ring.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Location {
    Inside,
    Boundary,
    Outside,
}

fn orient(a: [f64; 2], b: [f64; 2], p: [f64; 2]) -> f64 {
    robust::orient2d(
        robust::Coord { x: a[0], y: a[1] },
        robust::Coord { x: b[0], y: b[1] },
        robust::Coord { x: p[0], y: p[1] },
    )
}

/// Whether `p` is on the segment `ab` (exactly).
fn on_segment(a: [f64; 2], b: [f64; 2], p: [f64; 2]) -> bool {
    a[0].min(b[0]) <= p[0]
        && p[0] <= a[0].max(b[0])
        && a[1].min(b[1]) <= p[1]
        && p[1] <= a[1].max(b[1])
        && orient(a, b, p) == 0.0
}

/// Whether the ray from `p` towards +x crosses `ab`, counting an edge's lower end but
/// not its upper one (so a vertex on the ray is counted once). For a `p` not on `ab`.
fn crosses(a: [f64; 2], b: [f64; 2], p: [f64; 2]) -> bool {
    if (a[1] > p[1]) == (b[1] > p[1]) {
        return false;
    }
    let o = orient(a, b, p);
    if a[1] < b[1] { o > 0.0 } else { o < 0.0 }
}

/// `p` against one ring, testing every edge (for the few rings of the hole search).
fn ring_locate(ring: &[[f64; 2]], p: [f64; 2]) -> Location {
    let mut inside = false;
    for i in 0..ring.len() {
        let (a, b) = (ring[i], ring[(i + 1) % ring.len()]);
        if on_segment(a, b, p) {
            return Location::Boundary;
        }
        inside ^= crosses(a, b, p);
    }
    if inside {
        Location::Inside
    } else {
        Location::Outside
    }
}

/// Every ring edge filed under the horizontal bands its y range meets, so a point test
/// looks only at the edges a horizontal line through it can meet (a grid of a million
/// cells against an outline of thousands of edges would otherwise test them all).
#[derive(Clone, Debug)]
struct EdgeIndex {
    y0: f64,
    y1: f64,
    scale: f64,
    /// Per band: `(ring, edge)`; rings numbered through all polygons, outer ring first.
    bands: Vec<Vec<(u32, u32)>>,
    /// Per ring number: its polygon, and 0 for the outer ring or `k + 1` for hole `k`.
    rings: Vec<(usize, usize)>,
}

impl EdgeIndex {
    fn new(polygons: &[Polygon]) -> EdgeIndex {
        let all = || {
            polygons
                .iter()
                .flat_map(|p| std::iter::once(&p.outer).chain(&p.holes))
        };
        let (mut y0, mut y1) = (f64::INFINITY, f64::NEG_INFINITY);
        let mut edges = 0usize;
        for r in all() {
            edges += r.len();
            for v in r {
                y0 = y0.min(v[1]);
                y1 = y1.max(v[1]);
            }
        }
        let n = ((edges as f64).sqrt().ceil() as usize).clamp(1, 4096);
        let scale = if y1 > y0 { n as f64 / (y1 - y0) } else { 0.0 };
        let mut idx = EdgeIndex {
            y0,
            y1,
            scale,
            bands: vec![Vec::new(); n],
            rings: Vec::new(),
        };
        for (pi, p) in polygons.iter().enumerate() {
            idx.rings.extend((0..=p.holes.len()).map(|k| (pi, k)));
        }
        for (ri, r) in all().enumerate() {
            for i in 0..r.len() {
                let (a, b) = (r[i], r[(i + 1) % r.len()]);
                let (lo, hi) = (idx.band(a[1].min(b[1])), idx.band(a[1].max(b[1])));
                for band in &mut idx.bands[lo..=hi] {
                    band.push((ri as u32, i as u32));
                }
            }
        }
        idx
    }

    /// The band of `y` (monotone in `y`, so an edge's bands cover every y it spans).
    fn band(&self, y: f64) -> usize {
        (((y - self.y0) * self.scale) as usize).min(self.bands.len() - 1)
    }

    fn contains(&self, polygons: &[Polygon], p: [f64; 2]) -> bool {
        if !(p[1] >= self.y0 && p[1] <= self.y1 && p[0].is_finite()) {
            return false;
        }
        let ring = |ri: usize| -> &Ring {
            match self.rings[ri] {
                (pi, 0) => &polygons[pi].outer,
                (pi, k) => &polygons[pi].holes[k - 1],
            }
        };
        let mut parity = vec![false; self.rings.len()];
        for &(ri, i) in &self.bands[self.band(p[1])] {
            let r = ring(ri as usize);
            let i = i as usize;
            let (a, b) = (r[i], r[(i + 1) % r.len()]);
            if on_segment(a, b, p) {
                return true;
            }
            parity[ri as usize] ^= crosses(a, b, p);
        }
        // Inside an outer ring and outside all its holes.
        let mut ri = 0;
        for poly in polygons {
            let outer = parity[ri];
            let in_hole = parity[ri + 1..ri + 1 + poly.holes.len()].iter().any(|&h| h);
            if outer && !in_hole {
                return true;
            }
            ri += 1 + poly.holes.len();
        }
        false
    }
}
