//! Colour maps and the normalisation of a scalar onto them.
//!
//! Glyphs and surfaces carry data through colour, and the CPU oracle and the GLSL path
//! must turn the same scalar into the same bytes. This module is the single definition of
//! that mapping; `src/gpu/shaders/colormap.glsl` is its GLSL twin (the mirror rule) and
//! does the same f32 arithmetic in the same order.
//!
//! Conventions, stated once:
//! - A table holds 256 sRGB-encoded RGB entries in [0, 1], as matplotlib publishes them
//!   (`src/color/tables.rs` names the sources and licences). Sampling interpolates linearly between neighbouring entries of the
//!   table, in the encoded values, as matplotlib's 256-entry maps do at their resolution.
//! - [`Range::normalize`] maps a scalar onto [0, 1] without clamping; [`ColorMap::sample`]
//!   clamps, so values outside the range take the end colours.
//! - [`to_u8`] is the one 8-bit encoding both paths use.
//!
//! The GPU side uploads [`ColorMap::table`] flattened (`table().as_flattened()`, 768
//! floats) to `uniform vec3 u_colormap[256]`; [`ColorMap::index`] is the stable number a
//! shader or a scene file may use instead of the name.

mod colorbar;
mod range_spec;
mod tables;

pub use colorbar::colorbar_rgba8;
pub use range_spec::{RangeError, RangeSpec};

use std::fmt;
use std::str::FromStr;

/// A colour map: a 256-entry table sampled with linear interpolation.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ColorMap {
    /// Perceptually uniform, blue to yellow; the default.
    #[default]
    Viridis,
    /// Perceptually uniform, black to pale yellow through magenta.
    Magma,
    /// Perceptually uniform, black to pale yellow through red.
    Inferno,
    /// Perceptually uniform, blue to yellow through magenta.
    Plasma,
    /// Perceptually uniform and readable with colour-vision deficiency, blue to yellow.
    Cividis,
    /// Google's rainbow-like map; not uniform in lightness, so use it only where hue
    /// bands are wanted.
    Turbo,
    /// Black to white, equal steps in the encoded value.
    Grey,
    /// Diverging, blue through a light grey to red (Moreland's cool-warm): for signed
    /// values around 0, such as the points layer's errors, with 0 at the map's middle.
    Coolwarm,
}

const ALL: [ColorMap; 8] = [
    ColorMap::Viridis,
    ColorMap::Magma,
    ColorMap::Inferno,
    ColorMap::Plasma,
    ColorMap::Cividis,
    ColorMap::Turbo,
    ColorMap::Grey,
    ColorMap::Coolwarm,
];

impl ColorMap {
    /// The map's 256 entries, sRGB-encoded, each channel in [0, 1].
    #[must_use]
    pub fn table(self) -> &'static [[f32; 3]; 256] {
        match self {
            ColorMap::Viridis => &tables::VIRIDIS,
            ColorMap::Magma => &tables::MAGMA,
            ColorMap::Inferno => &tables::INFERNO,
            ColorMap::Plasma => &tables::PLASMA,
            ColorMap::Cividis => &tables::CIVIDIS,
            ColorMap::Turbo => &tables::TURBO,
            ColorMap::Grey => &tables::GREY,
            ColorMap::Coolwarm => &tables::COOLWARM,
        }
    }

    /// The colour at `t`: `t` clamped to `[0,1]` (NaN -> 0); `x = t * 255.0`;
    /// `i = min(floor(x), 254)`; `f = x - i`; `c = lut[i] + (lut[i+1] - lut[i]) * f`, per
    /// channel, f32, exactly this order of operations (the GLSL twin does the same).
    ///
    /// NaN is replaced before clamping because GLSL's `clamp` of NaN is undefined and the
    /// two paths must agree on it. Capping i at 254 makes t = 1 read entry 255 exactly
    /// (i = 254, f = 1) without reading past the table.
    #[must_use]
    #[inline]
    pub fn sample(self, t: f32) -> [f32; 3] {
        let lut = self.table();
        let t = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) };
        let x = t * 255.0;
        // The GLSL twin's `min(int(floor(x)), 254)`: x is in [0, 255] here, where the
        // cast truncates, which is the floor (and needs no call to libm's `floorf`).
        let i = (x as u32).min(254);
        // i is an integer in [0, 254], so it is exact as an f32.
        let f = x - i as f32;
        let i = i as usize;
        let (lo, hi) = (lut[i], lut[i + 1]);
        [
            lo[0] + (hi[0] - lo[0]) * f,
            lo[1] + (hi[1] - lo[1]) * f,
            lo[2] + (hi[2] - lo[2]) * f,
        ]
    }

    /// The lower-case name used in scene files and on the command line.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            ColorMap::Viridis => "viridis",
            ColorMap::Magma => "magma",
            ColorMap::Inferno => "inferno",
            ColorMap::Plasma => "plasma",
            ColorMap::Cividis => "cividis",
            ColorMap::Turbo => "turbo",
            ColorMap::Grey => "grey",
            ColorMap::Coolwarm => "coolwarm",
        }
    }

    /// Every map, in [`ColorMap::index`] order.
    #[must_use]
    pub fn all() -> &'static [ColorMap] {
        &ALL
    }

    /// A stable number for the map (its position in [`ColorMap::all`]); never reordered,
    /// new maps are appended.
    #[must_use]
    pub fn index(self) -> u32 {
        match self {
            ColorMap::Viridis => 0,
            ColorMap::Magma => 1,
            ColorMap::Inferno => 2,
            ColorMap::Plasma => 3,
            ColorMap::Cividis => 4,
            ColorMap::Turbo => 5,
            ColorMap::Grey => 6,
            ColorMap::Coolwarm => 7,
        }
    }
}

impl fmt::Display for ColorMap {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A colour-map name that is not one of [`ColorMap::all`].
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error(
    "unknown colour map `{name}`; expected one of {}",
    ALL.map(ColorMap::name).join(", ")
)]
pub struct UnknownColorMap {
    /// The name as given.
    pub name: String,
}

impl FromStr for ColorMap {
    type Err = UnknownColorMap;

    /// Parses the names [`ColorMap::name`] gives, the same spelling serde accepts.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        ALL.iter()
            .copied()
            .find(|m| m.name() == s)
            .ok_or_else(|| UnknownColorMap { name: s.to_owned() })
    }
}

/// Normalisation of a scalar to `[0,1]` for a colour map: `(v - min) / (max - min)`, f32,
/// with max == min giving 0.5.
///
/// A degenerate range (a uniform field) maps every value to the middle of the map rather
/// than dividing by zero; a value outside the range maps outside [0, 1] and is clamped by
/// [`ColorMap::sample`]; NaN stays NaN and samples as 0.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Range {
    /// The value drawn with the first table entry.
    pub min: f32,
    /// The value drawn with the last table entry.
    pub max: f32,
}

impl Range {
    /// (v - min) / (max - min) in f32, or 0.5 when max == min. Not clamped.
    #[must_use]
    #[inline]
    pub fn normalize(&self, v: f32) -> f32 {
        if self.max == self.min {
            0.5
        } else {
            (v - self.min) / (self.max - self.min)
        }
    }

    /// The smallest range holding every finite value; `None` if there is none. NaN and
    /// infinities (nodata, overflow) are skipped so that one bad sample cannot wash out
    /// the colours of a whole field.
    pub fn auto(values: impl IntoIterator<Item = f32>) -> Option<Range> {
        values
            .into_iter()
            .filter(|v| v.is_finite())
            .fold(None, |acc: Option<Range>, v| {
                Some(match acc {
                    None => Range { min: v, max: v },
                    Some(r) => Range {
                        min: r.min.min(v),
                        max: r.max.max(v),
                    },
                })
            })
    }
}

/// sRGB 8-bit encoding used by both paths: floor(c.clamp(0, 1) * 255.0 + 0.5) as u8, in
/// f32 (round half up; NaN gives 0).
///
/// The tables already hold encoded values, so this is a quantisation, not a transfer
/// function. GL's unorm conversion rounds to nearest too; the explicit form pins ties.
#[must_use]
#[inline]
pub fn to_u8(c: f32) -> u8 {
    // `as` saturates and maps NaN to 0, which is the documented NaN result.
    (c.clamp(0.0, 1.0) * 255.0 + 0.5).floor() as u8
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn color_sample_ends_are_table_ends() {
        for &m in ColorMap::all() {
            assert_eq!(m.sample(0.0), m.table()[0], "{m}");
            assert_eq!(m.sample(1.0), m.table()[255], "{m}");
            assert_eq!(m.sample(f32::NAN), m.table()[0], "{m}");
            assert_eq!(m.sample(-3.0), m.table()[0], "{m}");
            assert_eq!(m.sample(7.0), m.table()[255], "{m}");
        }
    }

    #[test]
    fn color_index_is_position_in_all() {
        for (i, &m) in ColorMap::all().iter().enumerate() {
            assert_eq!(m.index() as usize, i);
            assert_eq!(m.name().parse::<ColorMap>(), Ok(m));
        }
    }

    #[test]
    fn color_to_u8_rounds_half_up_and_clamps() {
        assert_eq!(to_u8(0.0), 0);
        assert_eq!(to_u8(1.0), 255);
        assert_eq!(to_u8(0.5), 128);
        assert_eq!(to_u8(-1.0), 0);
        assert_eq!(to_u8(2.0), 255);
        assert_eq!(to_u8(f32::NAN), 0);
    }
}
