//! The pipeline end to end with small programs: coverage exactly once across tessellated
//! patches, clipping at the near plane, perspective-correct attributes, depth, blending
//! order, and independence from the thread count.

use std::sync::atomic::{AtomicU32, Ordering};

use dunetess::pipeline::flat::{FlatQuad, FlatQuads, FlatVertex};
use dunetess::pipeline::{
    BATCH_PATCHES, DepthFunc, Draw, Fragment, FragmentOut, PatchControl, Program, State, Stats,
    TessLayout, Varyings, draw,
};
use dunetess::raster::{Framebuffer, blend_src_over};
use dunetess::tess::Spacing;
use glam::{Mat4, Vec3, Vec4};

const BG: [u8; 4] = [0, 0, 0, 0];

/// Wraps [`FlatQuads`]: same geometry, but the fragment stage counts its calls per
/// pixel and records the first two varyings and `gl_FragCoord.w` of the last call.
struct Recording<'a> {
    inner: FlatQuads<'a>,
    width: u32,
    count: Vec<AtomicU32>,
    record: Vec<[AtomicU32; 3]>,
}

impl<'a> Recording<'a> {
    fn new(inner: FlatQuads<'a>, width: u32, height: u32) -> Self {
        let n = (width * height) as usize;
        Recording {
            inner,
            width,
            count: (0..n).map(|_| AtomicU32::new(0)).collect(),
            record: (0..n)
                .map(|_| [0, 1, 2].map(|_| AtomicU32::new(0)))
                .collect(),
        }
    }
    fn counts(&self) -> Vec<u32> {
        self.count
            .iter()
            .map(|c| c.load(Ordering::Relaxed))
            .collect()
    }
    fn recorded(&self, x: u32, y: u32) -> [f32; 3] {
        self.record[(y * self.width + x) as usize]
            .each_ref()
            .map(|a| f32::from_bits(a.load(Ordering::Relaxed)))
    }
}

impl Program for Recording<'_> {
    type Input = ();
    type Vertex = FlatVertex;
    type Patch = ();
    fn patch_vertices(&self) -> usize {
        self.inner.patch_vertices()
    }
    fn layout(&self) -> TessLayout {
        self.inner.layout()
    }
    fn vertex(&self, input: &(), instance: u32, vertex: u32) -> FlatVertex {
        self.inner.vertex(input, instance, vertex)
    }
    fn control(&self, v: &[FlatVertex], id: u32) -> PatchControl<()> {
        self.inner.control(v, id)
    }
    fn evaluate(&self, v: &[FlatVertex], p: &(), c: [f32; 3]) -> (Vec4, Varyings) {
        self.inner.evaluate(v, p, c)
    }
    fn fragment(&self, varyings: &Varyings, f: &Fragment) -> Option<FragmentOut> {
        let i = (f.y * self.width + f.x) as usize;
        self.count[i].fetch_add(1, Ordering::Relaxed);
        let r = &self.record[i];
        r[0].store(varyings.0[0].to_bits(), Ordering::Relaxed);
        r[1].store(varyings.0[1].to_bits(), Ordering::Relaxed);
        r[2].store(f.frag_coord.w.to_bits(), Ordering::Relaxed);
        self.inner.fragment(varyings, f)
    }
}

fn quad(corners: [Vec3; 4], color: [f32; 4], id: u32, level: f32) -> FlatQuad {
    FlatQuad {
        corners,
        color,
        id,
        outer: [level; 4],
        inner: [level; 2],
    }
}

fn run<P: Program<Input = ()>>(
    fb: &mut Framebuffer,
    state: &State,
    program: &P,
    patches: usize,
) -> Stats {
    draw(
        fb,
        state,
        &Draw {
            program,
            input: &(),
            vertices: 4 * patches as u32,
            instances: 1,
        },
    )
}

/// An n x n grid of patches over [x0, x1] x [y0, y1] at height z, with levels that
/// differ from patch to patch but agree on every shared edge (each edge's level is a
/// function of the edge alone).
fn grid(n: usize, lo: Vec3, hi: Vec3, spacing_levels: bool) -> Vec<FlatQuad> {
    let edge_level = |kind: usize, i: usize, j: usize| -> f32 {
        if spacing_levels {
            1.0 + ((kind * 31 + i * 7 + j * 13) % 11) as f32 + 0.37
        } else {
            4.0
        }
    };
    let at = |i: usize, j: usize| {
        let (s, t) = (i as f32 / n as f32, j as f32 / n as f32);
        Vec3::new(
            lo.x + (hi.x - lo.x) * s,
            lo.y + (hi.y - lo.y) * t,
            lo.z + (hi.z - lo.z) * t,
        )
    };
    let mut out = Vec::new();
    for j in 0..n {
        for i in 0..n {
            // GL quad outer levels: edges u=0, v=0, u=1, v=1.
            let outer = [
                edge_level(0, i, j),
                edge_level(1, i, j),
                edge_level(0, i + 1, j),
                edge_level(1, i, j + 1),
            ];
            out.push(FlatQuad {
                corners: [at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)],
                color: [(i % 3) as f32 / 2.0, (j % 5) as f32 / 4.0, 0.5, 1.0],
                id: (j * n + i + 1) as u32,
                outer,
                inner: [2.0 + (i % 4) as f32, 3.0 + (j % 3) as f32],
            });
        }
    }
    out
}

fn no_depth() -> State {
    State {
        depth_test: false,
        ..State::default()
    }
}

#[test]
fn fill_rule_draws_each_pixel_of_a_full_screen_tessellated_grid_exactly_once() {
    let (w, h) = (160, 120);
    for spacing in [
        Spacing::Equal,
        Spacing::FractionalOdd,
        Spacing::FractionalEven,
    ] {
        let quads = grid(
            7,
            Vec3::new(-1.0, -1.0, 0.0),
            Vec3::new(1.0, 1.0, 0.0),
            true,
        );
        let mut program = FlatQuads::new(&quads, Mat4::IDENTITY);
        program.spacing = spacing;
        let rec = Recording::new(program, w, h);
        let mut fb = Framebuffer::new(w, h, BG).unwrap();
        let stats = run(&mut fb, &no_depth(), &rec, quads.len());
        let counts = rec.counts();
        let bad: Vec<_> = (0..counts.len())
            .filter(|&i| counts[i] != 1)
            .take(5)
            .collect();
        assert!(
            bad.is_empty(),
            "{spacing:?}: pixels not drawn exactly once: {bad:?}"
        );
        assert_eq!(stats.fragments_shaded, (w * h) as u64);
        assert!(fb.ids().iter().all(|&id| id != 0));
    }
}

#[test]
fn watertight_tessellated_patch_grid() {
    // A ground plane seen in perspective, filling the whole view, tessellated with
    // per-edge levels that match across patches: no pixel is missed or drawn twice.
    let (w, h) = (200, 150);
    let proj = Mat4::perspective_rh_gl(1.0, w as f32 / h as f32, 0.1, 100.0);
    let view = Mat4::look_at_rh(Vec3::new(0.3, -4.0, 2.0), Vec3::new(0.1, 3.0, 0.0), Vec3::Z);
    let quads = grid(
        9,
        Vec3::new(-20.0, -3.0, 0.0),
        Vec3::new(20.0, 60.0, 0.0),
        true,
    );
    for spacing in [Spacing::FractionalOdd, Spacing::FractionalEven] {
        let mut program = FlatQuads::new(&quads, proj * view);
        program.spacing = spacing;
        let rec = Recording::new(program, w, h);
        let mut fb = Framebuffer::new(w, h, BG).unwrap();
        run(&mut fb, &no_depth(), &rec, quads.len());
        let counts = rec.counts();
        // The plane fills the view below its horizon, and ends far beyond it: every
        // pixel of the lower half is covered once, none twice anywhere.
        assert!(counts.iter().all(|&c| c <= 1), "{spacing:?}: overlap");
        let holes = (0..w * h / 2).filter(|&i| counts[i as usize] == 0).count();
        assert_eq!(holes, 0, "{spacing:?}: holes in the lower half");
    }
}

#[test]
fn near_plane_crossing_patch_is_clipped_not_exploded() {
    // A ground quad that extends behind the camera. Unclipped, its behind-the-eye
    // vertices would project through the eye and paint the sky.
    let (w, h) = (128, 96);
    let proj = Mat4::perspective_rh_gl(1.2, w as f32 / h as f32, 0.5, 50.0);
    let view = Mat4::look_at_rh(Vec3::new(0.0, 0.0, 1.0), Vec3::new(0.0, 10.0, 1.0), Vec3::Z);
    let quads = [quad(
        [
            Vec3::new(-5.0, -5.0, 0.0),
            Vec3::new(5.0, -5.0, 0.0),
            Vec3::new(5.0, 20.0, 0.0),
            Vec3::new(-5.0, 20.0, 0.0),
        ],
        [1.0, 1.0, 1.0, 1.0],
        1,
        3.0,
    )];
    let program = FlatQuads::new(&quads, proj * view);
    let rec = Recording::new(program, w, h);
    let mut fb = Framebuffer::new(w, h, BG).unwrap();
    let stats = run(&mut fb, &State::default(), &rec, 1);
    assert!(stats.triangles_clipped > 0 && stats.triangles_in > 0);
    // Horizon at the middle row (the eye looks horizontally): the plane ends at y = 20,
    // below it; nothing above the middle row may be drawn.
    for y in h / 2..h {
        for x in 0..w {
            assert_eq!(fb.ids()[fb.index(x, y)], 0, "sky painted at ({x}, {y})");
        }
    }
    // The bottom rows are ground.
    assert!((0..w).all(|x| fb.ids()[fb.index(x, 0)] == 1));
    assert!(rec.counts().iter().all(|&c| c <= 1));
    // Depth stays within [0, 1] and varyings within the patch's domain.
    assert!(fb.depth().iter().all(|&d| (0.0..=1.0).contains(&d)));
    for y in 0..h {
        for x in 0..w {
            if fb.ids()[fb.index(x, y)] == 1 {
                let [u, v, _] = rec.recorded(x, y);
                assert!(
                    (-1e-4..=1.0001).contains(&u) && (-1e-4..=1.0001).contains(&v),
                    "({u}, {v})"
                );
            }
        }
    }
}

#[test]
fn perspective_correct_interpolation_matches_analytic() {
    // A single quad (two triangles, level 1) slanting away from the eye; (u, v) at each
    // pixel against the ray-plane intersection, and gl_FragCoord.w against 1/w.
    let (w, h) = (256, 256);
    let fovy = 1.0f32;
    let proj = Mat4::perspective_rh_gl(fovy, 1.0, 0.5, 20.0);
    let c = [
        Vec3::new(-1.0, -1.0, -2.0),
        Vec3::new(1.0, -1.0, -2.0),
        Vec3::new(1.0, 1.0, -6.0),
        Vec3::new(-1.0, 1.0, -6.0),
    ];
    let quads = [quad(c, [1.0; 4], 1, 1.0)];
    let rec = Recording::new(FlatQuads::new(&quads, proj), w, h);
    let mut fb = Framebuffer::new(w, h, BG).unwrap();
    run(&mut fb, &State::default(), &rec, 1);
    let tan = (fovy as f64 * 0.5).tan();
    let (mut checked, mut worst) = (0, 0.0f64);
    let mut nonlinearity = 0.0f64;
    for y in 0..h {
        for x in 0..w {
            if fb.ids()[fb.index(x, y)] != 1 {
                continue;
            }
            let dx = ((x as f64 + 0.5) / w as f64 * 2.0 - 1.0) * tan;
            let dy = ((y as f64 + 0.5) / h as f64 * 2.0 - 1.0) * tan;
            // Ray t * (dx, dy, -1) meets y = -1 + 2v, z = -2 - 4v.
            let v = (1.0 + 2.0 * dy) / (2.0 - 4.0 * dy);
            let t = 2.0 + 4.0 * v;
            let u = (t * dx + 1.0) / 2.0;
            let [ru, rv, rw] = rec.recorded(x, y);
            worst = worst.max((ru as f64 - u).abs()).max((rv as f64 - v).abs());
            assert!(
                (rw as f64 * t - 1.0).abs() < 1e-3,
                "gl_FragCoord.w at ({x}, {y})"
            );
            // How far from screen-linear v is: v's screen-linear value along this
            // column would be proportional to y.
            nonlinearity = nonlinearity.max((v - (dy / tan * 0.5 + 0.5)).abs());
            checked += 1;
        }
    }
    assert!(checked > 10_000, "only {checked} pixels covered");
    assert!(worst < 2e-3, "largest error {worst}");
    assert!(
        nonlinearity > 0.05,
        "the scene does not exercise perspective"
    );
}

fn flat_square(z: f32, color: [f32; 4], id: u32, half: f32, offset: f32) -> FlatQuad {
    quad(
        [
            Vec3::new(-half + offset, -half, z),
            Vec3::new(half + offset, -half, z),
            Vec3::new(half + offset, half, z),
            Vec3::new(-half + offset, half, z),
        ],
        color,
        id,
        2.0,
    )
}

#[test]
fn depth_test_keeps_nearest() {
    let (w, h) = (64, 64);
    let near = flat_square(-0.5, [1.0, 0.0, 0.0, 1.0], 1, 0.6, -0.2);
    let far = flat_square(0.5, [0.0, 1.0, 0.0, 1.0], 2, 0.6, 0.2);
    let mut results = Vec::new();
    for order in [[near, far], [far, near]] {
        let program = FlatQuads::new(&order, Mat4::IDENTITY);
        let mut fb = Framebuffer::new(w, h, BG).unwrap();
        run(&mut fb, &State::default(), &program, 2);
        let centre = fb.index(32, 32);
        assert_eq!(fb.ids()[centre], 1);
        assert_eq!(fb.color()[centre], [255, 0, 0, 255]);
        // z_ndc = -0.5 -> window depth 0.25.
        assert_eq!(fb.depth()[centre], 0.25);
        results.push(fb);
    }
    assert_eq!(
        results[0], results[1],
        "the nearest wins whatever the order"
    );
}

#[test]
fn blending_is_in_submission_order() {
    let (w, h) = (64, 64);
    let colors = [
        [1.0, 0.0, 0.0, 0.5],
        [0.0, 1.0, 0.0, 0.3],
        [0.0, 0.0, 1.0, 0.7],
    ];
    let squares: Vec<FlatQuad> = colors
        .iter()
        .enumerate()
        .map(|(k, &c)| flat_square(0.0, c, k as u32 + 1, 0.5, k as f32 * 0.1))
        .collect();
    let state = State {
        depth_test: false,
        blend: true,
        ..State::default()
    };
    let render = |qs: &[FlatQuad]| {
        let mut fb = Framebuffer::new(w, h, [20, 40, 60, 255]).unwrap();
        run(
            &mut fb,
            &state,
            &FlatQuads::new(qs, Mat4::IDENTITY),
            qs.len(),
        );
        fb
    };
    let fb = render(&squares);
    let mut expect = [20, 40, 60, 255];
    for c in colors {
        expect = blend_src_over(c, expect);
    }
    let centre = fb.index(34, 32);
    assert_eq!(fb.color()[centre], expect);
    assert_eq!(fb.ids()[centre], 3, "the last fragment's id");
    let reversed: Vec<FlatQuad> = squares.iter().rev().copied().collect();
    assert_ne!(
        render(&reversed).color()[centre],
        expect,
        "order must matter here"
    );
}

#[test]
fn back_faces_are_culled_only_when_asked() {
    let (w, h) = (32, 32);
    let mut back = flat_square(0.0, [1.0; 4], 1, 0.5, 0.0);
    back.corners.swap(1, 3); // clockwise on screen
    let quads = [back];
    for (cull, expect) in [(false, 1), (true, 0)] {
        let mut fb = Framebuffer::new(w, h, BG).unwrap();
        let state = State {
            cull_back: cull,
            ..State::default()
        };
        run(&mut fb, &state, &FlatQuads::new(&quads, Mat4::IDENTITY), 1);
        assert_eq!(fb.ids()[fb.index(16, 16)], expect);
    }
}

#[test]
fn point_mode_draws_a_square_per_generated_point() {
    let (w, h) = (64, 64);
    let quads = [flat_square(0.0, [1.0; 4], 1, 0.75, 0.0)];
    let mut program = FlatQuads::new(&quads, Mat4::IDENTITY);
    program.point_mode = true;
    let mut fb = Framebuffer::new(w, h, BG).unwrap();
    let state = State {
        point_size: 3.0,
        depth_test: false,
        ..State::default()
    };
    let stats = run(&mut fb, &state, &program, 1);
    // Level 2 everywhere: a 3 x 3 lattice of points, well apart, 9 pixels each.
    assert_eq!(stats.points_in, 9);
    assert_eq!(stats.fragments_shaded, 81);
    assert_eq!(fb.ids().iter().filter(|&&i| i == 1).count(), 81);
}

#[test]
fn one_thread_and_many_threads_give_identical_bytes() {
    let (w, h) = (300, 200);
    let proj = Mat4::perspective_rh_gl(1.1, w as f32 / h as f32, 0.2, 40.0);
    let view = Mat4::look_at_rh(Vec3::new(0.5, -3.0, 1.5), Vec3::new(0.0, 2.0, 0.0), Vec3::Z);
    // A tessellated ground crossing the near plane, then overlapping, translucent,
    // depth-tested quads standing on it.
    let mut quads = grid(
        6,
        Vec3::new(-6.0, -6.0, 0.0),
        Vec3::new(6.0, 12.0, 0.0),
        true,
    );
    for k in 0..40 {
        let (x, y) = ((k % 8) as f32 * 0.7 - 2.5, (k / 8) as f32 * 0.9);
        quads.push(FlatQuad {
            corners: [
                Vec3::new(x, y, 0.0),
                Vec3::new(x + 1.3, y + 0.4, 0.0),
                Vec3::new(x + 1.3, y + 0.4, 1.5),
                Vec3::new(x, y, 1.5),
            ],
            color: [
                (k % 3) as f32 * 0.4,
                (k % 5) as f32 * 0.2,
                0.8,
                0.35 + (k % 4) as f32 * 0.15,
            ],
            id: 1000 + k,
            outer: [3.3, 5.7, 2.2, 7.9],
            inner: [4.5, 3.1],
        });
    }
    let mut program = FlatQuads::new(&quads, proj * view);
    program.spacing = Spacing::FractionalOdd;
    let state = State {
        blend: true,
        ..State::default()
    };
    let render = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let mut fb = Framebuffer::new(w, h, [10, 20, 30, 255]).unwrap();
            let stats = run(&mut fb, &state, &program, quads.len());
            (fb, stats)
        })
    };
    let (one, s1) = render(1);
    for threads in [2, 4, 7] {
        let (many, sn) = render(threads);
        assert_eq!(
            one.color(),
            many.color(),
            "{threads} threads: colour differs"
        );
        assert_eq!(
            one.depth().iter().map(|d| d.to_bits()).collect::<Vec<_>>(),
            many.depth().iter().map(|d| d.to_bits()).collect::<Vec<_>>(),
            "{threads} threads: depth differs"
        );
        assert_eq!(one.ids(), many.ids(), "{threads} threads: ids differ");
        assert_eq!(s1, sn);
    }
    assert!(s1.triangles_clipped > 0 && s1.fragments_shaded > (w * h) as u64 / 2);
}

/// A draw of more patches than the largest batch holds streams through in several; its
/// pixels must be those of the same patches drawn as consecutive smaller draws, each
/// within one batch: translucent, depth-tested quads scattered so that patches of
/// different batches overlap, where any change of order changes the blend.
#[test]
fn a_draw_of_several_batches_equals_its_patches_drawn_in_order() {
    let (w, h) = (160, 120);
    let n = 2 * BATCH_PATCHES as usize + 1234;
    let mut seed = 0x9e37_79b9_7f4a_7c15u64;
    let mut next = || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 40) as f32 / (1u64 << 24) as f32
    };
    let quads: Vec<FlatQuad> = (0..n)
        .map(|k| {
            let (x, y, z) = (next() * 2.2 - 1.1, next() * 2.2 - 1.1, next() * 1.8 - 0.9);
            let s = 0.02 + 0.1 * next();
            FlatQuad {
                corners: [
                    Vec3::new(x, y, z),
                    Vec3::new(x + s, y, z),
                    Vec3::new(x + s, y + s, z),
                    Vec3::new(x, y + s, z),
                ],
                color: [next(), next(), next(), 0.2 + 0.6 * next()],
                id: k as u32 + 1,
                outer: [1.0 + 3.0 * next(); 4],
                inner: [2.0; 2],
            }
        })
        .collect();
    let state = State {
        blend: true,
        depth_func: DepthFunc::LessEqual,
        ..State::default()
    };
    let mut whole = Framebuffer::new(w, h, [10, 20, 30, 255]).unwrap();
    let stats = run(
        &mut whole,
        &state,
        &FlatQuads::new(&quads, Mat4::IDENTITY),
        n,
    );
    assert_eq!(stats.patches, n as u64);
    let mut parts = Framebuffer::new(w, h, [10, 20, 30, 255]).unwrap();
    let mut sum = Stats::default();
    for part in quads.chunks(1000) {
        sum += run(
            &mut parts,
            &state,
            &FlatQuads::new(part, Mat4::IDENTITY),
            part.len(),
        );
    }
    assert_eq!(whole.color(), parts.color(), "colour differs");
    assert_eq!(
        whole
            .depth()
            .iter()
            .map(|d| d.to_bits())
            .collect::<Vec<_>>(),
        parts
            .depth()
            .iter()
            .map(|d| d.to_bits())
            .collect::<Vec<_>>(),
        "depth differs"
    );
    assert_eq!(whole.ids(), parts.ids(), "ids differ");
    assert_eq!(stats.fragments_shaded, sum.fragments_shaded);
    // The scene is one where order shows: reversed, the blend differs.
    let reversed: Vec<FlatQuad> = quads.iter().rev().copied().collect();
    let mut back = Framebuffer::new(w, h, [10, 20, 30, 255]).unwrap();
    run(
        &mut back,
        &state,
        &FlatQuads::new(&reversed, Mat4::IDENTITY),
        n,
    );
    assert_ne!(whole.color(), back.color());
}

#[test]
fn isolines_draw_one_pixel_per_column_per_line() {
    let (w, h) = (64, 64);
    let mut q = flat_square(0.0, [1.0; 4], 1, 1.0, 0.0);
    q.outer = [4.0, 8.0, 0.0, 0.0]; // 4 lines of 8 segments
    let quads = [q];
    let mut program = FlatQuads::new(&quads, Mat4::IDENTITY);
    program.domain = dunetess::tess::Domain::Isolines;
    let mut fb = Framebuffer::new(w, h, BG).unwrap();
    let stats = run(&mut fb, &no_depth(), &program, 1);
    assert_eq!(stats.lines_in, 32);
    // Lines at v = 0, 1/4, 1/2, 3/4: window y 0, 16, 32, 48, each on a row boundary,
    // which the pipeline's lower-left rule (as llvmpipe) gives to the row below: rows
    // 15, 31, 47, and the first line's row -1 is off the framebuffer. Segments meet
    // without sharing a column.
    assert_eq!(stats.fragments_shaded, 3 * w as u64);
    for y in [15, 31, 47] {
        assert!((0..w).all(|x| fb.ids()[fb.index(x, y)] == 1), "row {y}");
    }
}
