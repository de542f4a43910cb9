//! Rasterizer and pipeline throughput at 1920x1080 with the flat-quad program: many small
//! tessellated triangles (triangles per second), and large overlapping blended quads
//! (fragments per second).
//!
//! `cargo bench --bench raster`. Runs on the global rayon pool (all cores).

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use dunetess::pipeline::flat::{FlatQuad, FlatQuads};
use dunetess::pipeline::{Draw, State, Stats, draw};
use dunetess::raster::Framebuffer;
use glam::{Mat4, Vec3};

const W: u32 = 1920;
const H: u32 = 1080;

/// A ground plane in perspective, `n x n` patches tessellated at `level`.
fn ground(n: usize, level: f32) -> Vec<FlatQuad> {
    let mut quads = Vec::with_capacity(n * n);
    let s = 40.0 / n as f32;
    for j in 0..n {
        for i in 0..n {
            let (x, y) = (-20.0 + i as f32 * s, -2.0 + j as f32 * s);
            quads.push(FlatQuad {
                corners: [
                    Vec3::new(x, y, 0.0),
                    Vec3::new(x + s, y, 0.0),
                    Vec3::new(x + s, y + s, 0.0),
                    Vec3::new(x, y + s, 0.0),
                ],
                color: [(i % 7) as f32 / 6.0, (j % 5) as f32 / 4.0, 0.6, 1.0],
                id: (j * n + i + 1) as u32,
                outer: [level; 4],
                inner: [level; 2],
            });
        }
    }
    quads
}

/// `n` translucent quads covering most of the screen.
fn overdraw(n: usize) -> Vec<FlatQuad> {
    (0..n)
        .map(|k| {
            let o = k as f32 * 0.01;
            FlatQuad {
                corners: [
                    Vec3::new(-0.9 + o, -0.9, 0.0),
                    Vec3::new(0.9 + o, -0.9, 0.0),
                    Vec3::new(0.9 + o, 0.9, 0.0),
                    Vec3::new(-0.9 + o, 0.9, 0.0),
                ],
                color: [0.2, 0.5, (k % 4) as f32 / 3.0, 0.3],
                id: k as u32 + 1,
                outer: [1.0; 4],
                inner: [1.0; 2],
            }
        })
        .collect()
}

fn render(program: &FlatQuads<'_>, state: &State) -> Stats {
    let mut fb = Framebuffer::new(W, H, [0, 0, 0, 255]).unwrap();
    let d = Draw {
        program,
        input: &(),
        vertices: 4 * program.quads.len() as u32,
        instances: 1,
    };
    draw(&mut fb, state, &d)
}

fn bench(c: &mut Criterion) {
    let proj = Mat4::perspective_rh_gl(0.9, W as f32 / H as f32, 0.1, 200.0);
    let view = Mat4::look_at_rh(
        Vec3::new(0.0, -4.0, 3.0),
        Vec3::new(0.0, 10.0, 0.0),
        Vec3::Z,
    );
    let mut group = c.benchmark_group("raster_1920x1080");
    group.sample_size(10);

    let quads = ground(64, 8.0);
    let program = FlatQuads::new(&quads, proj * view);
    let state = State::default();
    let stats = render(&program, &state);
    eprintln!("tessellated ground: {stats:?}");
    group.throughput(Throughput::Elements(stats.triangles_in));
    group.bench_function("triangles/tessellated_ground", |b| {
        b.iter(|| render(&program, &state))
    });

    let quads = overdraw(16);
    let program = FlatQuads::new(&quads, Mat4::IDENTITY);
    let state = State {
        blend: true,
        depth_test: false,
        ..State::default()
    };
    let stats = render(&program, &state);
    eprintln!("blended overdraw: {stats:?}");
    group.throughput(Throughput::Elements(stats.fragments_shaded));
    group.bench_function("fragments/blended_overdraw", |b| {
        b.iter(|| render(&program, &state))
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
