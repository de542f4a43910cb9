//! The triangle domain: `TriProcessTessFactors`, `TriGeneratePoints` and
//! `TriGenerateConnectivity` of the reference.
//!
//! The outer ring starts at (u, v) = (0, 1) and runs counter-clockwise (as GL draws the
//! domain; clockwise in D3D's v-down view) over the edges u=0, v=0,
//! w=0 (GL's outer[0..2]); interior rings follow, then the centre point (1/3, 1/3) for an
//! even inner factor.

use super::coord::Arith;
use super::factor::{FactorCtx, Parity};
use super::factor::{parity_of, process_levels};
use super::fixed;
use super::stitch::{Diagonals, Indices, Patch, RingWrap};
use super::{Generated, Spacing};

pub(super) fn generate<A: Arith>(
    a: &A,
    spacing: Spacing,
    outer: [f32; 3],
    inner: f32,
    idx: &mut Indices,
    only_points: bool,
) -> Option<Generated<A::C>> {
    // Unlike quads, the picture-frame test for odd spacing looks at the outer factors
    // only: a triangle has a single inner factor.
    let (outer, inner) = process_levels(spacing, &outer, &[inner], false)?;
    let inner = inner[0];
    let outer_ctx: Vec<FactorCtx> = outer
        .iter()
        .map(|&l| FactorCtx::new(l, parity_of(spacing, l, false)))
        .collect();
    let inner_ctx = FactorCtx::new(inner, parity_of(spacing, inner, true));

    let mut pts: Vec<(A::C, A::C)> = Vec::new();
    if spacing != Spacing::FractionalEven
        && inner_ctx.fixed == fixed::ONE
        && outer_ctx.iter().all(|c| c.fixed == fixed::ONE)
    {
        pts.push((a.zero(), a.one()));
        pts.push((a.zero(), a.zero()));
        pts.push((a.one(), a.zero()));
        if !only_points {
            idx.triangle(0, 1, 2);
        }
        return Some(Generated {
            points: pts,
            outer_points: 3,
        });
    }

    let num_outer: Vec<i32> = outer_ctx.iter().map(|c| c.num_points()).collect();
    let odd = inner_ctx.parity == Parity::Odd;
    let num_inner = inner_ctx.num_points().max(if odd { 4 } else { 3 });
    let inside_edge_point_base = num_outer.iter().sum::<i32>() - 3;

    // Outer ring. Edge 0 (u=0) has v decreasing, edge 1 (v=0) u increasing, edge 2
    // (w=0) u decreasing.
    for edge in 0..3 {
        let end = num_outer[edge] - 1;
        for p in 0..end {
            let q = if edge & 1 == 1 { p } else { end - p };
            let param = a.place(&outer_ctx[edge], q);
            match edge {
                0 => pts.push((a.zero(), param)),
                1 => pts.push((param, a.zero())),
                _ => pts.push((param, a.sub(a.one(), param))),
            }
        }
    }

    // Interior rings: each is the 1D subdivision of the inner factor, pushed in from the
    // edge by its perpendicular distance (2/3 of the 1D location in barycentric units).
    let num_rings = num_inner >> 1;
    for ring in 1..num_rings {
        let start = ring;
        let end = num_inner - 1 - start;
        for edge in 0..3 {
            let perp = a.tri_perp(a.place(&inner_ctx, start));
            for p in start..end {
                let q = if edge & 1 == 1 { p } else { end - (p - start) };
                let param = a.place(&inner_ctx, q);
                let along = a.tri_along(param, perp);
                match edge {
                    0 => pts.push((perp, along)),
                    1 => pts.push((along, perp)),
                    _ => pts.push((along, a.sub(a.sub(a.one(), along), perp))),
                }
            }
        }
    }
    if !odd {
        pts.push((a.third(), a.third()));
    }

    if !only_points {
        connect(
            &outer_ctx,
            &inner_ctx,
            &num_outer,
            num_inner,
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
    inner_ctx: &FactorCtx,
    num_outer: &[i32],
    num_inner: i32,
    inside_edge_point_base: i32,
    idx: &mut Indices,
) {
    // +1 so that an even factor's ring count includes the centre point.
    let num_rings = (num_inner + 1) >> 1;
    let mut outside_ctx = [outer_ctx[0], outer_ctx[1], outer_ctx[2]];
    let mut num_outside = [num_outer[0], num_outer[1], num_outer[2]];
    let mut inside_base = inside_edge_point_base;
    let mut outside_base = 0;
    for ring in 1..num_rings {
        let num_inside_edge = num_inner - 2 * ring;
        let edge0_inside_base = inside_base;
        let edge0_outside_base = outside_base;
        for edge in 0..3 {
            let (ins, outs) = if edge == 2 {
                let wrap = RingWrap::last_side(
                    inside_base,
                    num_inside_edge,
                    edge0_inside_base,
                    outside_base,
                    num_outside[edge],
                    edge0_outside_base,
                );
                idx.patch = Patch::Wrap(wrap);
                (0, wrap.stitch_outside_base())
            } else {
                (inside_base, outside_base)
            };
            if ring == 1 {
                idx.stitch_transition(
                    ins,
                    inner_ctx.num_half_points,
                    inner_ctx.parity,
                    outs,
                    outside_ctx[edge].num_half_points,
                    outside_ctx[edge].parity,
                );
            } else {
                idx.stitch_regular(true, Diagonals::Mirrored, num_inside_edge, ins, outs);
            }
            idx.patch = Patch::None;
            outside_base += num_outside[edge] - 1;
            inside_base += num_inside_edge - 1;
            num_outside[edge] = num_inside_edge;
        }
        if ring == 1 {
            outside_ctx = [*inner_ctx; 3];
        }
    }
    if inner_ctx.parity == Parity::Odd {
        // The centre is a single triangle.
        idx.triangle(outside_base, outside_base + 1, outside_base + 2);
    }
}
