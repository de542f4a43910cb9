//! The isoline domain: `IsoLineProcessTessFactors`, `IsoLineGeneratePoints` and
//! `IsoLineGenerateConnectivity` of the reference.
//!
//! GL's outer[0] is the line density (how many lines, always with equal spacing, the
//! line at v = 1 never drawn) and outer[1] the line detail (segments per line, with the
//! patch's spacing).

use super::coord::Arith;
use super::factor::FactorCtx;
use super::factor::{bounds, clamp, parity_of};
use super::stitch::Indices;
use super::{Generated, Spacing};

/// Clamps the levels (the density always as equal spacing, then rounded up; the detail
/// per the spacing); `None` when the patch is culled. Returns `(density, detail)`.
pub(super) fn process_levels(spacing: Spacing, density: f32, detail: f32) -> Option<(f32, f32)> {
    // Written so that NaN discards too.
    #[allow(clippy::neg_cmp_op_on_partial_ord)]
    if !(density > 0.0) || !(detail > 0.0) {
        return None;
    }
    let (lo, hi) = bounds(spacing);
    let mut detail = clamp(detail, lo, hi);
    if spacing == Spacing::Equal {
        detail = detail.ceil();
    }
    Some((clamp(density, 1.0, 64.0).ceil(), detail))
}

pub(super) fn generate<A: Arith>(
    a: &A,
    spacing: Spacing,
    density: f32,
    detail: f32,
    idx: &mut Indices,
    only_points: bool,
) -> Option<Generated<A::C>> {
    let (density, detail) = process_levels(spacing, density, detail)?;
    let detail_ctx = FactorCtx::new(detail, parity_of(spacing, detail, false));
    let points_per_line = detail_ctx.num_points();

    let density_ctx = FactorCtx::new(density, parity_of(Spacing::Equal, density, false));
    let lines = density_ctx.num_points() - 1;

    let mut pts = Vec::with_capacity((lines * points_per_line) as usize);
    for line in 0..lines {
        let v = a.place(&density_ctx, line);
        for point in 0..points_per_line {
            pts.push((a.place(&detail_ctx, point), v));
        }
    }
    if !only_points {
        for line in 0..lines {
            let first = line * points_per_line;
            for point in 1..points_per_line {
                idx.index(first + point - 1);
                idx.index(first + point);
            }
        }
    }
    Some(Generated {
        points: pts,
        outer_points: 0,
    })
}
