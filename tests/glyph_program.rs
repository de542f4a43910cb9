//! The glyph program's stage twins on the CPU: degenerate vectors, the rotation, the cone
//! normal, Cantlay's levels and culling (paper section 3.3.2).

use dunetess::color::{ColorMap, Range};
use dunetess::glyph::GlyphPatch;
use dunetess::glyph::evaluate::{CONE_NORMAL, bilinear, evaluate, surface};
use dunetess::glyph::geometry::{CUBE, PATCHES_PER_GLYPH};
use dunetess::glyph::transform::to_world;
use dunetess::glyph::vertex::vertex;
use dunetess::glyph::{GlyphInstance, GlyphUniforms, GlyphVertex, control::control};
use dunetess::pipeline::PatchControl;
use glam::{Mat4, Vec2, Vec3};

fn uniforms(eye: Vec3, target: Vec3) -> GlyphUniforms {
    GlyphUniforms {
        view: Mat4::look_at_rh(eye, target, Vec3::Y),
        proj: Mat4::perspective_rh_gl(50f32.to_radians(), 1.0, 0.1, 1000.0),
        viewport: [512.0, 512.0],
        lod_factor: 4.0,
        point_below: 0.0,
        max_length: 8.0,
        range: Range { min: 0.0, max: 2.0 },
        color_map: ColorMap::Viridis,
        uncertainty: None,
    }
}

fn above() -> GlyphUniforms {
    uniforms(Vec3::new(0.0, -12.0, 20.0), Vec3::ZERO)
}

fn instance(d: Vec2) -> GlyphInstance {
    instance3(d.extend(0.0))
}

fn instance3(d: Vec3) -> GlyphInstance {
    GlyphInstance {
        center: Vec3::ZERO,
        dir_and_scale: d,
        color_value: 1.0,
        certainty_value: 1.0,
        size: 1.0,
    }
}

fn patch_vertices(g: &GlyphInstance, u: &GlyphUniforms, patch: usize) -> Vec<GlyphVertex> {
    (0..4)
        .map(|k| vertex(Vec3::from(CUBE[patch * 4 + k]), g, u, 0))
        .collect()
}

fn controls(g: &GlyphInstance, u: &GlyphUniforms) -> Vec<PatchControl<GlyphPatch>> {
    (0..PATCHES_PER_GLYPH as usize)
        .map(|p| control(&patch_vertices(g, u, p), p as u32, u))
        .collect()
}

/// Every position and varying the evaluation stage gives on a 9x9 grid of each live
/// patch.
fn evaluate_all(g: &GlyphInstance, u: &GlyphUniforms) -> Vec<[f32; 12]> {
    let mut out = Vec::new();
    for (p, c) in controls(g, u).iter().enumerate() {
        if c.outer[0] <= 0.0 {
            continue;
        }
        let vs = patch_vertices(g, u, p);
        for i in 0..=8 {
            for j in 0..=8 {
                let tc = [i as f32 / 8.0, j as f32 / 8.0, 0.0];
                let (pos, var) = evaluate(&vs, &c.patch, tc, u);
                let mut row = [0.0; 12];
                row[..4].copy_from_slice(&pos.to_array());
                row[4..].copy_from_slice(&var.0[..8]);
                out.push(row);
            }
        }
    }
    out
}

#[test]
fn vertex_stage_maps_axis_directions_exactly() {
    let u = above();
    for (d, want) in [
        (Vec2::new(3.0, 0.0), Vec2::X),
        (Vec2::new(0.0, 0.25), Vec2::Y),
        (Vec2::new(-7.0, 0.0), -Vec2::X),
        (Vec2::new(0.0, -1e30), -Vec2::Y),
    ] {
        let v = vertex(Vec3::ZERO, &instance(d), &u, 0);
        assert_eq!(v.dir, want, "{d}");
    }
    let v = vertex(Vec3::ZERO, &instance(Vec2::new(3.0, 4.0)), &u, 4);
    assert_eq!(v.length, 5.0);
    assert_eq!(v.id, 5.0);
    assert_eq!(v.color_t, 0.5);
}

#[test]
fn zero_vector_draws_the_head_only_and_stays_finite() {
    let u = above();
    let g = instance(Vec2::ZERO);
    let v = vertex(Vec3::ZERO, &g, &u, 0);
    assert_eq!((v.dir, v.length), (Vec2::Y, 0.0));
    let c = controls(&g, &u);
    assert!(c[..5].iter().all(|c| c.outer[1] >= 1.0), "head drawn");
    assert!(c[5..].iter().all(|c| c.outer == [0.0; 4]), "tail culled");
    assert!(evaluate_all(&g, &u).iter().flatten().all(|x| x.is_finite()));
}

#[test]
fn huge_vectors_clamp_their_length_and_stay_finite() {
    let u = above();
    for d in [
        Vec2::new(3e38, -1e38),
        Vec2::new(f32::MAX, 0.0),
        Vec2::new(f32::MAX, f32::MAX),
        Vec2::new(-f32::MAX / 2.0, 1e-30),
    ] {
        let g = instance(d);
        let v = vertex(Vec3::ZERO, &g, &u, 0);
        assert_eq!(v.length, u.max_length, "{d}");
        assert!((v.dir.length() - 1.0).abs() < 1e-6, "{d}");
        assert!(
            evaluate_all(&g, &u).iter().flatten().all(|x| x.is_finite()),
            "{d}"
        );
    }
}

#[test]
fn nan_vector_degenerates_like_zero_if_it_ever_gets_past_placement() {
    let u = above();
    let g = instance(Vec2::new(f32::NAN, 1.0));
    let v = vertex(Vec3::ZERO, &g, &u, 0);
    assert!(v.dir.is_finite() && v.length.is_finite());
}

#[test]
fn cone_normal_is_unit_and_perpendicular_to_the_cone() {
    assert!((2.0 * CONE_NORMAL * CONE_NORMAL - 1.0).abs() < 1e-6);
    for patch in 1..5 {
        let c: [Vec3; 4] = std::array::from_fn(|k| Vec3::from(CUBE[patch * 4 + k]));
        for &(u, v) in &[(0.1f32, 0.2f32), (0.5, 0.5), (0.9, 0.7), (0.33, 0.05)] {
            let at = |u: f32, v: f32| surface(bilinear(c, u, v), u, v, false, true);
            let (p, n) = at(u, v);
            assert!((n.length() - 1.0).abs() < 1e-6, "|n| = {}", n.length());
            let h = 1e-3;
            let tu = at(u + h, v).0 - at(u - h, v).0;
            let tv = at(u, v + h).0 - at(u, v - h).0;
            for t in [tu, tv] {
                let cos = n.dot(t) / t.length();
                assert!(
                    cos.abs() < 1e-3,
                    "patch {patch} at ({u}, {v}): n.t = {cos}, p = {p}"
                );
            }
            // Outward: the normal points away from the axis and up towards the tip.
            assert!(n.y > 0.0 && n.x * p.x + n.z * p.z >= 0.0);
        }
    }
}

#[test]
fn cylinder_and_cap_normals_are_radial_and_axial() {
    let c: [Vec3; 4] = std::array::from_fn(|k| Vec3::from(CUBE[6 * 4 + k]));
    let (p, n) = surface(bilinear(c, 0.3, 0.6), 0.3, 0.6, false, false);
    assert!((n.length() - 1.0).abs() < 1e-6 && n.y == 0.0);
    assert!((Vec2::new(p.x, p.z).length() - 1.0).abs() < 1e-6);
    let c: [Vec3; 4] = std::array::from_fn(|k| Vec3::from(CUBE[k]));
    let (p, n) = surface(bilinear(c, 0.5, 0.5), 0.5, 0.5, true, true);
    assert_eq!((p, n), (Vec3::ZERO, Vec3::new(0.0, -1.0, 0.0)));
    let (p, _) = surface(bilinear(c, 1.0, 0.25), 1.0, 0.25, true, true);
    assert!(
        (Vec2::new(p.x, p.z).length() - 1.0).abs() < 1e-6,
        "cap rim on the circle"
    );
}

#[test]
fn cantlay_levels_grow_as_the_glyph_gets_closer() {
    let g = instance(Vec2::new(1.0, 2.0));
    let mut last = 0.0f32;
    for dist in [160.0, 80.0, 40.0, 20.0, 10.0] {
        let u = uniforms(Vec3::new(0.0, -0.6 * dist, 0.8 * dist), Vec3::ZERO);
        let c = controls(&g, &u);
        let total: f32 = c.iter().flat_map(|c| c.outer).sum();
        assert!(total > last, "{dist}: {total} after {last}");
        assert!(
            c[1..5]
                .iter()
                .all(|c| c.outer[0] == 1.0 && c.outer[2] == 1.0 && c.inner[1] == 1.0),
            "sides are not subdivided along the height"
        );
        last = total;
    }
}

#[test]
fn patches_outside_the_frustum_get_level_zero() {
    let g = GlyphInstance {
        center: Vec3::new(500.0, 0.0, 0.0),
        ..instance(Vec2::new(1.0, 0.0))
    };
    let u = above();
    assert!(
        controls(&g, &u)
            .iter()
            .all(|c| c.outer == [0.0; 4] && c.inner == [0.0; 2])
    );
    let behind = GlyphInstance {
        center: Vec3::new(0.0, -40.0, 40.0),
        ..g
    };
    assert!(controls(&behind, &u).iter().all(|c| c.outer == [0.0; 4]));
    // A glyph straddling the left edge of the view keeps its patches.
    let u = above();
    let edge = GlyphInstance {
        center: Vec3::new(-8.9, 0.0, 0.0),
        ..g
    };
    assert!(controls(&edge, &u).iter().any(|c| c.outer[1] > 0.0));
}

#[test]
fn shared_edges_get_the_same_level_from_both_patches() {
    let g = instance(Vec2::new(0.3, 0.9));
    let u = uniforms(Vec3::new(3.0, -5.0, 4.0), Vec3::ZERO);
    let c = controls(&g, &u);
    // Head cap edges v=0, u=1, v=1, u=0 meet the bottoms of sides -z, +x, +z, -x.
    assert_eq!(c[0].outer[1], c[2].outer[1]);
    assert_eq!(c[0].outer[2], c[1].outer[1]);
    assert_eq!(c[0].outer[3], c[4].outer[1]);
    assert_eq!(c[0].outer[0], c[3].outer[1]);
    assert_eq!(c[5].outer[1], c[7].outer[1]);
    assert_eq!(c[5].outer[2], c[6].outer[1]);
}

#[test]
fn a_tilted_glyph_points_along_its_three_components() {
    let u = above();
    for d in [
        Vec3::new(1.0, 0.0, 1.0),
        Vec3::new(-0.5, 2.0, -1.5),
        Vec3::new(0.0, 0.0, 3.0),
        Vec3::new(0.0, 0.0, -0.25),
    ] {
        let g = instance3(d);
        let v = vertex(Vec3::ZERO, &g, &u, 0);
        assert!((v.length - d.length()).abs() < 1e-6, "{d}: {}", v.length);
        let tip = to_world(Vec3::Y, true, v.length, 1.0, v.dir, v.tilt, Vec3::ZERO);
        assert!((tip - d.normalize()).length() < 1e-6, "{d}: tip {tip}");
        let end = to_world(-Vec3::Y, false, v.length, 1.0, v.dir, v.tilt, Vec3::ZERO);
        assert!((end + d).length() < 1e-5, "{d}: tail end {end}");
        // The glyph's width stays a head's width across: local x stays horizontal.
        let side = to_world(Vec3::X, true, v.length, 1.0, v.dir, v.tilt, Vec3::ZERO);
        assert!(
            side.z == 0.0 && (side.length() - 1.0).abs() < 1e-6,
            "{d}: {side}"
        );
    }
}

#[test]
fn a_flat_vector_gives_exactly_the_planar_direction_and_no_tilt() {
    let u = above();
    for d in [
        Vec2::new(0.3, 0.9),
        Vec2::new(-3e30, 1e30),
        Vec2::new(0.0, -2.0),
    ] {
        let v = vertex(Vec3::ZERO, &instance(d), &u, 0);
        assert_eq!(v.tilt, Vec2::new(1.0, 0.0), "{d}");
        let m = d.x.abs().max(d.y.abs());
        let (ex, ey) = (d.x / m, d.y / m);
        let n = (ex * ex + ey * ey).sqrt();
        assert_eq!(v.dir, Vec2::new(ex / n, ey / n), "{d}");
    }
}

#[test]
fn raised_and_tilted_glyphs_are_culled_by_where_they_are_not_by_the_plane() {
    let u = above();
    // Standing high above the view: every patch culled.
    let high = GlyphInstance {
        center: Vec3::new(0.0, 0.0, 60.0),
        ..instance(Vec2::new(1.0, 0.0))
    };
    assert!(controls(&high, &u).iter().all(|c| c.outer == [0.0; 4]));
    // Outside the view's left edge but pointing back into it: the tail side reaching
    // into the view keeps its patches.
    let reaching = GlyphInstance {
        center: Vec3::new(-13.0, 0.0, 0.0),
        ..instance3(Vec3::new(-6.0, 0.0, 3.0))
    };
    let c = controls(&reaching, &u);
    assert!(c[5..].iter().any(|c| c.outer[1] > 0.0), "{c:?}");
    assert!(
        c[..5].iter().all(|c| c.outer == [0.0; 4]),
        "the head stays out"
    );
    let flat_away = GlyphInstance {
        center: Vec3::new(-13.0, 0.0, 0.0),
        ..instance3(Vec3::new(3.0, 0.0, 0.0))
    };
    assert!(controls(&flat_away, &u).iter().all(|c| c.outer == [0.0; 4]));
}

/// [`above`] with glyphs shorter on screen than `px` drawn as points.
fn with_points(px: f32) -> GlyphUniforms {
    GlyphUniforms {
        point_below: px,
        ..above()
    }
}

/// The window position of a clip-space vertex.
fn window(clip: glam::Vec4, u: &GlyphUniforms) -> Vec2 {
    Vec2::new(
        (clip.x / clip.w + 1.0) * 0.5 * u.viewport[0],
        (clip.y / clip.w + 1.0) * 0.5 * u.viewport[1],
    )
}

#[test]
fn a_glyph_shorter_than_point_below_is_one_diamond_of_at_least_a_pixel() {
    use dunetess::glyph::control::{ends, screen_px};
    let d = Vec2::new(1.0, 2.0);
    for size in [0.004f32, 0.02, 0.035] {
        let g = GlyphInstance {
            size,
            ..instance(d)
        };
        let u = with_points(3.0);
        let v = vertex(Vec3::ZERO, &g, &u, 0);
        let (tail, tip) = ends(&v);
        let length_px = screen_px(tail, tip, &u).unwrap();
        assert!(length_px < 3.0, "size {size}: {length_px} px");
        let c = controls(&g, &u);
        assert_eq!((c[0].outer, c[0].inner), ([1.0; 4], [1.0; 2]), "the point");
        assert!(
            c[1..].iter().all(|c| c.outer == [0.0; 4]),
            "the rest culled"
        );
        // The corners, (u, v) = (0, 0), (1, 0), (1, 1), (0, 1): below, right of, above
        // and left of the midpoint, each at the half-diagonal.
        let vs = patch_vertices(&g, &u, 0);
        let corner = |s: f32, t: f32| {
            let (clip, var) = evaluate(&vs, &c[0].patch, [s, t, 0.0], &u);
            // The normal of the tail's upper side: world +z for a flat glyph.
            let up = u.view.transform_vector3(Vec3::Z);
            let n = Vec3::from_slice(&var.0[3..6]);
            assert!((n - up).length() < 1e-6, "normal {n}, want {up}");
            window(clip, &u)
        };
        let [b, r, a, l] = [
            corner(0.0, 0.0),
            corner(1.0, 0.0),
            corner(1.0, 1.0),
            corner(0.0, 1.0),
        ];
        let want = (0.4 * length_px).max(1.0);
        for (span, name) in [(a.y - b.y, "vertical"), (r.x - l.x, "horizontal")] {
            assert!(
                (span - 2.0 * want).abs() < 1e-3,
                "size {size}: {name} diagonal {span} px, want {}",
                2.0 * want
            );
        }
        assert!(
            (a.x - b.x).abs() < 1e-3 && (r.y - l.y).abs() < 1e-3,
            "a diamond"
        );
        // Counter-clockwise on screen: front-facing under the layer's back-face culling.
        assert!((r - b).perp_dot(a - b) > 0.0);
        // With the rule off the same glyph keeps all ten patches.
        let whole = controls(&g, &with_points(0.0));
        assert!(
            whole.iter().all(|c| c.outer[1] >= 1.0),
            "size {size}: whole"
        );
    }
    // A glyph longer than the limit is drawn whole.
    let g = GlyphInstance {
        size: 0.2,
        ..instance(d)
    };
    assert!(
        controls(&g, &with_points(3.0))
            .iter()
            .all(|c| c.outer[1] >= 1.0)
    );
}

#[test]
fn a_diamond_of_half_diagonal_one_pixel_covers_a_pixel_wherever_it_lies() {
    use dunetess::raster::Rect;
    use dunetess::raster::triangle::{FillRule, Triangle};
    // Every point of the plane is within 1 (the sum of the axis distances) of a pixel
    // centre, so the diamond always holds one; on its boundary the fill rule decides,
    // which the half-pixel offsets and the sub-pixel grid's steps exercise.
    let clip = Rect {
        x0: 0,
        y0: 0,
        x1: 64,
        y1: 64,
    };
    let mut offsets: Vec<f32> = (0..=64).map(|k| k as f32 / 64.0).collect();
    offsets.extend((0..97).map(|k| (k as f32 * 0.618_034).fract()));
    for rule in [FillRule::TopLeft, FillRule::BottomLeft] {
        for &fx in &offsets {
            for &fy in &offsets {
                let (x, y) = (20.0 + fx, 30.0 + fy);
                let [b, r, a, l] = [[x, y - 1.0], [x + 1.0, y], [x, y + 1.0], [x - 1.0, y]];
                // Either diagonal may split the quad.
                for tris in [[[b, r, a], [b, a, l]], [[b, r, l], [r, a, l]]] {
                    let mut covered = 0;
                    for t in tris {
                        if let Some(t) = Triangle::setup(t, rule) {
                            t.rasterize(clip, |_, _, _| covered += 1);
                        }
                    }
                    assert!(
                        covered >= 1,
                        "{rule:?}: the diamond at ({x}, {y}) covers nothing"
                    );
                }
            }
        }
    }
}
