//! The `.lr` reader's error reporting and robustness: malformed files give an error with
//! the line, mutated files never panic, and huge declared counts cost nothing.

use dunetess::lr::LrSurface;
use dunetess::lr::io::{self, ReadError};
use dunetess::lr::knots::{Dir, End, EndMultiplicity};
use proptest::prelude::*;

fn sample() -> String {
    let k = [0.0, 0.0, 0.0, 1.0, 2.0, 2.0, 2.0];
    let c: Vec<f64> = (0..16).map(|i| f64::from(i) * 0.25 - 1.0).collect();
    io::write(&LrSurface::from_tensor([3, 3], &k, &k, &c, 1).expect("tensor"))
}

#[test]
fn written_files_read_back_to_the_same_bytes() {
    let a = sample();
    assert_eq!(io::write(&io::read(&a).expect("read")), a);
}

#[test]
fn truncated_file_reports_end_of_file() {
    let a = sample();
    let cut = &a[..a.len() / 2];
    assert!(matches!(
        io::read(cut),
        Err(ReadError::Truncated { .. } | ReadError::Unexpected { .. })
    ));
}

#[test]
fn nan_reports_its_line() {
    let a = sample().replacen("0.25", "nan", 1);
    let line = a.lines().position(|l| l.contains("nan")).unwrap() + 1;
    assert_eq!(io::read(&a).err(), Some(ReadError::NonFinite { line }));
}

#[test]
fn decreasing_knots_report_their_line() {
    let a = sample().replacen("0: [0 0 0 1 ]", "0: [0 0 1 0 ]", 1);
    assert_eq!(io::read(&a).err(), Some(ReadError::KnotOrder { line: 5 }));
}

#[test]
fn a_function_with_more_than_order_equal_end_knots_is_refused_naming_its_knot_vector() {
    let a = sample().replacen("0: [0 0 0 1 ]", "0: [0 0 0 0 ]", 1);
    let err = io::read(&a).err();
    assert_eq!(
        err,
        Some(ReadError::KnotMultiplicity {
            line: 5,
            function: 0,
            dir: Dir::U,
            excess: EndMultiplicity {
                end: End::Lower,
                found: 4,
                allowed: 3,
            },
        })
    );
    let msg = err.map(|e| e.to_string());
    assert_eq!(
        msg.as_deref(),
        Some(
            "line 5: basis function 0, knot vector in u: 4 equal knots at the lower end, at most 3 (the order) allowed"
        )
    );
}

#[test]
fn support_id_out_of_range_reports_its_line() {
    let a = sample();
    let last = a.lines().count();
    let b = a.replace("{0, 1, 2,", "{0, 1, 99,");
    assert!(matches!(io::read(&b), Err(ReadError::SupportId { id: 99, line }) if line <= last));
}

#[test]
fn wrong_counts_are_errors() {
    let a = sample().replacen("\t16\t", "\t17\t", 1);
    assert!(io::read(&a).is_err());
    let b = sample().replacen("\t16\t", "\t15\t", 1);
    assert!(io::read(&b).is_err());
}

#[test]
fn a_volume_is_refused() {
    let a = sample().replacen("SURFACE", "VOLUME", 1);
    assert_eq!(
        io::read(&a).err(),
        Some(ReadError::NotSurface {
            line: 1,
            found: "# LRSPLINE VOLUME".into()
        })
    );
}

#[test]
fn huge_declared_counts_fail_fast() {
    let a = sample().replacen("\t16\t", "\t999999999999999999\t", 1);
    assert!(io::read(&a).is_err());
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]
    /// Any byte edits of a valid file: an error or a surface, never a panic or a hang.
    #[test]
    fn mutated_files_never_panic(edits in proptest::collection::vec((0usize..2000, 0u8..128, 0u8..3), 1..8)) {
        let mut b = sample().into_bytes();
        for (pos, byte, kind) in edits {
            let p = pos % (b.len() + 1);
            match kind {
                0 if p < b.len() => b[p] = byte,
                1 => b.insert(p, byte),
                _ if p < b.len() => { b.remove(p); }
                _ => {}
            }
        }
        let text = String::from_utf8_lossy(&b);
        if let Ok(s) = io::read(&text) {
            let _ = s.point(0.5, 0.5);
            let _ = io::write(&s);
        }
    }
}
