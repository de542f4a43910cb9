//! The measurements behind the glyph figures of `docs/glyphs.md`: the LOD trade-off, the
//! committed CSV its chart and table are drawn from, and the paper's cone normal. That
//! the figures themselves are the committed bytes is `figures_reproducible.rs`.

use std::fs;
use std::path::PathBuf;
use std::sync::OnceLock;

use dunetess::figures::glyphs::paper_normal_error;
use dunetess::figures::lod::{
    CSV_NAME, LOD_FACTORS, LodMeasurement, lod_scene, lod_table_markdown, measure, parse_csv,
    to_csv,
};

fn docs() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("docs")
}

/// The LOD scene measured once for every test of this file.
fn measured() -> &'static [LodMeasurement] {
    static ROWS: OnceLock<Vec<LodMeasurement>> = OnceLock::new();
    ROWS.get_or_init(|| measure(&lod_scene()).unwrap())
}

#[test]
fn lod_rows_trade_triangles_for_error_monotonically() {
    let rows = measured();
    assert_eq!(rows.len(), LOD_FACTORS.len());
    assert!(rows.iter().all(|r| r.glyphs > 100), "{rows:?}");
    for w in rows.windows(2) {
        let (fine, coarse) = (&w[0], &w[1]);
        assert!(fine.lod_factor < coarse.lod_factor);
        assert!(
            coarse.triangles <= fine.triangles,
            "triangles grow from lod {} to {}: {rows:?}",
            fine.lod_factor,
            coarse.lod_factor
        );
        assert!(
            coarse.max_error_px >= fine.max_error_px,
            "error shrinks from lod {} to {}: {rows:?}",
            fine.lod_factor,
            coarse.lod_factor
        );
    }
    // The finest tessellation is within a pixel of the exact surface; the coarsest not.
    assert!(rows[0].max_error_px < 1.0, "{rows:?}");
    assert!(rows[rows.len() - 1].max_error_px > 1.0, "{rows:?}");
}

/// The chart and the table show the benchmark's timings beside the code's own columns;
/// if the code's columns moved, the timings describe other work and must be taken again.
#[test]
fn committed_lod_csv_was_measured_on_this_code() {
    let path = docs().join(CSV_NAME);
    let text = fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let rows = parse_csv(&path, &text).unwrap_or_else(|e| panic!("{e}"));
    let committed: Vec<LodMeasurement> = rows.iter().map(|r| r.measured).collect();
    assert_eq!(
        committed,
        measured(),
        "{} was measured on other code: rerun \
         `GLYPH_LOD_CSV=docs/{CSV_NAME} cargo bench --bench glyph_lod`, redraw with \
         `dunetess figures` and update the table in docs/glyphs.md",
        path.display()
    );
    assert!(
        rows.iter()
            .all(|r| r.frame_ms > 0.0 && r.frames > 0 && r.threads > 0),
        "{rows:?}"
    );
    // The file is exactly what the benchmark writes, so the shortest-text floats read
    // back to the same bits and nothing was edited by hand.
    assert_eq!(to_csv(&rows), text, "{} is not as written", path.display());
    let table = lod_table_markdown(&rows);
    let doc = fs::read_to_string(docs().join("glyphs.md")).unwrap();
    assert!(
        doc.contains(&table),
        "the LOD table in docs/glyphs.md is not the one of docs/{CSV_NAME}:\n{table}"
    );
}

#[test]
fn paper_cone_normal_is_23_degrees_off_and_not_unit() {
    let (deg, len) = paper_normal_error();
    assert!((deg - 23.2).abs() < 0.05, "{deg}");
    assert!((len - 1.2042).abs() < 1e-3, "{len}");
}
