//! A memo of primitive-generator outputs keyed by the levels the generator actually
//! uses, for renderers that tessellate many patches with few distinct level sets.
//!
//! Levels are clamped and (for equal spacing) rounded before anything else happens, so
//! every raw level set with the same processed levels yields the same output: a glyph's
//! side faces at level 7.2 and 6.9 under equal spacing are one entry. The output is a
//! pure function of the key, so sharing it changes no bit of any result.

use std::sync::Arc;

use rustc_hash::FxHashMap;

use super::{Mode, TessParams, Tessellation, processed_levels, tessellate};

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
struct Key {
    mode: super::Mode,
    domain: super::Domain,
    spacing: super::Spacing,
    order: super::Order,
    point_mode: bool,
    levels: [u32; 6],
}

/// One per worker thread (no lock on the hot path); entries are shared by `Arc` so a
/// patch can keep its tessellation after the cache moves on.
#[derive(Default)]
pub struct TessCache {
    map: FxHashMap<Key, Arc<Tessellation>>,
}

impl TessCache {
    /// An empty cache.
    pub fn new() -> TessCache {
        TessCache::default()
    }

    /// `tessellate(params, mode)`, computed once per distinct processed level set.
    pub fn get(&mut self, params: &TessParams, mode: Mode) -> Arc<Tessellation> {
        let Some((outer, inner)) = processed_levels(params) else {
            return Arc::new(tessellate(params, mode));
        };
        let mut levels = [0u32; 6];
        for (slot, x) in levels.iter_mut().zip(outer.iter().chain(&inner)) {
            *slot = x.to_bits();
        }
        let key = Key {
            mode,
            domain: params.domain,
            spacing: params.spacing,
            order: params.order,
            point_mode: params.point_mode,
            levels,
        };
        Arc::clone(
            self.map
                .entry(key)
                .or_insert_with(|| Arc::new(tessellate(params, mode))),
        )
    }

    /// Distinct level sets seen.
    pub fn len(&self) -> usize {
        self.map.len()
    }

    /// Whether no level set has been seen yet.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}
