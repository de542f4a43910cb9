//! dunetess: a deterministic CPU reference renderer (a pixel oracle) for the GPU
//! techniques used to visualise marine sand dune displacements, with the GLSL paths it
//! checks. docs/architecture.md is the map of its modules and layers, kept true by
//! `tests/architecture.rs`.

#![warn(missing_docs)]

pub mod atomic_file;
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
pub mod lanes;
pub mod layers;
pub mod lr;
pub mod memo;
pub mod numeric;
pub mod pipeline;
pub mod raster;
pub mod render;
pub mod scene;
pub mod stage_math;
pub mod surface;
pub mod terrain;
pub mod tess;
pub mod tiles;
pub mod view;
pub mod workflow;
