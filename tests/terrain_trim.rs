//! The outline of a survey: a generated cloud with a known square gap gets that gap as
//! a hole and its true area back; every input point is inside or on the outline; the
//! real Norwegian lidar tile gets an outline in its CRS; pinch vertices split rings
//! deterministically; the GeoJSON round trip is bit for bit, and the reader names the
//! file and the JSON path of any defect, and never panics.

use std::path::{Path, PathBuf};
use std::process::Command;

use dunetess::terrain::geojson::GeoJsonError;
use dunetess::terrain::trim::{Extent, Polygon, TrimError};
use dunetess::terrain::{PointCloud, read_points, trim};
use proptest::prelude::*;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

const ORIGIN: [f64; 2] = [472_000.0, 6_150_000.0];

fn data(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("dunetess-trim-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

/// A jittered 1 m grid over [0, 100] x [0, 60] (absolute, near ORIGIN), without the
/// points strictly inside the 20 m square gap [40, 60] x [20, 40].
fn gappy_cloud(seed: u64) -> (Vec<[f64; 3]>, PointCloud) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut pts = Vec::new();
    for j in 0..=60 {
        for i in 0..=100 {
            let (x, y) = (f64::from(i), f64::from(j));
            if x > 40.0 && x < 60.0 && y > 20.0 && y < 40.0 {
                continue;
            }
            // Jitter only inside the rectangle and off the gap's edges, so the true
            // outline is exactly the nominal one.
            let edge =
                i == 0 || i == 100 || j == 0 || j == 60 || i == 40 || i == 60 || j == 20 || j == 40;
            let (dx, dy) = if edge {
                (0.0, 0.0)
            } else {
                (rng.random_range(-0.2..0.2), rng.random_range(-0.2..0.2))
            };
            pts.push([ORIGIN[0] + x + dx, ORIGIN[1] + y + dy, -20.0 + 0.01 * x]);
        }
    }
    let cloud = PointCloud::from_absolute(&pts, None, Some("EPSG:25832".into())).expect("cloud");
    (pts, cloud)
}

fn signed_area(ring: &[[f64; 2]]) -> f64 {
    let o = ring[0];
    let mut s = 0.0;
    for i in 0..ring.len() {
        let (a, b) = (ring[i], ring[(i + 1) % ring.len()]);
        s += (a[0] - o[0]) * (b[1] - o[1]) - (b[0] - o[0]) * (a[1] - o[1]);
    }
    0.5 * s
}

#[test]
fn a_square_gap_wider_than_max_edge_is_a_hole_and_the_area_is_the_true_one() {
    let (pts, cloud) = gappy_cloud(7);
    for max_edge in [None, Some(5.0)] {
        let e = trim(&cloud, max_edge).expect("trims");
        assert_eq!(e.polygons().len(), 1, "{max_edge:?}");
        let p = &e.polygons()[0];
        assert_eq!(p.holes.len(), 1, "{max_edge:?}");
        assert!(signed_area(&p.outer) > 0.0, "outer ring counter-clockwise");
        assert!(signed_area(&p.holes[0]) < 0.0, "hole clockwise");
        // The boundary points are unjittered, so the outer ring is the nominal one
        // exactly, and the area is 100 x 60 less the 20 x 20 gap, except that short
        // triangles cut the gap's corners: triangles with edges of at most max_edge
        // between points on the gap's two sides stay within a max_edge square at each
        // corner.
        let want = 100.0 * 60.0 - 20.0 * 20.0;
        let m = e.max_edge().unwrap();
        let area = e.area();
        assert!(
            area >= want - 1e-6 && area <= want + 4.0 * m * m,
            "area {area} vs {want}"
        );
        for q in &pts {
            assert!(
                e.contains(q[0], q[1]),
                "input point {q:?} outside the outline"
            );
        }
        // The gap's middle and the outside are not in the extent.
        assert!(!e.contains(ORIGIN[0] + 50.0, ORIGIN[1] + 30.0));
        assert!(!e.contains(ORIGIN[0] - 0.001, ORIGIN[1] + 30.0));
        assert!(!e.contains(ORIGIN[0] + 50.0, ORIGIN[1] + 60.000_001));
        // On the hole's edge and on the outer edge: inside (the extent is closed).
        assert!(e.contains(ORIGIN[0] + 50.0, ORIGIN[1] + 20.0));
        assert!(e.contains(ORIGIN[0] + 100.0, ORIGIN[1] + 33.3));
        assert!(e.contains(ORIGIN[0] + 50.0, ORIGIN[1] + 19.999));
        assert_eq!(e.crs(), Some("EPSG:25832"));
    }
}

#[test]
fn the_default_max_edge_is_four_times_the_90th_percentile_spacing() {
    let (pts, cloud) = gappy_cloud(3);
    let e = trim(&cloud, None).expect("trims");
    let m = e.max_edge().expect("recorded");
    // Every point's nearest neighbour by brute force, then the sorted value at
    // floor(0.9 (n - 1)), the quantile the module documents.
    let mut d: Vec<f64> = pts
        .iter()
        .enumerate()
        .map(|(i, p)| {
            pts.iter()
                .enumerate()
                .filter(|&(j, _)| j != i)
                .map(|(_, q)| (p[0] - q[0]).hypot(p[1] - q[1]))
                .fold(f64::INFINITY, f64::min)
        })
        .collect();
    d.sort_by(f64::total_cmp);
    let p90 = d[(0.9 * (d.len() - 1) as f64) as usize];
    // The trim measures in local coordinates, the test in absolute ones: equal to the
    // rounding of the origin's subtraction.
    assert!(
        (m - 4.0 * p90).abs() <= 1e-9 * m,
        "default max edge {m}, 4 x p90 {}",
        4.0 * p90
    );
    // Jitter of +-0.2 m on a 1 m grid: nearest neighbours 0.6-1 m apart.
    assert!((2.4..4.0).contains(&m), "default max edge {m}");
}

#[test]
fn the_outline_does_not_depend_on_the_order_or_duplicates_of_the_points() {
    let (mut pts, cloud) = gappy_cloud(11);
    let a = trim(&cloud, None).expect("trims");
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    for i in (1..pts.len()).rev() {
        pts.swap(i, rng.random_range(0..=i));
    }
    let dup: Vec<[f64; 3]> = pts.iter().chain(pts.iter().take(500)).copied().collect();
    let shuffled = PointCloud::from_absolute(&dup, None, Some("EPSG:25832".into())).unwrap();
    let b = trim(&shuffled, None).expect("trims");
    assert_eq!(a, b);
}

#[test]
fn the_norway_tile_has_an_outline_in_its_crs_around_its_points() {
    let cloud = read_points(&data("norway-32-1-472-150-76.laz"), None).expect("reads");
    let outside = |e: &Extent| {
        (0..cloud.len())
            .filter(|&i| {
                let p = cloud.absolute(i).unwrap();
                !e.contains(p[0], p[1])
            })
            .count()
    };
    // The tile's returns come in close clusters (median nearest neighbour 0.19 m, 99th
    // percentile 1.06 m). A default drawn from the median (0.76 m) left the sparse parts
    // out, 517 of 5,658 points; drawn from the 90th percentile (1.68 m) it leaves 63,
    // isolated returns.
    let d = trim(&cloud, None).expect("trims");
    assert_eq!(d.crs(), cloud.crs());
    assert!(outside(&d) < cloud.len() / 50, "{} outside", outside(&d));
    // A limit of a few of the widest spacings keeps every point.
    let e = trim(&cloud, Some(5.0)).expect("trims");
    assert_eq!(outside(&e), 0);
    let [x0, y0, x1, y1] = e.bounds();
    let area = e.area();
    assert!(area > 0.0 && area <= (x1 - x0) * (y1 - y0), "area {area}");
    for p in e.polygons() {
        assert!(signed_area(&p.outer) > 0.0);
        assert!(p.holes.iter().all(|h| signed_area(h) < 0.0));
    }
    // The same outline from the ground and water points only is smaller or equal.
    let ground = read_points(&data("norway-32-1-472-150-76.laz"), Some(&[2, 9])).expect("reads");
    let g = trim(&ground, e.max_edge()).expect("trims");
    assert!(g.area() <= area + 1e-6);
}

#[test]
fn two_triangles_meeting_at_a_vertex_are_two_rings_touching_there() {
    let pts = [
        [0.0, 0.0, 0.0],
        [-1.0, -0.5, 0.0],
        [-1.0, 0.5, 0.0],
        [1.0, -0.5, 0.0],
        [1.0, 0.5, 0.0],
    ];
    let abs: Vec<[f64; 3]> = pts
        .iter()
        .map(|p| [p[0] + 1000.0, p[1] + 2000.0, p[2]])
        .collect();
    let cloud = PointCloud::from_absolute(&abs, None, None).unwrap();
    let e = trim(&cloud, Some(1.5)).expect("trims");
    assert_eq!(e.polygons().len(), 2);
    for p in e.polygons() {
        assert_eq!(p.outer.len(), 3);
        assert!(p.holes.is_empty());
        assert!(p.outer.contains(&[1000.0, 2000.0]), "{:?}", p.outer);
    }
    // The left triangle first (rings and polygons start at their lowest vertex).
    assert_eq!(e.polygons()[0].outer[0], [999.0, 1999.5]);
    assert!(e.contains(1000.0, 2000.0));
    assert!(!e.contains(1000.0, 2000.1));
    assert!(e.contains(999.5, 2000.0));
}

#[test]
fn degenerate_clouds_are_errors_naming_the_problem() {
    let line: Vec<[f64; 3]> = (0..10)
        .map(|i| [f64::from(i), 2.0 * f64::from(i), 0.0])
        .collect();
    let c = PointCloud::from_absolute(&line, None, None).unwrap();
    assert_eq!(trim(&c, None), Err(TrimError::Collinear { distinct: 10 }));
    let two = [[0.0, 0.0, 1.0], [1.0, 1.0, 2.0], [0.0, 0.0, 3.0]];
    let c = PointCloud::from_absolute(&two, None, None).unwrap();
    assert_eq!(trim(&c, None), Err(TrimError::TooFewPoints { distinct: 2 }));
    let (_, c) = gappy_cloud(1);
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let e = trim(&c, Some(bad)).unwrap_err();
        assert!(e.to_string().contains("expected a finite length"), "{e}");
    }
    let e = trim(&c, Some(0.01)).unwrap_err();
    assert!(matches!(e, TrimError::NothingKept { .. }), "{e}");
}

#[test]
fn geojson_round_trips_bit_for_bit_with_the_crs_in_both_forms() {
    let (_, cloud) = gappy_cloud(2);
    let e = trim(&cloud, None).expect("trims");
    let text = e.to_geojson();
    assert!(
        text.contains("\"urn:ogc:def:crs:EPSG::25832\""),
        "{}",
        &text[..300]
    );
    assert!(text.contains("\"MultiPolygon\""));
    let back = Extent::from_geojson(&text, Path::new("x.geojson")).expect("reads");
    assert_eq!(back, e);
    // Through a file, and with a WKT CRS (a property only).
    let dir = scratch("roundtrip");
    let path = dir.join("extent.geojson");
    let wkt = e
        .clone()
        .with_crs(Some("PROJCS[\"ETRS89 / UTM zone 32N\"]".into()));
    wkt.write_geojson(&path).expect("writes");
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(!text.contains("urn:ogc"));
    assert_eq!(Extent::read_geojson(&path).expect("reads"), wkt);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn foreign_geojson_reads_whatever_the_winding() {
    // A clockwise outer ring with a counter-clockwise hole, as a bare Polygon, the CRS
    // only in the named member.
    let text = r#"{"type": "Polygon",
        "crs": {"type": "name", "properties": {"name": "urn:ogc:def:crs:EPSG::26915"}},
        "coordinates": [
          [[0, 0], [0, 10], [10, 10], [10, 0], [0, 0]],
          [[4, 4], [6, 4], [6, 6], [4, 6], [4, 4]]
        ]}"#;
    let e = Extent::from_geojson(text, Path::new("f.json")).expect("reads");
    assert_eq!(e.crs(), Some("EPSG:26915"));
    assert_eq!(e.area(), 96.0);
    let p: &Polygon = &e.polygons()[0];
    assert!(signed_area(&p.outer) > 0.0 && signed_area(&p.holes[0]) < 0.0);
    assert!(e.contains(2.0, 2.0) && !e.contains(5.0, 5.0) && e.contains(6.0, 5.0));
}

fn read_err(text: &str) -> String {
    let e: GeoJsonError = Extent::from_geojson(text, Path::new("bad.geojson")).unwrap_err();
    let s = e.to_string();
    assert!(s.starts_with("bad.geojson"), "{s}");
    s
}

#[test]
fn bad_geojson_names_the_file_and_the_json_path() {
    let fc = |geom: &str| {
        format!(
            r#"{{"type":"FeatureCollection","features":[{{"type":"Feature","properties":{{}},"geometry":{geom}}}]}}"#
        )
    };
    let s = read_err(&fc(
        r#"{"type":"Polygon","coordinates":[[[0,0],[1,0],[1,1],[0,1]]]}"#,
    ));
    assert!(
        s.contains("$.features[0].geometry.coordinates[0][3]") && s.contains("closed ring"),
        "{s}"
    );
    let s = read_err(&fc(r#"{"type":"LineString","coordinates":[[0,0],[1,1]]}"#));
    assert!(
        s.contains("$.features[0].geometry.type") && s.contains("MultiPolygon"),
        "{s}"
    );
    let s = read_err(&fc(
        r#"{"type":"MultiPolygon","coordinates":[[[[0,0],[1,0],["a",1],[0,0]]]]}"#,
    ));
    assert!(
        s.contains("$.features[0].geometry.coordinates[0][0][2]"),
        "{s}"
    );
    let s = read_err(&fc(
        r#"{"type":"Polygon","coordinates":[[[0,0],[1,1],[2,2],[0,0]]]}"#,
    ));
    assert!(s.contains("encloses no area"), "{s}");
    let s = read_err(r#"{"type":"FeatureCollection","features":[]}"#);
    assert!(s.contains("no Polygon"), "{s}");
    let s = read_err("{\"type\": \"Feature\",\n \"geometry\": [1, }");
    assert!(s.starts_with("bad.geojson:2:"), "{s}");
    let s = read_err(r#"{"features":[]}"#);
    assert!(s.contains("$.type"), "{s}");
    // What the geojson crate refuses is placed at the feature and says why.
    let s = read_err(&fc(r#"{"type":"Polygon"}"#));
    assert!(
        s.contains("$.features[0]: not a GeoJSON") && s.contains("coordinates"),
        "{s}"
    );
    let s = read_err(&fc(r#"{"type":"Blob","coordinates":[]}"#));
    assert!(
        s.contains("$.features[0]: not a GeoJSON") && s.contains("Blob"),
        "{s}"
    );
    let s = read_err(r#"{"type":"Polygon","coordinates":[[[0,0],[1,0],[1,null],[0,0]]]}"#);
    assert!(
        s.contains("$.coordinates[0][2][1]: expected a number"),
        "{s}"
    );
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]

    #[test]
    fn the_reader_never_panics_on_arbitrary_text(s in "\\PC{0,200}") {
        let _ = Extent::from_geojson(&s, Path::new("fuzz.geojson"));
    }

    #[test]
    fn the_reader_never_panics_on_mutated_extents(
        edits in prop::collection::vec((any::<prop::sample::Index>(), any::<char>()), 1..6),
        cut in any::<prop::sample::Index>(),
        truncate in any::<bool>(),
    ) {
        static TEXT: std::sync::OnceLock<String> = std::sync::OnceLock::new();
        let text = TEXT.get_or_init(|| {
            let (_, c) = gappy_cloud(9);
            trim(&c, None).unwrap().to_geojson()
        });
        let mut chars: Vec<char> = text.chars().collect();
        for (at, ch) in edits {
            let i = at.index(chars.len());
            chars[i] = ch;
        }
        if truncate {
            chars.truncate(cut.index(chars.len()));
        }
        let s: String = chars.into_iter().collect();
        if let Ok(e) = Extent::from_geojson(&s, Path::new("fuzz.geojson")) {
            // Whatever reads is a usable extent.
            let _ = e.contains(ORIGIN[0] + 50.0, ORIGIN[1] + 10.0);
            let _ = e.area();
        }
    }
}

fn dunetess() -> Command {
    Command::new(env!("CARGO_BIN_EXE_dunetess"))
}

#[test]
fn the_trim_command_writes_the_outline_and_refuses_bad_input_without_output() {
    let dir = scratch("cli");
    let out = dir.join("extent.geojson");
    let run = dunetess()
        .args(["trim"])
        .arg(data("norway-32-1-472-150-76.laz"))
        .args(["--class", "2,9", "-o"])
        .arg(&out)
        .output()
        .expect("runs");
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let e = Extent::read_geojson(&out).expect("reads what trim wrote");
    assert!(e.area() > 0.0);

    let bad = dir.join("bad.geojson");
    let run = dunetess()
        .args(["trim", "missing.laz", "-o"])
        .arg(&bad)
        .output()
        .unwrap();
    assert!(!run.status.success());
    assert!(String::from_utf8_lossy(&run.stderr).contains("missing.laz"));
    let run = dunetess()
        .arg("trim")
        .arg(data("norway-32-1-472-150-76.laz"))
        .args(["--max-edge=-3", "-o"])
        .arg(&bad)
        .output()
        .unwrap();
    assert!(!run.status.success());
    assert!(
        String::from_utf8_lossy(&run.stderr).contains("max edge -3"),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let run = dunetess()
        .arg("trim")
        .arg(data("norway-32-1-472-150-76.laz"))
        .args(["--crs", "WGS84", "-o"])
        .arg(&bad)
        .output()
        .unwrap();
    assert!(!run.status.success());
    assert!(String::from_utf8_lossy(&run.stderr).contains("expected EPSG:N"));
    assert!(!bad.exists());
    let left: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(
        left,
        vec![std::ffi::OsString::from("extent.geojson")],
        "no temporary file left"
    );
    std::fs::remove_dir_all(&dir).ok();
}
