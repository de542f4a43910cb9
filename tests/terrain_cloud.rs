//! Point clouds: real LAZ surveys (counts, classes, CRS), the XYZ reader's rules and
//! errors, the local frame's precision, and readers that never panic on bad bytes.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use dunetess::terrain::las::parse_las;
use dunetess::terrain::xyz::parse_xyz;
use dunetess::terrain::{CloudError, PointCloud, PointCloudError, read_points};
use proptest::prelude::*;

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

const NORWAY: &str = "norway-32-1-472-150-76.laz";
const SIMPLE: &str = "laspy-simple.laz";

#[test]
fn norway_survey_has_its_points_classes_and_utm_32n() {
    let c = read_points(&data(NORWAY), None).unwrap();
    assert_eq!(c.len(), 5_658);
    // Counted independently with laspy 2.7 (lazrs): 3,648 / 1,461 / 30 / 519.
    let counts = c.class_counts().unwrap();
    assert_eq!(
        counts,
        BTreeMap::from([(1, 3_648), (2, 1_461), (7, 30), (9, 519)])
    );
    // ProjectedCSTypeGeoKey 25832: ETRS89 / UTM zone 32N.
    assert_eq!(c.crs(), Some("EPSG:25832"));
    // The first point as laspy reads it, and the frame: whole metres below the minimum.
    assert_eq!(c.absolute(0), Some([326_451.79, 6_724_199.86, 170.1]));
    assert_eq!(c.origin(), [326_400.0, 6_724_172.0, -1.0]);
}

#[test]
fn class_filter_keeps_ground_and_water() {
    let c = read_points(&data(NORWAY), Some(&[2, 9])).unwrap();
    assert_eq!(c.len(), 1_461 + 519);
    assert!(c.classes().unwrap().iter().all(|k| [2, 9].contains(k)));
    let all = read_points(&data(NORWAY), None).unwrap();
    // Same frame, same points in file order.
    assert_eq!(c.origin(), all.origin());
    let kept: Vec<_> = all
        .relative()
        .iter()
        .zip(all.classes().unwrap())
        .filter(|(_, k)| [2, 9].contains(*k))
        .map(|(p, _)| *p)
        .collect();
    assert_eq!(c.relative(), kept.as_slice());
}

#[test]
fn empty_selection_names_the_classes_wanted_and_present() {
    let e = read_points(&data(NORWAY), Some(&[3, 5])).unwrap_err();
    assert!(matches!(
        e,
        CloudError::Points {
            source: PointCloudError::EmptySelection { .. },
            ..
        }
    ));
    let msg = e.to_string();
    assert!(msg.contains(NORWAY), "{msg}");
    assert!(
        msg.ends_with("no point of classes 3, 5 (the points have classes 1, 2, 7, 9)"),
        "{msg}"
    );
}

#[test]
fn laspy_simple_has_1065_points_and_no_crs() {
    let c = read_points(&data(SIMPLE), None).unwrap();
    assert_eq!(c.len(), 1_065);
    assert_eq!(
        c.class_counts().unwrap(),
        BTreeMap::from([(1, 789), (2, 276)])
    );
    assert_eq!(c.crs(), None);
    assert_eq!(c.absolute(0), Some([637_012.24, 849_028.31, 431.66]));
}

#[test]
fn xyz_with_header_comments_and_commas_names_the_bad_line() {
    let text = "\
easting,northing,height
# surveyed 2021
326400.5, 6724100.25, 12.5
326401.5,6724101.25,13.0, 7
# a comment between points

326402.5 , 6724102.25 , 13.5
326403.5, 6724103.25
326404.5, 6724104.25, 14.5
";
    let e = parse_xyz(text.as_bytes(), Path::new("survey.csv")).unwrap_err();
    assert!(matches!(e, CloudError::Syntax { line: 8, .. }), "{e}");
    let msg = e.to_string();
    assert!(msg.starts_with("survey.csv:8: expected a point"), "{msg}");
    assert!(msg.contains("found `326403.5, 6724103.25`"), "{msg}");
    // Without the bad line the same file reads, header and comments skipped.
    let good: String = text
        .lines()
        .filter(|l| *l != "326403.5, 6724103.25")
        .map(|l| format!("{l}\n"))
        .collect();
    let c = parse_xyz(good.as_bytes(), Path::new("survey.csv")).unwrap();
    assert_eq!(c.len(), 4);
    assert_eq!(c.absolute(3), Some([326_404.5, 6_724_104.25, 14.5]));
}

#[test]
fn xyz_bad_line_seven_from_a_file() {
    let dir = std::env::temp_dir().join(format!("dunetess-cloud-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("bad.xyz");
    std::fs::write(
        &path,
        "x y z\n# header above\n1 2 3\n4,5,6\n\n7 8 9 # ok\n10 11 twelve\n13 14 15\n",
    )
    .unwrap();
    let e = read_points(&path, None).unwrap_err();
    assert!(matches!(e, CloudError::Syntax { line: 7, .. }), "{e}");
    assert_eq!(e.path(), path.as_path());
    assert!(e.to_string().contains("bad.xyz:7: expected"), "{e}");
    let e = read_points(&path, Some(&[2])).unwrap_err();
    assert!(matches!(e, CloudError::Syntax { line: 7, .. }), "{e}");
    std::fs::write(&path, "1 2 3\n").unwrap();
    let e = read_points(&path, Some(&[2])).unwrap_err();
    assert!(e.to_string().ends_with("have no classification"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
    let e = read_points(&dir.join("missing.laz"), None).unwrap_err();
    assert!(matches!(e, CloudError::Io { .. }), "{e}");
    assert!(e.to_string().contains("missing.laz"), "{e}");
}

#[test]
fn xyz_non_finite_and_empty_files_are_errors() {
    let e = parse_xyz(b"1 2 3\n4 5 inf\n", Path::new("a.xyz")).unwrap_err();
    assert!(matches!(e, CloudError::NonFinite { line: 2, .. }), "{e}");
    let e = parse_xyz(b"NaN 2 3\n", Path::new("a.xyz")).unwrap_err();
    assert!(matches!(e, CloudError::NonFinite { line: 1, .. }), "{e}");
    let e = parse_xyz(b"x y z\n# nothing\n", Path::new("a.xyz")).unwrap_err();
    assert_eq!(e.to_string(), "a.xyz: no points");
}

#[test]
fn large_coordinates_round_trip_through_the_local_frame() {
    let pts: Vec<[f64; 3]> = (0..1000)
        .map(|i| {
            let f = f64::from(i);
            [
                500_000.0 + f * 0.123_456_789,
                6_500_000.0 + f * 0.987_654_321,
                -30.0 + f * 0.001_234_567,
            ]
        })
        .collect();
    let text: String = pts
        .iter()
        .map(|p| format!("{} {} {}\n", p[0], p[1], p[2]))
        .collect();
    let c = parse_xyz(text.as_bytes(), Path::new("big.xyz")).unwrap();
    for (i, p) in pts.iter().enumerate() {
        let r = c.relative()[i];
        for k in 0..3 {
            // Relative to the origin within 1e-6 m, and back in absolute terms.
            assert!(
                (r[k] - (p[k] - c.origin()[k])).abs() <= 1e-6,
                "point {i} axis {k}"
            );
            assert!((c.absolute(i).unwrap()[k] - p[k]).abs() <= 1e-6);
        }
        // Within a factor of two of the origin the subtraction is exact.
        assert_eq!(c.absolute(i).unwrap()[0], p[0]);
        assert_eq!(c.absolute(i).unwrap()[1], p[1]);
    }
    let c = PointCloud::from_absolute(&pts, None, Some("EPSG:25832".into())).unwrap();
    assert_eq!(c.crs(), Some("EPSG:25832"));
    assert_eq!(c.origin(), [500_000.0, 6_500_000.0, -30.0]);
}

/// Text made of the pieces XYZ files are made of, in any order.
fn xyz_like() -> impl Strategy<Value = String> {
    let piece = prop_oneof![
        Just("\n".to_string()),
        Just("\r\n".to_string()),
        Just(",".to_string()),
        Just(" ".to_string()),
        Just("\t".to_string()),
        Just("#".to_string()),
        Just("nan".to_string()),
        Just("-inf".to_string()),
        Just("x".to_string()),
        Just("1e400".to_string()),
        Just("\u{feff}".to_string()),
        any::<f64>().prop_map(|f| f.to_string()),
        any::<i32>().prop_map(|i| i.to_string()),
        "[ -~]{0,6}",
    ];
    prop::collection::vec(piece, 0..60).prop_map(|v| v.concat())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    #[test]
    fn xyz_parser_never_panics_on_text(text in xyz_like()) {
        match parse_xyz(text.as_bytes(), Path::new("fuzz.xyz")) {
            Ok(c) => {
                prop_assert!(!c.is_empty());
                prop_assert!(c.relative().iter().flatten().all(|v| v.is_finite()));
            }
            Err(e) => prop_assert!(e.to_string().starts_with("fuzz.xyz")),
        }
    }

    #[test]
    fn xyz_parser_never_panics_on_bytes(bytes in prop::collection::vec(any::<u8>(), 0..400)) {
        let _ = parse_xyz(&bytes, Path::new("fuzz.xyz"));
    }

    #[test]
    fn xyz_parser_never_panics_on_mutated_files(
        edits in prop::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 1..8),
    ) {
        let mut bytes = b"x,y,z\n# c\n326400.5, 6724100.25, 12.5\n1 2 3 4\n5\t6\t7\n".to_vec();
        for (at, b) in edits {
            let i = at.index(bytes.len());
            bytes[i] = b;
        }
        let _ = parse_xyz(&bytes, Path::new("fuzz.xyz"));
    }
}

fn norway_bytes() -> &'static [u8] {
    static BYTES: std::sync::OnceLock<Vec<u8>> = std::sync::OnceLock::new();
    BYTES.get_or_init(|| std::fs::read(data(NORWAY)).unwrap())
}

/// Cases of the LAZ fuzz test: 256 by default, `FUZZ_CASES=20000` for a longer hunt
/// (60,000 cases found nothing once the preflight checks were in).
fn laz_fuzz_cases() -> u32 {
    std::env::var("FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(256)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(laz_fuzz_cases()))]

    /// Bytes changed anywhere, most of them in the header and VLRs where the counts,
    /// offsets and sizes are, and files cut short: an error or a cloud, never a panic.
    #[test]
    fn las_reader_never_panics_on_mutated_laz(
        header_edits in prop::collection::vec((0usize..1200, any::<u8>()), 0..6),
        body_edits in prop::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 0..6),
        cut in prop::option::of(any::<prop::sample::Index>()),
        classes in prop::option::of(prop::collection::vec(0u8..12, 0..3)),
    ) {
        let mut bytes = norway_bytes().to_vec();
        for (i, b) in header_edits {
            bytes[i] = b;
        }
        for (at, b) in body_edits {
            let i = at.index(bytes.len());
            bytes[i] = b;
        }
        if let Some(at) = cut {
            bytes.truncate(at.index(bytes.len()));
        }
        match parse_las(&bytes, Path::new("fuzz.laz"), classes.as_deref()) {
            Ok(c) => prop_assert!(!c.is_empty()),
            Err(e) => prop_assert!(e.to_string().starts_with("fuzz.laz")),
        }
    }
}

#[test]
fn unmodified_bytes_read_like_the_file() {
    let c = parse_las(norway_bytes(), Path::new("mem.laz"), None).unwrap();
    assert_eq!(c, read_points(&data(NORWAY), None).unwrap());
}

/// A LAZ file cut short says so, how many points decode before the cut and what its
/// header promised, not the decoder's "failed to fill whole buffer".
#[test]
fn a_laz_file_cut_short_says_how_many_of_its_points_decode() {
    let bytes = norway_bytes();
    let mut last = 0;
    for tenths in [3, 5, 7, 9] {
        let cut = &bytes[..bytes.len() * tenths / 10];
        let e = parse_las(cut, Path::new("cut.laz"), None).unwrap_err();
        let CloudError::Truncated { read, declared, .. } = e else {
            panic!("expected Truncated, got {e}");
        };
        assert_eq!(declared, 5_658);
        // The chunk table at the end is gone, but the chunks are of a fixed size: the
        // points are decoded up to the cut. The compressed points fill the file after
        // its header and VLRs at a roughly even rate, so the count follows the cut.
        let read = read.expect("a count of the points before the cut");
        let share = read as f64 / declared as f64;
        let cut_share = tenths as f64 / 10.0;
        assert!(
            (share - cut_share).abs() < 0.1,
            "{read} points before a cut at {tenths}/10"
        );
        assert!(read > last, "{read} after a later cut, {last} before");
        last = read;
        let msg = e.to_string();
        assert!(
            msg.starts_with(&format!(
                "cut.laz: the file ends after {read} of the 5658 points its header declares"
            )),
            "{msg}"
        );
    }
}

/// The same for an uncompressed LAS file, cut inside its point records: the count read
/// is every whole record before the cut.
#[test]
fn a_las_file_cut_short_says_how_many_of_its_points_it_holds() {
    let cloud_bytes = {
        let mut reader = las::Reader::new(std::io::Cursor::new(norway_bytes().to_vec())).unwrap();
        let mut header = las::Builder::from(reader.header().version());
        header.point_format = *reader.header().point_format();
        header.point_format.is_compressed = false;
        header.transforms = *reader.header().transforms();
        let points = reader.read_points(1_000).unwrap();
        let mut w = las::Writer::new(
            std::io::Cursor::new(Vec::new()),
            header.into_header().unwrap(),
        )
        .unwrap();
        for p in points.points() {
            w.write_point(p.unwrap()).unwrap();
        }
        w.into_inner().unwrap().into_inner()
    };
    let whole = parse_las(&cloud_bytes, Path::new("all.las"), None).unwrap();
    assert_eq!(whole.len(), 1_000);
    let cut = &cloud_bytes[..cloud_bytes.len() - 10];
    let e = parse_las(cut, Path::new("cut.las"), None).unwrap_err();
    assert!(
        e.to_string()
            .contains("the file ends after 999 of the 1000 points its header declares"),
        "{e}"
    );
}

/// An XYZ file cut inside its last point says so, rather than that the line is no point.
#[test]
fn an_xyz_file_cut_inside_its_last_line_says_it_is_cut_short() {
    let text = "1 2 3\n4 5 6\n7 8";
    let e = parse_xyz(text.as_bytes(), Path::new("cut.xyz")).unwrap_err();
    assert!(matches!(e, CloudError::CutShort { line: 3, .. }), "{e}");
    assert!(e.to_string().contains("cut short"), "{e}");
    // The same line with its line end is a plain syntax error: the file is whole.
    let e = parse_xyz(b"1 2 3\n4 5 6\n7 8\n", Path::new("whole.xyz")).unwrap_err();
    assert!(matches!(e, CloudError::Syntax { line: 3, .. }), "{e}");
}
