//! Gridded data: displacement fields (dx, dy and any other channels, such as the
//! correlation coefficient) on a regular grid over a world rectangle, their sampling,
//! and their EXR I/O; digital elevation models and their GeoTIFF input.
//!
//! This is the bottom layer's one notion of "values on a grid": the correlation writes
//! fields, the glyph program places glyphs on them, the scene names them, and the terrain
//! workflow's DEMs live here too. It knows nothing of who reads it.
//!
//! - [`displacement`]: [`Field`], its conventions (cell centres, NaN as nodata) and the
//!   bilinear sampling every reader goes through; analytic test fields.
//! - [`exr`]: channels by name in EXR files, rows flipped to the project's y-up order.
//! - [`dem`]: [`Dem`], heights on a north-up grid with georeferencing and CRS, read
//!   from and written to single-band GeoTIFFs and EXR files.

pub mod dem;
pub mod displacement;
pub mod exr;

pub use dem::{Dem, DemError, DemFormat, GeoTransform, GridError};
pub use displacement::{Field, FieldError};
pub use exr::{ExrFieldError, FieldChannels};
