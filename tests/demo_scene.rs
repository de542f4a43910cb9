//! The demo's dune field against the pipeline's correlation settings: each epoch of the
//! embedded survey fitted, trimmed and gridded as the pipeline does (in memory), the DEMs
//! correlated by `workflow::stages::default_correlate` and compared node by node with
//! the synth's true displacement. This pins the two choices the demo's accuracy rests
//! on, the dunes' wavelengths in the embedded spec and the pipeline's window: a window
//! that resolves the dunes measures them to within a pixel at all but a few of the
//! nodes it keeps, and a window far shorter than the dunes does not (docs/workflow.md,
//! "The earlier demo scene").

use dunetess::correlate::{CorrelateOptions, Reason, correlate};
use dunetess::field::Dem;
use dunetess::terrain::fit::{FitOptions, fit};
use dunetess::terrain::grid::sample;
use dunetess::terrain::synth::{SynthSpec, Truth, generate};
use dunetess::terrain::trim;
use dunetess::workflow::demo::{RESOLUTION, SPEC, TOLERANCE};
use dunetess::workflow::stages::default_correlate;

/// Every epoch's DEM, made as the pipeline makes it: fit to the demo's tolerance, trim
/// to the survey's outline, sample at the demo's resolution.
fn dems(spec: &SynthSpec) -> Vec<Dem> {
    let survey = generate(spec).unwrap();
    let opts = FitOptions {
        tolerance: TOLERANCE,
        ..FitOptions::default()
    };
    survey
        .epochs
        .iter()
        .map(|e| {
            let fitted = fit(&e.cloud, &opts, |_| {}).unwrap();
            let extent = trim(&e.cloud, None).unwrap();
            sample(&fitted.surface, &fitted.georef, RESOLUTION, Some(&extent)).unwrap()
        })
        .collect()
}

/// What one interval's correlation gives against the truth.
#[derive(Debug)]
struct Outcome {
    truth_nodes: usize,
    valid: usize,
    /// Valid nodes more than one cell off.
    off: usize,
    rms_m: f64,
    /// Nodes giving at least the component across the crests (valid or along-crest
    /// unresolved), the RMS of that component's error in cells and how many are a
    /// cell off.
    across: usize,
    across_rms_px: f64,
    across_off: usize,
}

fn measure(spec: &SynthSpec, dems: &[Dem], opts: &CorrelateOptions, a: usize, b: usize) -> Outcome {
    let truth = Truth::new(spec);
    let d = correlate(&dems[a], &dems[b], opts, |_| {}).unwrap();
    let [ox, oy] = spec.origin;
    let mut o = Outcome {
        truth_nodes: 0,
        valid: 0,
        off: 0,
        rms_m: 0.0,
        across: 0,
        across_rms_px: 0.0,
        across_off: 0,
    };
    let mut sq = 0.0;
    let mut sq_across = 0.0;
    for l in 0..d.height {
        for k in 0..d.width {
            let x = d.origin[0] + k as f64 * d.node_step_m[0] - ox;
            let y = d.origin[1] - l as f64 * d.node_step_m[1] - oy;
            let t = truth.displacement(a, b, x, y);
            if !t[0].is_finite() {
                continue;
            }
            o.truth_nodes += 1;
            let n = l * d.width + k;
            if matches!(d.reason(k, l), Reason::Valid | Reason::AlongCrest) {
                // The truth seen along the node's normal.
                let a = f64::from(d.normal_angle[n]).to_radians();
                let e = (f64::from(d.normal[n]) - (t[0] * a.cos() + t[1] * a.sin())) / RESOLUTION;
                o.across += 1;
                sq_across += e * e;
                o.across_off += usize::from(e.abs() > 1.0);
            }
            if d.reason(k, l) != Reason::Valid {
                continue;
            }
            o.valid += 1;
            let e = [f64::from(d.east[n]) - t[0], f64::from(d.north[n]) - t[1]];
            let e2 = e[0] * e[0] + e[1] * e[1];
            sq += e2;
            if e2.sqrt() > RESOLUTION {
                o.off += 1;
            }
        }
    }
    o.rms_m = (sq / o.valid.max(1) as f64).sqrt();
    o.across_rms_px = (sq_across / o.across.max(1) as f64).sqrt();
    o
}

fn demo_spec() -> SynthSpec {
    serde_json::from_str(SPEC).unwrap()
}

#[test]
fn the_demo_dunes_are_measured_within_a_pixel_at_99_percent_of_the_valid_nodes() {
    let spec = demo_spec();
    let dems = dems(&spec);
    let opts = default_correlate();
    for (a, b) in [(0, 1), (1, 2), (0, 2)] {
        let o = measure(&spec, &dems, &opts, a, b);
        eprintln!("epochs {a} to {b}: {o:?}");
        assert!(o.truth_nodes > 2000, "{o:?}");
        // Most of the nodes without a valid match have nodata within their window (the
        // survey's outline, its hole) or straight crests flagged ambiguous.
        assert!(o.valid * 6 >= o.truth_nodes, "too few valid nodes: {o:?}");
        assert!(o.off * 100 < o.valid, "more than 1% a pixel off: {o:?}");
        assert!(o.rms_m < 0.5 * RESOLUTION, "RMS over half a pixel: {o:?}");
        // The component across the crests: measured where the full vector is, and
        // where straight crests leave only it (docs/workflow.md, "The demo").
        assert!(o.across_rms_px <= 0.1, "across RMS over 0.1 px: {o:?}");
        assert!(
            o.across_off * 100 < o.across,
            "more than 1% a pixel off: {o:?}"
        );
        // At least the across-crest component on 85 % of the truth nodes, on every
        // interval. An inherited ambiguity judged without the match's own ridge left 1
        // to 3 (shifts of 3 to 7 px) at 41 %, and one whose rival of the whole range
        // lay on that ridge at 82 %.
        assert!(
            o.across * 100 >= o.truth_nodes * 85,
            "across under 85%: {o:?}"
        );
        if b == a + 1 {
            assert!(
                o.valid * 10 >= o.truth_nodes * 3,
                "full vectors under 30%: {o:?}"
            );
        }
    }
}

#[test]
fn a_window_far_shorter_than_the_dunes_is_wrong_at_many_valid_nodes() {
    // The demo's earlier scene: the same field with the generator's default large
    // dunes (250 m to 1 km, motion up to 35 degrees off the crest normal) and a 62 m
    // window. Its stoss flanks are near-quadratic over a window, which a plane-removed
    // NCC cannot place, so the valid nodes are often more than a pixel off: the
    // window, not the correlation, is what the demo's accuracy depends on.
    let spec = SynthSpec {
        large_wavelength: [250.0, 1000.0],
        obliquity: 35.0,
        epochs: 2,
        ..demo_spec()
    };
    let opts = CorrelateOptions {
        window: 31,
        ..default_correlate()
    };
    let o = measure(&spec, &dems(&spec), &opts, 0, 1);
    eprintln!("epochs 0 to 1: {o:?}");
    assert!(o.valid > 100, "{o:?}");
    assert!(o.off * 10 > o.valid, "fewer than 10% a pixel off: {o:?}");
}
