//! The arrow glyph program of the paper's section 3.3: view-dependent placement, the
//! two-cube construction tessellated into an arrow, and its shading, as the CPU twin of
//! the GLSL program in `src/gpu/shaders/glyph.{vert,tesc,tese,frag}`.
//!
//! ```text
//!  Field + GlyphParams + camera ──place──> GlyphLayer { instances, uniforms }
//!                                              │                    │
//!                    CPU: pipeline::Draw(GlyphProgram)   GPU: gpu::glyph::render_glyphs
//! ```
//!
//! - [`layer`]: the scene's `[glyphs]` table interpreted, and the layer placed for its
//!   view ([`prepare`]); the field itself is [`crate::field::Field`].
//! - [`params`]: the scene's glyph-layer settings and their defaults.
//! - [`placement`]: the grid of glyph centres that follows the goal spacing on screen.
//! - [`geometry`]: the 10 cube patches (head 0-4, tail 5-9).
//! - [`vertex`], [`control`], [`evaluate`], [`shading`]: the four stage twins, each
//!   beside its GLSL file; [`transform`]: the arithmetic they share.
//! - [`program`]: the draw's input and the [`crate::pipeline::Program`] impl.
//!
//! Conventions: world z is up and the field lies in z = 0 (or at the heights of a `z`
//! channel); a glyph's local +y is its pointing direction, local x stays horizontal and
//! local z is world z for a flat glyph (tilted with it by a `dz` channel). One glyph unit is the head's height;
//! the head is 2 units wide, the tail 1 unit wide and `length` units long. The glyph's
//! origin (where head meets tail) stands on the sample point.

pub mod control;
pub mod evaluate;
pub mod geometry;
pub mod layer;
pub mod params;
pub mod placement;
pub mod program;
pub mod shading;
pub mod transform;
pub mod vertex;

pub use layer::{FieldSource, GlyphLayerError, GlyphSettings, prepare};
pub use params::{
    ColorSource, GlyphParams, ParamDomain, ParamError, RangeError, RangeSpec, SpacingMode,
    UncertaintyMode, UncertaintySpec,
};
pub use placement::{MAX_GLYPHS, PlacementError, SIZE_PER_SPACING, place};
pub use program::{
    Certainty, GlyphInstance, GlyphLayer, GlyphPatch, GlyphProgram, GlyphUniforms, GlyphVertex,
};
