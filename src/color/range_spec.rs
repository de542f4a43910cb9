//! A scene's `range` of a colour map or of a certainty: `"auto"` or fixed bounds, the
//! one spelling every program's table reads (`[glyphs]`, its `uncertainty`, and
//! `[surface]`), so it lives beside the [`super::Range`] it resolves to.

use serde::Deserialize;

/// The scalar range mapped onto the colour map.
#[derive(Clone, Copy, Debug, Default, PartialEq, Deserialize)]
#[serde(try_from = "RangeRepr")]
pub enum RangeSpec {
    /// The smallest range holding every finite value of the colour source over the whole
    /// field (not only the glyphs drawn), so that colours do not change as one zooms.
    #[default]
    Auto,
    /// A fixed range.
    Fixed {
        /// The value drawn with the colour map's first entry.
        min: f32,
        /// The value drawn with its last entry.
        max: f32,
    },
}

/// Why a scene's `range` is not a [`RangeSpec`].
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum RangeError {
    /// A name other than `auto`.
    #[error("range `{0}`: expected \"auto\", [min, max] or {{ min, max }}")]
    UnknownName(String),
    /// Bounds that are not finite, or out of order.
    #[error("range [{min}, {max}]: expected finite min <= max")]
    Bounds {
        /// The lower bound given.
        min: f32,
        /// The upper bound given.
        max: f32,
    },
}

/// The spellings a scene file may use for a [`RangeSpec`].
#[derive(Deserialize)]
#[serde(untagged)]
enum RangeRepr {
    Name(String),
    Pair([f32; 2]),
    Table { min: f32, max: f32 },
}

impl TryFrom<RangeRepr> for RangeSpec {
    type Error = RangeError;

    fn try_from(r: RangeRepr) -> Result<RangeSpec, RangeError> {
        let (min, max) = match r {
            RangeRepr::Name(n) if n == "auto" => return Ok(RangeSpec::Auto),
            RangeRepr::Name(n) => return Err(RangeError::UnknownName(n)),
            RangeRepr::Pair([min, max]) | RangeRepr::Table { min, max } => (min, max),
        };
        if min.is_finite() && max.is_finite() && min <= max {
            Ok(RangeSpec::Fixed { min, max })
        } else {
            Err(RangeError::Bounds { min, max })
        }
    }
}
