//! The glyph layer's settings, as the paper's user interface exposes them (section 3.3.1):
//! spacing, arrow properties and colour mapping.
//!
//! This is the scene file's `[glyphs]` table verbatim: it derives `Deserialize`
//! with `deny_unknown_fields`, so an unknown key is an error that names it, and every
//! key left out takes the default documented on its field. Both paths read only this
//! struct (the mirror rule: neither path has a parameter the other lacks).
//!
//! ```toml
//! [glyphs]
//! spacing_mode = "power_of_two"   # default | power_of_two | whole_fraction
//! goal_spacing = 32               # px between glyph centres
//! lod_factor = 4                  # px per tessellated edge
//! point_below = 3                 # px: shorter glyphs are drawn as points (0: never)
//! global_scale = 1.0
//! length_scale = 1.0
//! color_source = "length"         # or { channel = "correlation" }
//! color_map = "viridis"
//! range = "auto"                  # or [0.0, 2.5] or { min = 0.0, max = 2.5 }
//! max_length = 2.0               # default 2 / global_scale: the glyph's own cell
//! uncertainty = { channel = "correlation", mode = "opacity", range = [0.5, 1.0] }
//! dz = "dz"                       # vertical displacement channel: tilts each glyph
//! z = "z"                         # seabed height channel: where each glyph stands
//! ```

use serde::Deserialize;

use crate::color::ColorMap;

/// How the on-screen spacing follows the goal (section 3.3.1, "Glyph spacing").
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SpacingMode {
    /// The spacing on screen is the goal; the grid changes continuously with zoom.
    #[default]
    Default,
    /// The number of grid intervals across the field's x extent is the power of two whose
    /// on-screen spacing is closest to the goal, so zooming in by two keeps every glyph
    /// and adds one between each pair: nothing swims.
    PowerOfTwo,
    /// The same with any whole number of intervals.
    WholeFraction,
}

/// Where a glyph's colour-mapped scalar comes from (section 3.3.1, "Color mapping").
#[derive(Clone, Debug, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ColorSource {
    /// The length of the displacement (dx, dy) at the glyph, before the length scale.
    #[default]
    Length,
    /// A sample of the named field channel (`dx`, `dy` or an extra channel).
    Channel(String),
}

pub use crate::color::{RangeError, RangeSpec};

/// How a glyph shows the certainty of its measurement (the paper's section 5, future
/// work): a channel normalised by a range, 0 at `range.min` (least certain) and 1 at
/// `range.max`, clamped to [0, 1].
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UncertaintySpec {
    /// The channel read, such as a correlation coefficient.
    pub channel: String,
    /// What the normalised value drives.
    pub mode: UncertaintyMode,
    /// The values taken as least and most certain; default [`RangeSpec::Auto`] (every
    /// finite value of the channel over the field).
    #[serde(default)]
    pub range: RangeSpec,
}

/// What the normalised certainty drives.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum UncertaintyMode {
    /// The glyph's opacity, from [`super::shading::OPACITY_FLOOR`] (least certain) to 1;
    /// the layer is then drawn in two passes ([`super::GlyphLayer::states`]).
    Opacity,
    /// The diffuse colour's saturation, from grey (least certain) to the colour map's
    /// colour.
    Saturation,
}

/// Every setting of a glyph layer. `GlyphParams::default()` is what an empty
/// `[glyphs]` table gives.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GlyphParams {
    /// Default [`SpacingMode::Default`].
    pub spacing_mode: SpacingMode,
    /// Target on-screen distance between neighbouring glyph centres, in pixels.
    /// Default 40.
    pub goal_spacing: f32,
    /// Target on-screen length of one tessellated edge, in pixels: the divisor of
    /// Cantlay's sphere diameter. Smaller is smoother. Default 4.
    pub lod_factor: f32,
    /// A glyph whose length on screen (tail end to tip, projected as Cantlay's sphere
    /// is) is under this many pixels is drawn as a point: one square facing the camera,
    /// [`super::control`] says of which size, instead of its ten patches: below about
    /// three pixels an arrow's head is a pixel and its direction does not show. 0 draws
    /// every glyph whole. Default 3.
    pub point_below: f32,
    /// Multiplies the glyph's size, which otherwise follows the spacing
    /// ([`super::SIZE_PER_SPACING`]). Default 1.
    pub global_scale: f32,
    /// Multiplies (dx, dy) to give the tail's length in glyph units (one unit is the
    /// head's height). Default 1.
    pub length_scale: f32,
    /// Default [`ColorSource::Length`].
    pub color_source: ColorSource,
    /// Default viridis.
    pub color_map: ColorMap,
    /// Default [`RangeSpec::Auto`].
    pub range: RangeSpec,
    /// The longest tail, in glyph units (head heights): longer vectors (and vectors too
    /// large for f32 arithmetic) are drawn at this length in their own direction, so one
    /// outlier cannot cover the picture. Default (`None`) `2 / global_scale`: the tail
    /// ends at the border of the glyph's own cell (half its spacing behind the centre),
    /// so equal neighbouring vectors never lay tails over each other. A user may set it
    /// higher ([`GlyphParams::effective_max_length`]).
    pub max_length: Option<f32>,
    /// Default none: every glyph opaque, at the colour map's colour.
    pub uncertainty: Option<UncertaintySpec>,
    /// The channel of vertical displacement, in the units of dx and dy: the glyph points
    /// along (dx, dy, dz) and its tail is as long as all three components. Default none:
    /// every glyph lies flat.
    pub dz: Option<String>,
    /// The channel of the height each glyph stands at (the seabed, so that glyphs can be
    /// drawn over the rendered surface). Default none: the plane z = 0.
    pub z: Option<String>,
}

impl Default for GlyphParams {
    fn default() -> GlyphParams {
        GlyphParams {
            spacing_mode: SpacingMode::Default,
            goal_spacing: 40.0,
            lod_factor: 4.0,
            point_below: 3.0,
            global_scale: 1.0,
            length_scale: 1.0,
            color_source: ColorSource::Length,
            color_map: ColorMap::Viridis,
            range: RangeSpec::Auto,
            max_length: None,
            uncertainty: None,
            dz: None,
            z: None,
        }
    }
}

/// The domain a numeric glyph setting must lie in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum ParamDomain {
    /// Finite and above zero: spacings, sizes and lengths that divide or scale.
    #[error("a finite number > 0")]
    Positive,
    /// Finite and not negative: a scale that may switch tails off.
    #[error("a finite number >= 0")]
    NonNegative,
}

/// A setting outside its domain.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("glyph setting `{field}` = {value}: expected {expected}")]
pub struct ParamError {
    /// The scene-file key.
    pub field: &'static str,
    /// The value given.
    pub value: f32,
    /// The domain it misses.
    pub expected: ParamDomain,
}

/// The default longest tail, in glyph units at global scale 1: a glyph unit is a quarter
/// of the spacing ([`super::SIZE_PER_SPACING`]), so 2 units are half a spacing.
pub const CELL_MAX_LENGTH: f32 = 2.0;

impl GlyphParams {
    /// The longest tail in glyph units: `max_length` if set, else
    /// [`CELL_MAX_LENGTH`]` / global_scale` (the tail stays in the glyph's cell).
    #[must_use]
    pub fn effective_max_length(&self) -> f32 {
        self.max_length
            .unwrap_or(CELL_MAX_LENGTH / self.global_scale)
    }

    /// Checks every number's domain; placement calls it first.
    pub fn validate(&self) -> Result<(), ParamError> {
        let positive = |field, value: f32| {
            if value.is_finite() && value > 0.0 {
                Ok(())
            } else {
                Err(ParamError {
                    field,
                    value,
                    expected: ParamDomain::Positive,
                })
            }
        };
        positive("goal_spacing", self.goal_spacing)?;
        positive("lod_factor", self.lod_factor)?;
        positive("global_scale", self.global_scale)?;
        if let Some(m) = self.max_length {
            positive("max_length", m)?;
        }
        if !(self.length_scale.is_finite() && self.length_scale >= 0.0) {
            return Err(ParamError {
                field: "length_scale",
                value: self.length_scale,
                expected: ParamDomain::NonNegative,
            });
        }
        if !(self.point_below.is_finite() && self.point_below >= 0.0) {
            return Err(ParamError {
                field: "point_below",
                value: self.point_below,
                expected: ParamDomain::NonNegative,
            });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn empty_table_gives_the_defaults() {
        let p: GlyphParams = toml::from_str("").unwrap();
        assert_eq!(p, GlyphParams::default());
    }

    #[test]
    fn every_key_parses_with_its_scene_spelling() {
        let p: GlyphParams = toml::from_str(
            r#"
            spacing_mode = "power_of_two"
            goal_spacing = 32
            lod_factor = 2.5
            global_scale = 0.5
            length_scale = 3
            color_source = { channel = "correlation" }
            color_map = "magma"
            range = [0.0, 2.5]
            max_length = 4
            uncertainty = { channel = "correlation", mode = "saturation", range = [0.5, 1] }
            dz = "dz"
            z = "height"
            "#,
        )
        .unwrap();
        assert_eq!(p.spacing_mode, SpacingMode::PowerOfTwo);
        assert_eq!(p.goal_spacing, 32.0);
        assert_eq!(p.color_source, ColorSource::Channel("correlation".into()));
        assert_eq!(p.color_map, ColorMap::Magma);
        assert_eq!(p.range, RangeSpec::Fixed { min: 0.0, max: 2.5 });
        let t: GlyphParams = toml::from_str("range = { min = 1, max = 2 }").unwrap();
        assert_eq!(t.range, RangeSpec::Fixed { min: 1.0, max: 2.0 });
        assert_eq!(
            p.uncertainty,
            Some(UncertaintySpec {
                channel: "correlation".into(),
                mode: UncertaintyMode::Saturation,
                range: RangeSpec::Fixed { min: 0.5, max: 1.0 },
            })
        );
        assert_eq!(
            (p.dz.as_deref(), p.z.as_deref()),
            (Some("dz"), Some("height"))
        );
        let o: GlyphParams =
            toml::from_str("uncertainty = { channel = \"c\", mode = \"opacity\" }").unwrap();
        assert_eq!(o.uncertainty.unwrap().range, RangeSpec::Auto);
        let w: GlyphParams = toml::from_str("spacing_mode = \"whole_fraction\"").unwrap();
        assert_eq!(w.spacing_mode, SpacingMode::WholeFraction);
    }

    #[test]
    fn unknown_key_is_an_error_naming_it() {
        let e = toml::from_str::<GlyphParams>("goal_spacin = 3").unwrap_err();
        assert!(e.to_string().contains("goal_spacin"), "{e}");
    }

    #[test]
    fn bad_uncertainty_tables_name_the_key() {
        let e = toml::from_str::<GlyphParams>("uncertainty = { channel = \"c\", mode = \"blur\" }")
            .unwrap_err();
        assert!(e.to_string().contains("blur"), "{e}");
        assert!(e.to_string().contains("opacity"), "{e}");
        let e = toml::from_str::<GlyphParams>("uncertainty = { mode = \"opacity\" }").unwrap_err();
        assert!(e.to_string().contains("channel"), "{e}");
    }

    #[test]
    fn validate_rejects_non_positive_settings() {
        let p = GlyphParams {
            lod_factor: 0.0,
            ..GlyphParams::default()
        };
        assert_eq!(p.validate().unwrap_err().field, "lod_factor");
        assert!(GlyphParams::default().validate().is_ok());
        let e = GlyphParams {
            length_scale: -1.0,
            ..GlyphParams::default()
        }
        .validate()
        .unwrap_err();
        assert_eq!(e.expected, ParamDomain::NonNegative);
        assert_eq!(
            e.to_string(),
            "glyph setting `length_scale` = -1: expected a finite number >= 0"
        );
    }

    #[test]
    fn bad_ranges_say_what_was_expected() {
        let e = toml::from_str::<GlyphParams>("range = \"full\"").unwrap_err();
        assert!(
            e.to_string()
                .contains("range `full`: expected \"auto\", [min, max] or { min, max }"),
            "{e}"
        );
        let e = toml::from_str::<GlyphParams>("range = [2.0, 1.0]").unwrap_err();
        assert!(
            e.to_string()
                .contains("range [2, 1]: expected finite min <= max"),
            "{e}"
        );
    }
}
