//! The arithmetic every program's stages share, one file per shared GLSL file: each
//! module here is the Rust twin of the file of the same name in `src/gpu/shaders/`,
//! which the GPU path splices after the `#version` line of the stages that use it.
//!
//! | Rust | GLSL | what |
//! | --- | --- | --- |
//! | [`transform`] | `transform.glsl` | `mat_vec`, `mat3_vec`: matrix products in a fixed order |
//! | [`clip`] | `clip.glsl` | `outside_mask`: the clip planes a point lies outside of |
//! | [`phong`] | `phong.glsl` | `phong`: the head-light shading |
//!
//! The colour maps' twin (`colormap.glsl`) is [`crate::color`]. What one program alone
//! uses stays with it (the glyph's `glyph_transform.glsl` is [`crate::glyph::transform`],
//! the surface's `surface_bound.glsl` is [`crate::surface::bound`]). This module knows
//! nothing of any program: it sits below them, beside the pipeline.

pub mod clip;
pub mod phong;
pub mod transform;
