//! Refinement gives the same bits as before the indexes of `lr::line_index` and
//! `lr::knot_table` and the interior placement of `lr::index` (the hashes were taken from
//! meshes compared bit for bit with that code's): every function (id,
//! knots, weight, coefficient), mesh line (file order) and element (rectangle, support
//! ids) after refinement sequences that use every strategy, multiplicities 1 and 2,
//! orders 2-4, `refine_by_error`, `refine_functions` and hand-made lines. The speed work
//! on the indexes and on line insertion must not move one bit of them; a change that
//! does changes what LRSplines' sequences give, and has to say why.

use dunetess::lr::{LrSurface, MeshLine, RefineOptions, Strategy};
use sha2::{Digest, Sha256};

fn hash(s: &LrSurface) -> String {
    let mut h = Sha256::new();
    for (id, b) in s.basis() {
        h.update(id.to_le_bytes());
        for x in b
            .knots_u
            .iter()
            .chain(&b.knots_v)
            .chain([&b.weight])
            .chain(&b.coef)
        {
            h.update(x.to_bits().to_le_bytes());
        }
    }
    for l in s.lines() {
        h.update([l.const_dir.index() as u8]);
        for x in [l.value, l.start, l.stop] {
            h.update(x.to_bits().to_le_bytes());
        }
        h.update(l.multiplicity.to_le_bytes());
    }
    for e in s.elements() {
        for x in e.rect {
            h.update(x.to_bits().to_le_bytes());
        }
        for b in &e.support {
            h.update(b.to_le_bytes());
        }
        h.update([0xff]);
    }
    h.finalize().iter().map(|b| format!("{b:02x}")).collect()
}

/// splitmix64, as in `benches/lr.rs`.
fn splitmix(x: &mut u64) -> u64 {
    *x = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *x;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

fn surface(n: usize, order: usize) -> LrSurface {
    let mut k = vec![0.0; order];
    k.extend((1..n - order + 1).map(|i| i as f64));
    k.extend(vec![(n - order + 1) as f64; order]);
    let c: Vec<f64> = (0..n * n * 3)
        .map(|i| ((i * 7919) % 1000) as f64 / 1000.0)
        .collect();
    LrSurface::from_tensor([order, order], &k, &k, &c, 3).expect("tensor")
}

fn check(got: &[(String, String)], want: &[(&str, &str)]) {
    let got: Vec<(&str, &str)> = got.iter().map(|(a, b)| (a.as_str(), b.as_str())).collect();
    assert_eq!(got, want);
}

#[test]
fn the_bench_sweep_gives_the_same_meshes_bit_for_bit() {
    let mut s = surface(10, 4);
    let mut seed = 4u64;
    let mut got = Vec::new();
    for mark in [300usize, 2000, 8000] {
        while s.num_basis() < mark {
            let ids: Vec<usize> = (0..5)
                .map(|_| (splitmix(&mut seed) % s.num_elements() as u64) as usize)
                .collect();
            s.refine_elements(&ids, &RefineOptions::default())
                .expect("refine");
        }
        got.push((format!("{}", s.num_basis()), hash(&s)));
    }
    check(&got, WANT_SWEEP);
}

#[test]
fn every_strategy_gives_the_same_meshes_bit_for_bit() {
    let mut got = Vec::new();
    for (order, strategy, multiplicity, max_aspect_ratio, close_gaps) in [
        (3, Strategy::MinSpan, 1, 2.0, true),
        (2, Strategy::FullSpan, 1, 2.0, true),
        (3, Strategy::FullSpan, 2, 2.0, true),
        (4, Strategy::MinSpan, 1, 1.5, false),
        (3, Strategy::Structured, 1, 2.0, true),
    ] {
        let mut s = surface(8, order);
        let mut seed = 11u64 + order as u64;
        let opts = RefineOptions {
            strategy,
            multiplicity,
            max_aspect_ratio,
            close_gaps,
        };
        for call in 0..40 {
            if strategy == Strategy::Structured || call % 7 == 3 {
                let ids: Vec<u32> = s.basis().map(|(i, _)| i).collect();
                let pick: Vec<u32> = (0..3)
                    .map(|_| ids[(splitmix(&mut seed) % ids.len() as u64) as usize])
                    .collect();
                let o = RefineOptions {
                    strategy: Strategy::Structured,
                    ..opts
                };
                s.refine_functions(&pick, &o).expect("refine functions");
            } else if call % 5 == 4 {
                let errors: Vec<f64> = (0..s.num_elements())
                    .map(|_| (splitmix(&mut seed) % 100) as f64)
                    .collect();
                s.refine_by_error(&errors, 0.1, &opts)
                    .expect("refine by error");
            } else {
                let ids: Vec<usize> = (0..4)
                    .map(|_| (splitmix(&mut seed) % s.num_elements() as u64) as usize)
                    .collect();
                s.refine_elements(&ids, &opts).expect("refine elements");
            }
        }
        got.push((format!("o{order} {strategy:?} m{multiplicity}"), hash(&s)));
    }
    let mut s = surface(9, 3);
    let mut seed = 99u64;
    for _ in 0..200 {
        let mut r = |n: u64| (splitmix(&mut seed) % n) as f64;
        let (v, a) = (r(28) * 0.25, r(20) * 0.25);
        let b = (a + 0.25 + r(12) * 0.25).min(7.0);
        let m = 1 + r(3) as u32;
        let l = if r(2) == 0.0 {
            MeshLine::const_u(v, a, b, m)
        } else {
            MeshLine::const_v(v, a, b, m)
        };
        // Lines off the domain or above the order are refused and change nothing.
        let _ = s.insert_line(l);
    }
    got.push(("lines".to_string(), hash(&s)));
    check(&got, WANT_STRATEGIES);
}

const WANT_SWEEP: &[(&str, &str)] = &[
    (
        "335",
        "c41c3089faddd7dd8267cd0c672ff9b0daf38d7542e75e2d798f298356e17f96",
    ),
    (
        "2054",
        "b5cd0217277559d86f30201c6c212eb7b95cb04c2fc16f387f28323dd05e9497",
    ),
    (
        "8029",
        "8cf8fb6f901af623ef589539a6be93c6de763e804b030ac257e0a9c6d1b285aa",
    ),
];

const WANT_STRATEGIES: &[(&str, &str)] = &[
    (
        "o3 MinSpan m1",
        "ccc83347ed7c3ca2781b1d5c8db2c0cc35ad14c3b815c70a9e5d014f5b541600",
    ),
    (
        "o2 FullSpan m1",
        "d75c75cd80ada4fe9e3e845211853e9c4f13728e6f50f5495222e55278ae48f0",
    ),
    (
        "o3 FullSpan m2",
        "b735dd1d3da9466446fadcac12f8968cfa0edd066289e75819753972a7fde47f",
    ),
    (
        "o4 MinSpan m1",
        "62e7ba23cab946724ef6d5e05a51c3681dfd886f3c308d05b7891f7156011a37",
    ),
    (
        "o3 Structured m1",
        "70a71d3122c86bd3eb6d2760c821c30dee29ef4e6a0dad2fdf104c3dc35a051a",
    ),
    (
        "lines",
        "60fb1b8c9d9cdab2f609f2c48ef719f24eb487abb5589962340946dbb64e1fad",
    ),
];
