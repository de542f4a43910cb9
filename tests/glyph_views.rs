//! Glyph placement under random cameras (issue: glyphs under any camera): perspective and
//! orthographic, high and grazing, close, inside the field, with part of the field
//! behind the camera. The spacing on screen must stay near the goal everywhere in each
//! view, power-of-two lattices must nest bit for bit when the view moves, regions of
//! different levels must meet without gaps or crowding, and the number of glyphs must
//! stay bounded by the visible screen area.
//!
//! The local scale is measured here independently of the placement: by central
//! differences of the projection in f64.

use dunetess::field::Field;
use dunetess::glyph::placement::{DENSITY_BOUND, SHOW_FRACTION};
use dunetess::glyph::{GlyphLayer, GlyphParams, SIZE_PER_SPACING, SpacingMode, place};
use dunetess::pipeline::{self, State, Stats};
use dunetess::raster::Framebuffer;
use glam::{DMat4, DVec2, DVec3, DVec4, Mat4, Vec3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

const VIEWPORT: [u32; 2] = [480, 360];
const VIEWS: usize = 240;

/// The documented bounds (docs/glyphs.md): the 5th and 95th percentiles of the on-screen
/// nearest-neighbour distance, in goals, for every mode.
const P5_MIN: f64 = 0.25;
const P95_MAX: f64 = 2.0;
/// Views with fewer glyphs on screen are not held to the percentiles one by one.
const MIN_GLYPHS_MEASURED: usize = 50;
/// The count test's floor on the visible area, in goal squares: a view that sees a sliver
/// of the field still places the few glyphs around it.
const MIN_AREA_GOALS: f64 = 4.0;

#[derive(Clone, Copy, Debug)]
struct View {
    kind: &'static str,
    view: Mat4,
    proj: Mat4,
}

struct Projector {
    m: DMat4,
}

impl Projector {
    fn new(v: &View) -> Projector {
        Projector {
            m: v.proj.as_dmat4() * v.view.as_dmat4(),
        }
    }

    /// Window position of (x, y, 0), if in front of the camera.
    fn screen(&self, x: f64, y: f64) -> Option<DVec2> {
        let c = self.m * DVec4::new(x, y, 0.0, 1.0);
        if c.w.is_nan() || c.w <= 0.0 {
            return None;
        }
        Some(DVec2::new(
            (c.x / c.w * 0.5 + 0.5) * f64::from(VIEWPORT[0]),
            (c.y / c.w * 0.5 + 0.5) * f64::from(VIEWPORT[1]),
        ))
    }

    fn on_screen(&self, x: f64, y: f64, inset: f64) -> bool {
        let c = self.m * DVec4::new(x, y, 0.0, 1.0);
        if !(c.w > 0.0 && c.z >= -c.w && c.z <= c.w) {
            return false;
        }
        self.screen(x, y).is_some_and(|p| {
            p.x >= inset
                && p.y >= inset
                && p.x <= f64::from(VIEWPORT[0]) - inset
                && p.y <= f64::from(VIEWPORT[1]) - inset
        })
    }

    /// The local scale by central differences: singular values of the plane-to-pixel
    /// map, `s2 * sqrt(min(s1 / s2, 4))`.
    fn scale(&self, x: f64, y: f64) -> Option<f64> {
        let h = 1e-4 * (x.abs() + y.abs() + 1.0);
        let d = |dx: f64, dy: f64| -> Option<DVec2> {
            Some((self.screen(x + dx, y + dy)? - self.screen(x - dx, y - dy)?) / (2.0 * h))
        };
        let (a, b) = (d(h, 0.0)?, d(0.0, h)?);
        let sum = a.length_squared() + b.length_squared();
        let det = (a.x * b.y - a.y * b.x).abs();
        let p = (sum + 2.0 * det).sqrt();
        let q = (sum - 2.0 * det).max(0.0).sqrt();
        let (s1, s2) = ((p + q) / 2.0, (p - q) / 2.0);
        (s2 > 0.0).then(|| s2 * (s1 / s2).min(4.0).sqrt())
    }

    /// The world point seen at pixel (px, py) on the plane z = 0, between near and far.
    fn unproject(&self, px: f64, py: f64) -> Option<DVec2> {
        let inv = self.m.inverse();
        let nx = px / f64::from(VIEWPORT[0]) * 2.0 - 1.0;
        let ny = py / f64::from(VIEWPORT[1]) * 2.0 - 1.0;
        let a = inv * DVec4::new(nx, ny, -1.0, 1.0);
        let b = inv * DVec4::new(nx, ny, 1.0, 1.0);
        let (a, b) = (a.truncate() / a.w, b.truncate() / b.w);
        let t = a.z / (a.z - b.z);
        (t.is_finite() && (0.0..=1.0).contains(&t)).then(|| {
            let p = a + (b - a) * t;
            DVec2::new(p.x, p.y)
        })
    }
}

fn look(eye: DVec3, yaw: f64, pitch: f64) -> Mat4 {
    let dir = DVec3::new(
        yaw.cos() * pitch.cos(),
        yaw.sin() * pitch.cos(),
        pitch.sin(),
    );
    let e = eye.as_vec3();
    Mat4::look_at_rh(e, e + dir.as_vec3(), Vec3::Z)
}

/// One random view of the field `[0, w] x [0, h]`, of the kind `k % 6`.
fn random_view(rng: &mut ChaCha8Rng, k: usize, w: f64, h: f64) -> View {
    let aspect = f64::from(VIEWPORT[0]) / f64::from(VIEWPORT[1]);
    let inside =
        |rng: &mut ChaCha8Rng| DVec2::new(rng.random::<f64>() * w, rng.random::<f64>() * h);
    let size = w.max(h);
    let fov = rng.random_range(30f64..80.0).to_radians();
    let yaw = rng.random_range(0.0..std::f64::consts::TAU);
    let persp = |height: f64| {
        Mat4::perspective_rh_gl(
            fov as f32,
            aspect as f32,
            (height * 0.05) as f32,
            (size * 50.0) as f32,
        )
    };
    match k % 6 {
        0 => {
            // High above, tilted up to 60 degrees off vertical.
            let p = inside(rng);
            let height = rng.random_range(0.05..2.0) * size;
            let pitch = -rng.random_range(30f64..90.0).to_radians();
            View {
                kind: "above",
                view: look(p.extend(height), yaw, pitch),
                proj: persp(height),
            }
        }
        1 => {
            // Grazing: low, looking near the horizon, from inside or outside the field.
            let p = DVec2::new(
                rng.random_range(-0.3..1.3) * w,
                rng.random_range(-0.3..1.3) * h,
            );
            let height = rng.random_range(0.002..0.05) * size;
            let pitch = -rng.random_range(0f64..12.0).to_radians();
            View {
                kind: "grazing",
                view: look(p.extend(height), yaw, pitch),
                proj: persp(height),
            }
        }
        2 => {
            // Close above the field.
            let p = inside(rng);
            let height = rng.random_range(0.001..0.02) * size;
            let pitch = -rng.random_range(20f64..90.0).to_radians();
            View {
                kind: "close",
                view: look(p.extend(height), yaw, pitch),
                proj: persp(height),
            }
        }
        3 => {
            // Inside the field, low, looking anywhere down to level.
            let p = inside(rng);
            let height = rng.random_range(0.005..0.1) * size;
            let pitch = -rng.random_range(0f64..45.0).to_radians();
            View {
                kind: "inside",
                view: look(p.extend(height), yaw, pitch),
                proj: persp(height),
            }
        }
        4 => {
            // Looking up or level from over the field: much of it is behind the camera.
            let p = inside(rng);
            let height = rng.random_range(0.01..0.2) * size;
            let pitch = rng.random_range(-25f64..10.0).to_radians();
            View {
                kind: "behind",
                view: look(p.extend(height), yaw, pitch),
                proj: persp(height),
            }
        }
        _ => {
            // Orthographic, from any elevation.
            let p = inside(rng);
            let elevation = rng.random_range(10f64..90.0).to_radians();
            let dist = size * 2.0;
            let eye = p.extend(0.0)
                + DVec3::new(
                    -yaw.cos() * elevation.cos(),
                    -yaw.sin() * elevation.cos(),
                    elevation.sin(),
                ) * dist;
            let half = rng.random_range(0.01..1.0) * size;
            let up = if elevation > 1.5 { Vec3::Y } else { Vec3::Z };
            View {
                kind: "ortho",
                view: Mat4::look_at_rh(eye.as_vec3(), p.extend(0.0).as_vec3(), up),
                proj: Mat4::orthographic_rh_gl(
                    (-half * aspect) as f32,
                    (half * aspect) as f32,
                    -half as f32,
                    half as f32,
                    0.0,
                    (dist * 3.0) as f32,
                ),
            }
        }
    }
}

struct Case {
    field: Field,
    w: f64,
    h: f64,
    goal: f64,
    view: View,
}

fn cases() -> Vec<Case> {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    (0..VIEWS)
        .map(|k| {
            let w = rng.random_range(50.0..4000.0f64).round();
            let h = (w * rng.random_range(0.5..2.0)).round();
            let field = Field::analytic("uniform", 8, 8, [0.0, 0.0, w as f32, h as f32]).unwrap();
            let goal = rng.random_range(16.0..48.0f64).round();
            let view = random_view(&mut rng, k, w, h);
            Case {
                field,
                w,
                h,
                goal,
                view,
            }
        })
        .collect()
}

fn params(mode: SpacingMode, goal: f64) -> GlyphParams {
    GlyphParams {
        spacing_mode: mode,
        goal_spacing: goal as f32,
        ..GlyphParams::default()
    }
}

/// Every placed glyph's window position (None behind the camera).
fn positions(pr: &Projector, l: &GlyphLayer) -> Vec<Option<DVec2>> {
    l.instances
        .iter()
        .map(|g| pr.screen(f64::from(g.center.x), f64::from(g.center.y)))
        .collect()
}

/// The on-screen nearest-neighbour distance of every glyph whose centre is on screen,
/// searched among all placed glyphs (so that the image border does not lengthen it),
/// capped at 8 goals.
fn nearest_neighbours(pr: &Projector, l: &GlyphLayer, goal: f64) -> Vec<f64> {
    let pos = positions(pr, l);
    let cell = goal;
    let key = |p: DVec2| ((p.x / cell).floor() as i64, (p.y / cell).floor() as i64);
    let mut grid: std::collections::HashMap<(i64, i64), Vec<usize>> = Default::default();
    for (n, p) in pos.iter().enumerate() {
        if let Some(p) = p
            && p.x.abs() < 1e7
            && p.y.abs() < 1e7
        {
            grid.entry(key(*p)).or_default().push(n);
        }
    }
    let mut out = Vec::new();
    for (n, g) in l.instances.iter().enumerate() {
        if !pr.on_screen(f64::from(g.center.x), f64::from(g.center.y), 0.0) {
            continue;
        }
        let p = pos[n].unwrap();
        let (kx, ky) = key(p);
        let mut best = f64::INFINITY;
        for ring in 0..8i64 {
            for ix in kx - ring..=kx + ring {
                for iy in ky - ring..=ky + ring {
                    if (ix - kx).abs() != ring && (iy - ky).abs() != ring {
                        continue;
                    }
                    for &m in grid.get(&(ix, iy)).map_or(&[][..], |v| &v[..]) {
                        if m != n {
                            best = best.min((pos[m].unwrap() - p).length());
                        }
                    }
                }
            }
            if best <= ring as f64 * cell {
                break;
            }
        }
        out.push(best.min(8.0 * goal));
    }
    out
}

fn percentile(v: &mut [f64], q: f64) -> f64 {
    v.sort_by(f64::total_cmp);
    v[((v.len() - 1) as f64 * q).round() as usize]
}

/// The field's visible screen area in pixels, sampled every 3 pixels, over the image
/// grown by `margin` pixels on each side (where glyphs off the image still reach in).
fn visible_area(pr: &Projector, w: f64, h: f64, margin: f64) -> f64 {
    let step = 3.0;
    let mut n = 0usize;
    let mut y = -margin + step / 2.0;
    while y < f64::from(VIEWPORT[1]) + margin {
        let mut x = -margin + step / 2.0;
        while x < f64::from(VIEWPORT[0]) + margin {
            if let Some(p) = pr.unproject(x, y) {
                n += usize::from((0.0..=w).contains(&p.x) && (0.0..=h).contains(&p.y));
            }
            x += step;
        }
        y += step;
    }
    n as f64 * step * step
}

#[test]
fn nearest_neighbour_percentiles_stay_near_the_goal_on_random_views() {
    let cases = cases();
    for mode in [
        SpacingMode::PowerOfTwo,
        SpacingMode::WholeFraction,
        SpacingMode::Default,
    ] {
        let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
        let mut measured = 0;
        let mut pooled = Vec::new();
        for (k, c) in cases.iter().enumerate() {
            let l = place(
                &c.field,
                &params(mode, c.goal),
                c.view.view,
                c.view.proj,
                VIEWPORT,
            )
            .unwrap();
            let pr = Projector::new(&c.view);
            let mut nn = nearest_neighbours(&pr, &l, c.goal);
            // A percentile of fewer glyphs says little: the 95th of 20 is the second
            // largest. Such views (a field seen far off or in a sliver) are still in the
            // count test and the pooled figures below.
            pooled.extend(nn.iter().map(|d| d / c.goal));
            if nn.len() < MIN_GLYPHS_MEASURED {
                continue;
            }
            measured += 1;
            let p5 = percentile(&mut nn, 0.05) / c.goal;
            let p95 = percentile(&mut nn, 0.95) / c.goal;
            lo = lo.min(p5);
            hi = hi.max(p95);
            assert!(
                p5 >= P5_MIN && p95 <= P95_MAX,
                "{mode:?} view {k} ({}): 5th/95th percentiles {p5:.3}/{p95:.3} goals over {} glyphs",
                c.view.kind,
                nn.len(),
            );
        }
        let (p5, p95) = (percentile(&mut pooled, 0.05), percentile(&mut pooled, 0.95));
        println!(
            "{mode:?}: {measured} views measured, worst 5th {lo:.3}, worst 95th {hi:.3}; \
             all {} glyphs of all views: 5th {p5:.3}, 95th {p95:.3}",
            pooled.len()
        );
        assert!(
            p5 >= P5_MIN && p95 <= P95_MAX,
            "{mode:?}: pooled {p5:.3}/{p95:.3}"
        );
        assert!(
            measured >= VIEWS / 2,
            "{mode:?}: only {measured} views with glyphs"
        );
    }
}

#[test]
fn glyph_count_is_bounded_by_the_visible_screen_area() {
    let mut worst = 0.0f64;
    for (k, c) in cases().iter().enumerate() {
        let pr = Projector::new(&c.view);
        // A default glyph reaches one spacing from its centre (tail s/2, head s/4,
        // rounded up), about one goal on screen: glyphs that far off the image are placed.
        let area = visible_area(&pr, c.w, c.h, c.goal);
        for mode in [
            SpacingMode::PowerOfTwo,
            SpacingMode::WholeFraction,
            SpacingMode::Default,
        ] {
            let l = place(
                &c.field,
                &params(mode, c.goal),
                c.view.view,
                c.view.proj,
                VIEWPORT,
            )
            .unwrap();
            let goals = (area / (c.goal * c.goal)).max(MIN_AREA_GOALS);
            let per_goal2 = l.instances.len() as f64 / goals;
            worst = worst.max(per_goal2);
            assert!(
                per_goal2 <= DENSITY_BOUND,
                "{mode:?} view {k} ({}): {} glyphs on {area:.0} px^2 = {per_goal2:.2} per goal^2",
                c.view.kind,
                l.instances.len(),
            );
        }
    }
    println!("at most {worst:.2} glyphs per goal^2 of visible field");
}

/// The spacing of the glyph's region, from its size, checking that its centre lies on
/// that level's lattice to the bit.
fn own_spacing(w: f32, x: f32, y: f32, size: f32) -> f32 {
    let s = size / SIZE_PER_SPACING;
    // The size says the level; the centre must lie on that level's lattice exactly.
    let i = (x / s).round();
    let j = (y / s).round();
    assert_eq!(
        (i * s).to_bits(),
        x.to_bits(),
        "x {x} not on the lattice of {s} (w {w})"
    );
    assert_eq!(
        (j * s).to_bits(),
        y.to_bits(),
        "y {y} not on the lattice of {s}"
    );
    s
}

#[test]
fn power_of_two_glyphs_stay_bit_for_bit_under_random_zooms_and_pans() {
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    let mut checked = 0usize;
    for (k, c) in cases().iter().enumerate() {
        if c.view.kind == "ortho" {
            continue;
        }
        let p = params(SpacingMode::PowerOfTwo, c.goal);
        let a = place(&c.field, &p, c.view.view, c.view.proj, VIEWPORT).unwrap();
        // Zoom by moving the eye along its view direction, and pan sideways.
        let inv = c.view.view.inverse();
        let eye = inv.w_axis.truncate();
        let fwd = -inv.z_axis.truncate();
        let right = inv.x_axis.truncate();
        let height = eye.z.abs().max(1e-3);
        let zoom = rng.random_range(-0.6f32..0.6) * height;
        let pan = rng.random_range(-0.5f32..0.5) * height;
        let moved = Mat4::from_translation(-(fwd * zoom + right * pan)) * Mat4::IDENTITY;
        let view2 = c.view.view * moved;
        let v2 = View {
            kind: c.view.kind,
            view: view2,
            proj: c.view.proj,
        };
        let b = place(&c.field, &p, view2, c.view.proj, VIEWPORT).unwrap();
        let pr = Projector::new(&v2);
        let in_b: std::collections::HashSet<(u32, u32, u32)> = b
            .instances
            .iter()
            .map(|g| (g.center.x.to_bits(), g.center.y.to_bits(), g.size.to_bits()))
            .collect();
        for g in &a.instances {
            let (x, y) = (f64::from(g.center.x), f64::from(g.center.y));
            let s = own_spacing(c.w as f32, g.center.x, g.center.y, g.size);
            // Kept by the second view, with the same size, if well on its screen and its
            // region keeps its level there, with a margin (the rule is strict at the
            // threshold).
            let Some(k2) = pr.scale(x, y) else { continue };
            let show = c.goal * SHOW_FRACTION;
            let keeps = k2 * f64::from(s) > show * 1.01
                && k2 * f64::from(s) / 2.0 < show * 0.99
                && 2.0 * k2 * f64::from(g.size) > 1.01;
            if keeps && pr.on_screen(x, y, c.goal) {
                checked += 1;
                assert!(
                    in_b.contains(&(g.center.x.to_bits(), g.center.y.to_bits(), g.size.to_bits())),
                    "view {k} ({}): glyph at ({x}, {y}) of spacing {s} did not stay",
                    c.view.kind
                );
            }
        }
        for g in &b.instances {
            own_spacing(c.w as f32, g.center.x, g.center.y, g.size);
        }
    }
    assert!(checked > 10_000, "only {checked} glyphs compared");
    println!("{checked} glyphs stayed");
}

#[test]
fn power_of_two_regions_meet_without_gaps_or_crowding() {
    let mut rng = ChaCha8Rng::seed_from_u64(13);
    let (mut samples, mut pairs) = (0usize, 0usize);
    for (k, c) in cases().iter().enumerate() {
        let p = params(SpacingMode::PowerOfTwo, c.goal);
        let l = place(&c.field, &p, c.view.view, c.view.proj, VIEWPORT).unwrap();
        if l.instances.len() < 2 {
            continue;
        }
        let pr = Projector::new(&c.view);
        let centres: Vec<(DVec2, f64)> = l
            .instances
            .iter()
            .map(|g| {
                (
                    DVec2::new(f64::from(g.center.x), f64::from(g.center.y)),
                    f64::from(g.size / SIZE_PER_SPACING),
                )
            })
            .collect();
        // No two glyphs closer (in the field) than the finer of their spacings.
        let mut sorted = centres.clone();
        sorted.sort_by(|a, b| a.0.x.total_cmp(&b.0.x));
        for (n, &(a, sa)) in sorted.iter().enumerate() {
            for &(b, sb) in &sorted[n + 1..] {
                if b.x - a.x >= sa.max(sb) {
                    break;
                }
                pairs += 1;
                assert!(
                    (a - b).length() >= sa.min(sb) * (1.0 - 1e-6),
                    "view {k}: glyphs at {a} and {b} closer than the finer spacing {}",
                    sa.min(sb)
                );
            }
        }
        // No gap wider than the coarser spacing: a point of the visible field whose
        // finest shown level is s has a glyph within 2 s.
        let w_level0 = c.w;
        for _ in 0..40 {
            let px = rng.random_range(c.goal * 2.0..f64::from(VIEWPORT[0]) - c.goal * 2.0);
            let py = rng.random_range(c.goal * 2.0..f64::from(VIEWPORT[1]) - c.goal * 2.0);
            let Some(x) = pr.unproject(px, py) else {
                continue;
            };
            let Some(kx) = pr.scale(x.x, x.y) else {
                continue;
            };
            let show = c.goal * SHOW_FRACTION;
            // The finest level shown at x, with the scale a little above the threshold.
            let mut s = w_level0;
            while kx * s / 2.0 > show * 1.05 {
                s /= 2.0;
            }
            while kx * s <= show * 1.05 && s < 4.0 * c.w.max(c.h) {
                s *= 2.0;
            }
            let coarse = 2.0 * s;
            if x.x < coarse || x.y < coarse || x.x > c.w - coarse || x.y > c.h - coarse {
                continue;
            }
            // The neighbourhood must be in front of the camera at the finer level's scale.
            let around = [(-1.0, -1.0), (1.0, -1.0), (-1.0, 1.0), (1.0, 1.0)];
            if !around.iter().all(|&(a, b)| {
                let q = x + DVec2::new(a, b) * coarse;
                pr.on_screen(q.x, q.y, 0.0)
                    && pr
                        .scale(q.x, q.y)
                        .is_some_and(|kq| kq * s > show * 1.02 || kq * coarse > show * 1.02)
            }) {
                continue;
            }
            samples += 1;
            let nearest = centres
                .iter()
                .map(|&(q, _)| (q - x).length())
                .fold(f64::INFINITY, f64::min);
            assert!(
                nearest <= coarse,
                "view {k} ({}): point {x} is {nearest} from the nearest glyph, coarser spacing {coarse}",
                c.view.kind
            );
        }
    }
    assert!(
        samples > 1000 && pairs > 1000,
        "{samples} samples, {pairs} pairs"
    );
    println!("{samples} field points and {pairs} close pairs checked");
}

#[test]
fn every_head_follows_the_local_spacing_on_screen() {
    // At global scale 1 a head is half its region's spacing wide, and a region's spacing
    // is between 2/3 and 4/3 goals at the local scale: so every head is between 1/3 and
    // 2/3 of a goal wide, a coarse lattice point among finer ones included.
    let mut checked = 0usize;
    for (k, c) in cases().iter().enumerate() {
        let pr = Projector::new(&c.view);
        for mode in [
            SpacingMode::PowerOfTwo,
            SpacingMode::WholeFraction,
            SpacingMode::Default,
        ] {
            let l = place(
                &c.field,
                &params(mode, c.goal),
                c.view.view,
                c.view.proj,
                VIEWPORT,
            )
            .unwrap();
            for g in &l.instances {
                let (x, y) = (f64::from(g.center.x), f64::from(g.center.y));
                let Some(kp) = pr.scale(x, y) else { continue };
                let head = 2.0 * f64::from(g.size) * kp / c.goal;
                checked += 1;
                assert!(
                    head > 1.0 / 3.0 * 0.999 && head <= 2.0 / 3.0 * 1.001,
                    "{mode:?} view {k} ({}): head at ({x}, {y}) is {head:.3} goals wide",
                    c.view.kind
                );
            }
        }
    }
    assert!(checked > 50_000, "only {checked} heads");
    println!("{checked} heads checked");
}

/// The glyph layer culls back faces (`GlyphLayer::states`) because a glyph is closed and
/// its outside is front-facing, so that no back face is ever what a pixel shows except
/// at a depth tie on a silhouette. On random views of a field of varied directions, the
/// culled picture must equal the unculled one but for such ties, while far fewer
/// triangles reach the rasterizer.
#[test]
fn culling_back_faces_changes_only_silhouette_ties_on_random_views() {
    let (mut differing, mut covered) = (0usize, 0usize);
    let (mut culled_tris, mut all_tris) = (0u64, 0u64);
    for c in cases().iter().take(60) {
        let field = Field::analytic("vortex", 16, 16, [0.0, 0.0, c.w as f32, c.h as f32]).unwrap();
        let layer = place(
            &field,
            &params(SpacingMode::PowerOfTwo, c.goal),
            c.view.view,
            c.view.proj,
            VIEWPORT,
        )
        .unwrap();
        let draw = |cull: bool| {
            let mut fb = Framebuffer::new(VIEWPORT[0], VIEWPORT[1], [0, 0, 0, 255]).unwrap();
            let program = layer.program();
            let mut stats = Stats::default();
            for state in layer.states() {
                let state = State {
                    cull_back: cull && state.cull_back,
                    ..state
                };
                stats += pipeline::draw(&mut fb, &state, &layer.draw(&program));
            }
            (fb, stats)
        };
        let (culled, s_culled) = draw(true);
        let (whole, s_whole) = draw(false);
        covered += whole.ids().iter().filter(|&&id| id != 0).count();
        differing += culled
            .color()
            .iter()
            .zip(whole.color())
            .filter(|(a, b)| a != b)
            .count();
        culled_tris += s_culled.triangles_rasterized;
        all_tris += s_whole.triangles_rasterized;
    }
    let share = differing as f64 / covered.max(1) as f64;
    let kept = culled_tris as f64 / all_tris.max(1) as f64;
    println!(
        "{differing} of {covered} covered pixels differ ({share:.2e}); {culled_tris} of \
         {all_tris} triangles rasterized ({kept:.3})"
    );
    assert!(covered > 100_000, "the views show glyphs: {covered} pixels");
    assert!(share < 1e-3, "{differing} of {covered} pixels differ");
    assert!(kept < 0.6, "culling kept {kept:.3} of the triangles");
}
