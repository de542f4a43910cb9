//! The surface program on the CPU path, against what the paper promises (section 3.2):
//! watertight at every view, the same bits on both sides of every shared edge, and every
//! pixel within the tolerance of the exact surface, measured by an independent ray cast.
//!
//! Views are random (seeded): perspective and orthographic, high and grazing, far and
//! close, some with the eye inside the surface's box. The tables
//! (`cargo test --release --test surface_program -- --nocapture`) are the ones
//! docs/surface.md reports.

use std::path::{Path, PathBuf};

use dunetess::layers;
use dunetess::lr::{Evaluator, LrSurface};
use dunetess::render;
use dunetess::scene::Scene;
use dunetess::surface::edge_pass;
use dunetess::surface::mesh::tessellate;
use dunetess::surface::raycast::RayCaster;
use dunetess::surface::{SURFACE_IDS, SurfaceLayer};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The project's test surfaces: the golden dunes and lidar surfaces, and a bicubic dune
/// surface built here, each with its box (x0, x1, y0, y1, z0, z1).
struct Case {
    name: &'static str,
    surface: LrSurface,
    bbox: [f32; 6],
}

fn golden(name: &'static str) -> Case {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("golden/surfaces")
        .join(name);
    let text = std::fs::read_to_string(&path).expect("golden surface");
    case(name, dunetess::lr::io::read(&text).expect("valid .lr"))
}

fn case(name: &'static str, surface: LrSurface) -> Case {
    let b = dunetess::surface::SurfaceBuffers::new(&surface).expect("drawable");
    let d = b.domain;
    Case {
        name,
        bbox: [
            d[0] as f32,
            d[1] as f32,
            d[2] as f32,
            d[3] as f32,
            b.height_range[0],
            b.height_range[1],
        ],
        surface,
    }
}

fn bicubic_dunes() -> Case {
    case(
        "dunes-bicubic.lr",
        dunetess::surface::samples::dune_surface(300, 4).expect("dunes"),
    )
}

/// Dunes with sharp lines: a quadratic surface on 200 x 150 with, in each direction, a
/// double knot (C0, a crease) and two simple ones (C1) among uniform knots, and the
/// heights of the dunes plus ridges along the C0 lines (`-A |x - 100|`, `-A |y - 75|`),
/// which only the double knots let the spline follow. The coefficients are the heights
/// at the Greville abscissae, so each ridge sits on its crease.
fn creased_dunes() -> Case {
    let knots = |hi: f64, crease: f64, c1: [f64; 2]| -> Vec<f64> {
        let mut k = vec![0.0; 3];
        let mut inner: Vec<f64> = (1..8).map(|i| hi * f64::from(i) / 8.0).collect();
        inner.extend([crease, crease]);
        inner.extend(c1);
        inner.sort_by(f64::total_cmp);
        k.extend(inner);
        k.extend([hi; 3]);
        k
    };
    // The uniform knots (multiples of hi/8) are apart from the crease and the extra C1
    // knots, so the crease has multiplicity exactly 2.
    let ku = knots(200.0, 110.0, [37.0, 160.0]);
    let kv = knots(150.0, 70.0, [20.0, 120.0]);
    let greville = |k: &[f64], i: usize| (k[i + 1] + k[i + 2]) / 2.0;
    let (nu, nv) = (ku.len() - 3, kv.len() - 3);
    let mut h = Vec::with_capacity(nu * nv);
    for j in 0..nv {
        for i in 0..nu {
            let (x, y) = (greville(&ku, i), greville(&kv, j));
            h.push(
                dunetess::surface::samples::dune_height(x, y)
                    - 0.6 * (x - 110.0).abs()
                    - 0.4 * (y - 70.0).abs(),
            );
        }
    }
    let s = LrSurface::from_tensor([3, 3], &ku, &kv, &h, 1).expect("creased surface");
    case("dunes-creased.lr", s)
}

/// The dune surface cut into 3 x 3 tiles off its knots (`LrSurface::restricted`, as a
/// tile's fit is cut back to its square) and drawn as a tile set: the union has lines
/// of full multiplicity inside what were elements, where every function ends, as a
/// stitched tile set has along its borders.
fn tiled_dunes() -> (Case, Vec<LrSurface>) {
    let s = golden("dunes.lr").surface;
    let d = s.domain();
    let cut = |a: f64, b: f64, k: usize| a + (b - a) * [0.0, 0.347, 0.671, 1.0][k];
    let mut tiles = Vec::new();
    for j in 0..3 {
        for i in 0..3 {
            let r = [
                cut(d[0], d[1], i),
                cut(d[0], d[1], i + 1),
                cut(d[2], d[3], j),
                cut(d[2], d[3], j + 1),
            ];
            tiles.push(s.restricted(r).expect("a tile"));
        }
    }
    let union = LrSurface::union(&tiles).expect("the tiles cover the domain");
    (case("dunes-tiles/", union), tiles)
}

/// The test surfaces.
const CASES: usize = 5;

/// The test surfaces written into `dir`, with their evaluators.
fn written_cases(dir: &Path) -> ([Case; CASES], Vec<Evaluator>) {
    let (tiled, tiles) = tiled_dunes();
    write_tiles(dir, tiled.name, &tiles);
    let cases = [
        golden("dunes.lr"),
        golden("lidar.lr"),
        bicubic_dunes(),
        creased_dunes(),
        tiled,
    ];
    let evals = cases
        .iter()
        .map(|c| {
            if !c.name.ends_with('/') {
                write_surface(dir, c.name, &c.surface);
            }
            Evaluator::new(&c.surface).expect("evaluator")
        })
        .collect();
    (cases, evals)
}

/// A tile set as the folder `dir/name`, one `.lr` file per tile.
fn write_tiles(dir: &Path, name: &str, tiles: &[LrSurface]) {
    std::fs::create_dir_all(dir.join(name)).expect("tile folder");
    for (k, t) in tiles.iter().enumerate() {
        write_surface(&dir.join(name), &format!("{k}.lr"), t);
    }
}

fn write_surface(dir: &Path, name: &str, s: &LrSurface) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, dunetess::lr::io::write(s)).expect("write .lr");
    p
}

/// A random camera for a surface whose box is `b` (x0, x1, y0, y1, z0, z1): high and
/// far, grazing, close, or with the eye inside the box; perspective or orthographic.
fn random_camera(rng: &mut ChaCha8Rng, b: [f32; 6]) -> String {
    let kind = rng.random_range(0..4);
    let (w, d, zh) = (b[1] - b[0], b[3] - b[2], b[5] - b[4]);
    let size = w.max(d);
    let target = [
        b[0] + w * rng.random_range(0.1..0.9f32),
        b[2] + d * rng.random_range(0.1..0.9f32),
        b[4] + zh * rng.random_range(0.2..0.8f32),
    ];
    let azimuth: f32 = rng.random_range(0.0..std::f32::consts::TAU);
    let (elevation, distance): (f32, f32) = match kind {
        0 => (
            rng.random_range(30.0..85.0),
            size * rng.random_range(0.6..2.0),
        ),
        1 => (
            rng.random_range(1.0..8.0),
            size * rng.random_range(0.3..1.2),
        ),
        2 => (
            rng.random_range(5.0..60.0),
            size * rng.random_range(0.02..0.12),
        ),
        _ => (
            rng.random_range(2.0..20.0),
            size * rng.random_range(0.05..0.3),
        ),
    };
    let el = elevation.to_radians();
    let mut eye = [
        target[0] + distance * el.cos() * azimuth.cos(),
        target[1] + distance * el.cos() * azimuth.sin(),
        target[2] + distance * el.sin(),
    ];
    if kind == 3 {
        // Inside the box, a little below its top.
        eye[2] = eye[2].min(b[5] - 0.05 * zh);
    }
    let fmt = |v: [f32; 3]| format!("[{}, {}, {}]", v[0], v[1], v[2]);
    let clip = format!("near = {}\nfar = {}", size * 0.0025, size * 10.0);
    let projection = if rng.random_bool(0.25) {
        format!(
            "projection = \"orthographic\"\nheight = {}\n{clip}",
            size * rng.random_range(0.03..1.1f32)
        )
    } else {
        format!("fov_y = {}\n{clip}", rng.random_range(25.0..75.0f32))
    };
    format!(
        "[camera]\neye = {}\ntarget = {}\n{projection}\n",
        fmt(eye),
        fmt(target)
    )
}

fn scene(dir: &Path, lr: &str, camera: &str, size: [u32; 2], tolerance: f32) -> Scene {
    // A name ending in `/` is a folder of tiles.
    let key = if lr.ends_with('/') { "tiles" } else { "lr" };
    let text = format!(
        "[image]\nwidth = {}\nheight = {}\nbackground = [0, 0, 0, 0]\n\n{camera}\n[surface]\n{key} = \"{lr}\"\ntolerance_px = {tolerance}\n",
        size[0], size[1]
    );
    Scene::parse(&text, &dir.join("scene.toml")).expect("scene")
}

fn surface_layer(scene: &Scene) -> SurfaceLayer {
    layers::prepare(scene)
        .expect("prepare")
        .surface
        .expect("a surface layer")
}

/// A vertex on a patch side as bits: parameter u, v and clip position.
type SideVertex = (u32, u32, [u32; 4]);

/// Every vertex on a side shared by two drawn patches has the same parameter and clip
/// position bits from both patches, and both see the same vertices there (a vertex only
/// one of them has would be a T-junction).
#[test]
fn shared_edges_carry_the_same_bits_from_both_patches() {
    let dir = tempdir();
    let (tiled, tiles) = tiled_dunes();
    write_tiles(dir.path(), tiled.name, &tiles);
    for (k, c) in [
        golden("dunes.lr"),
        golden("lidar.lr"),
        bicubic_dunes(),
        creased_dunes(),
        tiled,
    ]
    .into_iter()
    .enumerate()
    {
        if !c.name.ends_with('/') {
            write_surface(dir.path(), c.name, &c.surface);
        }
        let mut rng = ChaCha8Rng::seed_from_u64(9 + k as u64);
        let mut checked = 0usize;
        for _ in 0..24 {
            let sc = scene(
                dir.path(),
                c.name,
                &random_camera(&mut rng, c.bbox),
                [320, 240],
                0.5,
            );
            let layer = surface_layer(&sc);
            let levels = edge_pass::run(&layer.grid.edges, &layer.uniforms);
            let meshes = tessellate(&layer, &levels);
            let n = layer.grid.n;
            // Per drawn patch, its vertices on each side keyed by the side's global edge.
            let mut sides: std::collections::HashMap<u32, Vec<Vec<SideVertex>>> =
                Default::default();
            for m in &meshes {
                let (i, j) = (m.patch % n[0], m.patch / n[0]);
                let edges = dunetess::surface::PatchGrid::patch_edges(n, i, j);
                for (side, &e) in edges.iter().enumerate() {
                    let mut on: Vec<SideVertex> = m
                        .coords
                        .iter()
                        .enumerate()
                        .filter(|(_, c)| match side {
                            0 => c[0] == 0.0,
                            1 => c[1] == 0.0,
                            2 => c[0] == 1.0,
                            _ => c[1] == 1.0,
                        })
                        .map(|(k, _)| {
                            let p = m.clip[k];
                            (
                                m.uv[k][0].to_bits(),
                                m.uv[k][1].to_bits(),
                                [p.x.to_bits(), p.y.to_bits(), p.z.to_bits(), p.w.to_bits()],
                            )
                        })
                        .collect();
                    on.sort_unstable();
                    sides.entry(e).or_default().push(on);
                }
            }
            for (e, v) in &sides {
                if v.len() == 2 {
                    assert_eq!(
                        v[0], v[1],
                        "edge {e}: the two patches differ on their shared side"
                    );
                    checked += v[0].len();
                }
            }
        }
        assert!(
            checked > 1000,
            "only {checked} shared-edge vertices checked"
        );
        println!(
            "{}: {checked} shared-edge vertices bit-identical from both patches",
            c.name
        );
    }
}

struct TempDir(PathBuf);
impl TempDir {
    fn path(&self) -> &Path {
        &self.0
    }
}
impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}
fn tempdir() -> TempDir {
    use std::sync::atomic::{AtomicUsize, Ordering};
    static N: AtomicUsize = AtomicUsize::new(0);
    let p = std::env::temp_dir().join(format!(
        "dunetess-surface-{}-{}",
        std::process::id(),
        N.fetch_add(1, Ordering::Relaxed)
    ));
    std::fs::create_dir_all(&p).expect("temp dir");
    TempDir(p)
}

/// Per view: the ray-cast reference's hits, and which of them are more than a pixel
/// from the picture's silhouette and the surface's boundary (all 8 neighbours hit too).
struct Reference {
    hits: Vec<Option<dunetess::surface::raycast::Hit>>,
    interior: Vec<bool>,
}

fn reference(s: &LrSurface, eval: &Evaluator, sc: &Scene) -> Reference {
    use rayon::prelude::*;
    let (w, h) = (sc.image.width, sc.image.height);
    let vp = sc.camera.projection(sc.aspect()) * sc.camera.view();
    let rc = RayCaster::new(s, eval, vp, [w, h]);
    let hits: Vec<_> = (0..w * h)
        .into_par_iter()
        .map(|k| rc.cast((k % w) as f64 + 0.5, (k / w) as f64 + 0.5))
        .collect();
    let interior = (0..w * h)
        .map(|k| {
            let (x, y) = ((k % w) as i64, (k / w) as i64);
            (-1..=1).all(|dy| {
                (-1..=1).all(|dx| {
                    let (a, b) = (x + dx, y + dy);
                    a >= 0
                        && b >= 0
                        && a < w as i64
                        && b < h as i64
                        && hits[(b * w as i64 + a) as usize].is_some()
                })
            })
        })
        .collect();
    Reference { hits, interior }
}

/// A view's window positions back in the world, in f64.
struct Unproject {
    view: glam::DMat4,
    inverse: glam::DMat4,
    size: [f64; 2],
}

impl Unproject {
    fn new(sc: &Scene) -> Unproject {
        let d = |m: glam::Mat4| glam::DMat4::from_cols_array(&m.to_cols_array().map(f64::from));
        let view = d(sc.camera.view());
        Unproject {
            view,
            inverse: (d(sc.camera.projection(sc.aspect())) * view).inverse(),
            size: [f64::from(sc.image.width), f64::from(sc.image.height)],
        }
    }

    /// The view-space depth (distance in front of the eye along the view direction) of
    /// window position `(x, y, depth)`, and the world size of a pixel there.
    fn view_depth(&self, x: f64, y: f64, depth: f64) -> (f64, f64) {
        let [w, h] = self.size;
        let world = |x: f64, y: f64| {
            let a = self.inverse
                * glam::DVec4::new(2.0 * x / w - 1.0, 2.0 * y / h - 1.0, 2.0 * depth - 1.0, 1.0);
            a / a.w
        };
        let (p, q) = (world(x, y), world(x + 1.0, y));
        (-(self.view * p).z, (p - q).truncate().length())
    }
}

/// Pixels whose drawn surface lies behind the exact surface's first hit there: a crack
/// that shows a farther part of the surface, which the background test cannot see.
///
/// A drawn point may be off the exact surface by `tolerance` pixels across the ray, and
/// along it by what that error is in world units, so it passes when its view depth is at
/// most the largest first-hit depth within `ceil(tolerance) + 1` pixels (near a ridge's
/// silhouette, the lowered ridge lets the farther surface show there) plus
/// `tolerance + 0.05` pixels in world units at its depth. Returns the failing pixels and
/// how many were checked.
fn behind_first_hit(
    sc: &Scene,
    r: &Reference,
    depth: &[f32],
    ids: &[u32],
    tolerance: f32,
) -> (Vec<(u32, u32, f64)>, usize) {
    let (w, h) = (sc.image.width as i64, sc.image.height as i64);
    let reach = tolerance.ceil() as i64 + 1;
    let un = Unproject::new(sc);
    let first: Vec<Option<f64>> = r
        .hits
        .iter()
        .enumerate()
        .map(|(k, hit)| {
            hit.map(|hit| {
                let (x, y) = ((k as i64 % w) as f64 + 0.5, (k as i64 / w) as f64 + 0.5);
                un.view_depth(x, y, hit.depth).0
            })
        })
        .collect();
    let mut bad = Vec::new();
    let mut checked = 0;
    for k in 0..(w * h) as usize {
        if !r.interior[k] || ids[k] < SURFACE_IDS {
            continue;
        }
        let (x, y) = (k as i64 % w, k as i64 / w);
        let mut far = f64::NEG_INFINITY;
        for dy in -reach..=reach {
            for dx in -reach..=reach {
                let (a, b) = (x + dx, y + dy);
                if a >= 0
                    && b >= 0
                    && a < w
                    && b < h
                    && let Some(z) = first[(b * w + a) as usize]
                {
                    far = far.max(z);
                }
            }
        }
        let (z, px) = un.view_depth(x as f64 + 0.5, y as f64 + 0.5, f64::from(depth[k]));
        checked += 1;
        let over = (z - far) / px;
        if over > f64::from(tolerance) + 0.05 {
            bad.push((x as u32, y as u32, over));
        }
    }
    (bad, checked)
}

/// At least 200 random views: no pixel whose centre the exact surface covers, more than
/// a pixel from its silhouette and boundary, shows the background, nor a part of the
/// surface behind the first hit of its ray ([`behind_first_hit`]). Zero, not a share.
#[test]
fn watertight_at_212_random_views() {
    let dir = tempdir();
    let (cases, evals) = written_cases(dir.path());
    let mut rng = ChaCha8Rng::seed_from_u64(200);
    let mut interior_total = 0usize;
    let mut depth_checked = 0usize;
    for view in 0..212 {
        let (c, eval) = (&cases[view % CASES], &evals[view % CASES]);
        let s = &c.surface;
        let sc = scene(
            dir.path(),
            c.name,
            &random_camera(&mut rng, c.bbox),
            [96, 72],
            0.5,
        );
        let layer = surface_layer(&sc);
        let frame = render::render(
            &sc,
            layers::Layers {
                surface: Some(&layer),
                ..Default::default()
            },
        );
        let r = reference(s, eval, &sc);
        let ids = frame.framebuffer.ids();
        let holes: Vec<usize> = (0..ids.len())
            .filter(|&k| r.interior[k] && ids[k] < SURFACE_IDS)
            .collect();
        interior_total += r.interior.iter().filter(|&&b| b).count();
        assert!(
            holes.is_empty(),
            "view {view} of {}: {} interior pixels show the background, first at {:?} ({:?})",
            c.name,
            holes.len(),
            holes.first().map(|&k| (k % 96, k / 96)),
            sc.camera
        );
        let (behind, checked) = behind_first_hit(&sc, &r, frame.framebuffer.depth(), ids, 0.5);
        depth_checked += checked;
        assert!(
            behind.is_empty(),
            "view {view} of {}: {} interior pixels show the surface behind the first hit, \
             first (x, y, pixels behind) {:?} ({:?})",
            c.name,
            behind.len(),
            behind.first(),
            sc.camera
        );
    }
    assert!(
        interior_total > 200 * 500,
        "only {interior_total} interior pixels checked"
    );
    assert!(
        depth_checked > 200 * 500,
        "only {depth_checked} pixels checked against the first hit"
    );
    println!(
        "212 views: {interior_total} interior pixels, 0 holes; {depth_checked} drawn pixels, \
         none behind the first hit"
    );
}

/// The screen-space error of every interior pixel: the point drawn there (from its
/// rendered depth) against the nearest point of the exact surface, projected. At every
/// tolerance of the trade-off sweep (the default 0.5 px among them) its maximum over the
/// views, creased surface included, stays within the tolerance plus what rasterization
/// allows (vertices snapped to 1/256 px and f32 depth: a few hundredths of a pixel).
#[test]
fn pixel_accurate_at_every_tolerance_of_the_sweep() {
    let dir = tempdir();
    let (cases, evals) = written_cases(dir.path());
    // The tolerances of the trade-off sweep (figures::surface::tradeoff::TOLERANCES_PX).
    for tolerance in dunetess::figures::surface::tradeoff::TOLERANCES_PX {
        let mut rng = ChaCha8Rng::seed_from_u64(77);
        let mut errors = Vec::new();
        let (mut drawn, mut unmeasured) = (0usize, 0usize);
        for view in 0..36 {
            let (c, eval) = (&cases[view % CASES], &evals[view % CASES]);
            let sc = scene(
                dir.path(),
                c.name,
                &random_camera(&mut rng, c.bbox),
                [160, 120],
                tolerance,
            );
            let measured = screen_errors(&c.surface, eval, &sc);
            drawn += measured.len();
            unmeasured += measured.iter().filter(|e| e.is_none()).count();
            let errs: Vec<f64> = measured.into_iter().flatten().collect();
            if std::env::var("SURFACE_DEBUG").is_ok() {
                let m = errs.iter().cloned().fold(0.0, f64::max);
                if m > tolerance as f64 {
                    println!("view {:?}: max {m}", sc.camera);
                }
            }
            errors.extend(errs);
        }
        errors.sort_by(f64::total_cmp);
        let max = *errors.last().expect("errors");
        let p99 = dunetess::numeric::percentile(&errors, 0.99).expect("errors");
        println!(
            "tolerance {tolerance} px: {} pixels ({unmeasured} of {drawn} drawn not measured), \
             max {max:.3} px, 99th percentile {p99:.3} px",
            errors.len()
        );
        // Enough pixels for the maximum to mean something, and the ones the reference
        // could not measure (the nearest point outside the domain) counted, not dropped.
        assert!(
            errors.len() > 36 * 2_000,
            "only {} pixels measured at {tolerance} px",
            errors.len()
        );
        assert!(
            unmeasured * 1000 <= drawn,
            "{unmeasured} of {drawn} drawn pixels could not be measured at {tolerance} px"
        );
        assert!(
            max <= tolerance as f64 + 0.05,
            "max screen error {max} px at {tolerance} px"
        );
    }
}

/// Per interior pixel the surface covers, its screen error, `None` where the reference
/// cannot measure it.
fn screen_errors(s: &LrSurface, eval: &Evaluator, sc: &Scene) -> Vec<Option<f64>> {
    use rayon::prelude::*;
    let (w, h) = (sc.image.width, sc.image.height);
    let layer = surface_layer(sc);
    let frame = render::render(
        sc,
        layers::Layers {
            surface: Some(&layer),
            ..Default::default()
        },
    );
    let vp = sc.camera.projection(sc.aspect()) * sc.camera.view();
    let rc = RayCaster::new(s, eval, vp, [w, h]);
    let r = reference(s, eval, sc);
    let depth = frame.framebuffer.depth();
    let ids = frame.framebuffer.ids();
    (0..(w * h) as usize)
        .into_par_iter()
        .filter_map(|k| {
            if !r.interior[k] || ids[k] < SURFACE_IDS {
                return None;
            }
            let (x, y) = ((k as u32 % w) as f64 + 0.5, (k as u32 / w) as f64 + 0.5);
            Some(rc.screen_error(x, y, depth[k] as f64))
        })
        .collect()
}

/// A surface of dimension 3 is drawn as it is: the same dunes written as a map
/// (u, v) -> (x, y, z) whose x and y are the identity (the Greville abscissae reproduce
/// linear functions exactly) cover the same pixels as the height field, with the same
/// shading up to the different f32 arithmetic of the two forms.
#[test]
fn a_space_surface_draws_as_its_height_field() {
    let dir = tempdir();
    let p = 3;
    let knots = |n: usize, hi: f64| {
        let mut k = vec![0.0; p];
        k.extend((1..n).map(|i| hi * i as f64 / n as f64));
        k.extend(vec![hi; p]);
        k
    };
    let (ku, kv) = (knots(16, 200.0), knots(12, 150.0));
    let g = |k: &[f64], i: usize| (k[i + 1] + k[i + 2]) / 2.0;
    let (nu, nv) = (ku.len() - p, kv.len() - p);
    let (mut heights, mut points) = (Vec::new(), Vec::new());
    for j in 0..nv {
        for i in 0..nu {
            let (x, y) = (g(&ku, i), g(&kv, j));
            let z = dunetess::surface::samples::dune_height(x, y);
            heights.push(z);
            points.extend([x, y, z]);
        }
    }
    let h = LrSurface::from_tensor([p, p], &ku, &kv, &heights, 1).expect("height field");
    let s = LrSurface::from_tensor([p, p], &ku, &kv, &points, 3).expect("space surface");
    write_surface(dir.path(), "h.lr", &h);
    write_surface(dir.path(), "s.lr", &s);
    let camera = "[camera]\neye = [100, -90, 60]\ntarget = [100, 75, -20]\nnear = 1\nfar = 1000\n";
    let draw = |lr: &str| {
        let sc = scene(dir.path(), lr, camera, [320, 240], 0.5);
        let layer = surface_layer(&sc);
        render::render(
            &sc,
            layers::Layers {
                surface: Some(&layer),
                ..Default::default()
            },
        )
        .framebuffer
    };
    let (a, b) = (draw("h.lr"), draw("s.lr"));
    let covered = |fb: &dunetess::raster::Framebuffer| -> Vec<bool> {
        fb.ids().iter().map(|&id| id >= SURFACE_IDS).collect()
    };
    let (ca, cb) = (covered(&a), covered(&b));
    let n = ca.iter().filter(|&&c| c).count();
    let coverage_differs = ca.iter().zip(&cb).filter(|(x, y)| x != y).count();
    let far = a
        .color()
        .iter()
        .zip(b.color())
        .filter(|(x, y)| x.iter().zip(y.iter()).any(|(p, q)| p.abs_diff(*q) > 2))
        .count();
    println!(
        "dimension 3 against 1: {n} pixels, coverage differs on {coverage_differs}, colour by more than 2 on {far}"
    );
    assert!(n > 30_000, "{n} pixels covered");
    assert!(
        coverage_differs <= n / 500,
        "coverage differs on {coverage_differs} pixels"
    );
    assert!(
        far <= n / 200,
        "colour differs by more than 2 on {far} pixels"
    );
}

/// A tolerance no frame can meet is refused with an error naming it, before either path
/// tries to hold billions of triangles.
#[test]
fn a_tolerance_too_small_to_draw_is_an_error() {
    let dir = tempdir();
    let c = golden("dunes.lr");
    write_surface(dir.path(), c.name, &c.surface);
    let camera = "[camera]\neye = [100, -70, 45]\ntarget = [100, 75, -22]\nnear = 1\nfar = 1000\n";
    let sc = scene(dir.path(), c.name, camera, [320, 240], 1e-5);
    let err = layers::prepare(&sc).expect_err("too many triangles");
    let text = err.to_string();
    assert!(
        text.contains("tolerance_px = 0.00001") && text.contains("raise tolerance_px"),
        "{text}"
    );
    // The same view at the default tolerance draws.
    let sc = scene(dir.path(), c.name, camera, [320, 240], 0.5);
    let layer = surface_layer(&sc);
    let frame = render::render(
        &sc,
        layers::Layers {
            surface: Some(&layer),
            ..Default::default()
        },
    );
    let bound = layer.triangle_bound();
    assert!(
        frame.stats.triangles_in <= bound,
        "{} > {bound}",
        frame.stats.triangles_in
    );
    assert!(bound < 1 << 20);
}
