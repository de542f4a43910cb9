//! A TIN made by greedy insertion: the classic adaptive alternative to both regular DEMs
//! and spline surfaces, for [`super`]'s comparison.
//!
//! The TIN starts from the convex hull of the points (every point is then inside it)
//! and repeatedly inserts the point with the largest vertical error against the TIN's
//! linear interpolation, keeping the triangulation Delaunay (spade). It is a model of
//! the points it is given, so its vertices are survey points and its heights survey
//! heights, noise included.
//!
//! To stay near `O(n log n)` for 1e5 points and more, every triangle keeps the points
//! inside it and its worst one, and a max-heap holds the triangles' worst points. An
//! insertion changes only the triangles of the new vertex's star: the cavity it
//! replaces is made of triangles whose three corners are all neighbours of the new
//! vertex, so comparing the triangles each neighbour had with those it has now finds
//! every destroyed triangle, and only their points are located again (in the star).
//! Heap entries of destroyed triangles are dropped lazily, when they come to the top.
//!
//! Where the method leaves a choice: a point at the (x, y) of a vertex cannot get a
//! height of its own in a TIN, so it leaves the candidates (and the error measured over
//! them); ties in error go to the lower point index, so the TIN is a function of its
//! input alone.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use rustc_hash::FxHashMap;
use spade::handles::FixedVertexHandle;
use spade::{DelaunayTriangulation, HasPosition, Point2, PositionInTriangulation, Triangulation};

/// A vertex: a survey point's position and height.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TinVertex {
    position: Point2<f64>,
    z: f64,
}

impl HasPosition for TinVertex {
    type Scalar = f64;
    fn position(&self) -> Point2<f64> {
        self.position
    }
}

/// Why a TIN cannot be made.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum TinError {
    /// Fewer than three points, or all on one line: no triangle to start from.
    #[error(
        "{points} point(s) with no three of them spanning a triangle; a TIN needs points spread in two directions"
    )]
    Degenerate {
        /// Points given.
        points: usize,
    },
    /// A coordinate spade cannot triangulate (NaN, infinite or too large).
    #[error("point {index}: {source}")]
    Insertion {
        /// The point's index.
        index: usize,
        /// spade's reason.
        source: spade::InsertionError,
    },
}

/// A triangle by its three vertex indices, sorted.
type Key = [u32; 3];

/// The points inside one triangle, its plane and its worst point.
struct Bucket {
    points: Vec<u32>,
    /// `(error, point)` of the worst point, `None` when the triangle holds none.
    worst: Option<(f64, u32)>,
}

/// A heap entry: a triangle's worst point when it was computed.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Candidate {
    error: f64,
    point: u32,
    key: Key,
}

impl Eq for Candidate {}

impl Ord for Candidate {
    fn cmp(&self, other: &Self) -> Ordering {
        // Largest error first; among equal errors, the lower point index.
        self.error
            .total_cmp(&other.error)
            .then_with(|| other.point.cmp(&self.point))
            .then_with(|| other.key.cmp(&self.key))
    }
}

impl PartialOrd for Candidate {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

/// A TIN of a point set under greedy insertion; see the module docs.
pub struct Tin {
    points: Vec<[f64; 3]>,
    tri: DelaunayTriangulation<TinVertex>,
    buckets: FxHashMap<Key, Bucket>,
    /// Per vertex (spade's index, which is the insertion order): the triangles it had
    /// after the last insertion that touched it.
    incident: Vec<Vec<Key>>,
    heap: BinaryHeap<Candidate>,
}

fn point2(p: [f64; 3]) -> Point2<f64> {
    Point2::new(p[0], p[1])
}

fn sorted(mut k: Key) -> Key {
    k.sort_unstable();
    k
}

/// The plane `z = a x + b y + c` through three vertices, as `[a, b, c]`; `None` for a
/// triangle without area (never one of a Delaunay triangulation's inner faces).
fn plane(v: [TinVertex; 3]) -> Option<[f64; 3]> {
    let [p, q, r] = v;
    let (ux, uy, uz) = (
        q.position.x - p.position.x,
        q.position.y - p.position.y,
        q.z - p.z,
    );
    let (wx, wy, wz) = (
        r.position.x - p.position.x,
        r.position.y - p.position.y,
        r.z - p.z,
    );
    let det = ux * wy - uy * wx;
    if det == 0.0 {
        return None;
    }
    let a = (uz * wy - uy * wz) / det;
    let b = (ux * wz - uz * wx) / det;
    Some([a, b, p.z - a * p.position.x - b * p.position.y])
}

impl Tin {
    /// The TIN of the convex hull of `points` (`[x, y, z]`), with every other point a
    /// candidate for insertion.
    pub fn new(points: &[[f64; 3]]) -> Result<Tin, TinError> {
        let degenerate = TinError::Degenerate {
            points: points.len(),
        };
        // The hull's vertices, from a throwaway triangulation of every point.
        let mut all: DelaunayTriangulation<TinVertex> = DelaunayTriangulation::new();
        let mut index_of: Vec<u32> = Vec::with_capacity(points.len());
        let mut hint = None;
        for (i, &p) in points.iter().enumerate() {
            let v = TinVertex {
                position: point2(p),
                z: p[2],
            };
            let h = match hint {
                Some(h) => all.insert_with_hint(v, h),
                None => all.insert(v),
            }
            .map_err(|source| TinError::Insertion { index: i, source })?;
            if h.index() == index_of.len() {
                index_of.push(i as u32);
            }
            hint = Some(h);
        }
        if all.num_inner_faces() == 0 {
            return Err(degenerate);
        }
        let mut hull: Vec<u32> = all
            .convex_hull()
            .map(|e| index_of[e.from().fix().index()])
            .collect();
        // Insertion order is then the hull's order from its lowest index, whatever
        // spade's iteration starts from.
        let first = hull
            .iter()
            .enumerate()
            .min_by_key(|(_, p)| **p)
            .map_or(0, |(k, _)| k);
        hull.rotate_left(first);
        drop(all);

        let mut tin = Tin {
            points: points.to_vec(),
            tri: DelaunayTriangulation::new(),
            buckets: FxHashMap::default(),
            incident: Vec::new(),
            heap: BinaryHeap::new(),
        };
        let mut is_vertex = vec![false; points.len()];
        for &p in &hull {
            tin.tri
                .insert(tin.vertex(p))
                .map_err(|source| TinError::Insertion {
                    index: p as usize,
                    source,
                })?;
            is_vertex[p as usize] = true;
        }
        if tin.tri.num_inner_faces() == 0 {
            return Err(degenerate);
        }
        tin.incident = vec![Vec::new(); tin.tri.num_vertices()];
        for v in 0..tin.tri.num_vertices() {
            tin.incident[v] = tin.faces_of(FixedVertexHandle::from_index(v));
        }
        let rest: Vec<u32> = (0..points.len() as u32)
            .filter(|&p| !is_vertex[p as usize])
            .collect();
        let keys: Vec<Key> = tin.tri.inner_faces().map(|f| tin.key_of(f.fix())).collect();
        for k in &keys {
            tin.buckets.insert(
                *k,
                Bucket {
                    points: Vec::new(),
                    worst: None,
                },
            );
        }
        tin.distribute(&rest, FixedVertexHandle::from_index(0));
        for k in keys {
            tin.rate(k);
        }
        Ok(tin)
    }

    fn vertex(&self, p: u32) -> TinVertex {
        let q = self.points[p as usize];
        TinVertex {
            position: point2(q),
            z: q[2],
        }
    }

    fn key_of(&self, f: spade::handles::FixedFaceHandle<spade::handles::InnerTag>) -> Key {
        let v = self.tri.face(f).vertices();
        sorted(v.map(|h| h.fix().index() as u32))
    }

    /// The inner triangles around vertex `v` now.
    fn faces_of(&self, v: FixedVertexHandle) -> Vec<Key> {
        self.tri
            .vertex(v)
            .out_edges()
            .filter_map(|e| e.face().as_inner().map(|f| self.key_of(f.fix())))
            .collect()
    }

    /// The inner triangle holding `p`, for points inside the hull; `None` at a vertex
    /// or outside.
    fn face_at(
        &self,
        p: Point2<f64>,
        hint: FixedVertexHandle,
    ) -> Option<spade::handles::FixedFaceHandle<spade::handles::InnerTag>> {
        match self.tri.locate_with_hint(p, hint) {
            PositionInTriangulation::OnFace(f) => Some(f),
            PositionInTriangulation::OnEdge(e) => {
                let e = self.tri.directed_edge(e);
                e.face()
                    .as_inner()
                    .or_else(|| e.rev().face().as_inner())
                    .map(|f| f.fix())
            }
            _ => None,
        }
    }

    /// Puts each of `points` into the bucket of the triangle holding it.
    fn distribute(&mut self, points: &[u32], hint: FixedVertexHandle) {
        for &p in points {
            let Some(f) = self.face_at(point2(self.points[p as usize]), hint) else {
                continue;
            };
            let k = self.key_of(f);
            if let Some(b) = self.buckets.get_mut(&k) {
                b.points.push(p);
            }
        }
    }

    /// Recomputes the worst point of triangle `k` and queues it.
    fn rate(&mut self, k: Key) {
        let verts = k.map(|v| {
            *self
                .tri
                .vertex(FixedVertexHandle::from_index(v as usize))
                .data()
        });
        let Some([a, b, c]) = plane(verts) else {
            return;
        };
        let Some(bucket) = self.buckets.get_mut(&k) else {
            return;
        };
        let mut worst: Option<(f64, u32)> = None;
        for &p in &bucket.points {
            let q = self.points[p as usize];
            let e = (a * q[0] + b * q[1] + c - q[2]).abs();
            let better = match worst {
                None => true,
                Some((w, i)) => e > w || (e == w && p < i),
            };
            if better {
                worst = Some((e, p));
            }
        }
        bucket.worst = worst;
        if let Some((error, point)) = worst {
            self.heap.push(Candidate {
                error,
                point,
                key: k,
            });
        }
    }

    /// Drops heap entries of triangles that are gone or were re-rated.
    fn settle(&mut self) {
        while let Some(top) = self.heap.peek() {
            let live = self
                .buckets
                .get(&top.key)
                .and_then(|b| b.worst)
                .is_some_and(|(e, p)| e.to_bits() == top.error.to_bits() && p == top.point);
            if live {
                break;
            }
            self.heap.pop();
        }
    }

    /// Vertices of the TIN.
    #[must_use]
    pub fn vertices(&self) -> usize {
        self.tri.num_vertices()
    }

    /// The largest |TIN - z| over the points not yet inserted; 0 when none is left.
    pub fn max_error(&mut self) -> f64 {
        self.settle();
        self.heap.peek().map_or(0.0, |c| c.error)
    }

    /// Inserts the worst point; false when every candidate is in.
    pub fn insert_worst(&mut self) -> Result<bool, TinError> {
        self.settle();
        let Some(top) = self.heap.pop() else {
            return Ok(false);
        };
        let v = self
            .tri
            .insert(self.vertex(top.point))
            .map_err(|source| TinError::Insertion {
                index: top.point as usize,
                source,
            })?;
        let neighbours: Vec<FixedVertexHandle> = self
            .tri
            .vertex(v)
            .out_edges()
            .map(|e| e.to().fix())
            .collect();
        if v.index() >= self.incident.len() {
            self.incident.resize(v.index() + 1, Vec::new());
        }
        let mut orphans = Vec::new();
        for &w in &neighbours {
            let now = self.faces_of(w);
            let before = std::mem::take(&mut self.incident[w.index()]);
            for k in before {
                if !now.contains(&k)
                    && let Some(b) = self.buckets.remove(&k)
                {
                    orphans.extend(b.points);
                }
            }
            self.incident[w.index()] = now;
        }
        let star = self.faces_of(v);
        self.incident[v.index()] = star.clone();
        for &k in &star {
            self.buckets.entry(k).or_insert_with(|| Bucket {
                points: Vec::new(),
                worst: None,
            });
        }
        // The order points were gathered in depends on hash order; sorted, a bucket's
        // points are in index order whatever it was.
        orphans.sort_unstable();
        orphans.retain(|&p| p != top.point);
        self.distribute(&orphans, v);
        for k in star {
            self.rate(k);
        }
        self.settle();
        Ok(true)
    }

    /// Inserts worst points until the largest error is at most `threshold` or the TIN
    /// has `max_vertices` vertices (or every point is in); returns whether the
    /// threshold was reached.
    pub fn refine_to(&mut self, threshold: f64, max_vertices: usize) -> Result<bool, TinError> {
        loop {
            if self.max_error() <= threshold {
                return Ok(true);
            }
            if self.vertices() >= max_vertices || !self.insert_worst()? {
                return Ok(self.max_error() <= threshold);
            }
        }
    }

    /// The TIN's height at `(x, y)`, `None` outside its hull.
    #[must_use]
    pub fn height(&self, x: f64, y: f64) -> Option<f64> {
        let p = Point2::new(x, y);
        match self.tri.locate(p) {
            PositionInTriangulation::OnVertex(v) => Some(self.tri.vertex(v).data().z),
            PositionInTriangulation::OutsideOfConvexHull(_)
            | PositionInTriangulation::NoTriangulation => None,
            _ => {
                let f = self.face_at(p, FixedVertexHandle::from_index(0))?;
                let verts = self.tri.face(f).vertices().map(|h| *h.data());
                let [a, b, c] = plane(verts)?;
                Some(a * x + b * y + c)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_plane_needs_only_its_hull() {
        let pts: Vec<[f64; 3]> = (0..400)
            .map(|i| {
                let (x, y) = (f64::from(i % 20), f64::from(i / 20));
                [x, y, 0.5 * x - 0.25 * y + 3.0]
            })
            .collect();
        let mut tin = Tin::new(&pts).unwrap();
        assert!(tin.max_error() < 1e-12);
        assert!(tin.refine_to(1e-9, usize::MAX).unwrap());
        assert!((tin.height(3.3, 7.7).unwrap() - (0.5 * 3.3 - 0.25 * 7.7 + 3.0)).abs() < 1e-12);
        assert_eq!(tin.height(-1.0, 0.0), None);
    }

    #[test]
    fn collinear_points_are_an_error() {
        let pts: Vec<[f64; 3]> = (0..10).map(|i| [f64::from(i), 0.0, 1.0]).collect();
        assert!(matches!(Tin::new(&pts), Err(TinError::Degenerate { .. })));
    }
}
