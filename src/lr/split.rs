//! A basis function in the middle of line insertion, split by knot insertion without
//! allocating.
//!
//! Inserting a line removes the functions it crosses and splits each, and their
//! children, until no line crosses them; most children turn out equal to a function
//! already there and are merged into it. Every child of one removed function has that
//! function's coefficient, so a [`Piece`] keeps its knots inline and its coefficient
//! as the index of the function it came from: splitting copies a few hundred bytes on
//! the stack instead of allocating three vectors, and only a child that becomes a new
//! function allocates. The arithmetic is [`super::basis::split_1d`]'s, operation for
//! operation, so the weights are the same bits.

use super::basis::{BasisFunction, split_weights};
use super::surface::MAX_ORDER;

/// A function's knots and weight, and the removed function whose coefficient it has.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Piece {
    /// `[u knots, v knots]`, the first `len[d]` of each used.
    knots: [[f64; MAX_ORDER + 1]; 2],
    len: [u8; 2],
    /// The partition-of-unity weight.
    pub(crate) weight: f64,
    /// Which removed function's coefficient this piece has (the caller's numbering).
    pub(crate) source: u32,
}

impl Piece {
    /// The piece of function `f` (orders up to [`MAX_ORDER`]) with coefficient `source`.
    pub(crate) fn of(f: &BasisFunction, source: u32) -> Self {
        let mut knots = [[0.0; MAX_ORDER + 1]; 2];
        knots[0][..f.knots_u.len()].copy_from_slice(&f.knots_u);
        knots[1][..f.knots_v.len()].copy_from_slice(&f.knots_v);
        Piece {
            knots,
            len: [f.knots_u.len() as u8, f.knots_v.len() as u8],
            weight: f.weight,
            source,
        }
    }

    /// The local knot vector in direction `dir` (0 = u).
    #[inline]
    pub(crate) fn knots(&self, dir: usize) -> &[f64] {
        &self.knots[dir][..usize::from(self.len[dir])]
    }

    /// The support as `[umin, umax, vmin, vmax]`.
    #[inline]
    pub(crate) fn support(&self) -> [f64; 4] {
        let (u, v) = (self.knots(0), self.knots(1));
        [u[0], u[u.len() - 1], v[0], v[v.len() - 1]]
    }

    /// How many times `x` occurs in the knot vector of direction `dir`.
    #[inline]
    pub(crate) fn multiplicity(&self, dir: usize, x: f64) -> u32 {
        self.knots(dir).iter().filter(|&&t| t == x).count() as u32
    }

    /// The two children of inserting `x` (strictly inside the support) in direction
    /// `dir`: `B = a1 B[first] + a2 B[second]`, with the weights times `a1` and `a2`.
    pub(crate) fn split(&self, dir: usize, x: f64) -> [Piece; 2] {
        let t = self.knots(dir);
        let k = t.len() - 1;
        let mut ext = [0.0; MAX_ORDER + 2];
        let pos = t.iter().position(|&y| y > x).unwrap_or(t.len());
        ext[..pos].copy_from_slice(&t[..pos]);
        ext[pos] = x;
        ext[pos + 1..=k + 1].copy_from_slice(&t[pos..]);
        let (a1, a2) = split_weights(t, x);
        let (mut first, mut second) = (*self, *self);
        first.knots[dir][..=k].copy_from_slice(&ext[..=k]);
        second.knots[dir][..=k].copy_from_slice(&ext[1..=k + 1]);
        first.weight = self.weight * a1;
        second.weight = self.weight * a2;
        [first, second]
    }

    /// The basis function this piece is, with coefficient `coef`.
    pub(crate) fn function(&self, coef: &[f64]) -> BasisFunction {
        BasisFunction {
            knots_u: self.knots(0).to_vec(),
            knots_v: self.knots(1).to_vec(),
            weight: self.weight,
            coef: coef.to_vec(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::basis::split_1d;
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Random knot vectors of orders 2 to 15 with repeated knots, split at random knots
    /// and midpoints in both directions: the same knots and the same weight bits as
    /// splitting the function with `split_1d`.
    #[test]
    fn a_split_piece_has_the_knots_and_weight_bits_of_split_1d() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let knots = |rng: &mut ChaCha8Rng, order: usize| -> Vec<f64> {
            let mut t: Vec<f64> = (0..=order)
                .map(|_| f64::from(rng.random_range(0..12u32)) / 4.0)
                .collect();
            t.sort_by(f64::total_cmp);
            if t[0] == t[order] {
                t[order] += 1.0;
            }
            t
        };
        for _ in 0..20_000 {
            let (pu, pv) = (
                rng.random_range(2..=MAX_ORDER),
                rng.random_range(2..=MAX_ORDER),
            );
            let f = BasisFunction {
                knots_u: knots(&mut rng, pu),
                knots_v: knots(&mut rng, pv),
                weight: rng.random_range(0.01..1.0),
                coef: vec![rng.random_range(-1.0..1.0); 3],
            };
            let dir = rng.random_range(0..2);
            let t = if dir == 0 { &f.knots_u } else { &f.knots_v };
            let (lo, hi) = (t[0], t[t.len() - 1]);
            let x = if rng.random_range(0..2) == 0 {
                t[rng.random_range(0..t.len())]
            } else {
                lo + (hi - lo) * f64::from(rng.random_range(1..8u32)) / 8.0
            };
            if !(lo < x && x < hi) {
                continue;
            }
            let piece = Piece::of(&f, 9);
            assert_eq!(piece.support(), f.support());
            assert_eq!(piece.multiplicity(dir, x), f.multiplicity(dir, x));
            let (k1, a1, k2, a2) = split_1d(t, x);
            let [c1, c2] = piece.split(dir, x);
            for (c, k, a) in [(c1, k1, a1), (c2, k2, a2)] {
                let g = c.function(&f.coef);
                let (want_u, want_v) = if dir == 0 {
                    (&k, &f.knots_v)
                } else {
                    (&f.knots_u, &k)
                };
                assert_eq!(&g.knots_u, want_u);
                assert_eq!(&g.knots_v, want_v);
                assert_eq!(g.weight.to_bits(), (f.weight * a).to_bits());
                assert_eq!(g.coef, f.coef);
                assert_eq!(c.source, 9);
            }
        }
    }
}
