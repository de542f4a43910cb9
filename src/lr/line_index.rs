//! The mesh lines by direction and constant value, so that the lines refinement asks
//! about are found from their values instead of by area.
//!
//! Every question line insertion asks is about lines of one direction whose constant
//! value lies at one knot or strictly between two: which lines continue this one,
//! which lines cross this support, which lines end on this edge of an element. Mesh
//! lines are long and thin, so an area index keeps each one in every cell along it and
//! cannot split a cell that lines cross from side to side: its cells fill up with most
//! of the mesh's lines, and every query scans them. Keyed by value, a query reads the
//! values in its interval and the segments at each, which is what it needs to look at.

use std::collections::BTreeMap;
use std::ops::Bound;

use super::knots::{Dir, MeshLine, key};

/// Line ids by direction, then by the exact bits of their constant value.
#[derive(Clone, Debug, Default)]
pub struct LineIndex {
    /// `[constant u, constant v]`: order-preserving knot key -> the ids of the segments
    /// at that value, in no particular order.
    by_value: [BTreeMap<u64, Vec<u32>>; 2],
}

impl LineIndex {
    /// An empty index.
    #[must_use]
    pub fn new() -> Self {
        LineIndex::default()
    }

    /// Adds line `id`.
    pub fn insert(&mut self, id: u32, l: &MeshLine) {
        self.by_value[l.const_dir.index()]
            .entry(key(l.value))
            .or_default()
            .push(id);
    }

    /// Removes line `id`, which must have been inserted with the same direction and value.
    pub fn remove(&mut self, id: u32, l: &MeshLine) {
        let map = &mut self.by_value[l.const_dir.index()];
        let k = key(l.value);
        if let Some(ids) = map.get_mut(&k) {
            if let Some(p) = ids.iter().position(|&x| x == id) {
                ids.swap_remove(p);
            }
            if ids.is_empty() {
                map.remove(&k);
            }
        }
    }

    /// The ids of the lines of direction `dir` at exactly `value`.
    #[must_use]
    pub fn at(&self, dir: Dir, value: f64) -> &[u32] {
        self.by_value[dir.index()]
            .get(&key(value))
            .map_or(&[], Vec::as_slice)
    }

    /// Calls `f(id)` for every line of direction `dir` whose value lies strictly between
    /// `lo` and `hi`, by increasing value (each line once).
    #[inline]
    pub fn for_each_between(&self, dir: Dir, lo: f64, hi: f64, mut f: impl FnMut(u32)) {
        if lo.partial_cmp(&hi) != Some(std::cmp::Ordering::Less) {
            return;
        }
        let range = (Bound::Excluded(key(lo)), Bound::Excluded(key(hi)));
        for ids in self.by_value[dir.index()].range(range).map(|(_, ids)| ids) {
            for &id in ids {
                f(id);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Random dyadic lines on [0, 8]^2, some sharing values, inserted and removed at
    /// random; after every step each query equals a scan of the live lines.
    #[test]
    fn queries_equal_a_scan_of_every_line_through_random_inserts_and_removals() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let mut index = LineIndex::new();
        let mut live: Vec<Option<MeshLine>> = Vec::new();
        let dyadic = |rng: &mut ChaCha8Rng| f64::from(rng.random_range(0..=64u32)) / 8.0;
        for step in 0..3000 {
            let alive: Vec<u32> = (0..live.len() as u32)
                .filter(|&i| live[i as usize].is_some())
                .collect();
            if !alive.is_empty() && rng.random_range(0..3) == 0 {
                let id = alive[rng.random_range(0..alive.len())];
                let l = live[id as usize].take().expect("live");
                index.remove(id, &l);
            } else {
                let (a, b) = (dyadic(&mut rng), dyadic(&mut rng));
                let (start, stop) = (a.min(b), a.max(b) + 0.125);
                let value = dyadic(&mut rng);
                let m = rng.random_range(1..4);
                let l = if rng.random_range(0..2) == 0 {
                    MeshLine::const_u(value, start, stop, m)
                } else {
                    MeshLine::const_v(value, start, stop, m)
                };
                let id = live.len() as u32;
                live.push(Some(l));
                index.insert(id, &l);
            }
            if step % 10 != 0 {
                continue;
            }
            for dir in [Dir::U, Dir::V] {
                let value = dyadic(&mut rng);
                let mut got = index.at(dir, value).to_vec();
                got.sort_unstable();
                let want: Vec<u32> = (0..live.len() as u32)
                    .filter(|&i| {
                        live[i as usize].is_some_and(|l| l.const_dir == dir && l.value == value)
                    })
                    .collect();
                assert_eq!(got, want, "step {step}: lines of {dir} at {value}");

                let (a, b) = (dyadic(&mut rng), dyadic(&mut rng));
                let mut got = Vec::new();
                let mut last = f64::NEG_INFINITY;
                index.for_each_between(dir, a, b, |id| {
                    let l = live[id as usize].expect("reported lines are live");
                    assert!(l.value >= last, "by increasing value");
                    last = l.value;
                    got.push(id);
                });
                got.sort_unstable();
                let want: Vec<u32> = (0..live.len() as u32)
                    .filter(|&i| {
                        live[i as usize]
                            .is_some_and(|l| l.const_dir == dir && a < l.value && l.value < b)
                    })
                    .collect();
                assert_eq!(got, want, "step {step}: lines of {dir} in ({a}, {b})");
            }
        }
    }
}
