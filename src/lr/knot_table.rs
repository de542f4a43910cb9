//! Basis functions by their exact knots, to merge a new function into an identical one.
//!
//! Line insertion asks, for every child it makes, whether a function with the same
//! knots exists. Keying a map by the knot vector itself costs an allocation and a
//! hash of the whole key per question; here the map keys a 64-bit hash of the knot
//! bits and the caller compares the knots of the functions it names, so a question
//! allocates nothing. Functions whose knots share a hash are chained through `next`,
//! so a collision costs a comparison and never a wrong merge.

use std::hash::Hasher;

use rustc_hash::{FxHashMap, FxHasher};

use super::knots::key;

const END: u32 = u32::MAX;

/// Function ids by knot hash, with the ids that share a hash chained.
#[derive(Clone, Debug, Default)]
pub struct KnotTable {
    heads: FxHashMap<u64, u32>,
    /// Per id, the next id with the same hash, or `END`.
    next: Vec<u32>,
}

/// The hash of the knot vectors `ku` and `kv`, by their exact bits (-0.0 as 0.0).
#[inline]
#[must_use]
pub fn knot_hash(ku: &[f64], kv: &[f64]) -> u64 {
    let mut h = FxHasher::default();
    h.write_usize(ku.len());
    for &x in ku.iter().chain(kv) {
        h.write_u64(key(x));
    }
    h.finish()
}

impl KnotTable {
    /// An empty table.
    #[must_use]
    pub fn new() -> Self {
        KnotTable::default()
    }

    /// The id with hash `h` for which `same(id)` holds, if any.
    #[inline]
    pub fn find(&self, h: u64, mut same: impl FnMut(u32) -> bool) -> Option<u32> {
        let mut id = *self.heads.get(&h)?;
        while id != END {
            if same(id) {
                return Some(id);
            }
            id = self.next[id as usize];
        }
        None
    }

    /// Adds `id` with hash `h` (not in the table).
    pub fn insert(&mut self, h: u64, id: u32) {
        if self.next.len() <= id as usize {
            self.next.resize(id as usize + 1, END);
        }
        self.next[id as usize] = self.heads.insert(h, id).unwrap_or(END);
    }

    /// Removes `id`, which was added with hash `h`.
    pub fn remove(&mut self, h: u64, id: u32) {
        let Some(&head) = self.heads.get(&h) else {
            return;
        };
        let after = self.next[id as usize];
        if head == id {
            if after == END {
                self.heads.remove(&h);
            } else {
                self.heads.insert(h, after);
            }
            return;
        }
        let mut at = head;
        while at != END {
            let n = self.next[at as usize];
            if n == id {
                self.next[at as usize] = after;
                return;
            }
            at = n;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;
    use std::collections::HashMap;

    /// Random inserts, removals and questions, with the real hash and with a hash of
    /// four values (so most ids share a chain): every answer equals a map keyed by the
    /// whole knot vector.
    #[test]
    fn answers_equal_a_map_keyed_by_the_knots_also_when_hashes_collide() {
        for weak in [false, true] {
            let mut rng = ChaCha8Rng::seed_from_u64(5);
            let mut table = KnotTable::new();
            let mut want: HashMap<Vec<u64>, u32> = HashMap::new();
            let mut slots: Vec<Option<[f64; 4]>> = Vec::new();
            let hash = |k: &[f64; 4]| {
                let h = knot_hash(&k[..2], &k[2..]);
                if weak { h % 4 } else { h }
            };
            let bits = |k: &[f64; 4]| k.iter().map(|x| x.to_bits()).collect::<Vec<u64>>();
            for _ in 0..20_000 {
                let k: [f64; 4] = std::array::from_fn(|_| f64::from(rng.random_range(0..4u32)));
                let h = hash(&k);
                let found = table.find(h, |id| slots[id as usize] == Some(k));
                assert_eq!(found, want.get(&bits(&k)).copied(), "{k:?}");
                match (found, rng.random_range(0..3)) {
                    (Some(id), 0) => {
                        table.remove(h, id);
                        want.remove(&bits(&k));
                        slots[id as usize] = None;
                    }
                    (None, _) => {
                        let id = slots
                            .iter()
                            .position(Option::is_none)
                            .unwrap_or(slots.len());
                        if id == slots.len() {
                            slots.push(None);
                        }
                        slots[id] = Some(k);
                        table.insert(h, id as u32);
                        want.insert(bits(&k), id as u32);
                    }
                    _ => {}
                }
            }
            assert!(!want.is_empty());
        }
    }
}
