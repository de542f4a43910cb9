//! The built-in surfaces of `surface::samples`: the dune surface approximates its field
//! within a bound that falls as it is refined, the lidar surface its DEM; the
//! quasi-interpolant reproduces linear functions on a refined mesh; the meshes are
//! genuinely locally refined and independent; the same arguments give the same `.lr`
//! bytes, and the committed goldens of `golden/surfaces/` are reproduced by the commands
//! the manifest names.

use std::path::PathBuf;
use std::process::Command;

use dunetess::field::Dem;
use dunetess::lr::{LrSurface, RefineOptions, io};
use dunetess::surface::samples::{
    self, DUNE_DOMAIN, QuasiInterpolant, SampleError, dem_surface, dune_height, dune_mesh,
    dune_surface, greville,
};

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn lidar() -> Dem {
    Dem::read_geotiff(repo().join("tests/data/lidar-dem-minnesota-1m.tif")).expect("DEM")
}

/// Largest absolute difference from `f` on an `n x n` grid of points spanning the
/// surface's domain, edges included.
fn max_error(s: &LrSurface, f: impl Fn(f64, f64) -> f64, n: usize) -> f64 {
    let [u0, u1, v0, v1] = s.domain();
    let mut worst = 0.0f64;
    for j in 0..=n {
        let v = v0 + (v1 - v0) * j as f64 / n as f64;
        for i in 0..=n {
            let u = u0 + (u1 - u0) * i as f64 / n as f64;
            let z = s.point(u, v).expect("inside")[0];
            worst = worst.max((z - f(u, v)).abs());
        }
    }
    worst
}

/// The sides of the elements, sorted and deduplicated: more than one value in a
/// direction means elements of different sizes.
fn sizes(s: &LrSurface) -> (Vec<f64>, Vec<f64>) {
    let mut w: Vec<f64> = s.elements().iter().map(|e| e.umax() - e.umin()).collect();
    let mut h: Vec<f64> = s.elements().iter().map(|e| e.vmax() - e.vmin()).collect();
    for x in [&mut w, &mut h] {
        x.sort_by(f64::total_cmp);
        x.dedup();
    }
    (w, h)
}

/// Whether some element has a corner of another element inside one of its edges: a
/// T-joint, which a tensor mesh never has.
fn has_t_joint(s: &LrSurface) -> bool {
    let els = s.elements();
    els.iter().any(|a| {
        els.iter().any(|b| {
            let (u, v) = (b.umin(), b.vmin());
            let on_bottom = v == a.vmax() && a.umin() < u && u < a.umax();
            let on_left = u == a.umax() && a.vmin() < v && v < a.vmax();
            on_bottom || on_left
        })
    })
}

/// Dune surface error bounds (metres, on a grid of 1 m by 0.75 m over the domain, edges
/// included), by element target, about 20% above what was measured (1.49, 0.50 and
/// 0.155 m). The field's dunes are 1.5 to 2.5 m high with lee slopes up to about 30
/// degrees, and the quasi-interpolant's error falls with the square of the element size,
/// so a coarse surface misses the crests by most of a dune height and a fine one by
/// centimetres.
const DUNE_BOUNDS: [(usize, f64); 3] = [(200, 1.8), (800, 0.6), (3000, 0.19)];

#[test]
fn the_dune_surface_error_is_bounded_and_falls_as_elements_grow() {
    let mut last = f64::INFINITY;
    for (target, bound) in DUNE_BOUNDS {
        let s = dune_surface(target, 3).expect("dunes");
        assert!(s.num_elements() >= target);
        assert!(
            s.num_elements() <= target + target / 4,
            "{} elements for a target of {target}",
            s.num_elements()
        );
        let e = max_error(&s, dune_height, 200);
        eprintln!(
            "dunes: target {target}: {} elements, {} functions, max error {e:.4} m",
            s.num_elements(),
            s.num_basis()
        );
        assert!(
            e < bound,
            "{target} elements: max error {e} m, bound {bound} m"
        );
        assert!(e < last, "error grew from {last} to {e}");
        last = e;
    }
}

#[test]
fn the_dune_surface_is_locally_refined_with_t_joints_and_independent() {
    let s = dune_surface(300, 3).expect("dunes");
    let (w, h) = sizes(&s);
    assert!(w.len() >= 3 && h.len() >= 3, "widths {w:?}, heights {h:?}");
    assert!(has_t_joint(&s));
    assert!(s.is_linearly_independent());
    assert_eq!(s.domain(), DUNE_DOMAIN);
    let s2 = dune_surface(150, 2).expect("dunes, order 2");
    assert!(s2.is_linearly_independent());
    assert!(has_t_joint(&s2));
}

const LINEAR: fn(f64, f64) -> f64 = |x, y| 3.25 - 0.0625 * x + 0.0171875 * y;

#[test]
fn the_quasi_interpolant_reproduces_linear_functions_on_a_refined_mesh() {
    for order in [2, 3, 4] {
        let (mut q, _) = dune_mesh(400, order).expect("dunes");
        let s = q.fit(LINEAR).expect("finite");
        assert!(has_t_joint(&s));
        let e = max_error(&s, LINEAR, 157);
        assert!(e < 1e-9, "order {order}: linear function missed by {e}");
        // Refining further keeps it so.
        let errors: Vec<f64> = (0..s.num_elements()).map(|i| (i % 7) as f64).collect();
        q.refine_by_error(&errors, 0.2, &RefineOptions::default())
            .expect("refined");
        let e = max_error(&q.fit(LINEAR).expect("finite"), LINEAR, 157);
        assert!(e < 1e-9, "order {order}, refined again: missed by {e}");
        // Every sample point lies on the domain (a point may leave its own function's
        // support for one of the supports it was split from, so not closer than that).
        let [u0, u1, v0, v1] = q.mesh().domain();
        for (id, [u, v]) in q.points() {
            assert!(
                u0 <= u && u <= u1 && v0 <= v && v <= v1,
                "order {order}, {id}: {u}, {v}"
            );
        }
    }
}

/// Why the sample points are carried through refinement: the Greville points of the
/// functions' own local knot vectors reproduce a linear function on a tensor mesh, but
/// not on an LR mesh.
#[test]
fn own_knot_greville_points_miss_linear_functions_on_an_lr_mesh() {
    let own = |q: &QuasiInterpolant| {
        let mut s = q.mesh().clone();
        s.set_coefficients(1, |b| {
            let [u, v] = greville(b);
            vec![LINEAR(u, v)]
        })
        .expect("finite");
        s
    };
    let (tensor, _) = dune_mesh(0, 3).expect("tensor");
    assert!(max_error(&own(&tensor), LINEAR, 100) < 1e-12);
    let (lr, _) = dune_mesh(400, 3).expect("refined");
    let e = max_error(&own(&lr), LINEAR, 157);
    eprintln!("own-knot Greville points on the 400-element dune mesh miss by {e:.4} m");
    assert!(e > 1e-3, "missed by only {e}");
    let moved = lr
        .points()
        .filter(|&(id, p)| greville(lr.mesh().basis_function(id).expect("live")) != p)
        .count();
    assert!(moved > 0);
}

/// Lidar surface error bounds at the DEM's 160,000 cell centres, metres, about 20% above
/// what was measured for a knot every 16 cells refined in 3 steps (rms 0.256 m, max
/// 0.881 m; 0.478 and 2.22 m before refining). The DEM is 1 m lidar of gently rolling
/// ground whose banks and ditches a surface with knots metres apart smooths over.
const LIDAR_RMS_BOUND: f64 = 0.31;
const LIDAR_MAX_BOUND: f64 = 1.06;

fn lidar_errors(s: &LrSurface, dem: &Dem) -> (f64, f64) {
    let (mut sum, mut worst, mut n) = (0.0f64, 0.0f64, 0usize);
    for row in 0..dem.height() {
        for col in 0..dem.width() {
            let [x, y] = dem.local_cell_centre(col, row);
            let z = f64::from(dem.value(col, row).expect("inside"));
            let d = s.point(x, y).expect("inside")[0] - z;
            sum += d * d;
            worst = worst.max(d.abs());
            n += 1;
        }
    }
    ((sum / n as f64).sqrt(), worst)
}

#[test]
fn the_lidar_surface_is_close_to_its_dem_and_refinement_brings_it_closer() {
    let dem = lidar();
    let coarse = dem_surface(&dem, 16, 0, 3).expect("tensor");
    let fine = dem_surface(&dem, 16, 3, 3).expect("refined");
    let (rms0, max0) = lidar_errors(&coarse, &dem);
    let (rms, max) = lidar_errors(&fine, &dem);
    eprintln!(
        "lidar: {} -> {} elements; rms {rms0:.4} -> {rms:.4} m, max {max0:.4} -> {max:.4} m",
        coarse.num_elements(),
        fine.num_elements()
    );
    assert!(rms < LIDAR_RMS_BOUND, "rms {rms} m");
    assert!(max < LIDAR_MAX_BOUND, "max {max} m");
    assert!(rms < rms0 && max < max0);
    assert_eq!(fine.domain(), [0.0, 400.0, 0.0, 400.0]);
    let (w, h) = sizes(&fine);
    assert!(w.len() >= 2 && h.len() >= 2, "widths {w:?}, heights {h:?}");
    assert!(has_t_joint(&fine));
}

#[test]
fn dem_nodata_is_filled_for_the_fit_and_left_out_of_the_error() {
    let dem = lidar();
    let mut values = dem.values().to_vec();
    // A 30 x 20 cell hole, and the whole first column.
    for row in 100..120 {
        for col in 200..230 {
            values[row * 400 + col] = f32::NAN;
        }
    }
    for row in 0..400 {
        values[row * 400] = f32::NAN;
    }
    let holed = Dem::new(400, 400, values, dem.geo(), None).expect("grid");
    let s = dem_surface(&holed, 16, 2, 3).expect("fitted");
    let [x, y] = holed.local_cell_centre(215, 110);
    let z = s.point(x, y).expect("inside")[0];
    assert!((370.0..420.0).contains(&z), "inside the hole: {z}");
    assert!(s.point(0.0, 200.0).expect("inside")[0].is_finite());

    let empty = Dem::new(2, 2, vec![f32::NAN; 4], dem.geo(), None).expect("grid");
    assert_eq!(
        dem_surface(&empty, 1, 0, 3).err(),
        Some(SampleError::NoData(4))
    );
}

#[test]
fn bad_options_are_refused() {
    let dem = lidar();
    assert_eq!(dune_surface(10, 1).err(), Some(SampleError::Order(1)));
    assert_eq!(dune_surface(10, 16).err(), Some(SampleError::Order(16)));
    assert_eq!(
        dune_surface(usize::MAX, 3).err(),
        Some(SampleError::TooManyElements(usize::MAX))
    );
    assert_eq!(
        dem_surface(&dem, 0, 1, 3).err(),
        Some(SampleError::KnotSpacing)
    );
    assert_eq!(
        dem_surface(&dem, 8, 1, 0).err(),
        Some(SampleError::Order(0))
    );
    // A spacing wider than the grid gives one element per direction to start from.
    let s = dem_surface(&dem, 1000, 0, 3).expect("one element");
    assert_eq!(s.num_elements(), 1);
}

#[test]
fn the_same_arguments_give_the_same_lr_bytes() {
    let a = io::write(&dune_surface(500, 3).expect("dunes"));
    let b = io::write(&dune_surface(500, 3).expect("dunes"));
    assert_eq!(a, b);
    let dem = lidar();
    let a = io::write(&dem_surface(&dem, 16, 2, 3).expect("lidar"));
    let b = io::write(&dem_surface(&dem, 16, 2, 3).expect("lidar"));
    assert_eq!(a, b);
    // Other thread counts change nothing: the construction runs on the calling thread.
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(3)
        .build()
        .expect("pool");
    let c = pool.install(|| io::write(&dem_surface(&dem, 16, 2, 3).expect("lidar")));
    assert_eq!(a, c);
}

/// The golden surfaces and the arguments of the `dunetess` command that made each, as
/// `golden/manifest.txt` records them.
const GOLDEN: [(&str, &[&str]); 2] = [
    (
        "dunes.lr",
        &["lr", "dunes", "--elements", "500", "--order", "3"],
    ),
    (
        "lidar.lr",
        &[
            "lr",
            "from-dem",
            "tests/data/lidar-dem-minnesota-1m.tif",
            "--knot-spacing",
            "16",
            "--refine",
            "3",
            "--order",
            "3",
        ],
    ),
];

fn bless() -> bool {
    std::env::var("DUNETESS_BLESS").is_ok_and(|v| v == "1")
}

#[test]
fn the_golden_surfaces_are_reproduced_byte_for_byte_by_their_commands() {
    let manifest = std::fs::read_to_string(repo().join("golden/manifest.txt")).expect("manifest");
    let out = std::env::temp_dir().join(format!("dunetess-surfaces-{}", std::process::id()));
    std::fs::create_dir_all(&out).expect("temp dir");
    for (name, args) in GOLDEN {
        let line = format!(
            "# surface {name}: dunetess {} -o golden/surfaces/{name}",
            args.join(" ")
        );
        assert!(
            manifest.lines().any(|l| l == line),
            "golden/manifest.txt lacks the line `{line}`"
        );
        let path = out.join(name);
        let status = Command::new(env!("CARGO_BIN_EXE_dunetess"))
            .current_dir(repo())
            .args(args)
            .arg("-o")
            .arg(&path)
            .status()
            .expect("dunetess runs");
        assert!(status.success(), "dunetess {}", args.join(" "));
        let made = std::fs::read_to_string(&path).expect("written");
        let golden_path = repo().join("golden/surfaces").join(name);
        if bless() {
            std::fs::write(&golden_path, &made).expect("blessed");
        }
        let golden = std::fs::read_to_string(&golden_path)
            .unwrap_or_else(|e| panic!("{}: {e}", golden_path.display()));
        assert!(made == golden, "{name} differs from its golden");
        assert!(golden.len() < 1_500_000, "{name}: {} bytes", golden.len());
        let s = io::read(&golden).expect("golden reads");
        eprintln!(
            "{name}: {} elements, {} functions, {} bytes",
            s.num_elements(),
            s.num_basis(),
            golden.len()
        );
    }
    std::fs::remove_dir_all(&out).ok();
    // The same text comes from the library directly.
    let direct = io::write(&samples::dune_surface(500, 3).expect("dunes"));
    let golden = std::fs::read_to_string(repo().join("golden/surfaces/dunes.lr")).expect("golden");
    assert!(direct == golden, "the library and the command differ");
}
