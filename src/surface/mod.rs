//! The LR B-spline surface program (paper section 3.2, after Hjelmervik and Fuchs
//! 2015): the surface drawn through the tessellator so that every triangle stays within
//! a tolerance in pixels of the exact surface, without cracks where render patches meet.
//!
//! ```text
//!  LrSurface ──SurfaceBuffers::new──> Bezier coefficients, element lookup, bounds
//!                                         │ (view-independent, uploaded as they are)
//!  camera ──prepare──> PatchGrid (subdivided for the view) + SurfaceUniforms
//!                                         │
//!     edge pass: one level per grid edge (CPU: edge_pass, GPU: surface_edges.comp)
//!                                         │
//!     draw: vertex → control (outer levels from the edge buffer, inner from the
//!           patch's bound) → generator → evaluate (element lookup, Bezier) → shading
//! ```
//!
//! - [`buffers`]: the flat buffers both paths read, and the element bounds.
//! - [`grid`]: render patches independent of the elements; the subdivision rule.
//! - [`bound`]: the screen-space error bound the levels come from.
//! - [`edge_pass`]: the edge levels, from each edge alone.
//! - [`program`]: uniforms, the prepared layer, the vertex and control twins and the
//!   [`crate::pipeline::Program`] impl; [`evaluate`] and [`shading`] the other two.
//! - [`settings`]: the scene's `[surface]` table and [`prepare`].
//! - [`mesh`]: the emitted triangles kept, for tests and figures; [`raycast`]: the exact
//!   picture of a height field, the reference they are measured against.
//! - [`overlay`]: element outlines, patch outlines and the wireframe (`overlay = [...]`),
//!   drawn over the surface by both paths.
//! - [`points`]: the survey's points drawn against the surface, coloured by their
//!   error (a program of its own, drawn after the surface).
//! - [`samples`]: built-in surfaces (analytic dunes, a lidar DEM) made by
//!   quasi-interpolation, for tests, benchmarks and figures.
//!
//! Conventions: a surface of dimension 1 is a height field whose parameters are world x
//! and y; dimension 3 is drawn as it is. The patch corner order is GL's
//! (`(0,0), (1,0), (1,1), (0,1)`).

pub mod bound;
pub mod buffers;
pub mod edge_pass;
pub mod evaluate;
pub mod grid;
pub mod mesh;
pub mod overlay;
pub mod points;
pub mod program;
pub mod raycast;
pub mod samples;
pub mod settings;
pub mod shading;

pub use buffers::{BufferError, SurfaceBuffers};
pub use grid::PatchGrid;
pub use program::{SURFACE_IDS, SurfaceLayer, SurfaceProgram, SurfaceUniforms};
pub use settings::{
    ColorBy, LoadedSurface, SurfaceLayerError, SurfaceParams, SurfaceSettings, prepare,
    prepare_memo,
};
