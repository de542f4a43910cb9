//! The quad domain: `QuadProcessTessFactors`, `QuadGeneratePoints` and
//! `QuadGenerateConnectivity` of the reference.
//!
//! Points are stored ring by ring from the outside in: the outer ring from (0, 1),
//! counter-clockwise as GL draws the domain (u right, v up; clockwise in D3D's v-down
//! view), with its edges in the order u=0, v=0, u=1, v=1 (GL's outer[0..3]), then each
//! interior ring, and for an even inner factor a degenerate middle row.

use super::coord::Arith;
use super::factor::{FactorCtx, Parity, parity_of, process_levels};
use super::fixed;
use super::stitch::{Diagonals, Indices, Patch, RingWrap, RowInversion};
use super::{Generated, Spacing};

pub(super) fn generate<A: Arith>(
    a: &A,
    spacing: Spacing,
    outer: [f32; 4],
    inner: [f32; 2],
    idx: &mut Indices,
    only_points: bool,
) -> Option<Generated<A::C>> {
    let (outer, inner) = process_levels(spacing, &outer, &inner, true)?;
    let outer_ctx: Vec<FactorCtx> = outer
        .iter()
        .map(|&l| FactorCtx::new(l, parity_of(spacing, l, false)))
        .collect();
    let inner_ctx: Vec<FactorCtx> = inner
        .iter()
        .map(|&l| FactorCtx::new(l, parity_of(spacing, l, true)))
        .collect();

    let mut pts: Vec<(A::C, A::C)> = Vec::new();

    // All factors 1: two triangles (equal and odd spacing only).
    if spacing != Spacing::FractionalEven
        && inner_ctx
            .iter()
            .chain(outer_ctx.iter())
            .all(|c| c.fixed == fixed::ONE)
    {
        pts.push((a.zero(), a.zero()));
        pts.push((a.one(), a.zero()));
        pts.push((a.one(), a.one()));
        pts.push((a.zero(), a.one()));
        if !only_points {
            idx.triangle(0, 1, 3);
            idx.triangle(1, 2, 3);
        }
        return Some(Generated {
            points: pts,
            outer_points: 4,
        });
    }

    let num_outer: Vec<i32> = outer_ctx.iter().map(|c| c.num_points()).collect();
    let num_inner: Vec<i32> = inner_ctx
        .iter()
        .map(|c| {
            // At least 3 (even) or 4 (odd) points: an inner factor of 1 still makes a
            // degenerate ring to stitch the outer edges to.
            let min = if c.parity == Parity::Odd { 4 } else { 3 };
            c.num_points().max(min)
        })
        .collect();
    let inside_edge_point_base = num_outer.iter().sum::<i32>() - 4;

    // Outer ring, edge by edge; edges 0 and 3 run backwards so the ring is one
    // clockwise loop.
    for edge in 0..4 {
        let end = num_outer[edge] - 1;
        for p in 0..end {
            let q = if edge == 1 || edge == 2 { p } else { end - p };
            let param = a.place(&outer_ctx[edge], q);
            if edge & 1 == 1 {
                pts.push((param, if edge == 3 { a.one() } else { a.zero() }));
            } else {
                pts.push((if edge == 2 { a.one() } else { a.zero() }, param));
            }
        }
    }

    // Interior rings, spiralling in.
    let num_rings = num_inner[0].min(num_inner[1]) >> 1;
    for ring in 1..num_rings {
        let start = ring;
        let end = [num_inner[0] - 1 - start, num_inner[1] - 1 - start];
        for edge in 0..4usize {
            let axis = [edge & 1, (edge + 1) & 1];
            let perp_point = if edge < 2 { start } else { end[axis[0]] };
            let perp = a.place(&inner_ctx[axis[0]], perp_point);
            for p in start..end[axis[1]] {
                let q = if edge == 1 || edge == 2 {
                    p
                } else {
                    end[axis[1]] - (p - start)
                };
                let param = a.place(&inner_ctx[axis[1]], q);
                if axis[1] == 1 {
                    pts.push((perp, param))
                } else {
                    pts.push((param, perp))
                }
            }
        }
    }
    // An even inner factor leaves a degenerate middle row of points.
    if num_inner[0] > num_inner[1] && inner_ctx[1].parity == Parity::Even {
        let start = num_rings;
        let end = num_inner[0] - 1 - start;
        for p in start..=end {
            pts.push((a.place(&inner_ctx[0], p), a.half()));
        }
    } else if num_inner[1] >= num_inner[0] && inner_ctx[0].parity == Parity::Even {
        let start = num_rings;
        let end = num_inner[1] - 1 - start;
        for p in (start..=end).rev() {
            pts.push((a.half(), a.place(&inner_ctx[1], p)));
        }
    }

    if !only_points {
        connect(
            &outer_ctx,
            &inner_ctx,
            &num_outer,
            &num_inner,
            inside_edge_point_base,
            idx,
        );
    }
    Some(Generated {
        points: pts,
        outer_points: inside_edge_point_base as usize,
    })
}

fn connect(
    outer_ctx: &[FactorCtx],
    inner_ctx: &[FactorCtx],
    num_outer: &[i32],
    num_inner: &[i32],
    inside_edge_point_base: i32,
    idx: &mut Indices,
) {
    let rows_to_center = [(num_inner[0] + 1) >> 1, (num_inner[1] + 1) >> 1];
    let num_rings = rows_to_center[0].min(rows_to_center[1]);
    // Even partitioning leaves a degenerate row, stored reversed; the ring that reaches
    // it needs its indices inverted.
    let degenerate_ring = [
        if inner_ctx[1].parity == Parity::Even {
            rows_to_center[1] - 1
        } else {
            -1
        },
        if inner_ctx[0].parity == Parity::Even {
            rows_to_center[0] - 1
        } else {
            -1
        },
    ];
    let mut outside_ctx: [FactorCtx; 4] = [outer_ctx[0], outer_ctx[1], outer_ctx[2], outer_ctx[3]];
    let mut num_outside: [i32; 4] = [num_outer[0], num_outer[1], num_outer[2], num_outer[3]];
    let mut inside_base = inside_edge_point_base;
    let mut outside_base = 0;

    for ring in 1..num_rings {
        let num_inside_edge = [num_inner[0] - 2 * ring, num_inner[1] - 2 * ring];
        let edge0_inside_base = inside_base;
        let edge0_outside_base = outside_base;
        for edge in 0..4usize {
            let axis = (edge + 1) & 1;
            let (ins, outs);
            if edge == 3 {
                if ring == degenerate_ring[axis] {
                    let inv = RowInversion {
                        base_to_invert: inside_base + 1,
                        corner_bad: outside_base + num_outside[edge] - 1,
                        corner_replacement: edge0_outside_base,
                        inversion_end: ((inside_base + 1) << 1) - 1,
                    };
                    idx.patch = Patch::Invert(inv);
                    ins = inv.base_to_invert;
                    outs = outside_base;
                } else {
                    // The last side wraps to the ring's first points: stitch it as if it
                    // saw two increasing rows and remap the indices.
                    let wrap = RingWrap::last_side(
                        inside_base,
                        num_inside_edge[axis],
                        edge0_inside_base,
                        outside_base,
                        num_outside[edge],
                        edge0_outside_base,
                    );
                    idx.patch = Patch::Wrap(wrap);
                    ins = 0;
                    outs = wrap.stitch_outside_base();
                }
            } else if edge == 2 && ring == degenerate_ring[axis] {
                let inv = RowInversion {
                    base_to_invert: inside_base,
                    corner_bad: -1,
                    corner_replacement: -1,
                    inversion_end: inside_base << 1,
                };
                idx.patch = Patch::Invert(inv);
                ins = inv.base_to_invert;
                outs = outside_base;
            } else {
                ins = inside_base;
                outs = outside_base;
            }
            if ring == 1 {
                idx.stitch_transition(
                    ins,
                    inner_ctx[axis].num_half_points,
                    inner_ctx[axis].parity,
                    outs,
                    outside_ctx[edge].num_half_points,
                    outside_ctx[edge].parity,
                );
            } else {
                idx.stitch_regular(true, Diagonals::Mirrored, num_inside_edge[axis], ins, outs);
            }
            idx.patch = Patch::None;
            outside_base += num_outside[edge] - 1;
            if edge == 2 && ring == degenerate_ring[axis] {
                inside_base -= num_inside_edge[axis] - 1;
            } else {
                inside_base += num_inside_edge[axis] - 1;
            }
            num_outside[edge] = num_inside_edge[axis];
        }
        if ring == 1 {
            for (edge, ctx) in outside_ctx.iter_mut().enumerate() {
                *ctx = inner_ctx[edge & 1];
            }
        }
    }

    // The centre: a row of quads when the smaller inner factor is odd. Its diagonals may
    // be asymmetric about the patch centre, as in the reference.
    if num_inner[0] > num_inner[1] && inner_ctx[1].parity == Parity::Odd {
        let strip_quads = (((num_inner[0] >> 1) - (num_inner[1] >> 1)) << 1)
            + if inner_ctx[0].parity == Parity::Even {
                2
            } else {
                1
            };
        let base = outside_base + strip_quads + 2;
        idx.patch = Patch::Invert(RowInversion {
            base_to_invert: base,
            corner_bad: base,
            corner_replacement: outside_base,
            inversion_end: base + base + strip_quads,
        });
        idx.stitch_regular(
            false,
            Diagonals::InsideToOutside,
            strip_quads + 1,
            base,
            outside_base + 1,
        );
        idx.patch = Patch::None;
    } else if num_inner[1] >= num_inner[0] && inner_ctx[0].parity == Parity::Odd {
        let strip_quads = (((num_inner[1] >> 1) - (num_inner[0] >> 1)) << 1)
            + if inner_ctx[1].parity == Parity::Even {
                2
            } else {
                1
            };
        let base = outside_base + strip_quads + 1;
        idx.patch = Patch::Invert(RowInversion {
            base_to_invert: base,
            corner_bad: -1,
            // The reference leaves this unset; -1 can never match an index.
            corner_replacement: -1,
            inversion_end: base + base + strip_quads,
        });
        let diagonals = if inner_ctx[1].parity == Parity::Even {
            Diagonals::InsideToOutside
        } else {
            Diagonals::InsideToOutsideExceptMiddle
        };
        idx.stitch_regular(false, diagonals, strip_quads + 1, base, outside_base);
        idx.patch = Patch::None;
    }
}
