//! dunetess's LR B-splines against SINTEF's LRSplines: the files, values, derivatives,
//! refinement counts and Bezier extraction written by `tests/data/lr/make_reference.py`.

use std::path::PathBuf;

use dunetess::lr::{LrSurface, MeshLine, RefineOptions, Strategy, io};
use serde_json::Value;

const CASES: &[&str] = &[
    "tp_o2_d1",
    "tp_o3_d3_nonuniform",
    "tp_o4_o3_d1_mult",
    "example_fullspan",
    "example_minspan",
    "example_structured",
    "lines_mult",
    "corner_o3_d1",
    "random_fullspan",
    "random_minspan",
    "error_fullspan",
    "error_minspan",
    "error_structured",
    // Line sequences from LRSplines' own regression tests (test/RefinementUnchanged).
    "article_example",
    "lindep_elongation",
    "lindep_newline",
];

fn dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/lr")
}

fn load(case: &str) -> (String, Value) {
    let lr = std::fs::read_to_string(dir().join(format!("{case}.lr"))).expect("reference .lr");
    let js = std::fs::read_to_string(dir().join(format!("{case}.json"))).expect("reference .json");
    (lr, serde_json::from_str(&js).expect("reference json"))
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .expect("array")
        .iter()
        .map(|x| x.as_f64().expect("number"))
        .collect()
}

fn strategy(v: &Value) -> Strategy {
    match v.as_str().expect("strategy") {
        "minspan" => Strategy::MinSpan,
        "structured" => Strategy::Structured,
        _ => Strategy::FullSpan,
    }
}

/// Agreement to 1e-12 relative to the size of the quantity (values and derivatives of
/// different orders have different scales, so each is compared with its own magnitude,
/// floored at 1 so that values near zero are compared absolutely).
fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * b.abs().max(1.0)
}

fn check_values(s: &LrSurface, js: &Value, what: &str) {
    let dim = s.dim();
    let pts = js["points"].as_array().expect("points");
    let vals = js["values"].as_array().expect("values");
    for (p, want) in pts.iter().zip(vals) {
        let p = floats(p);
        let want = floats(want);
        let got = s.evaluate(p[0], p[1]).expect("point in domain");
        // LRSplines lays out [derivative][dim], as dunetess does.
        assert_eq!(got.len(), 6 * dim);
        for k in 0..6 * dim {
            assert!(
                close(got[k], want[k]),
                "{what}: at {p:?} entry {k}: {} vs LRSplines {}",
                got[k],
                want[k]
            );
        }
    }
}

fn replay(js: &Value) -> LrSurface {
    let order = floats(&js["order"]);
    let mut s = LrSurface::from_tensor(
        [order[0] as usize, order[1] as usize],
        &floats(&js["knots_u"]),
        &floats(&js["knots_v"]),
        &floats(&js["coefs"]),
        js["dim"].as_u64().expect("dim") as usize,
    )
    .expect("tensor product");
    let name = js["name"].as_str().expect("name");
    for (i, (op, want)) in js["ops"]
        .as_array()
        .expect("ops")
        .iter()
        .zip(js["counts"].as_array().expect("counts"))
        .enumerate()
    {
        match op["op"].as_str().expect("op") {
            "elements" => {
                let ids: Vec<usize> = floats(&op["ids"]).iter().map(|&x| x as usize).collect();
                let opts = RefineOptions {
                    strategy: strategy(&op["strategy"]),
                    ..Default::default()
                };
                s.refine_elements(&ids, &opts).expect("refine elements");
            }
            "functions" => {
                let ids: Vec<u32> = op["knots"]
                    .as_array()
                    .expect("knots")
                    .iter()
                    .map(|k| {
                        let (ku, kv) = (floats(&k[0]), floats(&k[1]));
                        s.basis()
                            .find(|(_, b)| b.knots_u == ku && b.knots_v == kv)
                            .expect("function by knots")
                            .0
                    })
                    .collect();
                let opts = RefineOptions {
                    strategy: Strategy::Structured,
                    ..Default::default()
                };
                s.refine_functions(&ids, &opts).expect("refine functions");
            }
            "line" => {
                let (v, a, b) = (
                    op["value"].as_f64().unwrap(),
                    op["start"].as_f64().unwrap(),
                    op["stop"].as_f64().unwrap(),
                );
                let m = op["mult"].as_u64().unwrap() as u32;
                let l = if op["dir"].as_u64() == Some(0) {
                    MeshLine::const_u(v, a, b, m)
                } else {
                    MeshLine::const_v(v, a, b, m)
                };
                s.insert_line(l).expect("insert line");
            }
            "error" => {
                let opts = RefineOptions {
                    strategy: strategy(&op["strategy"]),
                    ..Default::default()
                };
                s.refine_by_error(&floats(&op["errors"]), op["beta"].as_f64().unwrap(), &opts)
                    .expect("refine by error");
            }
            other => panic!("unknown op {other}"),
        }
        let want = floats(want);
        let got = [s.num_basis(), s.num_lines(), s.num_elements()];
        assert_eq!(
            got.map(|x| x as f64),
            [want[0], want[1], want[2]],
            "{name}: counts (functions, lines, elements) after op {i}"
        );
    }
    s
}

#[test]
fn reads_every_reference_file_and_matches_lrsplines_values() {
    for case in CASES {
        let (lr, js) = load(case);
        let s = io::read(&lr).unwrap_or_else(|e| panic!("{case}: {e}"));
        check_values(&s, &js, case);
    }
}

#[test]
fn same_refinement_sequence_gives_lrsplines_counts_and_surface() {
    for case in CASES {
        let (lr, js) = load(case);
        let s = replay(&js);
        check_values(&s, &js, case);
        // The same set of basis functions and elements as LRSplines wrote.
        let theirs = io::read(&lr).expect("reference");
        let key = |s: &LrSurface| {
            let mut k: Vec<Vec<u64>> = s
                .basis()
                .map(|(_, b)| {
                    b.knots_u
                        .iter()
                        .chain(&b.knots_v)
                        .map(|x| x.to_bits())
                        .collect()
                })
                .collect();
            k.sort();
            k
        };
        assert_eq!(key(&s), key(&theirs), "{case}: basis functions");
        let rects = |s: &LrSurface| {
            s.elements()
                .iter()
                .map(|e| e.rect.map(f64::to_bits))
                .collect::<Vec<_>>()
        };
        assert_eq!(
            rects(&s),
            rects(&theirs),
            "{case}: elements in LRSplines' order"
        );
    }
}

#[test]
fn writing_what_was_read_round_trips_bytes() {
    for case in CASES {
        let (lr, _) = load(case);
        let s = io::read(&lr).expect("reference");
        let once = io::write(&s);
        let again = io::write(&io::read(&once).expect("own output"));
        assert_eq!(once, again, "{case}");
    }
}

#[test]
fn bezier_extraction_matches_lrsplines() {
    for case in CASES {
        let (lr, js) = load(case);
        let s = io::read(&lr).expect("reference");
        for b in js["bezier"].as_array().expect("bezier") {
            let e = b["element"].as_u64().unwrap() as usize;
            assert_eq!(
                s.elements()[e].rect.to_vec(),
                floats(&b["rect"]),
                "{case}: element {e}"
            );
            let rows = s.bezier_extraction(e).expect("extraction");
            let el = &s.elements()[e];
            for (k, want) in b["support_knots"]
                .as_array()
                .unwrap()
                .iter()
                .zip(b["matrix"].as_array().unwrap())
            {
                let (ku, kv) = (floats(&k[0]), floats(&k[1]));
                let pos = el
                    .support
                    .iter()
                    .position(|&id| {
                        let f = s.basis_function(id).unwrap();
                        f.knots_u == ku && f.knots_v == kv
                    })
                    .expect("supported function by knots");
                for (g, w) in rows[pos].iter().zip(floats(want)) {
                    assert!(close(*g, w), "{case}: element {e}: {g} vs LRSplines {w}");
                }
            }
        }
    }
}

#[test]
fn cached_bezier_evaluator_matches_lrsplines() {
    for case in CASES {
        let (lr, js) = load(case);
        let s = io::read(&lr).expect("reference");
        let ev = dunetess::lr::Evaluator::new(&s).expect("fresh supports");
        let dim = s.dim();
        let mut out = vec![0.0; 6 * dim];
        for (p, want) in js["points"]
            .as_array()
            .unwrap()
            .iter()
            .zip(js["values"].as_array().unwrap())
        {
            let (p, want) = (floats(p), floats(want));
            assert!(ev.evaluate_into(p[0], p[1], 2, &mut out));
            for k in 0..6 * dim {
                // Bernstein evaluation rounds differently from the B-spline recursion:
                // on the smallest elements (width 1/64 in random_minspan) second
                // derivatives carry the rounding of the coefficients times 1/h^2, so
                // the fast path is held to 1e-10 relative; values and first
                // derivatives stay within 1e-12 (checked by `close` on k < 3 * dim).
                let ok = if k < 3 * dim {
                    close(out[k], want[k])
                } else {
                    (out[k] - want[k]).abs() <= 1e-10 * want[k].abs().max(1.0)
                };
                assert!(
                    ok,
                    "{case}: at {p:?} entry {k}: {} vs LRSplines {}",
                    out[k], want[k]
                );
            }
        }
    }
}

#[test]
fn lrsplines_article_example_gives_36_functions_13_lines_20_elements() {
    // Issue 4's example: knots 0 0 0 2 4 6 6 6 x 0 0 0 2 3 5 5 5 and the five lines of
    // LRSplines' test/RefinementUnchanged/article_example.inp, which LRSplines itself
    // takes to 36 functions, 13 mesh lines and 20 elements.
    let (_, js) = load("article_example");
    let counts = js["counts"].as_array().expect("counts");
    assert_eq!(
        counts.last().expect("ops"),
        &serde_json::json!([36, 13, 20])
    );
    let s = replay(&js);
    assert_eq!(
        (s.num_basis(), s.num_lines(), s.num_elements()),
        (36, 13, 20)
    );
}

#[test]
fn fast_evaluator_values_and_first_derivatives_match_lrsplines() {
    // derivs 0 and 1 take the unrolled Bernstein path for orders 2-4.
    for case in CASES {
        let (lr, js) = load(case);
        let s = io::read(&lr).expect("reference");
        let ev = dunetess::lr::Evaluator::new(&s).expect("fresh supports");
        let dim = s.dim();
        for derivs in [0, 1] {
            let mut out = vec![0.0; ev.stride(derivs)];
            for (p, want) in js["points"]
                .as_array()
                .unwrap()
                .iter()
                .zip(js["values"].as_array().unwrap())
            {
                let (p, want) = (floats(p), floats(want));
                assert!(ev.evaluate_into(p[0], p[1], derivs, &mut out));
                for k in 0..ev.stride(derivs) {
                    assert!(
                        close(out[k], want[k]),
                        "{case}: derivs {derivs} at {p:?} entry {k}: {} vs LRSplines {}",
                        out[k],
                        want[k]
                    );
                }
                assert_eq!(ev.element_at(p[0], p[1]), s.element_at(p[0], p[1]));
            }
            let _ = dim;
        }
    }
}
