//! LR B-spline surfaces (Dokken, Lyche, Pettersen 2013): locally refined splines on a
//! box-partition mesh, the surface representation of the terrain workflow.
//!
//! ```text
//!   v ^   +-------+---+---+        mesh lines: constant u or v, a span and a multiplicity
//!     |   |       |   |   |        elements:   the rectangles they cut the domain into
//!     |   |       +---+---+        basis:      tensor B-splines on local knot vectors,
//!     |   |       |   |   |                    each with a partition-of-unity weight
//!     |   +-------+---+---+
//!     +-------------------> u
//! ```
//!
//! - [`knots`]: knot values (exact, never compared with a tolerance) and mesh lines.
//! - [`basis`]: basis functions and univariate B-spline evaluation.
//! - [`element`]: elements and rectangle predicates.
//! - [`index`]: the quadtree behind element lookup and local refinement.
//! - [`line_index`]: the mesh lines by direction and value.
//! - [`knot_table`]: basis functions by their exact knots.
//! - [`surface`]: the surface, construction and evaluation through the basis.
//! - [`refine`]: line insertion and the refinement strategies.
//! - `split`: knot insertion in a function without allocating, for line insertion.
//! - [`bezier`]: Bezier extraction.
//! - [`evaluator`]: the fast evaluator through cached Bezier coefficients.
//! - [`independence`]: the linear independence check.
//! - [`io`]: LRSplines' `.lr` text format.
//!
//! Conventions: orders are degree + 1; derivatives come in the order value, du, dv,
//! duu, duv, dvv; evaluation is continuous from the right at interior knot lines and
//! from the left at the upper end of the domain.

pub mod basis;
pub mod bezier;
pub mod element;
pub mod evaluator;
pub mod independence;
pub mod index;
pub mod io;
pub mod knot_table;
pub mod knots;
pub mod line_index;
pub mod refine;
pub(crate) mod split;
pub mod surface;

pub use basis::BasisFunction;
pub use bezier::{BezierError, Evaluator};
pub use element::Element;
pub use independence::IndependenceReport;
pub use knots::{Dir, MeshLine};
pub use refine::{RefineError, RefineOptions, Strategy};
pub use surface::{BuildError, CoefError, EvalError, LrSurface};
