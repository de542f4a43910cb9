//! Image comparison on rendered-like images: a shaded background, a lit disc and thin
//! glyph-like bars, as the oracle and the GPU path draw them.

use std::path::PathBuf;

use dunetess::color::{ColorMap, to_u8};
use dunetess::compare::{
    CompareError, CompareOptions, DiffStyle, Rgba8Image, Tolerance, ToleranceFailure, compare,
    compare_files, diff_image, exact, flip, read_png, sibling_path, threshold, tolerant, write_png,
};
use proptest::prelude::*;

const W: u32 = 320;
const H: u32 = 200;

/// A frame like the renderer's: viridis background ramp, a disc shaded by a head light
/// whose centre is `dx` pixels right of the middle, and three thin bars.
fn scene(dx: i32) -> Rgba8Image {
    let (cx, cy, r) = (W as f32 / 2.0 + dx as f32, H as f32 / 2.0, 60.0f32);
    Rgba8Image::from_fn(W, H, |x, y| {
        let (px, py) = (x as f32 + 0.5, y as f32 + 0.5);
        let (ux, uy) = ((px - cx) / r, (py - cy) / r);
        let d2 = ux * ux + uy * uy;
        let c = if d2 <= 1.0 {
            let shade = (1.0 - d2).sqrt();
            ColorMap::Magma.sample(0.3 + 0.6 * shade)
        } else if (40..43).contains(&x) || (250..252).contains(&x) && y > 20 || y == 180 {
            ColorMap::Grey.sample(0.95)
        } else {
            ColorMap::Viridis.sample((px + py) / (W + H) as f32)
        };
        [to_u8(c[0]), to_u8(c[1]), to_u8(c[2]), 255]
    })
}

/// Deterministic noise of amplitude `amp` on every colour channel (xorshift32).
fn noisy(img: &Rgba8Image, amp: u8, seed: u32) -> Rgba8Image {
    let mut s = seed.max(1);
    let mut data = img.data().to_vec();
    for (i, v) in data.iter_mut().enumerate() {
        s ^= s << 13;
        s ^= s >> 17;
        s ^= s << 5;
        if i % 4 != 3 {
            let n = (s % (2 * amp as u32 + 1)) as i32 - amp as i32;
            *v = (*v as i32 + n).clamp(0, 255) as u8;
        }
    }
    Rgba8Image::new(img.width(), img.height(), data).unwrap()
}

fn out_dir(name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join("compare")
        .join(name);
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn compare_identical_images_agree_in_every_metric() {
    let a = scene(0);
    let c = compare(&a, &a.clone(), &CompareOptions::default()).unwrap();
    let r = &c.report;
    assert_eq!(r.exact.matching, u64::from(W * H));
    assert_eq!(r.exact.share(), 1.0);
    assert_eq!(r.threshold.max_diff, 0);
    assert_eq!(r.threshold.histogram[0], u64::from(W * H));
    assert_eq!((r.tolerant.a_unmatched, r.tolerant.b_unmatched), (0, 0));
    let f = r.flip.unwrap();
    assert_eq!(
        (f.mean, f.median, f.p95, f.p99, f.max),
        (0.0, 0.0, 0.0, 0.0, 0.0)
    );
    let strict = Tolerance {
        exact_share_min: Some(1.0),
        max_channel_diff: Some(0),
        tolerant_mismatch_max: Some(0),
        flip_mean_max: Some(0.0),
    };
    assert_eq!(strict.check(r), Ok(()));
}

#[test]
fn compare_edge_shifted_one_pixel_passes_tolerant_but_not_exact() {
    let (a, b) = (scene(0), scene(1));
    let e = exact(&a, &b).unwrap();
    assert!(e.matching < e.total, "the shift must change pixels");
    let t = threshold(&a, &b, 2).unwrap();
    assert!(t.max_diff > 50, "an edge moved: {}", t.max_diff);
    let tol = tolerant(&a, &b, 2).unwrap();
    assert_eq!((tol.a_unmatched, tol.b_unmatched), (0, 0), "{tol:?}");
}

#[test]
fn compare_edge_shifted_three_pixels_fails_tolerant_both_ways() {
    let tol = tolerant(&scene(0), &scene(3), 2).unwrap();
    assert!(tol.a_unmatched > 0 && tol.b_unmatched > 0, "{tol:?}");
}

#[test]
fn compare_missing_bar_is_unmatched_only_from_the_side_that_has_it() {
    let a = scene(0);
    // b lacks the horizontal bar at y = 180: a's bar pixels find no match in b, while
    // b's background there still finds a's background one row away.
    let bar = a.pixel(100, 180).unwrap();
    let b = Rgba8Image::from_fn(W, H, |x, y| {
        if y == 180 && a.pixel(x, y) == Some(bar) {
            a.pixel(x, 181).unwrap()
        } else {
            a.pixel(x, y).unwrap()
        }
    });
    let tol = tolerant(&a, &b, 2).unwrap();
    assert!(tol.a_unmatched > 100, "{tol:?}");
    assert_eq!(tol.b_unmatched, 0, "{tol:?}");
}

#[test]
fn compare_noisy_image_has_positive_flip_and_rounding_noise_small_flip() {
    let a = scene(0);
    let loud = flip(&a, &noisy(&a, 40, 7), 67.02).unwrap().stats;
    let quiet = flip(&a, &noisy(&a, 1, 7), 67.02).unwrap().stats;
    assert!(loud.mean > 0.0 && quiet.mean > 0.0);
    assert!(quiet.mean < loud.mean, "{quiet:?} vs {loud:?}");
    assert!(loud.median <= loud.p95 && loud.p95 <= loud.p99 && loud.p99 <= loud.max);
    assert!(loud.max <= 1.0);
}

#[test]
fn compare_flip_is_deterministic() {
    let (a, b) = (scene(0), noisy(&scene(1), 3, 11));
    let one = flip(&a, &b, 67.02).unwrap();
    let two = flip(&a, &b, 67.02).unwrap();
    assert_eq!(one, two);
}

#[test]
fn compare_counts_are_identical_for_any_thread_count() {
    let (a, b) = (scene(0), noisy(&scene(1), 2, 5));
    let run = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| compare(&a, &b, &CompareOptions::default()).unwrap())
    };
    assert_eq!(run(1), run(4));
}

#[test]
fn compare_size_mismatch_is_an_error_naming_both_files() {
    let dir = out_dir("size_mismatch");
    let (pa, pb) = (dir.join("a.png"), dir.join("b.png"));
    write_png(&pa, &scene(0)).unwrap();
    write_png(&pb, &Rgba8Image::filled(W, H + 1, [0, 0, 0, 255])).unwrap();
    let err = compare_files(&pa, &pb, &CompareOptions::default()).unwrap_err();
    assert!(matches!(err, CompareError::SizeMismatch { .. }), "{err}");
    let msg = err.to_string();
    assert!(
        msg.contains("a.png") && msg.contains("b.png") && msg.contains("320x201"),
        "{msg}"
    );
    assert!(exact(&scene(0), &Rgba8Image::filled(1, 1, [0; 4])).is_err());
}

#[test]
fn compare_unreadable_png_is_an_error_naming_the_file() {
    let dir = out_dir("unreadable");
    let p = dir.join("broken.png");
    std::fs::write(&p, b"\x89PNG\r\n\x1a\nnot really").unwrap();
    let err = read_png(&p).unwrap_err();
    assert!(matches!(err, CompareError::ReadPng { .. }));
    assert!(err.to_string().contains("broken.png"), "{err}");
    let missing = read_png(&dir.join("missing.png")).unwrap_err();
    assert!(missing.to_string().contains("missing.png"), "{missing}");
}

#[test]
fn compare_bad_buffer_length_is_an_error() {
    assert!(matches!(
        Rgba8Image::new(2, 2, vec![0; 15]),
        Err(CompareError::BadBuffer {
            width: 2,
            height: 2,
            len: 15
        })
    ));
}

#[test]
fn compare_png_round_trip_is_lossless() {
    let dir = out_dir("round_trip");
    let img = noisy(&scene(0), 5, 3);
    let p = dir.join("frame.png");
    write_png(&p, &img).unwrap();
    assert_eq!(read_png(&p).unwrap(), img);
    assert!(!dir.join("frame.png.tmp").exists());
}

#[test]
fn compare_tolerance_lists_each_exceeded_bound() {
    let (a, b) = (scene(0), scene(3));
    let r = compare(&a, &b, &CompareOptions::default()).unwrap().report;
    let t = Tolerance {
        exact_share_min: Some(1.0),
        max_channel_diff: Some(0),
        tolerant_mismatch_max: Some(0),
        flip_mean_max: Some(0.0),
    };
    let typed = t.check(&r).unwrap_err();
    assert!(matches!(
        typed[1],
        ToleranceFailure::MaxChannelDiff { diff, max: 0 } if diff == r.threshold.max_diff
    ));
    let failures: Vec<String> = typed.iter().map(ToString::to_string).collect();
    assert_eq!(failures.len(), 5, "{failures:#?}");
    assert!(failures[0].contains("exact-match share") && failures[0].contains("minimum 1"));
    assert!(failures[1].contains(&format!("max channel difference {}", r.threshold.max_diff)));
    assert!(failures[4].contains("FLIP mean"));
    assert_eq!(Tolerance::default().check(&r), Ok(()));
    let no_flip = compare(
        &a,
        &b,
        &CompareOptions {
            flip: false,
            ..Default::default()
        },
    )
    .unwrap()
    .report;
    let needs_flip = Tolerance {
        flip_mean_max: Some(1.0),
        ..Default::default()
    };
    let missing = needs_flip.check(&no_flip).unwrap_err();
    assert_eq!(missing, [ToleranceFailure::FlipMissing { max: 1.0 }]);
    assert!(missing[0].to_string().contains("not computed"));
}

#[test]
fn compare_tolerance_reads_from_toml_and_rejects_unknown_fields() {
    let t: Tolerance = toml::from_str("exact_share_min = 0.99\nflip_mean_max = 0.01").unwrap();
    assert_eq!(t.exact_share_min, Some(0.99));
    assert_eq!(t.max_channel_diff, None);
    assert!(toml::from_str::<Tolerance>("exact_min = 1").is_err());
}

#[test]
fn compare_report_display_has_one_line_per_metric() {
    let r = compare(&scene(0), &scene(1), &CompareOptions::default())
        .unwrap()
        .report;
    let text = r.to_string();
    let starts: Vec<&str> = text.lines().map(|l| l.split(':').next().unwrap()).collect();
    assert_eq!(
        starts,
        [
            "size",
            "exact",
            "threshold",
            "difference histogram (max channel difference",
            "tolerant (1 px, threshold 1)",
            "flip (ppd 67.02)"
        ]
    );
}

#[test]
fn compare_write_images_puts_diff_and_flip_next_to_actual() {
    let dir = out_dir("artefacts");
    let (a, b) = (scene(0), scene(3));
    let c = compare(&a, &b, &CompareOptions::default()).unwrap();
    let actual = dir.join("frame.png");
    let written = c
        .write_images(&actual, &a, &b, DiffStyle::default())
        .unwrap();
    assert_eq!(
        written,
        [
            actual.clone(),
            sibling_path(&actual, "diff"),
            sibling_path(&actual, "flip")
        ]
    );
    let diff = read_png(&written[1]).unwrap();
    // Unmatched pixels are red; unchanged background is dimmed grey.
    assert!(diff.data().chunks_exact(4).any(|p| p == [255, 0, 0, 255]));
    let p = diff.pixel(5, 5).unwrap();
    assert!(p[0] == p[1] && p[1] == p[2]);
    assert_eq!(read_png(&written[2]).unwrap().width(), W);
}

#[test]
fn compare_amplified_diff_is_zero_where_equal() {
    let (a, b) = (scene(0), scene(1));
    let d = diff_image(&a, &b, DiffStyle::Amplified { gain: 16 }).unwrap();
    assert_eq!(d.pixel(0, 0), Some([0, 0, 0, 255]));
    assert!(
        d.data()
            .chunks_exact(4)
            .any(|p| p[0] == 255 || p[1] == 255 || p[2] == 255)
    );
}

fn small_image() -> impl Strategy<Value = (Rgba8Image, Rgba8Image)> {
    (0u32..7, 0u32..7).prop_flat_map(|(w, h)| {
        let n = (w * h * 4) as usize;
        (
            proptest::collection::vec(any::<u8>(), n),
            proptest::collection::vec(any::<u8>(), n),
        )
            .prop_map(move |(da, db)| {
                (
                    Rgba8Image::new(w, h, da).unwrap(),
                    Rgba8Image::new(w, h, db).unwrap(),
                )
            })
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn compare_pixel_metrics_are_symmetric((a, b) in small_image(), t in any::<u8>()) {
        prop_assert_eq!(exact(&a, &b).unwrap(), exact(&b, &a).unwrap());
        prop_assert_eq!(threshold(&a, &b, t).unwrap(), threshold(&b, &a, t).unwrap());
        let ab = tolerant(&a, &b, t).unwrap();
        let ba = tolerant(&b, &a, t).unwrap();
        prop_assert_eq!((ab.a_unmatched, ab.b_unmatched), (ba.b_unmatched, ba.a_unmatched));
        // Being within 1 px is weaker than being at the same position.
        let th = threshold(&a, &b, t).unwrap();
        prop_assert!(ab.a_unmatched <= th.total - th.within);
    }

    #[test]
    fn compare_never_panics_on_small_images((a, b) in small_image()) {
        let c = compare(&a, &b, &CompareOptions::default()).unwrap();
        let s = c.report.flip.unwrap();
        prop_assert!(s.mean.is_finite() && (0.0..=1.0).contains(&s.max));
        let _ = c.report.to_string();
        diff_image(&a, &b, DiffStyle::default()).unwrap();
        diff_image(&a, &b, DiffStyle::Amplified { gain: 200 }).unwrap();
        let self_flip = flip(&a, &a, 67.02).unwrap().stats;
        prop_assert_eq!(self_flip.max, 0.0);
    }
}
