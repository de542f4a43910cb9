//! Placement properties of the glyph layer (paper section 3.3.1, "Glyph spacing").

use dunetess::field::Field;
use dunetess::glyph::{ColorSource, GlyphParams, SpacingMode, place};
use glam::{Mat4, Vec3, Vec4};

const VIEWPORT: [u32; 2] = [800, 600];

/// A camera straight above `(cx, cy)` at height `h`: the field plane is parallel to the
/// image plane, so its scale on screen is the same everywhere.
fn top_down(cx: f32, cy: f32, h: f32) -> (Mat4, Mat4) {
    let view = Mat4::look_at_rh(Vec3::new(cx, cy, h), Vec3::new(cx, cy, 0.0), Vec3::Y);
    let aspect = VIEWPORT[0] as f32 / VIEWPORT[1] as f32;
    let proj = Mat4::perspective_rh_gl(60f32.to_radians(), aspect, 0.1, 10_000.0);
    (view, proj)
}

fn screen(view: Mat4, proj: Mat4, p: Vec3) -> [f32; 2] {
    let c = proj * view * Vec4::new(p.x, p.y, p.z, 1.0);
    [
        (c.x / c.w * 0.5 + 0.5) * VIEWPORT[0] as f32,
        (c.y / c.w * 0.5 + 0.5) * VIEWPORT[1] as f32,
    ]
}

fn uniform_field() -> Field {
    Field::analytic("uniform", 50, 50, [0.0, 0.0, 100.0, 100.0]).unwrap()
}

#[test]
fn power_of_two_centres_at_one_zoom_are_a_subset_of_the_next() {
    let field = uniform_field();
    let params = GlyphParams {
        spacing_mode: SpacingMode::PowerOfTwo,
        goal_spacing: 30.0,
        ..GlyphParams::default()
    };
    let mut previous: Option<Vec<[u32; 2]>> = None;
    let mut h = 400.0;
    for level in 0..6 {
        let (view, proj) = top_down(37.0, 61.0, h);
        let layer = place(&field, &params, view, proj, VIEWPORT).unwrap();
        assert!(!layer.instances.is_empty(), "zoom {level}");
        let centres: Vec<[u32; 2]> = layer
            .instances
            .iter()
            .map(|g| [g.center.x.to_bits(), g.center.y.to_bits()])
            .collect();
        if let Some(prev) = previous {
            let mut kept = 0;
            for c in &prev {
                let p = Vec3::new(f32::from_bits(c[0]), f32::from_bits(c[1]), 0.0);
                let [sx, sy] = screen(view, proj, p);
                let on_screen = (0.0..VIEWPORT[0] as f32).contains(&sx)
                    && (0.0..VIEWPORT[1] as f32).contains(&sy);
                if on_screen {
                    assert!(centres.contains(c), "zoom {level}: glyph at {p} swam away");
                    kept += 1;
                }
            }
            assert!(kept > 0, "zoom {level}: no common glyph checked");
        }
        previous = Some(centres);
        h *= 0.5;
    }
}

#[test]
fn power_of_two_and_whole_fraction_pick_the_spacing_closest_to_the_goal() {
    let field = uniform_field();
    let (view, proj) = top_down(50.0, 50.0, 150.0);
    let k = {
        let a = screen(view, proj, Vec3::new(0.0, 50.0, 0.0));
        let b = screen(view, proj, Vec3::new(100.0, 50.0, 0.0));
        (b[0] - a[0]) / 100.0
    };
    for (mode, goal) in [
        (SpacingMode::PowerOfTwo, 23.0),
        (SpacingMode::WholeFraction, 23.0),
    ] {
        let params = GlyphParams {
            spacing_mode: mode,
            goal_spacing: goal,
            ..GlyphParams::default()
        };
        let layer = place(&field, &params, view, proj, VIEWPORT).unwrap();
        let n = (100.0 / layer.spacing).round();
        assert_eq!(
            100.0 / n,
            layer.spacing,
            "{mode:?}: whole number of intervals"
        );
        let err = |n: f32| (k * 100.0 / n - goal).abs();
        let candidates: Vec<f32> = match mode {
            SpacingMode::PowerOfTwo => (0..12).map(|e| 2f32.powi(e)).collect(),
            _ => (1..400).map(|n| n as f32).collect(),
        };
        for c in candidates {
            assert!(
                err(n) <= err(c) + 1e-3,
                "{mode:?}: n = {n} but {c} is closer"
            );
        }
    }
}

#[test]
fn default_spacing_on_screen_equals_the_goal_within_a_pixel() {
    let field = uniform_field();
    for (goal, h) in [(40.0, 150.0), (25.0, 90.0), (61.0, 300.0)] {
        let params = GlyphParams {
            goal_spacing: goal,
            ..GlyphParams::default()
        };
        let (view, proj) = top_down(50.0, 50.0, h);
        let layer = place(&field, &params, view, proj, VIEWPORT).unwrap();
        let s = layer.spacing;
        let mid = Vec3::new(0.0, 0.0, 0.0)
            + Vec3::new((50.0 / s).floor() * s, (50.0 / s).floor() * s, 0.0);
        for d in [Vec3::new(s, 0.0, 0.0), Vec3::new(0.0, s, 0.0)] {
            let a = screen(view, proj, mid);
            let b = screen(view, proj, mid + d);
            let px = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt();
            assert!((px - goal).abs() < 1.0, "goal {goal}: {px} px on screen");
        }
        let centres = &layer.instances;
        assert!(
            centres
                .iter()
                .any(|g| g.center.x == mid.x && g.center.y == mid.y)
        );
    }
}

#[test]
fn nodata_and_outside_centres_are_skipped() {
    let field = Field::analytic("dunes", 80, 80, [0.0, 0.0, 100.0, 100.0]).unwrap();
    let params = GlyphParams {
        goal_spacing: 10.0,
        color_source: ColorSource::Channel("correlation".into()),
        ..GlyphParams::default()
    };
    let (view, proj) = top_down(50.0, 50.0, 120.0);
    let layer = place(&field, &params, view, proj, VIEWPORT).unwrap();
    let s = layer.spacing;
    let per_axis = (100.0 / s).floor() as usize + 1;
    assert!(
        layer.instances.len() < per_axis * per_axis,
        "holes must drop glyphs"
    );
    for g in &layer.instances {
        let [dx, dy] = field.sample_displacement(g.center.x, g.center.y);
        assert!(dx.is_finite() && dy.is_finite());
        assert!(g.color_value.is_finite());
        assert!((0.0..=100.0).contains(&g.center.x) && (0.0..=100.0).contains(&g.center.y));
        assert_eq!(g.center.z, 0.0);
    }
    // A hole's centre (0.3, 0.7) of the rectangle has no glyph within its radius.
    assert!(layer.instances.iter().all(|g| {
        let (u, v) = (g.center.x / 100.0 - 0.3, g.center.y / 100.0 - 0.7);
        u * u + v * v >= 0.07 * 0.07
    }));
}

#[test]
fn unknown_colour_channel_is_an_error() {
    let field = uniform_field();
    let params = GlyphParams {
        color_source: ColorSource::Channel("nope".into()),
        ..GlyphParams::default()
    };
    let (view, proj) = top_down(50.0, 50.0, 150.0);
    let err = place(&field, &params, view, proj, VIEWPORT).unwrap_err();
    assert_eq!(
        err.to_string(),
        "colour channel `nope` is not in the field (it has dx, dy)"
    );
    let rect = [0.0, 0.0, 100.0, 100.0];
    let extra = vec![("correlation".to_string(), vec![1.0])];
    let with_extra = Field::new(1, 1, rect, vec![0.0], vec![0.0], extra).unwrap();
    let err = place(&with_extra, &params, view, proj, VIEWPORT).unwrap_err();
    assert_eq!(
        err.to_string(),
        "colour channel `nope` is not in the field (it has dx, dy, correlation)"
    );
}

#[test]
fn field_behind_the_camera_places_nothing() {
    let field = uniform_field();
    let view = Mat4::look_at_rh(
        Vec3::new(50.0, 50.0, 10.0),
        Vec3::new(50.0, 50.0, 20.0),
        Vec3::Y,
    );
    let proj = Mat4::perspective_rh_gl(1.0, 1.0, 0.1, 100.0);
    let layer = place(&field, &GlyphParams::default(), view, proj, VIEWPORT).unwrap();
    assert!(layer.instances.is_empty());
}

#[test]
fn degenerate_fields_place_finite_instances() {
    let (view, proj) = top_down(50.0, 50.0, 150.0);
    for name in ["zero", "huge"] {
        let field = Field::analytic(name, 20, 20, [0.0, 0.0, 100.0, 100.0]).unwrap();
        let params = GlyphParams {
            length_scale: 10.0,
            ..GlyphParams::default()
        };
        let layer = place(&field, &params, view, proj, VIEWPORT).unwrap();
        assert!(!layer.instances.is_empty(), "{name}");
        for g in &layer.instances {
            assert!(
                g.dir_and_scale.is_finite() && g.color_value.is_finite(),
                "{name}: {g:?}"
            );
        }
        let u = layer.uniforms;
        assert!(u.range.min.is_finite() && u.range.max.is_finite());
        // The glyph size moved from the uniforms onto each instance.
        assert!(layer.instances.iter().all(|g| g.size > 0.0), "{name}");
    }
}

/// Each glyph's footprint along its own direction, from the vertex stage twin: from the
/// tail's end to the head's tip, in world units from the centre.
fn footprint(g: &dunetess::glyph::GlyphInstance, u: &dunetess::glyph::GlyphUniforms) -> (f32, f32) {
    let v = dunetess::glyph::vertex::vertex(Vec3::ZERO, g, u, 0);
    (v.length * g.size, g.size)
}

#[test]
fn equal_long_vectors_keep_their_tails_in_their_own_cells_by_default() {
    // Long equal vectors along +x: with a tail longer than half the spacing, each tail
    // would lie over its left neighbour's head and tail.
    let n = 24;
    let rect = [0.0, 0.0, 100.0, 100.0];
    let field = Field::new(n, n, rect, vec![50.0; n * n], vec![0.0; n * n], vec![]).unwrap();
    let (view, proj) = top_down(50.0, 50.0, 120.0);
    for global_scale in [1.0, 0.5, 1.7] {
        let params = GlyphParams {
            spacing_mode: SpacingMode::PowerOfTwo,
            goal_spacing: 30.0,
            global_scale,
            ..GlyphParams::default()
        };
        let layer = place(&field, &params, view, proj, VIEWPORT).unwrap();
        assert!(layer.instances.len() > 50);
        for g in &layer.instances {
            let s = g.size / (global_scale * dunetess::glyph::SIZE_PER_SPACING);
            let (tail, head) = footprint(g, &layer.uniforms);
            assert!(tail > 0.0);
            // The tail ends at the cell's border, half a spacing behind the centre.
            assert!(tail <= 0.5 * s * (1.0 + 1e-6), "tail {tail} of spacing {s}");
            // The right neighbour's tail and this head never overlap: this head's tip,
            // s/4 * global_scale ahead, against the neighbour's tail end at s - tail.
            assert!(head < s - tail, "head {head}, tail {tail}, spacing {s}");
        }
    }
    // A user may set it higher: the tails then reach into the neighbours' cells.
    let params = GlyphParams {
        spacing_mode: SpacingMode::PowerOfTwo,
        goal_spacing: 30.0,
        max_length: Some(8.0),
        ..GlyphParams::default()
    };
    let layer = place(&field, &params, view, proj, VIEWPORT).unwrap();
    let g = &layer.instances[0];
    let (tail, _) = footprint(g, &layer.uniforms);
    assert_eq!(tail, 8.0 * g.size);
    assert!(tail > g.size / dunetess::glyph::SIZE_PER_SPACING);
}
