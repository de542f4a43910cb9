//! The fast evaluator's batch path: the same bits for any thread count, and the same
//! bits as point-by-point evaluation.

use dunetess::lr::{EvalError, Evaluator, LrSurface, RefineOptions};

fn refined() -> LrSurface {
    let mut k = vec![0.0; 4];
    k.extend((1..20).map(f64::from));
    k.extend([20.0; 4]);
    let n = k.len() - 4;
    let c: Vec<f64> = (0..n * n * 3)
        .map(|i| ((i * 7919) % 1000) as f64 / 1000.0)
        .collect();
    let mut s = LrSurface::from_tensor([4, 4], &k, &k, &c, 3).expect("tensor");
    for round in 0..3 {
        let ids: Vec<usize> = (0..s.num_elements())
            .filter(|&e| s.elements()[e].umin() < 8.0 / f64::from(round + 1))
            .collect();
        s.refine_elements(&ids, &RefineOptions::default())
            .expect("refine");
    }
    s
}

fn points(s: &LrSurface, n: usize) -> Vec<[f64; 2]> {
    let d = s.domain();
    let mut pts: Vec<[f64; 2]> = (0..n)
        .map(|i| {
            let a = (0.5 + i as f64 * 0.618_033_988_749_894_9) % 1.0;
            let b = (0.5 + i as f64 * 0.754_877_666_246_692_7) % 1.0;
            [d[0] + (d[1] - d[0]) * a, d[2] + (d[3] - d[2]) * b]
        })
        .collect();
    // Corners, knot lines, and two points outside.
    pts.extend([
        [d[0], d[2]],
        [d[1], d[3]],
        [1.0, 2.0],
        [d[1] + 1.0, 0.0],
        [f64::NAN, 0.0],
    ]);
    pts
}

#[test]
fn batch_results_are_bit_identical_for_any_thread_count() {
    let s = refined();
    let ev = Evaluator::new(&s).expect("fresh supports");
    let pts = points(&s, 20_000);
    for derivs in [0, 1, 2] {
        let k = ev.stride(derivs);
        let mut single = vec![0.0; pts.len() * k];
        for (p, o) in pts.iter().zip(single.chunks_exact_mut(k)) {
            if !ev.evaluate_into(p[0], p[1], derivs, o) {
                o.fill(f64::NAN);
            }
        }
        for threads in [1, 2, 3, 8] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .expect("pool");
            let mut out = vec![0.0; pts.len() * k];
            let missed = pool.install(|| ev.evaluate_batch(&pts, derivs, &mut out));
            assert_eq!(missed, 2);
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert!(
                bits(&out) == bits(&single),
                "{threads} threads, derivs {derivs}"
            );
        }
    }
}

#[test]
fn fast_path_agrees_with_the_basis_path_on_a_refined_surface() {
    let s = refined();
    let ev = Evaluator::new(&s).expect("fresh supports");
    let mut out = vec![0.0; ev.stride(1)];
    for p in points(&s, 5_000) {
        let want = match s.evaluate(p[0], p[1]) {
            Ok(want) => want,
            Err(EvalError::OutsideDomain { .. }) => {
                assert!(!ev.evaluate_into(p[0], p[1], 1, &mut out));
                continue;
            }
            Err(e) => panic!("{p:?}: {e}"),
        };
        assert_eq!(ev.element_at(p[0], p[1]), s.element_at(p[0], p[1]));
        assert!(ev.evaluate_into(p[0], p[1], 1, &mut out));
        for k in 0..9 {
            assert!(
                (out[k] - want[k]).abs() <= 1e-12 * want[k].abs().max(1.0),
                "{p:?} {k}: {} vs {}",
                out[k],
                want[k]
            );
        }
    }
}
