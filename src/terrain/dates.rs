//! Survey dates: what turns a series of epochs into migration rates.
//!
//! A date is a calendar day (`YYYY-MM-DD`, ISO 8601), from a LAS header's creation day
//! and year or from the command line. Time between epochs is counted in Julian years of
//! 365.25 days, the unit of the rates (metres per year); a day is the finest step a LAS
//! header records, so a survey's date is the day it was written, whatever its hour.

use chrono::{Datelike, NaiveDate};

/// Days in the year the rates are counted in (a Julian year).
pub const DAYS_PER_YEAR: f64 = 365.25;

/// Parses one `YYYY-MM-DD` date; the error says what was expected.
pub fn parse(text: &str) -> Result<NaiveDate, String> {
    let t = text.trim();
    // chrono accepts a one-digit month or day and a sign; the ISO form is asked for.
    let shaped = t.len() == 10
        && t.bytes().enumerate().all(|(i, b)| {
            if i == 4 || i == 7 {
                b == b'-'
            } else {
                b.is_ascii_digit()
            }
        });
    if !shaped {
        return Err(format!("`{t}`: expected a date as YYYY-MM-DD"));
    }
    NaiveDate::parse_from_str(t, "%Y-%m-%d")
        .map_err(|e| format!("`{t}`: expected a date as YYYY-MM-DD ({e})"))
}

/// Parses a comma-separated list of dates, strictly increasing (epoch 1 first); the
/// error names the item.
pub fn parse_list(text: &str) -> Result<Vec<NaiveDate>, String> {
    let dates = text
        .split(',')
        .enumerate()
        .map(|(i, d)| parse(d).map_err(|e| format!("date {}: {e}", i + 1)))
        .collect::<Result<Vec<_>, _>>()?;
    check_increasing(&dates)?;
    Ok(dates)
}

/// Checks that each date is later than the one before it.
pub fn check_increasing(dates: &[NaiveDate]) -> Result<(), String> {
    for (i, pair) in dates.windows(2).enumerate() {
        if pair[1] <= pair[0] {
            return Err(format!(
                "date {} ({}) is not after date {} ({}): expected the epochs in time order",
                i + 2,
                pair[1],
                i + 1,
                pair[0]
            ));
        }
    }
    Ok(())
}

/// Years from `a` to `b` (negative if `b` is earlier).
#[must_use]
pub fn years_between(a: NaiveDate, b: NaiveDate) -> f64 {
    (b - a).num_days() as f64 / DAYS_PER_YEAR
}

/// Each date's time in years after the first.
#[must_use]
pub fn years_from_first(dates: &[NaiveDate]) -> Vec<f64> {
    dates
        .first()
        .map(|&d0| dates.iter().map(|&d| years_between(d0, d)).collect())
        .unwrap_or_default()
}

/// The date a LAS header records (`file_creation_year`, `file_creation_day_of_year`),
/// `None` where either is zero (not set) or the pair is no day.
#[must_use]
pub fn from_year_day(year: u16, day: u16) -> Option<NaiveDate> {
    if year == 0 || day == 0 {
        return None;
    }
    NaiveDate::from_yo_opt(i32::from(year), u32::from(day))
}

/// The `(year, day of the year)` a LAS header stores for `date`.
#[must_use]
pub fn to_year_day(date: NaiveDate) -> (u16, u16) {
    (
        u16::try_from(date.year()).unwrap_or(0),
        u16::try_from(date.ordinal()).unwrap_or(0),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        /// Any text is a list of dates or an error naming the item, never a panic; a
        /// list that parses is strictly increasing.
        #[test]
        fn any_text_parses_or_names_what_is_wrong(text in "[0-9,+ -]{0,40}|\\PC{0,30}") {
            match parse_list(&text) {
                Ok(d) => prop_assert!(d.windows(2).all(|w| w[0] < w[1])),
                Err(e) => prop_assert!(e.starts_with("date "), "{}", e),
            }
        }
    }

    #[test]
    fn dates_parse_in_iso_form_only_and_in_order() {
        let d = parse_list("2014-03-01,2014-09-12, 2015-03-02").unwrap();
        assert_eq!(d.len(), 3);
        assert_eq!(d[1].to_string(), "2014-09-12");
        for bad in [
            "2014-3-01",
            "2014-02-30",
            "14-03-01",
            "+2014-03-01",
            "2014/03/01",
            "",
        ] {
            assert!(parse(bad).is_err(), "{bad} parsed");
        }
        let e = parse_list("2014-03-01,2014-03-01").unwrap_err();
        assert!(e.contains("date 2 (2014-03-01) is not after date 1"), "{e}");
        let e = parse_list("2014-03-01,2014-13-01").unwrap_err();
        assert!(e.starts_with("date 2: `2014-13-01`"), "{e}");
    }

    #[test]
    fn years_count_julian_years_and_las_days_round_trip() {
        let d = parse_list("2020-01-01,2020-07-02,2021-01-01").unwrap();
        let y = years_from_first(&d);
        assert_eq!(y[0], 0.0);
        assert_eq!(y[1], 183.0 / 365.25);
        assert_eq!(y[2], 366.0 / 365.25);
        for date in &d {
            let (year, day) = to_year_day(*date);
            assert_eq!(from_year_day(year, day), Some(*date));
        }
        assert_eq!(from_year_day(0, 12), None);
        assert_eq!(from_year_day(2021, 366), None);
    }
}
