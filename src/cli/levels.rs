//! Parsing of tessellation levels given on the command line (`--outer 2.5,3.7,1.2,5`).
//!
//! NaN, infinities and negative values are legal levels (they mean discard or clamp), so
//! the parser accepts every f32 spelling; what it rejects is text that is no number and a
//! list of the wrong length for the domain.

use std::fmt;

use crate::tess::Domain;

/// Which list of levels an option gives: `--outer` or `--inner`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LevelList {
    /// `gl_TessLevelOuter`: up to 4.
    Outer,
    /// `gl_TessLevelInner`: up to 2.
    Inner,
}

impl LevelList {
    /// How many levels a domain's primitive generator reads from this list.
    #[must_use]
    pub fn needed(self, domain: Domain) -> usize {
        match (self, domain) {
            (LevelList::Outer, Domain::Quads) => 4,
            (LevelList::Outer, Domain::Triangles) => 3,
            (LevelList::Outer, Domain::Isolines) => 2,
            (LevelList::Inner, Domain::Quads) => 2,
            (LevelList::Inner, Domain::Triangles) => 1,
            (LevelList::Inner, Domain::Isolines) => 0,
        }
    }

    /// A well-formed value of the option, for error messages.
    #[must_use]
    pub fn example(self) -> &'static str {
        match self {
            LevelList::Outer => "2,3,4,5",
            LevelList::Inner => "3,4",
        }
    }
}

/// The option's name without dashes.
impl fmt::Display for LevelList {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            LevelList::Outer => "outer",
            LevelList::Inner => "inner",
        })
    }
}

/// What is wrong with a level list on the command line.
#[derive(Debug, PartialEq, thiserror::Error)]
pub enum LevelsError {
    /// An entry that is no f32 spelling.
    #[error("--{list}: '{text}' is not a number (expected e.g. 2.5, NaN, inf, -1)")]
    NotANumber {
        /// The option.
        list: LevelList,
        /// The entry as given.
        text: String,
    },
    /// Fewer entries than the domain reads, or more than the list holds.
    #[error(
        "--{list}: {domain} need {need} value(s), got {got} (e.g. --{list} {})",
        list.example()
    )]
    Count {
        /// The option.
        list: LevelList,
        /// The domain asked for.
        domain: Domain,
        /// How many the domain reads.
        need: usize,
        /// How many were given.
        got: usize,
    },
}

/// Parses a comma-separated list of up to `N` levels. The domain decides how many are
/// needed; unused trailing entries default to 1, as a control shader that never writes
/// them leaves them undefined and they do not matter.
pub fn parse<const N: usize>(
    list: LevelList,
    text: Option<&str>,
    domain: Domain,
) -> Result<[f32; N], LevelsError> {
    let need = list.needed(domain);
    let mut out = [1.0f32; N];
    let values: Vec<&str> = match text {
        None => Vec::new(),
        Some(t) => t.split(',').map(str::trim).collect(),
    };
    let got = values.len();
    if got < need || got > N {
        return Err(LevelsError::Count {
            list,
            domain,
            need,
            got,
        });
    }
    for (slot, v) in out.iter_mut().zip(&values) {
        *slot = v.parse::<f32>().map_err(|_| LevelsError::NotANumber {
            list,
            text: v.to_string(),
        })?;
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn accepts_special_values() {
        let v: [f32; 4] = parse(LevelList::Outer, Some("NaN,inf,-1,1e30"), Domain::Quads).unwrap();
        assert!(v[0].is_nan());
        assert_eq!(&v[1..], &[f32::INFINITY, -1.0, 1e30]);
    }

    #[test]
    fn rejects_text_and_wrong_counts() {
        assert!(matches!(
            parse::<4>(LevelList::Outer, Some("2,x,3,4"), Domain::Quads),
            Err(LevelsError::NotANumber { .. })
        ));
        assert!(matches!(
            parse::<4>(LevelList::Outer, Some("2,3"), Domain::Quads),
            Err(LevelsError::Count {
                need: 4,
                got: 2,
                ..
            })
        ));
        assert!(matches!(
            parse::<2>(LevelList::Inner, Some("1,2,3"), Domain::Quads),
            Err(LevelsError::Count { got: 3, .. })
        ));
        assert_eq!(
            parse::<2>(LevelList::Inner, None, Domain::Isolines),
            Ok([1.0, 1.0])
        );
        assert_eq!(
            parse::<4>(LevelList::Outer, Some("2,3"), Domain::Triangles)
                .unwrap_err()
                .to_string(),
            "--outer: triangles need 3 value(s), got 2 (e.g. --outer 2,3,4,5)"
        );
    }
}

#[cfg(test)]
mod fuzz {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        /// Any text, well-formed or not, gives a value or an error, never a panic.
        #[test]
        fn never_panics(text in ".{0,64}", domain in 0..3usize) {
            let domain = [Domain::Quads, Domain::Triangles, Domain::Isolines][domain];
            let _ = parse::<4>(LevelList::Outer, Some(&text), domain);
            let _ = parse::<2>(LevelList::Inner, Some(&text), domain);
        }

        /// Lists of numbers round-trip.
        #[test]
        fn numbers_round_trip(v in proptest::collection::vec(-100.0f32..100.0, 4)) {
            let text = v.iter().map(|x| x.to_string()).collect::<Vec<_>>().join(",");
            let got = parse::<4>(LevelList::Outer, Some(&text), Domain::Quads).unwrap();
            prop_assert_eq!(got.to_vec(), v);
        }
    }
}
