//! LR B-spline speed, on the same work as `benches/lr_compare.py` gives LRSplines:
//! value + first derivatives at 10,000 points of a Weyl sequence on a 50x50 bicubic
//! surface (fast Bezier path single-threaded and batched on rayon, and the reference
//! basis path), and one refinement call (5 elements, full span, ids from splitmix64)
//! as the surface grows.
//!
//! `LR_SWEEP_CSV=path cargo bench --bench lr` instead refines from 100 functions to
//! 20,000 (or `LR_SWEEP_TARGET`) with that shared sequence and writes
//! `functions_before,seconds` per call.

use criterion::{Criterion, criterion_group};
use dunetess::lr::{Evaluator, LrSurface, RefineOptions};
use std::hint::black_box;
use std::time::Instant;

fn surface(n: usize) -> LrSurface {
    let mut k = vec![0.0; 4];
    k.extend((1..n - 3).map(|i| i as f64));
    k.extend([(n - 3) as f64; 4]);
    let c: Vec<f64> = (0..n * n * 3)
        .map(|i| ((i * 7919) % 1000) as f64 / 1000.0)
        .collect();
    LrSurface::from_tensor([4, 4], &k, &k, &c, 3).expect("tensor")
}

/// The point sequence of `lrsplines_tool.cpp` and `lr_compare.py`.
fn points(s: &LrSurface, n: usize) -> Vec<[f64; 2]> {
    let d = s.domain();
    (0..n)
        .map(|i| {
            let a = (0.5 + i as f64 * 0.618_033_988_749_894_9) % 1.0;
            let b = (0.5 + i as f64 * 0.754_877_666_246_692_7) % 1.0;
            [d[0] + (d[1] - d[0]) * a, d[2] + (d[3] - d[2]) * b]
        })
        .collect()
}

/// splitmix64, as in `lrsplines_tool.cpp`.
fn splitmix(x: &mut u64) -> u64 {
    *x = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *x;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

fn next_ids(s: &LrSurface, seed: &mut u64) -> Vec<usize> {
    (0..5)
        .map(|_| (splitmix(seed) % s.num_elements() as u64) as usize)
        .collect()
}

fn eval(c: &mut Criterion) {
    let s = surface(50);
    let pts = points(&s, 10_000);
    let ev = Evaluator::new(&s).expect("fresh supports");
    let mut out = vec![0.0; 9];
    c.bench_function("lr_eval_bezier_d1_10k", |b| {
        b.iter(|| {
            for p in &pts {
                ev.evaluate_into(p[0], p[1], 1, &mut out);
                black_box(&out);
            }
        })
    });
    let big = points(&s, 1_000_000);
    let mut outs = vec![0.0; big.len() * 9];
    for threads in [1, 2, 4, 8, 16] {
        if threads > std::thread::available_parallelism().map_or(1, |n| n.get()) {
            break;
        }
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("pool");
        c.bench_function(&format!("lr_eval_batch_d1_1m_{threads}_threads"), |b| {
            b.iter(|| pool.install(|| black_box(ev.evaluate_batch(&big, 1, &mut outs))))
        });
    }
    c.bench_function("lr_eval_basis_10k", |b| {
        b.iter(|| {
            for p in &pts {
                let _ = black_box(s.evaluate(p[0], p[1]));
            }
        })
    });
}

fn grown(target: usize) -> (LrSurface, u64) {
    let mut s = surface(10);
    let mut seed = 4u64;
    while s.num_basis() < target {
        let ids = next_ids(&s, &mut seed);
        s.refine_elements(&ids, &RefineOptions::default())
            .expect("refine");
    }
    (s, seed)
}

fn refine(c: &mut Criterion) {
    for target in [200usize, 5_000, 15_000] {
        let (s, seed) = grown(target);
        c.bench_function(&format!("lr_refine_5_elements_at_{target}"), |b| {
            b.iter_batched(
                || s.clone(),
                |mut t| {
                    let ids = next_ids(&t, &mut seed.clone());
                    t.refine_elements(&ids, &RefineOptions::default())
                        .expect("refine");
                    t
                },
                criterion::BatchSize::LargeInput,
            )
        });
    }
}

fn sweep(path: &str, target: usize) {
    let mut s = surface(10);
    let mut seed = 4u64;
    let mut csv = String::from("functions_before,seconds\n");
    while s.num_basis() < target {
        let ids = next_ids(&s, &mut seed);
        let before = s.num_basis();
        let t = Instant::now();
        s.refine_elements(&ids, &RefineOptions::default())
            .expect("refine");
        csv.push_str(&format!("{before},{:.9}\n", t.elapsed().as_secs_f64()));
    }
    csv.push_str(&format!(
        "# final {} {} {}\n",
        s.num_basis(),
        s.num_lines(),
        s.num_elements()
    ));
    std::fs::write(path, csv).expect("write sweep");
}

criterion_group!(benches, eval, refine);

fn main() {
    let target = std::env::var("LR_SWEEP_TARGET")
        .ok()
        .and_then(|t| t.parse().ok())
        .unwrap_or(20_000);
    if let Ok(path) = std::env::var("LR_SWEEP_CSV") {
        sweep(&path, target);
        return;
    }
    benches();
    Criterion::default().configure_from_args().final_summary();
}
