//! The tessellation primitive generator: what a GPU's fixed-function tessellator does
//! between the tessellation control and evaluation shaders.
//!
//! Input: a domain, a spacing, a vertex order, point mode, and the outer and inner levels
//! as the control shader writes them (`gl_TessLevelOuter[4]`, `gl_TessLevelInner[2]`).
//! Output: the tessellation coordinates and the primitives built from them, in emission
//! order. Two arithmetics produce the coordinates ([`Mode`]):
//!
//! - [`Mode::D3d11`] reproduces, bit for bit, Microsoft's D3D11 reference tessellator as
//!   Mesa uses it for llvmpipe and lavapipe (`src/gallium/auxiliary/tessellator/`): same
//!   vertex set, same f32 bits (every coordinate is k/65536), same primitives, same
//!   order. The files of this module are cut like the reference so that each can be read
//!   beside it: [`fixed`] (16.16 arithmetic), [`factor`] (one factor's context and 1D point
//!   placement), `quad`, `tri`, `isoline` (the three domains), `stitch` (the index
//!   strips).
//! - [`Mode::Spec`] places the same points with exact rational arithmetic as GL 4.6
//!   section 11.2.2 describes them, rounded once (see [`coord`]).
//!
//! Conventions, as GL sees them (the GL-to-D3D glue is Mesa's `p_tessellator.cpp` plus
//! the draw module): quad `outer[0..3]` are the edges u=0, v=0, u=1, v=1; triangle
//! `outer[0..2]` the edges u=0, v=0, w=0; `inner[0]` subdivides along u; a triangle's w is
//! `1 - u - v` (exact, since u and v are on a 2^-16 or 2^-24 grid); quads and isolines
//! have w = 0. GL's `cw` selects the D3D tessellator's counter-clockwise output and `ccw`
//! its clockwise one, because D3D's domain has v pointing the other way.

mod bound;
mod cache;
pub mod cases;
pub mod coord;
pub mod factor;
pub mod fixed;
mod isoline;
mod quad;
mod stitch;
mod tri;

use std::fmt;
use std::str::FromStr;

use serde::Serialize;

pub use bound::primitive_bound;
pub use cache::TessCache;

/// The abstract patch being subdivided (`layout(quads|triangles|isolines)`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Domain {
    /// The unit square, (u, v); emits triangles.
    Quads,
    /// A triangle in barycentric (u, v, w); emits triangles.
    Triangles,
    /// Lines of constant v across the unit square, u along each; emits lines.
    Isolines,
}

/// How levels become segments (`layout(equal_spacing|fractional_even_spacing|...)`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Spacing {
    /// Levels rounded up to a whole number of equal segments.
    Equal,
    /// An even number of segments, two of them shorter, growing smoothly with the
    /// level.
    FractionalEven,
    /// As [`Spacing::FractionalEven`] with an odd number of segments.
    FractionalOdd,
}

/// The winding of emitted triangles in (u, v) (`layout(cw|ccw)`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Order {
    /// Clockwise in (u, v).
    Cw,
    /// Counter-clockwise in (u, v): front-facing where (u, v) maps to window space
    /// without a flip.
    Ccw,
}

/// Which arithmetic places the points.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Mode {
    /// Bit-exact with the D3D11 reference tessellator (Mesa's llvmpipe, lavapipe).
    D3d11,
    /// Exact rational coordinates rounded once (GL 4.6 section 11.2.2).
    Spec,
}

/// What the primitive generator emits.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PrimitiveKind {
    /// Three vertices each: quads and triangles.
    Triangles,
    /// Two vertices each: isolines.
    Lines,
    /// One vertex each: point mode, each generated point once.
    Points,
}

impl PrimitiveKind {
    /// Vertices per primitive.
    pub fn arity(self) -> usize {
        match self {
            PrimitiveKind::Triangles => 3,
            PrimitiveKind::Lines => 2,
            PrimitiveKind::Points => 1,
        }
    }
}

/// Everything a tessellation control shader and the evaluation shader's layout hand to
/// the primitive generator for one patch.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct TessParams {
    /// The evaluation layout's domain.
    pub domain: Domain,
    /// The evaluation layout's spacing.
    pub spacing: Spacing,
    /// The evaluation layout's vertex order.
    pub order: Order,
    /// The evaluation layout's `point_mode`.
    pub point_mode: bool,
    /// `gl_TessLevelOuter` as the control stage wrote it (NaN and negatives
    /// included: discarding and clamping are the generator's).
    pub outer: [f32; 4],
    /// `gl_TessLevelInner` likewise.
    pub inner: [f32; 2],
}

impl TessParams {
    /// What the generator emits for these parameters.
    pub fn primitive_kind(&self) -> PrimitiveKind {
        if self.point_mode {
            PrimitiveKind::Points
        } else if self.domain == Domain::Isolines {
            PrimitiveKind::Lines
        } else {
            PrimitiveKind::Triangles
        }
    }
}

/// One patch's output: its points, and primitives as indices into them.
#[derive(Clone, Debug, PartialEq)]
pub struct Tessellation {
    /// What the indices group into.
    pub kind: PrimitiveKind,
    /// (u, v, w) of every generated point, in generation order.
    pub coords: Vec<[f32; 3]>,
    /// `kind.arity()` indices per primitive, in emission order.
    pub indices: Vec<u32>,
    /// How many of the first `coords` are the outer edges' points (the outer ring, in
    /// ring order); interior points follow. Zero for isolines, which have no boundary.
    pub outer_points: usize,
}

impl Tessellation {
    /// Primitives emitted; 0 for a discarded patch.
    pub fn primitive_count(&self) -> usize {
        self.indices.len() / self.kind.arity()
    }

    /// The primitives as their vertices' coordinates, in emission order: what transform
    /// feedback captures.
    pub fn primitives(&self) -> Vec<Vec<[f32; 3]>> {
        self.indices
            .chunks(self.kind.arity())
            .map(|p| p.iter().map(|&i| self.coords[i as usize]).collect())
            .collect()
    }
}

/// Points in the arithmetic's own representation, before conversion to f32.
struct Generated<C> {
    points: Vec<(C, C)>,
    /// How many leading points belong to the outer ring.
    outer_points: usize,
}

/// Runs the primitive generator on one patch. A discarded patch (an outer level that
/// matters is <= 0 or NaN) yields no points and no primitives.
pub fn tessellate(params: &TessParams, mode: Mode) -> Tessellation {
    match mode {
        Mode::D3d11 => run(&coord::Fixed, params),
        Mode::Spec => run(&coord::Exact, params),
    }
}

/// The levels the generator actually uses for `params`, after clamping and (for equal
/// spacing) rounding: `(outer, inner)`, unused entries zero; `None` for a discarded
/// patch. Tessellating these instead of the raw levels gives the same output.
pub fn processed_levels(params: &TessParams) -> Option<([f32; 4], [f32; 2])> {
    let (mut outer, mut inner) = ([0.0f32; 4], [0.0f32; 2]);
    match params.domain {
        Domain::Quads => {
            let (o, i) =
                factor::process_levels(params.spacing, &params.outer, &params.inner, true)?;
            outer.copy_from_slice(&o);
            inner.copy_from_slice(&i);
        }
        Domain::Triangles => {
            let (o, i) = factor::process_levels(
                params.spacing,
                &params.outer[..3],
                &params.inner[..1],
                false,
            )?;
            outer[..3].copy_from_slice(&o);
            inner[0] = i[0];
        }
        Domain::Isolines => {
            let (density, detail) =
                isoline::process_levels(params.spacing, params.outer[0], params.outer[1])?;
            outer[0] = density;
            outer[1] = detail;
        }
    }
    Some((outer, inner))
}

fn run<A: coord::Arith>(a: &A, p: &TessParams) -> Tessellation {
    let kind = p.primitive_kind();
    // GL cw is the reference's counter-clockwise (see the module doc).
    let mut idx = stitch::Indices::new(p.order == Order::Ccw);
    let only_points = p.point_mode;
    let generated = match p.domain {
        Domain::Quads => quad::generate(a, p.spacing, p.outer, p.inner, &mut idx, only_points),
        Domain::Triangles => tri::generate(
            a,
            p.spacing,
            [p.outer[0], p.outer[1], p.outer[2]],
            p.inner[0],
            &mut idx,
            only_points,
        ),
        Domain::Isolines => {
            isoline::generate(a, p.spacing, p.outer[0], p.outer[1], &mut idx, only_points)
        }
    };
    let Some(generated) = generated else {
        return Tessellation {
            kind,
            coords: Vec::new(),
            indices: Vec::new(),
            outer_points: 0,
        };
    };
    let coords: Vec<[f32; 3]> = generated
        .points
        .iter()
        .map(|&(u, v)| {
            let (u, v) = (a.to_f32(u), a.to_f32(v));
            let w = if p.domain == Domain::Triangles {
                1.0 - u - v
            } else {
                0.0
            };
            [u, v, w]
        })
        .collect();
    let indices = if only_points {
        (0..coords.len() as u32).collect()
    } else {
        idx.list
    };
    Tessellation {
        kind,
        coords,
        indices,
        outer_points: generated.outer_points,
    }
}

impl fmt::Display for Domain {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Domain::Quads => "quads",
            Domain::Triangles => "triangles",
            Domain::Isolines => "isolines",
        })
    }
}

impl fmt::Display for Spacing {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Spacing::Equal => "equal",
            Spacing::FractionalEven => "fractional_even",
            Spacing::FractionalOdd => "fractional_odd",
        })
    }
}

impl fmt::Display for Order {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Order::Cw => "cw",
            Order::Ccw => "ccw",
        })
    }
}

impl fmt::Display for Mode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Mode::D3d11 => "d3d11",
            Mode::Spec => "spec",
        })
    }
}

/// A name that is none of an enum's spellings.
#[derive(Debug, thiserror::Error)]
#[error("unknown {what} '{got}': expected one of {}", expected.join(", "))]
pub struct ParseNameError {
    /// What the name was to be: `domain`, `spacing`, `vertex order` or `mode`.
    pub what: &'static str,
    /// The name given.
    pub got: String,
    /// Every spelling the enum accepts.
    pub expected: &'static [&'static str],
}

// The accepted spellings and the error's list of them come from one list, so they
// cannot drift apart.
macro_rules! from_names {
    ($ty:ty, $what:literal, { $($name:literal => $val:expr),+ $(,)? }) => {
        impl FromStr for $ty {
            type Err = ParseNameError;
            fn from_str(s: &str) -> Result<Self, Self::Err> {
                match s {
                    $($name => Ok($val),)+
                    _ => Err(ParseNameError { what: $what, got: s.to_string(), expected: &[$($name),+] }),
                }
            }
        }
    };
}

from_names!(Domain, "domain", {
    "quads" => Domain::Quads, "triangles" => Domain::Triangles, "isolines" => Domain::Isolines,
});
from_names!(Spacing, "spacing", {
    "equal" => Spacing::Equal, "fractional_even" => Spacing::FractionalEven,
    "fractional_odd" => Spacing::FractionalOdd,
});
from_names!(Order, "vertex order", { "cw" => Order::Cw, "ccw" => Order::Ccw });
from_names!(Mode, "mode", { "d3d11" => Mode::D3d11, "spec" => Mode::Spec });

/// Every domain, spacing, order and point mode: the 36 configurations a test sweeps.
pub fn all_configurations() -> Vec<(Domain, Spacing, Order, bool)> {
    let mut out = Vec::new();
    for d in [Domain::Quads, Domain::Triangles, Domain::Isolines] {
        for s in [
            Spacing::Equal,
            Spacing::FractionalEven,
            Spacing::FractionalOdd,
        ] {
            for o in [Order::Cw, Order::Ccw] {
                for pm in [false, true] {
                    out.push((d, s, o, pm));
                }
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unknown_names_list_every_spelling() {
        let e = "fractional".parse::<Spacing>().unwrap_err();
        assert_eq!(
            e.to_string(),
            "unknown spacing 'fractional': expected one of equal, fractional_even, fractional_odd"
        );
        for name in e.expected {
            assert!(name.parse::<Spacing>().is_ok(), "{name}");
        }
    }

    fn quad(spacing: Spacing, outer: [f32; 4], inner: [f32; 2]) -> TessParams {
        TessParams {
            domain: Domain::Quads,
            spacing,
            order: Order::Ccw,
            point_mode: false,
            outer,
            inner,
        }
    }

    /// The points of the v = 0 edge (outer[1]), in u order.
    fn bottom_edge(p: &TessParams, mode: Mode) -> Vec<f32> {
        let t = tessellate(p, mode);
        let mut u: Vec<f32> = t.coords[..t.outer_points]
            .iter()
            .filter(|c| c[1] == 0.0)
            .map(|c| c[0])
            .collect();
        u.sort_by(f32::total_cmp);
        u
    }

    #[test]
    fn d3d11_thirds_are_sixteen_bit_fixed_point() {
        let p = quad(Spacing::Equal, [3.0; 4], [3.0; 2]);
        let u = bottom_edge(&p, Mode::D3d11);
        assert_eq!(
            u.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
            [0, 0x3eaa_aa00, 0x3f2a_ab00, 0x3f80_0000]
        );
    }

    #[test]
    fn spec_thirds_are_rounded_once_and_symmetric() {
        let p = quad(Spacing::Equal, [3.0; 4], [3.0; 2]);
        let two_thirds = (2.0f64 / 3.0) as f32;
        assert_eq!(
            bottom_edge(&p, Mode::Spec),
            vec![0.0, 1.0 - two_thirds, two_thirds, 1.0]
        );
    }

    #[test]
    fn fractional_even_two_and_a_half_d3d11_lerps_where_gl_uses_one_over_f() {
        let p = quad(Spacing::FractionalEven, [2.5; 4], [2.5; 2]);
        assert_eq!(
            bottom_edge(&p, Mode::D3d11),
            vec![0.0, 0.4375, 0.5, 0.5625, 1.0]
        );
        // GL's rule: n - 2 = 2 segments of 1/f = 0.4, two short ones of 0.1.
        assert_eq!(
            bottom_edge(&p, Mode::Spec),
            vec![0.0, 1.0 - 0.6, 0.5, 0.6, 1.0]
        );
    }

    #[test]
    fn point_mode_repeats_corners_when_an_odd_inner_level_clamps_to_one() {
        // The inner ring degenerates onto the corners; the reference emits each of its
        // points all the same, and llvmpipe shows the duplicates.
        let mut p = quad(Spacing::FractionalOdd, [1.0, 1.0, 1.0, 1.5], [1.0, 1.0]);
        p.point_mode = true;
        let t = tessellate(&p, Mode::D3d11);
        let corners = t
            .coords
            .iter()
            .filter(|c| c[0].fract() == 0.0 && c[1].fract() == 0.0)
            .count();
        assert_eq!(corners, 8, "{:?}", t.coords);
    }

    #[test]
    fn all_ones_is_two_triangles_or_one() {
        let p = quad(Spacing::Equal, [1.0; 4], [1.0; 2]);
        assert_eq!(tessellate(&p, Mode::D3d11).primitive_count(), 2);
        let t = TessParams {
            domain: Domain::Triangles,
            ..p
        };
        assert_eq!(tessellate(&t, Mode::D3d11).primitive_count(), 1);
        // Fractional even has no level 1: it clamps to 2.
        let e = quad(Spacing::FractionalEven, [1.0; 4], [1.0; 2]);
        assert_eq!(tessellate(&e, Mode::D3d11).primitive_count(), 8);
    }

    #[test]
    fn isolines_never_draw_the_line_at_v_one() {
        let p = TessParams {
            domain: Domain::Isolines,
            outer: [4.0, 3.0, 0.0, 0.0],
            ..quad(Spacing::Equal, [1.0; 4], [1.0; 2])
        };
        let t = tessellate(&p, Mode::D3d11);
        assert_eq!(t.primitive_count(), 4 * 3);
        assert!(t.coords.iter().all(|c| c[1] < 1.0));
    }
}
