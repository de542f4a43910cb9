//! Level sets for checking a primitive generator against another: the hand-picked edge
//! cases every check runs, seeded random ones, and the comparison of two emissions.
//!
//! Shared by the test suite and `dunetess tess check`, so that what CI checks and what a
//! user runs on their own GPU are the same cases.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::{TessParams, all_configurations};

/// One patch's levels: `(outer, inner)`.
pub type Levels = ([f32; 4], [f32; 2]);

/// The edge cases of level handling: all 1; inner 1 with outer above 1; outer 1 with
/// inner above 1; the maximum 64, above it, 63.5; just below and above 1; exactly 2 and
/// 3; tiny; zero, negative and NaN outer (discard); NaN and negative inner; huge.
pub fn edge_cases() -> Vec<Levels> {
    let nan = f32::NAN;
    vec![
        ([1.0; 4], [1.0; 2]),
        ([3.0, 2.0, 4.0, 5.0], [1.0, 1.0]),
        ([2.5, 1.5, 3.7, 1.2], [1.0, 1.0]),
        ([1.0; 4], [3.0, 4.0]),
        ([1.0; 4], [2.5, 1.7]),
        ([1.0; 4], [1.0, 3.0]),
        ([64.0; 4], [64.0; 2]),
        ([65.0, 64.5, 100.0, 64.0], [70.0, 1000.0]),
        ([63.5; 4], [63.5; 2]),
        ([63.5, 2.0, 64.0, 3.0], [63.5, 1.0]),
        ([0.999; 4], [0.999; 2]),
        ([1.0001; 4], [1.0001; 2]),
        ([1.0001, 1.0, 1.0, 1.0], [1.0; 2]),
        ([1.0; 4], [1.0001, 1.0]),
        ([2.0; 4], [2.0; 2]),
        ([3.0; 4], [3.0; 2]),
        ([2.0, 3.0, 2.0, 3.0], [3.0, 2.0]),
        ([1e-7; 4], [1e-7; 2]),
        ([1e-7, 2.0, 3.0, 4.0], [2.0, 2.0]),
        ([0.0, 2.0, 3.0, 4.0], [2.0, 2.0]),
        ([2.0, 0.0, 3.0, 4.0], [2.0, 2.0]),
        ([2.0, 3.0, 0.0, 4.0], [2.0, 2.0]),
        ([2.0, 3.0, 4.0, 0.0], [2.0, 2.0]),
        ([-1.0, 2.0, 3.0, 4.0], [2.0, 2.0]),
        ([2.0, 3.0, 4.0, -0.5], [2.0, 2.0]),
        ([nan, 2.0, 3.0, 4.0], [2.0, 2.0]),
        ([2.0, 3.0, nan, 4.0], [2.0, 2.0]),
        ([2.0, 3.0, 4.0, 5.0], [nan, 3.0]),
        ([2.0, 3.0, 4.0, 5.0], [3.0, nan]),
        ([2.0, 3.0, 4.0, 5.0], [nan, nan]),
        ([2.0, 3.0, 4.0, 5.0], [-2.0, 3.0]),
        ([2.0, 3.0, 4.0, 5.0], [-1.0, -1.0]),
        ([1e30; 4], [1e30; 2]),
        ([1e30, 2.0, 3.0, 4.0], [1e30, 2.0]),
        ([f32::INFINITY, 2.0, 3.0, 4.0], [5.0, f32::INFINITY]),
        ([2.5, 3.7, 1.2, 5.0], [4.3, 2.2]),
        ([1.5; 4], [1.5; 2]),
        ([4.0, 4.0, 4.0, 4.0], [1.0, 6.0]),
        ([5.0, 7.0, 6.0, 8.0], [6.0, 1.0]),
        ([17.3, 33.9, 8.1, 47.5], [25.5, 40.25]),
    ]
}

/// `n` random level sets from `seed`: a mix of continuous values over the whole range,
/// whole and half levels (where spacings change parity), and occasional special values.
pub fn random_cases(n: usize, seed: u64) -> Vec<Levels> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let level = |rng: &mut ChaCha8Rng| -> f32 {
        match rng.random_range(0..10u32) {
            0..=3 => rng.random_range(0.5f32..66.0),
            4..=5 => rng.random_range(1u32..=16) as f32,
            6 => rng.random_range(2u32..=130) as f32 * 0.5,
            7 => rng.random_range(0.9f32..3.2),
            8 => rng.random_range(1u32..=64) as f32,
            _ => [0.0, -1.0, f32::NAN, 1e-7, 1e30, 1.0, 64.0, 63.5][rng.random_range(0..8usize)],
        }
    };
    (0..n)
        .map(|_| {
            let outer = [
                level(&mut rng),
                level(&mut rng),
                level(&mut rng),
                level(&mut rng),
            ];
            let inner = [level(&mut rng), level(&mut rng)];
            (outer, inner)
        })
        .collect()
}

/// Every configuration (domain, spacing, order, point mode) with every level set.
pub fn sweep(levels: &[Levels]) -> Vec<TessParams> {
    let mut out = Vec::with_capacity(levels.len() * 36);
    for &(domain, spacing, order, point_mode) in &all_configurations() {
        for &(outer, inner) in levels {
            out.push(TessParams {
                domain,
                spacing,
                order,
                point_mode,
                outer,
                inner,
            });
        }
    }
    out
}

/// Where two emissions first differ.
#[derive(Clone, Debug, PartialEq)]
pub enum Difference {
    /// The two emit different numbers of primitives.
    Count {
        /// Primitives of the expected emission.
        expected: usize,
        /// Primitives of the actual one.
        actual: usize,
    },
    /// The first primitive whose vertices differ in order or in any bit.
    Primitive {
        /// Its index in emission order.
        index: usize,
        /// Its vertices in the expected emission.
        expected: Vec<[f32; 3]>,
        /// Its vertices in the actual one.
        actual: Vec<[f32; 3]>,
    },
}

impl std::fmt::Display for Difference {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let bits = |p: &Vec<[f32; 3]>| {
            p.iter()
                .map(|c| {
                    format!(
                        "({:08x} {:08x} {:08x})",
                        c[0].to_bits(),
                        c[1].to_bits(),
                        c[2].to_bits()
                    )
                })
                .collect::<Vec<_>>()
                .join(" ")
        };
        match self {
            Difference::Count { expected, actual } => {
                write!(f, "primitive count: expected {expected}, got {actual}")
            }
            Difference::Primitive {
                index,
                expected,
                actual,
            } => write!(
                f,
                "primitive {index}: expected {expected:?} [{}], got {actual:?} [{}]",
                bits(expected),
                bits(actual)
            ),
        }
    }
}

/// Compares two emissions bit for bit (primitive count, order, and every coordinate's
/// f32 bits). `None` when identical.
pub fn difference(expected: &[Vec<[f32; 3]>], actual: &[Vec<[f32; 3]>]) -> Option<Difference> {
    let same = |a: &Vec<[f32; 3]>, b: &Vec<[f32; 3]>| {
        a.len() == b.len()
            && a.iter()
                .zip(b)
                .all(|(x, y)| x.iter().zip(y).all(|(p, q)| p.to_bits() == q.to_bits()))
    };
    for (index, (e, a)) in expected.iter().zip(actual).enumerate() {
        if !same(e, a) {
            return Some(Difference::Primitive {
                index,
                expected: e.clone(),
                actual: a.clone(),
            });
        }
    }
    (expected.len() != actual.len()).then_some(Difference::Count {
        expected: expected.len(),
        actual: actual.len(),
    })
}

/// A digest of an emission: SHA-256 over every coordinate's f32 bits (little endian) in
/// emission order, with the primitive count in front, truncated to 128 bits (32 hex
/// digits). Goldens store this instead of the coordinates themselves.
pub fn digest(primitives: &[Vec<[f32; 3]>]) -> String {
    use sha2::{Digest, Sha256};
    let mut h = Sha256::new();
    h.update((primitives.len() as u64).to_le_bytes());
    for prim in primitives {
        for c in prim {
            for x in c {
                h.update(x.to_bits().to_le_bytes());
            }
        }
    }
    h.finalize()
        .iter()
        .take(16)
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// A short name for a configuration, for reports.
pub fn describe(p: &TessParams) -> String {
    format!(
        "{} {} {}{} outer {:?} inner {:?}",
        p.domain,
        p.spacing,
        p.order,
        if p.point_mode { " point_mode" } else { "" },
        p.outer,
        p.inner
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn difference_sees_bits_counts_and_order() {
        let a = vec![vec![[0.0, 0.5, 0.5]], vec![[1.0, 0.0, 0.0]]];
        assert_eq!(difference(&a, &a), None);
        let mut signed_zero = a.clone();
        signed_zero[0][0][0] = -0.0;
        assert!(matches!(
            difference(&a, &signed_zero),
            Some(Difference::Primitive { index: 0, .. })
        ));
        let swapped = vec![a[1].clone(), a[0].clone()];
        assert!(difference(&a, &swapped).is_some());
        assert!(matches!(
            difference(&a, &a[..1]),
            Some(Difference::Count {
                expected: 2,
                actual: 1
            })
        ));
    }

    #[test]
    fn random_cases_are_reproducible() {
        let (a, b) = (random_cases(50, 3), random_cases(50, 3));
        let bits = |v: &[Levels]| -> Vec<u32> {
            v.iter()
                .flat_map(|(o, i)| o.iter().chain(i).map(|x| x.to_bits()))
                .collect()
        };
        assert_eq!(bits(&a), bits(&b));
        assert_ne!(bits(&a), bits(&random_cases(50, 4)));
    }
}
