//! What a synthetic survey is asked to be: [`SynthSpec`], its documented defaults and the
//! checks that turn a bad value into an error naming the field.
//!
//! The spec is the whole input of the generator: the same spec gives the same dune field
//! and the same points, byte for byte, so `truth.json` records it and a reader can
//! rebuild the [`super::Truth`] from it.

use serde::{Deserialize, Serialize};

use super::SynthError;
use crate::terrain::dates;

/// How many gaps each epoch's survey has (each epoch draws its own).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GapSpec {
    /// Survey lines left out entirely (never the first or last line). Default 0.
    pub missing_lines: usize,
    /// Lines with a stretch left out (15 to 30 % of the line's length). Default 1.
    pub partial_lines: usize,
    /// Circular holes without returns. Default 2.
    pub holes: usize,
    /// The holes' radius range, metres. Default 15 to 40.
    pub hole_radius: [f64; 2],
}

impl Default for GapSpec {
    fn default() -> Self {
        GapSpec {
            missing_lines: 0,
            partial_lines: 1,
            holes: 2,
            hole_radius: [15.0, 40.0],
        }
    }
}

/// A synthetic multibeam survey of a dune field, over several epochs. Every field has a
/// default (see [`SynthSpec::default`]); the defaults make a 1.5 km x 1 km survey of about
/// 2e5 points per epoch, and `points` scales it to 1e6 and more.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SynthSpec {
    /// Seed of every random choice (ChaCha8). Default 1.
    pub seed: u64,
    /// Width (x, easting) and height (y, northing) of the surveyed rectangle, metres.
    /// Default 1500 x 1000.
    pub extent: [f64; 2],
    /// Points per epoch the survey plan aims at (before gaps and dropped beams, which
    /// remove a few percent). Default 200 000.
    pub points: usize,
    /// Epochs (surveys of the same seabed). Default 2.
    pub epochs: usize,
    /// Range of each dune train's migration per year, metres (without `dates`, the
    /// epochs are a year apart, so this is also the migration between consecutive
    /// epochs). Large dunes draw from the lower 60 % of the range, small dunes from the
    /// upper 60 %. Default 3 to 20.
    pub migration: [f64; 2],
    /// Standard deviation of the depth noise at nadir in 50 m of water, metres; it grows
    /// with depth and beam angle (see the module docs of `survey`). Default 0.05.
    pub noise_sigma: f64,
    /// Fraction of the points that are spikes (outliers of 1 to 10 m). Default 5e-4.
    pub spike_fraction: f64,
    /// Range of the regional depth of the dune troughs (negative: below sea level),
    /// metres; the seabed tilts across the extent between the two. Default -70 to -50.
    pub depth: [f64; 2],
    /// Trains of large dunes. Default 3.
    pub large_trains: usize,
    /// Range the large trains draw their wavelengths from (log-uniformly), metres.
    /// Default 250 m to 1 km.
    pub large_wavelength: [f64; 2],
    /// The most a train's migration turns away from its crest normal, either way,
    /// degrees: the part of the motion that runs along the crests. Default 35.
    pub obliquity: f64,
    /// Trains of small dunes (wavelengths 100 to 200 m) riding on large ones. Default 2.
    pub small_trains: usize,
    /// Heading of the survey lines, degrees counter-clockwise from +x. Default 15.
    pub line_heading: f64,
    /// The outermost beam's angle from nadir, degrees. Default 60.
    pub swath_angle: f64,
    /// Fraction of a swath's width shared with each neighbour. Default 0.2.
    pub swath_overlap: f64,
    /// Gaps in each epoch's coverage.
    pub gaps: GapSpec,
    /// The coordinate reference system, `EPSG:N` of a projected CRS. Default
    /// `EPSG:32630` (WGS 84 / UTM zone 30N, which covers western Brittany).
    pub crs: String,
    /// Absolute coordinates of the extent's lower-left corner (the local frame's origin)
    /// in the CRS. Default (360 000, 5 362 000), near the Banc du Four.
    pub origin: [f64; 2],
    /// Cell size of the true displacement fields written beside the points, metres.
    /// Default 10.
    pub truth_cell: f64,
    /// The survey date of each epoch, `YYYY-MM-DD`, strictly increasing, written into
    /// each LAS header; the dunes move by their migration times the years since the
    /// first date. Empty (the default): the epochs are a year apart and undated.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub dates: Vec<String>,
}

impl Default for SynthSpec {
    fn default() -> Self {
        SynthSpec {
            seed: 1,
            extent: [1500.0, 1000.0],
            points: 200_000,
            epochs: 2,
            migration: [3.0, 20.0],
            noise_sigma: 0.05,
            spike_fraction: 5e-4,
            depth: [-70.0, -50.0],
            large_trains: 3,
            large_wavelength: [250.0, 1000.0],
            obliquity: 35.0,
            small_trains: 2,
            line_heading: 15.0,
            swath_angle: 60.0,
            swath_overlap: 0.2,
            gaps: GapSpec::default(),
            crs: "EPSG:32630".into(),
            origin: [360_000.0, 5_362_000.0],
            truth_cell: 10.0,
            dates: Vec::new(),
        }
    }
}

/// The most points per epoch: the LAS 1.2 header counts them in 32 bits, and a plan past
/// this is a typo rather than a benchmark.
pub const MAX_POINTS: usize = 200_000_000;

impl SynthSpec {
    /// Checks every field against what the generator can make.
    pub fn validate(&self) -> Result<(), SynthError> {
        let bad = |field: &'static str, value: String, expected: &'static str| {
            Err(SynthError::Spec {
                field,
                value,
                expected,
            })
        };
        let [w, h] = self.extent;
        let side = 200.0..=100_000.0;
        if !(side.contains(&w) && side.contains(&h)) {
            return bad(
                "extent",
                format!("{w} x {h}"),
                "a width and height between 200 m and 100 km",
            );
        }
        if !(1000..=MAX_POINTS).contains(&self.points) {
            return bad(
                "points",
                self.points.to_string(),
                "between 1000 and 200000000 points per epoch",
            );
        }
        if !(1..=100).contains(&self.epochs) {
            return bad("epochs", self.epochs.to_string(), "1 to 100 epochs");
        }
        let [m0, m1] = self.migration;
        if !(m0.is_finite() && m1.is_finite() && 0.0 <= m0 && m0 <= m1 && m1 <= 200.0) {
            return bad(
                "migration",
                format!("{m0} to {m1}"),
                "a range 0 <= min <= max <= 200 m",
            );
        }
        if !(self.noise_sigma.is_finite() && (0.0..=5.0).contains(&self.noise_sigma)) {
            return bad(
                "noise_sigma",
                self.noise_sigma.to_string(),
                "a standard deviation from 0 to 5 m",
            );
        }
        if !(0.0..=0.1).contains(&self.spike_fraction) {
            return bad(
                "spike_fraction",
                self.spike_fraction.to_string(),
                "a fraction from 0 to 0.1",
            );
        }
        let [d0, d1] = self.depth;
        if !(d0.is_finite() && d1.is_finite() && -11_000.0 <= d0 && d0 <= d1 && d1 <= -5.0) {
            return bad(
                "depth",
                format!("{d0} to {d1}"),
                "a range -11000 <= min <= max <= -5 m (below sea level)",
            );
        }
        if !(1..=16).contains(&self.large_trains) {
            return bad(
                "large_trains",
                self.large_trains.to_string(),
                "1 to 16 trains",
            );
        }
        let [l0, l1] = self.large_wavelength;
        if !(l0.is_finite() && l1.is_finite() && 10.0 <= l0 && l0 <= l1 && l1 <= 10_000.0) {
            return bad(
                "large_wavelength",
                format!("{l0} to {l1}"),
                "a range 10 <= min <= max <= 10000 m",
            );
        }
        if !(0.0..=90.0).contains(&self.obliquity) {
            return bad(
                "obliquity",
                self.obliquity.to_string(),
                "an angle from 0 to 90 degrees",
            );
        }
        if self.small_trains > 16 {
            return bad(
                "small_trains",
                self.small_trains.to_string(),
                "0 to 16 trains",
            );
        }
        if !self.line_heading.is_finite() {
            return bad(
                "line_heading",
                self.line_heading.to_string(),
                "a finite angle in degrees",
            );
        }
        if !(10.0..=75.0).contains(&self.swath_angle) {
            return bad(
                "swath_angle",
                self.swath_angle.to_string(),
                "an angle from 10 to 75 degrees",
            );
        }
        if !(0.0..=0.8).contains(&self.swath_overlap) {
            return bad(
                "swath_overlap",
                self.swath_overlap.to_string(),
                "a fraction from 0 to 0.8",
            );
        }
        let [r0, r1] = self.gaps.hole_radius;
        if !(r0.is_finite() && r1.is_finite() && 0.0 < r0 && r0 <= r1) {
            return bad(
                "gaps.hole_radius",
                format!("{r0} to {r1}"),
                "a range 0 < min <= max metres",
            );
        }
        if self.gaps.holes > 1000 {
            return bad(
                "gaps.holes",
                self.gaps.holes.to_string(),
                "at most 1000 holes",
            );
        }
        if crs_code(&self.crs).is_none() {
            return bad(
                "crs",
                self.crs.clone(),
                "EPSG:N with N an EPSG code from 1024 to 32766",
            );
        }
        let [ox, oy] = self.origin;
        if !(ox.is_finite() && oy.is_finite() && ox.abs() < 1e9 && oy.abs() < 1e9) {
            return bad(
                "origin",
                format!("{ox}, {oy}"),
                "finite coordinates within 1e9 of zero",
            );
        }
        let cells = (w / self.truth_cell).ceil() * (h / self.truth_cell).ceil();
        if !(self.truth_cell.is_finite() && self.truth_cell > 0.0 && cells <= 1e8) {
            return bad(
                "truth_cell",
                self.truth_cell.to_string(),
                "a positive cell size giving at most 1e8 cells",
            );
        }
        self.parsed_dates()?;
        Ok(())
    }

    /// The dates parsed: empty without `dates`, else one per epoch in time order.
    pub fn parsed_dates(&self) -> Result<Vec<chrono::NaiveDate>, SynthError> {
        if self.dates.is_empty() {
            return Ok(Vec::new());
        }
        let bad = |expected: String| SynthError::Dates {
            value: self.dates.join(","),
            expected,
        };
        if self.dates.len() != self.epochs {
            return Err(bad(format!(
                "one date per epoch ({}), or none",
                self.epochs
            )));
        }
        let dates = self
            .dates
            .iter()
            .enumerate()
            .map(|(i, d)| dates::parse(d).map_err(|e| bad(format!("date {}: {e}", i + 1))))
            .collect::<Result<Vec<_>, _>>()?;
        dates::check_increasing(&dates).map_err(bad)?;
        Ok(dates)
    }

    /// Each epoch's time in years after the first: from `dates`, else 0, 1, 2, ...
    /// Call on a validated spec.
    #[must_use]
    pub fn epoch_times(&self) -> Vec<f64> {
        match self.parsed_dates() {
            Ok(d) if !d.is_empty() => dates::years_from_first(&d),
            _ => (0..self.epochs).map(|e| e as f64).collect(),
        }
    }
}

/// The EPSG code of `EPSG:N` (any case), where N fits a GeoTIFF key.
#[must_use]
pub fn crs_code(crs: &str) -> Option<u16> {
    let (auth, code) = crs.split_once(':')?;
    if !auth.eq_ignore_ascii_case("epsg") {
        return None;
    }
    code.trim()
        .parse::<u16>()
        .ok()
        .filter(|c| (1024..=32766).contains(c))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid() {
        SynthSpec::default().validate().unwrap();
    }

    #[test]
    fn errors_name_the_field() {
        let mut s = SynthSpec {
            migration: [5.0, 2.0],
            ..SynthSpec::default()
        };
        let e = s.validate().unwrap_err().to_string();
        assert!(e.contains("migration") && e.contains("5 to 2"), "{e}");
        s = SynthSpec {
            crs: "UTM30".into(),
            ..SynthSpec::default()
        };
        assert!(s.validate().unwrap_err().to_string().contains("crs"));
        s = SynthSpec {
            extent: [f64::NAN, 100.0],
            ..SynthSpec::default()
        };
        assert!(s.validate().unwrap_err().to_string().contains("extent"));
        s = SynthSpec {
            depth: [-50.0, 10.0],
            ..SynthSpec::default()
        };
        assert!(s.validate().unwrap_err().to_string().contains("depth"));
        s = SynthSpec {
            large_wavelength: [120.0, 60.0],
            ..SynthSpec::default()
        };
        let e = s.validate().unwrap_err().to_string();
        assert!(
            e.contains("large_wavelength") && e.contains("120 to 60"),
            "{e}"
        );
        s = SynthSpec {
            obliquity: f64::NAN,
            ..SynthSpec::default()
        };
        assert!(s.validate().unwrap_err().to_string().contains("obliquity"));
        for (dates, expected) in [
            (vec!["2014-03-01"], "one date per epoch (2), or none"),
            (
                vec!["2014-03-01", "2014-02-01"],
                "date 2 (2014-02-01) is not after",
            ),
            (vec!["2014-03-01", "2014-02-30"], "date 2: `2014-02-30`"),
        ] {
            s = SynthSpec {
                dates: dates.into_iter().map(String::from).collect(),
                ..SynthSpec::default()
            };
            let e = s.validate().unwrap_err().to_string();
            assert!(
                e.starts_with("synth spec: dates = ") && e.contains(expected),
                "{e}"
            );
        }
    }

    #[test]
    fn dated_epochs_are_years_after_the_first_and_undated_ones_a_year_apart() {
        let undated = SynthSpec {
            epochs: 3,
            ..SynthSpec::default()
        };
        assert_eq!(undated.epoch_times(), [0.0, 1.0, 2.0]);
        let dated = SynthSpec {
            epochs: 3,
            dates: vec![
                "2014-03-01".into(),
                "2014-09-12".into(),
                "2016-03-01".into(),
            ],
            ..SynthSpec::default()
        };
        dated.validate().unwrap();
        assert_eq!(dated.epoch_times(), [0.0, 195.0 / 365.25, 731.0 / 365.25]);
    }

    #[test]
    fn crs_codes() {
        assert_eq!(crs_code("EPSG:32630"), Some(32630));
        assert_eq!(crs_code("epsg:2154"), Some(2154));
        assert_eq!(crs_code("EPSG:99999"), None);
        assert_eq!(crs_code("32630"), None);
    }
}
