//! The CPU oracle's frame time on the glyphs' LOD trade-off scene
//! (`dunetess::figures::lod::LOD_SCENE`, 640x480, a few hundred glyphs) at each LOD
//! factor of `LOD_FACTORS`.
//!
//! `cargo bench --bench glyph_lod`: one criterion benchmark per LOD factor.
//!
//! `GLYPH_LOD_CSV=docs/glyph-lod-tradeoff.csv cargo bench --bench glyph_lod` instead
//! measures each LOD factor (`figures::lod::measure`: glyphs, triangles, error), times
//! [`FRAMES`] frames after [`WARM_UP`] untimed ones, and writes the CSV that
//! `dunetess figures` draws as `docs/figures/glyphs-lod-tradeoff.png` and
//! `docs/glyphs.md` tabulates. The figures are drawn from the committed file, never
//! timed while drawing, so they are the same bytes on every run; rerun this on the
//! project's 2-core machine when the glyph program or the pipeline changes (a test says
//! when the committed rows no longer describe the code).

use std::hint::black_box;
use std::time::Instant;

use criterion::{Criterion, criterion_group};
use dunetess::figures::lod::{LOD_FACTORS, LodRow, at_lod, lod_scene, measure, to_csv};
use dunetess::layers::Layers;
use dunetess::{glyph, render};

// Frames are timed as the `dunetess` binary runs them: with its allocator (see
// src/main.rs), which keeps the per-patch buffers of one frame for the next.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

/// Untimed frames before the timed ones: the first frame pays for the allocator's
/// first pages and the tessellation cache.
const WARM_UP: usize = 2;

/// Timed frames per LOD factor; the median is written.
const FRAMES: usize = 21;

fn frames(c: &mut Criterion) {
    let base = lod_scene();
    for lod in LOD_FACTORS {
        let scene = at_lod(&base, lod);
        let prepared = glyph::prepare(&scene).expect("the LOD scene places");
        c.bench_function(&format!("glyph_lod_frame_{lod}px"), |b| {
            b.iter(|| black_box(render::render(&scene, Layers::glyphs(prepared.as_ref()))))
        });
    }
}

fn median_ms(scene: &dunetess::scene::Scene) -> f64 {
    let prepared = glyph::prepare(scene).expect("the LOD scene places");
    for _ in 0..WARM_UP {
        black_box(render::render(scene, Layers::glyphs(prepared.as_ref())));
    }
    let mut ms: Vec<f64> = (0..FRAMES)
        .map(|_| {
            let t = Instant::now();
            black_box(render::render(scene, Layers::glyphs(prepared.as_ref())));
            t.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    ms.sort_by(f64::total_cmp);
    ms[ms.len() / 2]
}

fn write_csv(path: &str) {
    let base = lod_scene();
    let rows: Vec<LodRow> = measure(&base)
        .expect("the LOD scene places")
        .into_iter()
        .map(|m| LodRow {
            measured: m,
            frame_ms: median_ms(&at_lod(&base, m.lod_factor)),
            frames: FRAMES,
            threads: rayon::current_num_threads(),
        })
        .collect();
    let csv = to_csv(&rows);
    print!("{csv}");
    std::fs::write(path, csv).expect("write the LOD CSV");
}

criterion_group!(benches, frames);

fn main() {
    if let Ok(path) = std::env::var("GLYPH_LOD_CSV") {
        write_csv(&path);
        return;
    }
    benches();
    Criterion::default().configure_from_args().final_summary();
}
