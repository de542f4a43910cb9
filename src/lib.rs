//! dunetess: a deterministic CPU reference renderer (a pixel oracle) for the GPU
//! techniques used to visualise marine sand dune displacements, with the GLSL paths it
//! checks. See `DESIGN.md` for the map; this crate is laid out as it describes.

#![warn(missing_docs)]

pub mod check;
pub mod cli;
pub mod color;
pub mod compare;
pub mod correlate;
pub mod csv_rows;
pub mod field;
pub mod figures;
pub mod glyph;
pub mod gpu;
pub mod layers;
pub mod lr;
pub mod pipeline;
pub mod raster;
pub mod render;
pub mod scene;
pub mod surface;
pub mod terrain;
pub mod tess;
pub mod workflow;
