//! Linear independence of LR B-spline bases, decided exactly, against LRSplines' verdicts
//! (`tests/data/lr/independence.json`, written by `make_reference.py` through
//! `lrsplines_tool.cpp`: its exact mapping-matrix test modulo 2^31-1).

use std::path::PathBuf;

use dunetess::lr::{LrSurface, MeshLine, RefineOptions, io};
use serde_json::Value;

fn dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/lr")
}

fn read(case: &str) -> LrSurface {
    let text = std::fs::read_to_string(dir().join(format!("{case}.lr"))).expect("reference .lr");
    io::read(&text).expect("valid .lr")
}

fn tensor(order: [usize; 2], ku: &[f64], kv: &[f64]) -> LrSurface {
    let n = (ku.len() - order[0]) * (kv.len() - order[1]);
    LrSurface::from_tensor(order, ku, kv, &vec![0.5; n], 1).expect("tensor")
}

#[test]
fn tensor_products_are_independent() {
    for (order, ku, kv) in [
        ([2, 2], vec![0., 0., 1., 2., 2.], vec![0., 0., 1., 1.]),
        (
            [3, 3],
            vec![0., 0., 0., 2., 4., 6., 6., 6.],
            vec![0., 0., 0., 2., 3., 5., 5., 5.],
        ),
        (
            [4, 3],
            vec![0., 0., 0., 0., 1., 2., 2., 2., 3., 4., 4., 4., 4.],
            vec![0., 0., 0., 1., 1., 2., 3., 3., 3.],
        ),
        (
            [5, 2],
            vec![0., 0., 0., 0., 0., 0.1, 0.35, 1., 1., 1., 1., 1.],
            vec![-1., -1., 0., 3., 3.],
        ),
    ] {
        let s = tensor(order, &ku, &kv);
        let r = s.linear_independence();
        assert!(r.independent(), "{order:?}: {r:?}");
        assert_eq!(r.rank, s.num_basis());
        assert_eq!(
            r.overloaded_elements, 0,
            "a tensor mesh has no overloaded element"
        );
    }
}

#[test]
fn verdicts_agree_with_lrsplines_on_every_reference_surface() {
    let js: Value = serde_json::from_str(
        &std::fs::read_to_string(dir().join("independence.json")).expect("independence.json"),
    )
    .expect("json");
    let cases = js.as_object().expect("object");
    assert!(cases.len() >= 16);
    for (case, v) in cases {
        let s = read(case);
        assert_eq!(
            s.num_basis() as u64,
            v["functions"].as_u64().unwrap(),
            "{case}"
        );
        let r = s.linear_independence();
        let theirs = v["mapping_matrix"].as_bool().unwrap();
        assert_eq!(r.independent(), theirs, "{case}: {r:?}");
        if v["overloading"].as_bool().unwrap() {
            // LRSplines' overloading test is only sufficient; when it says independent,
            // so must the exact test.
            assert!(r.independent(), "{case}");
        }
    }
}

#[test]
fn lrsplines_dependent_meshes_are_dependent_with_a_stated_deficit() {
    // LRSplines' regression tests expect both meshes to be dependent
    // (test/RefinementUnchanged/LinDep_elongation.reg, LinDep_newline.reg).
    for (case, functions) in [("lindep_elongation", 82), ("lindep_newline", 251)] {
        let r = read(case).linear_independence();
        assert_eq!(r.functions, functions);
        assert!(!r.independent(), "{case}: {r:?}");
        assert!(r.rank < r.functions);
        assert!(
            r.overloaded_elements > 0,
            "dependence needs an overloaded element"
        );
    }
}

#[test]
fn article_example_is_independent() {
    let r = read("article_example").linear_independence();
    assert_eq!(r.functions, 36);
    assert!(r.independent(), "{r:?}");
}

#[test]
fn full_span_refinement_keeps_independence_up_to_thousands_of_functions() {
    let k: Vec<f64> = [0.0; 3]
        .into_iter()
        .chain((1..8).map(f64::from))
        .chain([8.0; 3])
        .collect();
    let mut s = tensor([3, 3], &k, &k);
    let mut c = 8.0;
    while s.num_basis() < 2_000 {
        let ids: Vec<usize> = (0..s.num_elements())
            .filter(|&e| s.elements()[e].umin() < c && s.elements()[e].vmin() < c)
            .collect();
        s.refine_elements(&ids, &RefineOptions::default())
            .expect("refine");
        c *= 0.7;
    }
    let r = s.linear_independence();
    assert!(r.independent(), "{r:?}");
}

#[test]
fn dependence_found_by_lines_alone_matches_the_line_sequence_replayed() {
    // The LinDep_elongation sequence, inserted here line by line: the verdict follows
    // the mesh, not the file it came from.
    let ku = [0., 0., 0., 1., 2., 3., 6., 8., 9., 10., 10., 10.];
    let kv = [0., 0., 0., 1., 2., 4., 6., 7., 8., 8., 8.];
    let mut s = tensor([3, 3], &ku, &kv);
    assert!(s.is_linearly_independent());
    let lines = [
        (false, 3., 3., 9.),
        (true, 5., 2., 7.),
        (true, 7., 2., 6.),
        (false, 5., 1., 7.),
        (true, 4., 2., 5.),
        (true, 4., 1., 2.),
    ];
    for (i, &(const_u, x, a, b)) in lines.iter().enumerate() {
        let l = if const_u {
            MeshLine::const_u(x, a, b, 1)
        } else {
            MeshLine::const_v(x, a, b, 1)
        };
        s.insert_line(l).expect("line");
        // Only the last line makes the basis dependent.
        assert_eq!(
            s.is_linearly_independent(),
            i + 1 < lines.len(),
            "after line {i}"
        );
    }
    assert_eq!(
        (s.num_basis(), s.num_lines(), s.num_elements()),
        (82, 20, 61)
    );
}

#[test]
fn mesh_figure_surface_is_refined_and_independent() {
    let s = dunetess::figures::lr::mesh_figure_surface();
    assert!(s.num_basis() > 64);
    assert!(s.is_linearly_independent());
}

#[test]
fn lr_figures_are_written() {
    let dir = std::env::temp_dir().join(format!("dunetess-lr-fig-{}", std::process::id()));
    let data = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("docs");
    let out = dunetess::figures::lr::write_lr_figures(&dir, &data).expect("figures");
    assert!(out[0].ends_with("lr-mesh.png") && out[0].exists());
    assert!(out[1].ends_with("lr-refine-cost.png") && out[1].exists());
    let _ = std::fs::remove_dir_all(&dir);
}
