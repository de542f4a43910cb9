//! The terrain workflow's inputs and steps: point clouds now; fitting, trimming and DEM
//! sampling build on them (DESIGN.md's data flow).
//!
//! It is layer 2: it reads files and does arithmetic, and imports only layer-1 modules,
//! so the programs above it (the surface's points layer) and the command line share one
//! reader and one set of errors.
//!
//! - [`cloud`]: [`PointCloud`], an f64 local origin with f64 coordinates relative to it,
//!   optional classification and the CRS; [`read_points`] dispatches on the extension.
//! - [`dates`]: survey dates (`YYYY-MM-DD`, from LAS headers or given) and the years
//!   between them, the time base of migration rates.
//! - [`xyz`]: ASCII XYZ (whitespace or comma separated, header lines, `#` comments).
//! - [`models`]: regular DEMs, a TIN and LR surfaces on the same points, by
//!   held-out error against size and fitting time.
//! - [`fit`]: [`fit::fit`], the LR B-spline approximation of a cloud to a tolerance.
//! - [`georef`]: [`Georef`], the origin and CRS a fitted surface carries in its `.lr` file.
//! - [`las`]: LAS and LAZ through the `las` crate, with the CRS from the header's VLRs.
//! - [`synth`]: synthetic multibeam surveys of a migrating dune field, with their truth.
//! - [`trim`](mod@trim): [`Extent`], the outline of the data (a concave hull with holes).
//! - [`geojson`]: an [`Extent`] as GeoJSON, written and read.
//! - [`grid`]: a surface sampled to a [`crate::field::Dem`] on an aligned grid.

pub mod cloud;
pub mod dates;
pub mod fit;
pub mod geojson;
pub mod georef;
pub mod grid;
pub mod las;
pub mod models;
pub mod synth;
pub mod trim;
pub mod xyz;

pub use cloud::{CloudError, PointCloud, PointCloudError, read_points};
pub use georef::Georef;
pub use trim::{Extent, Polygon, trim};
