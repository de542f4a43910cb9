//! The transform-feedback capture of the primitive generator against the oracle, bit for
//! bit, on every domain and spacing, discarded patches, batched captures and a capture
//! buffer that must grow. Needs OpenGL; skips loudly without it (see
//! `gpu::context_or_skip`).

use dunetess::gpu::{TessCapture, context_or_skip};
use dunetess::tess::{Domain, Mode, Order, Spacing, TessParams, all_configurations, tessellate};

fn params(
    domain: Domain,
    spacing: Spacing,
    order: Order,
    point_mode: bool,
    outer: [f32; 4],
    inner: [f32; 2],
) -> TessParams {
    TessParams {
        domain,
        spacing,
        order,
        point_mode,
        outer,
        inner,
    }
}

fn bits(prims: &[Vec<[f32; 3]>]) -> Vec<Vec<[u32; 3]>> {
    prims
        .iter()
        .map(|p| p.iter().map(|v| v.map(f32::to_bits)).collect())
        .collect()
}

/// Compares bit for bit and, on a mismatch, says where the two first part.
fn assert_matches_oracle(cap: &mut TessCapture<'_>, p: &TessParams) {
    let gpu = cap.capture(p).expect("capture");
    let cpu = tessellate(p, Mode::D3d11).primitives();
    let (g, c) = (bits(&gpu), bits(&cpu));
    if g != c {
        let first = g
            .iter()
            .zip(&c)
            .position(|(a, b)| a != b)
            .unwrap_or(g.len().min(c.len()));
        panic!(
            "GPU and CPU differ for {p:?}: {} vs {} primitives; first difference at primitive {first}: \
             GPU {:?} CPU {:?}",
            gpu.len(),
            cpu.len(),
            gpu.get(first),
            cpu.get(first)
        );
    }
}

#[test]
fn quads_equal_ccw_match_oracle() {
    let Some(ctx) = context_or_skip("gpu_capture::quads_equal_ccw_match_oracle") else {
        return;
    };
    let mut cap = TessCapture::new(&ctx).unwrap();
    let p = params(
        Domain::Quads,
        Spacing::Equal,
        Order::Ccw,
        false,
        [2.0, 3.0, 4.0, 5.0],
        [3.0, 4.0],
    );
    assert!(!cap.capture(&p).unwrap().is_empty());
    assert_matches_oracle(&mut cap, &p);
}

#[test]
fn triangles_match_oracle() {
    let Some(ctx) = context_or_skip("gpu_capture::triangles_match_oracle") else {
        return;
    };
    let mut cap = TessCapture::new(&ctx).unwrap();
    for (spacing, order, outer, inner) in [
        (Spacing::Equal, Order::Cw, [2.0, 3.0, 4.0, 0.0], [5.0, 0.0]),
        (
            Spacing::FractionalOdd,
            Order::Ccw,
            [2.5, 3.7, 1.2, 0.0],
            [4.3, 0.0],
        ),
        (
            Spacing::FractionalEven,
            Order::Cw,
            [5.1, 2.0, 7.9, 0.0],
            [6.6, 0.0],
        ),
    ] {
        assert_matches_oracle(
            &mut cap,
            &params(Domain::Triangles, spacing, order, false, outer, inner),
        );
    }
}

#[test]
fn isolines_match_oracle() {
    let Some(ctx) = context_or_skip("gpu_capture::isolines_match_oracle") else {
        return;
    };
    let mut cap = TessCapture::new(&ctx).unwrap();
    for (spacing, outer) in [
        (Spacing::Equal, [3.0, 4.0, 0.0, 0.0]),
        (Spacing::FractionalOdd, [2.0, 5.5, 0.0, 0.0]),
        (Spacing::FractionalEven, [4.0, 3.3, 0.0, 0.0]),
    ] {
        assert_matches_oracle(
            &mut cap,
            &params(
                Domain::Isolines,
                spacing,
                Order::Ccw,
                false,
                outer,
                [0.0; 2],
            ),
        );
    }
}

#[test]
fn fractional_quads_and_point_mode_match_oracle() {
    let Some(ctx) = context_or_skip("gpu_capture::fractional_quads_and_point_mode_match_oracle")
    else {
        return;
    };
    let mut cap = TessCapture::new(&ctx).unwrap();
    for (spacing, order, pm) in [
        (Spacing::FractionalEven, Order::Cw, false),
        (Spacing::FractionalOdd, Order::Ccw, false),
        (Spacing::FractionalOdd, Order::Cw, true),
    ] {
        let p = params(
            Domain::Quads,
            spacing,
            order,
            pm,
            [1.5, 6.25, 3.0, 9.75],
            [7.5, 2.2],
        );
        assert_matches_oracle(&mut cap, &p);
    }
}

#[test]
fn discarded_patches_are_empty() {
    let Some(ctx) = context_or_skip("gpu_capture::discarded_patches_are_empty") else {
        return;
    };
    let mut cap = TessCapture::new(&ctx).unwrap();
    for outer in [
        [0.0, 3.0, 3.0, 3.0],
        [3.0, -1.0, 3.0, 3.0],
        [3.0, 3.0, f32::NAN, 3.0],
    ] {
        let p = params(
            Domain::Quads,
            Spacing::Equal,
            Order::Ccw,
            false,
            outer,
            [3.0, 3.0],
        );
        assert_eq!(
            cap.capture(&p).unwrap(),
            Vec::<Vec<[f32; 3]>>::new(),
            "{p:?}"
        );
        assert!(tessellate(&p, Mode::D3d11).primitives().is_empty(), "{p:?}");
    }
}

#[test]
fn capture_many_equals_one_by_one() {
    let Some(ctx) = context_or_skip("gpu_capture::capture_many_equals_one_by_one") else {
        return;
    };
    let mut cap = TessCapture::new(&ctx).unwrap();
    let mut all = Vec::new();
    for (i, (d, s, o, pm)) in all_configurations().into_iter().enumerate() {
        let l = 1.0 + i as f32 * 0.37;
        all.push(params(
            d,
            s,
            o,
            pm,
            [l, l + 1.3, l * 0.5 + 1.0, 2.0],
            [l + 0.6, 3.1],
        ));
        // A second patch with the same program, so that passes hold several draws.
        all.push(params(d, s, o, pm, [2.0, 2.0, 2.0, 2.0], [2.0, 2.0]));
    }
    let many = cap.capture_many(&all).unwrap();
    assert_eq!(many.len(), all.len());
    for (p, got) in all.iter().zip(&many) {
        assert_eq!(bits(got), bits(&cap.capture(p).unwrap()), "{p:?}");
    }
}

#[test]
fn largest_patches_fit_and_buffer_grows() {
    let Some(ctx) = context_or_skip("gpu_capture::largest_patches_fit_and_buffer_grows") else {
        return;
    };
    let mut cap = TessCapture::new(&ctx).unwrap();
    let big = params(
        Domain::Quads,
        Spacing::FractionalOdd,
        Order::Ccw,
        false,
        [64.0; 4],
        [64.0; 2],
    );
    // Enough level-64 patches to overflow the initial buffer within one pass.
    let many = cap.capture_many(&vec![big; 40]).unwrap();
    let one = cap.capture(&big).unwrap();
    assert!(many.iter().all(|m| bits(m) == bits(&one)));
    // A buffer too small for even one patch must grow, not truncate.
    cap.resize_buffer(4096).unwrap();
    assert_eq!(bits(&cap.capture(&big).unwrap()), bits(&one));
    assert_matches_oracle(&mut cap, &big);
}
