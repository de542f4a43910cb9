//! The GLSL every program splices in: the twins of [`crate::stage_math`] and of the
//! colour maps, one file each in `src/gpu/shaders/`, and the splice itself. GLSL has no
//! include; a helper written once and inserted after each stage's `#version` line cannot
//! drift between the stages and programs that use it.

/// The colour maps and their normalisation (the twin of [`crate::color`]), spliced into
/// the stages that colour-map.
pub const COLORMAP_GLSL: &str = include_str!("shaders/colormap.glsl");
/// The head-light Phong term (the twin of [`crate::stage_math::phong`]), spliced into
/// the fragment stages that shade.
pub const PHONG_GLSL: &str = include_str!("shaders/phong.glsl");
/// The matrix products in a fixed order (the twin of [`crate::stage_math::transform`]),
/// spliced into every stage that transforms a point.
pub const TRANSFORM_GLSL: &str = include_str!("shaders/transform.glsl");
/// The clip-plane test (the twin of [`crate::stage_math::clip`]), spliced into every
/// stage that culls.
pub const CLIP_GLSL: &str = include_str!("shaders/clip.glsl");

/// `stage` with `snippet` inserted after its `#version` line.
#[must_use]
pub fn spliced(stage: &str, snippet: &str) -> String {
    let (version, body) = stage.split_once('\n').unwrap_or((stage, ""));
    format!("{version}\n{snippet}\n{body}")
}
