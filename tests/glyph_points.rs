//! The point rule (`point_below`) on the dense overview of `figures::points`: what it
//! saves and what it costs against every glyph drawn whole, the numbers the chart in
//! docs/glyphs.md shows.

use dunetess::figures::points::{GOAL_SPACINGS, PointRow, measure, point_scene};

fn show(r: &PointRow) {
    eprintln!(
        "spacing {:>4} point_below {}: {} glyphs, {} points, {:.2} triangles a glyph, {:.2}% of {} pixels changed, {:.2}% visible, colour moved {:.2} over {} glyphs",
        r.goal_spacing,
        r.point_below,
        r.glyphs,
        r.points,
        r.triangles_per_glyph(),
        r.changed_percent(),
        r.covered,
        r.visible_percent(),
        r.color_error,
        r.compared
    );
}

#[test]
fn points_cut_the_triangles_and_keep_every_glyph_visible_that_whole_glyphs_lose() {
    let rows = measure(&point_scene()).unwrap();
    assert_eq!(rows.len(), GOAL_SPACINGS.len());
    for (whole, points) in &rows {
        show(whole);
        show(points);
        assert_eq!((whole.points, whole.changed), (0, 0));
        assert_eq!(whole.glyphs, points.glyphs, "the same placement");
        assert!(points.triangles <= whole.triangles);
        assert!(
            points.visible >= whole.visible,
            "a point never hides a glyph"
        );
        if points.points == 0 {
            assert_eq!(points.changed, 0, "no point, no change");
        }
    }
    // The densest view: every glyph a point, two triangles each, every glyph on screen,
    // where the whole drawing leaves a fifth of them without a pixel.
    let (whole, points) = &rows[0];
    assert_eq!(points.points, points.glyphs);
    assert_eq!(points.triangles, 2 * points.glyphs as u64);
    assert_eq!(points.visible, points.glyphs);
    assert!(whole.visible_percent() < 90.0, "{whole:?}");
    // The sparsest: nothing is a point.
    assert_eq!(rows.last().unwrap().1.points, 0);
}
