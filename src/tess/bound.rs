//! An upper bound on what one patch emits, from its levels alone: a property of the
//! generator, so that whoever records its output (the transform-feedback capture, a
//! buffer sized ahead of a draw) can size for it without running it.

use super::{Domain, TessParams};

/// An upper bound on the primitives one patch emits, from its levels alone. A capture sizes
/// its passes with it: an underestimate there costs a redraw, never a wrong capture.
pub fn primitive_bound(p: &TessParams, max_level: i32) -> usize {
    let max = max_level.max(1) as f32;
    // Segments along an edge: the level rounded up, plus one for the fractional modes'
    // rounding to an even or odd count; NaN or huge levels clamp to the maximum.
    let n = |l: f32| -> usize {
        let l = if l.is_nan() { max } else { l.clamp(1.0, max) };
        l.ceil() as usize + 1
    };
    let [o0, o1, o2, o3] = p.outer.map(n);
    let [i0, i1] = p.inner.map(n);
    let (points, segments_or_triangles) = match p.domain {
        // A triangulation of V points has fewer than 2V triangles.
        Domain::Quads => {
            let v = (i0 + 1) * (i1 + 1) + o0 + o1 + o2 + o3;
            (v, 2 * v)
        }
        Domain::Triangles => {
            let v = (i0 + 1) * (i0 + 1) + o0 + o1 + o2;
            (v, 2 * v)
        }
        Domain::Isolines => (o0 * (o1 + 1), o0 * o1),
    };
    if p.point_mode {
        points
    } else {
        segments_or_triangles
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tess::{Mode, all_configurations, tessellate};

    /// The bound must hold for what the generator emits, at every configuration.
    #[test]
    fn primitive_bound_is_an_upper_bound() {
        let levels = [
            0.5,
            1.0,
            1.5,
            2.0,
            2.01,
            3.0,
            7.3,
            16.0,
            33.9,
            62.5,
            63.0,
            64.0,
            100.0,
            f32::NAN,
        ];
        for (domain, spacing, order, point_mode) in all_configurations() {
            for (i, &a) in levels.iter().enumerate() {
                for &b in &levels[i % 3..] {
                    let p = TessParams {
                        domain,
                        spacing,
                        order,
                        point_mode,
                        outer: [a, b, a.max(b), b + 1.0],
                        inner: [b, a],
                    };
                    let got = tessellate(&p, Mode::D3d11).primitive_count();
                    assert!(
                        got <= primitive_bound(&p, 64),
                        "{p:?}: {got} > {}",
                        primitive_bound(&p, 64)
                    );
                }
            }
        }
    }
}
