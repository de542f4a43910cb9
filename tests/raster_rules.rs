//! The rasterizer's rules, checked on hand-made primitives: the fill rule on shared
//! edges, the top-left classification in the y-up frame, lines, points, the 8-bit
//! conversion, and the files a framebuffer writes.

use dunetess::raster::{
    FillRule, Framebuffer, Line, Point, Rect, Triangle, blend_src_over, from_unorm8, to_unorm8,
};

/// A small deterministic generator (no dependency on a random crate's stream).
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> u32 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 33) as u32
    }
    /// A coordinate in [0, n) on a half-pixel grid, so that many pixel centres land
    /// exactly on edges and vertices.
    fn half_grid(&mut self, n: u32) -> f32 {
        (self.next() % (2 * n)) as f32 * 0.5
    }
}

fn coverage(tris: &[[[f32; 2]; 3]], rule: FillRule, size: u32) -> Vec<u32> {
    let mut count = vec![0u32; (size * size) as usize];
    let clip = Rect::new(0, 0, size, size);
    for t in tris {
        if let Some(tri) = Triangle::setup(*t, rule) {
            tri.rasterize(clip, |x, y, _| count[(y * size + x) as usize] += 1);
        }
    }
    count
}

#[test]
fn fill_rule_draws_shared_edge_pixels_exactly_once() {
    // Two triangles sharing a diagonal through pixel centres, and a square split along
    // its other diagonal: the union of each pair is the square, each centre once.
    for rule in [FillRule::TopLeft, FillRule::BottomLeft] {
        let (a, b, c, d) = ([1.5, 1.5], [9.5, 1.5], [9.5, 9.5], [1.5, 9.5]);
        for pair in [
            [[a, b, c], [a, c, d]],
            [[a, b, d], [b, c, d]],
            [[a, c, b], [a, d, c]],
        ] {
            let count = coverage(&pair, rule, 12);
            let single = coverage(&[[a, b, c], [a, c, d]], rule, 12);
            assert!(
                count.iter().all(|&n| n <= 1),
                "{rule:?}: a centre drawn twice"
            );
            assert_eq!(
                count, single,
                "{rule:?}: the split changed the square's coverage"
            );
        }
    }
}

#[test]
fn fill_rule_fans_around_random_points_cover_each_centre_once() {
    // A closed fan around an interior point: a centre inside the fan's polygon belongs
    // to exactly one triangle, including centres on the spokes and on the hub.
    let mut rng = Lcg(7);
    for rule in [FillRule::TopLeft, FillRule::BottomLeft] {
        for _ in 0..200 {
            let size = 24;
            let hub = [rng.half_grid(8) + 8.0, rng.half_grid(8) + 8.0];
            // A rectangle around the hub, its corners on the half-pixel grid.
            let (x0, y0) = (rng.half_grid(4) + 1.0, rng.half_grid(4) + 1.0);
            let (x1, y1) = (rng.half_grid(4) + 18.0, rng.half_grid(4) + 18.0);
            let mut ring = vec![[x0, y0], [x1, y0], [x1, y1], [x0, y1]];
            // Extra ring points on the sides, so spokes take many directions.
            let mx = rng.half_grid(6) + 8.0;
            ring.insert(1, [mx, y0]);
            ring.insert(4, [mx, y1]);
            let tris: Vec<[[f32; 2]; 3]> = (0..ring.len())
                .map(|i| [hub, ring[i], ring[(i + 1) % ring.len()]])
                .collect();
            let count = coverage(&tris, rule, size);
            let whole = coverage(
                &[
                    [[x0, y0], [x1, y0], [x1, y1]],
                    [[x0, y0], [x1, y1], [x0, y1]],
                ],
                rule,
                size,
            );
            assert_eq!(
                count, whole,
                "{rule:?}: fan around {hub:?} differs from its rectangle"
            );
            assert!(count.iter().all(|&n| n <= 1));
        }
    }
}

#[test]
fn top_left_rule_owns_the_top_and_left_edges_with_y_up() {
    // The square [0.5, 4.5]^2 has pixel centres on all four sides. Top-left (y up)
    // keeps the left column (x = 0.5) and the top row (y = 4.5): pixels x 0..4, y 1..5.
    let sq = [
        [[0.5, 0.5], [4.5, 0.5], [4.5, 4.5]],
        [[0.5, 0.5], [4.5, 4.5], [0.5, 4.5]],
    ];
    let covered = |rule| {
        let c = coverage(&sq, rule, 6);
        (0..36u32)
            .filter(|&i| c[i as usize] == 1)
            .map(|i| (i % 6, i / 6))
            .collect::<Vec<_>>()
    };
    let expect = |ys: std::ops::Range<u32>| {
        ys.flat_map(|y| (0..4u32).map(move |x| (x, y)))
            .collect::<Vec<_>>()
    };
    assert_eq!(covered(FillRule::TopLeft), expect(1..5));
    assert_eq!(covered(FillRule::BottomLeft), expect(0..4));
    // The same holds for either winding.
    let cw = [
        [sq[0][0], sq[0][2], sq[0][1]],
        [sq[1][0], sq[1][2], sq[1][1]],
    ];
    assert_eq!(
        coverage(&cw, FillRule::TopLeft, 6),
        coverage(&sq, FillRule::TopLeft, 6)
    );
}

#[test]
fn vertices_snap_to_eight_subpixel_bits() {
    // A shift of less than half a sub-pixel step does not move the snapped edge.
    let base = [[0.0, 0.0], [10.0, 0.0], [0.0, 10.0]];
    let nudged = [
        [0.0, 0.0],
        [10.0 + 1.0 / 1024.0, 0.0],
        [0.0, 10.0 - 1.0 / 1024.0],
    ];
    assert_eq!(
        coverage(&[base], FillRule::TopLeft, 12),
        coverage(&[nudged], FillRule::TopLeft, 12)
    );
    // A triangle thinner than a sub-pixel snaps to zero area and draws nothing.
    assert!(Triangle::setup([[0.0, 0.0], [10.0, 0.001], [20.0, 0.0]], FillRule::TopLeft).is_none());
}

#[test]
fn triangle_weights_interpolate_linearly_and_sum_to_one() {
    let tri = Triangle::setup([[0.0, 0.0], [16.0, 0.0], [0.0, 16.0]], FillRule::TopLeft).unwrap();
    tri.rasterize(Rect::new(0, 0, 16, 16), |x, y, w| {
        assert!((w[0] + w[1] + w[2] - 1.0).abs() < 1e-6);
        assert!((w[1] - (x as f32 + 0.5) / 16.0).abs() < 1e-6);
        assert!((w[2] - (y as f32 + 0.5) / 16.0).abs() < 1e-6);
    });
}

#[test]
fn tiles_see_the_same_fragments_as_the_whole_screen() {
    let mut rng = Lcg(11);
    for _ in 0..100 {
        let t = [0, 1, 2].map(|_| [rng.half_grid(40) - 4.0, rng.half_grid(40) - 4.0]);
        let Some(tri) = Triangle::setup(t, FillRule::TopLeft) else {
            continue;
        };
        let mut whole = Vec::new();
        tri.rasterize(Rect::new(0, 0, 32, 32), |x, y, w| {
            whole.push((x, y, w.map(f32::to_bits)))
        });
        let mut tiled = Vec::new();
        for ty in 0..4 {
            for tx in 0..4 {
                tri.rasterize(
                    Rect::new(tx * 8, ty * 8, tx * 8 + 8, ty * 8 + 8),
                    |x, y, w| tiled.push((x, y, w.map(f32::to_bits))),
                );
            }
        }
        whole.sort_by_key(|p| (p.1, p.0));
        tiled.sort_by_key(|p| (p.1, p.0));
        assert_eq!(whole, tiled);
    }
}

fn line_pixels(p0: [f32; 2], p1: [f32; 2]) -> Vec<(u32, u32)> {
    let mut out = Vec::new();
    Line::setup(p0, p1)
        .unwrap()
        .rasterize(Rect::new(0, 0, 64, 64), |x, y, _| out.push((x, y)));
    out
}

#[test]
fn line_covers_one_pixel_per_major_column_end_excluded() {
    let px = line_pixels([2.5, 3.5], [12.5, 8.5]);
    assert_eq!(px.len(), 10, "columns 2..12, the end column excluded");
    assert_eq!(px.first(), Some(&(2, 3)));
    for (k, &(x, _)) in px.iter().enumerate() {
        assert_eq!(x, 2 + k as u32);
    }
    // y-major, travelling down.
    let px = line_pixels([5.5, 20.5], [7.5, 10.5]);
    assert_eq!(px.len(), 10);
    assert_eq!(px.first(), Some(&(5, 20)));
    assert!(px.windows(2).all(|w| w[1].1 + 1 == w[0].1));
}

#[test]
fn line_strip_of_one_major_axis_draws_each_joint_once() {
    // Segments that share a major axis and a direction meet in one column, drawn by the
    // segment that starts there. (Where the major axis changes GL's rule, like this one,
    // may draw a corner pixel twice.)
    let pts = [
        [3.3, 4.1],
        [20.7, 9.9],
        [40.2, 12.6],
        [60.9, 5.4],
        [62.0, 5.0],
    ];
    let mut all: Vec<(u32, u32)> = pts
        .windows(2)
        .flat_map(|w| line_pixels(w[0], w[1]))
        .collect();
    let n = all.len();
    all.sort();
    all.dedup();
    assert_eq!(all.len(), n);
}

#[test]
fn point_covers_the_centres_inside_its_square() {
    let pixels = |c, s| {
        let r = Point::setup(c, s).unwrap().bounds();
        (r.x0, r.y0, r.x1, r.y1)
    };
    assert_eq!(pixels([10.5, 10.5], 1.0), (10, 10, 11, 11));
    assert_eq!(pixels([10.5, 10.5], 3.0), (9, 9, 12, 12));
    // Even sizes centred on a pixel corner: centres 9.5 and 10.5 in each direction.
    assert_eq!(pixels([10.0, 10.0], 2.0), (9, 9, 11, 11));
    // Sizes below 1 are raised to 1 (GL's smallest aliased point).
    assert_eq!(pixels([10.5, 10.5], 0.25), (10, 10, 11, 11));
}

#[test]
fn unorm8_conversion_rounds_half_up_and_clamps() {
    assert_eq!(to_unorm8(0.0), 0);
    assert_eq!(to_unorm8(1.0), 255);
    assert_eq!(to_unorm8(0.5), 128); // 127.5 + 0.5
    assert_eq!(to_unorm8(-3.0), 0);
    assert_eq!(to_unorm8(7.0), 255);
    assert_eq!(to_unorm8(f32::NAN), 0);
    for c in 0..=255u8 {
        assert_eq!(to_unorm8(from_unorm8(c)), c);
    }
}

#[test]
fn src_over_blending_matches_the_blend_equation() {
    let out = blend_src_over([1.0, 0.0, 0.0, 0.25], [0, 0, 255, 255]);
    // r = 1 * 0.25 = 0.25 -> 64; b = 1 * 0.75 -> 191; a = 0.25 * 0.25 + 1 * 0.75.
    assert_eq!(out, [64, 0, 191, to_unorm8(0.25 * 0.25 + 0.75)]);
}

#[test]
fn framebuffer_files_are_written_top_row_first() {
    let dir = std::env::temp_dir().join(format!("dunetess-raster-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut fb = Framebuffer::new(3, 2, [0, 0, 0, 255]).unwrap();
    let bottom_left = fb.index(0, 0);
    fb.color_mut()[bottom_left] = [255, 0, 0, 255];
    fb.depth_mut()[bottom_left] = 0.25;
    let png = dir.join("c.png");
    fb.write_png(&png).unwrap();
    let img = image::open(&png).unwrap().to_rgba8();
    assert_eq!(
        img.get_pixel(0, 1).0,
        [255, 0, 0, 255],
        "bottom-left is in the last row"
    );
    assert_eq!(img.get_pixel(0, 0).0, [0, 0, 0, 255]);
    assert_eq!(img.as_raw(), &fb.to_rgba8_top_down());

    let exr_path = dir.join("d.exr");
    fb.write_depth_exr(&exr_path).unwrap();
    use exr::prelude::*;
    let image = read()
        .no_deep_data()
        .largest_resolution_level()
        .all_channels()
        .first_valid_layer()
        .all_attributes()
        .from_file(&exr_path)
        .unwrap();
    let layer = &image.layer_data;
    assert_eq!(layer.channel_data.list.len(), 1);
    assert_eq!(layer.channel_data.list[0].name, Text::from("Z"));
    let FlatSamples::F32(z) = &layer.channel_data.list[0].sample_data else {
        panic!("not f32")
    };
    assert_eq!(z, &fb.depth_top_down());
    assert_eq!(z[3], 0.25);
    assert!(!dir.join(".c.png.tmp").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn writing_into_a_missing_directory_names_the_file() {
    let fb = Framebuffer::new(2, 2, [0; 4]).unwrap();
    let path = std::path::Path::new("/nonexistent-dunetess-dir/out.png");
    let err = fb.write_png(path).unwrap_err().to_string();
    assert!(err.contains("/nonexistent-dunetess-dir/out.png"), "{err}");
}

/// At a pixel boundary the default rule sends a line's pixel up (or right), the
/// pipeline's lower-left rule down (or left); elsewhere the two agree.
#[test]
fn line_ties_go_up_by_default_and_lower_left_in_the_pipeline() {
    use dunetess::raster::LineTies;
    let pixels = |p0: [f32; 2], p1: [f32; 2], ties| {
        let mut v = Vec::new();
        Line::setup_with(p0, p1, ties)
            .unwrap()
            .rasterize(Rect::new(0, 0, 64, 64), |x, y, _| v.push((x, y)));
        v
    };
    // Horizontal on the boundary between rows 9 and 10, vertical between columns 4 and 5.
    let (h0, h1, v0, v1) = ([2.5, 10.0], [8.5, 10.0], [5.0, 3.5], [5.0, 9.5]);
    assert!(pixels(h0, h1, LineTies::Up).iter().all(|p| p.1 == 10));
    assert!(pixels(h0, h1, LineTies::LowerLeft).iter().all(|p| p.1 == 9));
    assert!(pixels(v0, v1, LineTies::Up).iter().all(|p| p.0 == 5));
    assert!(pixels(v0, v1, LineTies::LowerLeft).iter().all(|p| p.0 == 4));
    // Reversed, the same rows and columns.
    assert!(pixels(h1, h0, LineTies::LowerLeft).iter().all(|p| p.1 == 9));
    assert!(pixels(v1, v0, LineTies::LowerLeft).iter().all(|p| p.0 == 4));
    // Off the boundaries both rules give the same pixels.
    let (a, b) = ([1.3, 2.7], [40.2, 17.9]);
    assert_eq!(
        pixels(a, b, LineTies::Up),
        pixels(a, b, LineTies::LowerLeft)
    );
    assert_eq!(
        pixels(b, a, LineTies::Up),
        pixels(b, a, LineTies::LowerLeft)
    );
}
