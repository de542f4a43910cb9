//! The colour maps: tables as matplotlib publishes them, the sampling rule both paths
//! share, normalisation, and the colour bar.

use dunetess::color::{ColorMap, Range, colorbar_rgba8, to_u8};
use proptest::prelude::*;

#[test]
fn color_every_table_has_256_entries_in_unit_range() {
    for &m in ColorMap::all() {
        let t = m.table();
        assert_eq!(t.len(), 256);
        for (i, c) in t.iter().enumerate() {
            for &v in c {
                assert!((0.0..=1.0).contains(&v), "{m} entry {i}: {v}");
            }
        }
    }
    assert_eq!(ColorMap::all().len(), 8);
    assert_eq!(ColorMap::default(), ColorMap::Viridis);
}

#[test]
fn color_tables_match_matplotlib_spot_values() {
    // matplotlib.colormaps[name](i)[:3], matplotlib 3.11.2.
    let spots: [(ColorMap, usize, [f32; 3]); 11] = [
        (ColorMap::Viridis, 0, [0.267004, 0.004874, 0.329415]),
        (ColorMap::Viridis, 128, [0.127568, 0.566949, 0.550556]),
        (ColorMap::Viridis, 255, [0.993248, 0.906157, 0.143936]),
        (ColorMap::Magma, 64, [0.316654, 0.07169, 0.48538]),
        (ColorMap::Inferno, 192, [0.978422, 0.557937, 0.034931]),
        (ColorMap::Plasma, 100, [0.683758, 0.156278, 0.57166]),
        (ColorMap::Cividis, 32, [0.103401, 0.220406, 0.43579]),
        (ColorMap::Turbo, 200, [0.95801, 0.39958, 0.08831]),
        // coolwarm: matplotlib's lookup-table entry (cmap._lut) rounded to f32.
        (ColorMap::Coolwarm, 0, [0.2298057, 0.29871798, 0.75368315]),
        (ColorMap::Coolwarm, 128, [0.86742765, 0.8643766, 0.8626025]),
        (ColorMap::Coolwarm, 255, [0.70567316, 0.01555616, 0.1502328]),
    ];
    for (m, i, c) in spots {
        assert_eq!(m.table()[i], c, "{m} entry {i}");
    }
    for i in 0..256 {
        assert_eq!(ColorMap::Grey.table()[i], [i as f32 / 255.0; 3], "grey {i}");
    }
}

#[test]
fn color_sample_ends_are_table_ends() {
    for &m in ColorMap::all() {
        assert_eq!(m.sample(0.0), m.table()[0], "{m}");
        assert_eq!(m.sample(1.0), m.table()[255], "{m}");
        assert_eq!(m.sample(f32::NAN), m.table()[0], "{m}");
        assert_eq!(m.sample(f32::NEG_INFINITY), m.table()[0], "{m}");
        assert_eq!(m.sample(f32::INFINITY), m.table()[255], "{m}");
    }
}

#[test]
fn color_sample_at_knots_is_the_table_entry() {
    for &m in ColorMap::all() {
        for i in 0..256 {
            let c = m.sample(i as f32 / 255.0);
            for (v, e) in c.iter().zip(m.table()[i]) {
                assert!((v - e).abs() <= 1e-6, "{m} knot {i}");
            }
        }
    }
}

#[test]
fn color_sample_follows_the_documented_arithmetic() {
    // t = 0.5: x = 127.5, i = 127, f = 0.5.
    let lut = ColorMap::Viridis.table();
    let c = ColorMap::Viridis.sample(0.5);
    for k in 0..3 {
        assert_eq!(c[k], lut[127][k] + (lut[128][k] - lut[127][k]) * 0.5);
    }
}

/// CIE L* of an sRGB-encoded colour (D65), for the lightness ordering of the maps.
fn lightness(c: [f32; 3]) -> f64 {
    let lin = |v: f32| {
        let v = f64::from(v);
        if v <= 0.04045 {
            v / 12.92
        } else {
            ((v + 0.055) / 1.055).powf(2.4)
        }
    };
    let y = 0.2126 * lin(c[0]) + 0.7152 * lin(c[1]) + 0.0722 * lin(c[2]);
    if y > 216.0 / 24389.0 {
        116.0 * y.cbrt() - 16.0
    } else {
        y * 24389.0 / 27.0
    }
}

#[test]
fn color_perceptual_maps_increase_in_lightness() {
    for m in [
        ColorMap::Viridis,
        ColorMap::Magma,
        ColorMap::Inferno,
        ColorMap::Plasma,
        ColorMap::Cividis,
        ColorMap::Grey,
    ] {
        let t = m.table();
        for i in 1..256 {
            assert!(
                lightness(t[i]) > lightness(t[i - 1]),
                "{m}: L* falls at entry {i}"
            );
        }
    }
}

#[test]
fn color_names_parse_and_serialise_alike() {
    for &m in ColorMap::all() {
        assert_eq!(m.name().parse::<ColorMap>(), Ok(m));
        assert_eq!(
            serde_json::to_string(&m).unwrap(),
            format!("\"{}\"", m.name())
        );
        assert_eq!(
            serde_json::from_str::<ColorMap>(&format!("\"{m}\"")).unwrap(),
            m
        );
    }
}

#[test]
fn color_unknown_name_error_lists_the_allowed_names() {
    let err = "jet".parse::<ColorMap>().unwrap_err().to_string();
    assert!(err.contains("`jet`"), "{err}");
    for &m in ColorMap::all() {
        assert!(err.contains(m.name()), "{err}");
    }
}

#[test]
fn color_range_degenerate_maps_to_middle() {
    let r = Range { min: 3.0, max: 3.0 };
    assert_eq!(r.normalize(3.0), 0.5);
    assert_eq!(r.normalize(-100.0), 0.5);
    let r = Range {
        min: -1.0,
        max: 3.0,
    };
    assert_eq!(r.normalize(-1.0), 0.0);
    assert_eq!(r.normalize(3.0), 1.0);
    assert_eq!(r.normalize(1.0), 0.5);
    assert_eq!(r.normalize(7.0), 2.0);
}

#[test]
fn color_range_auto_skips_non_finite_values() {
    let r = Range::auto([f32::NAN, 2.0, f32::INFINITY, -1.5, 0.0, f32::NEG_INFINITY]);
    assert_eq!(
        r,
        Some(Range {
            min: -1.5,
            max: 2.0
        })
    );
    assert_eq!(Range::auto([f32::NAN]), None);
    assert_eq!(Range::auto(std::iter::empty()), None);
}

#[test]
fn color_colorbar_horizontal_runs_from_start_to_end() {
    let (w, h) = (64u32, 5u32);
    let bar = colorbar_rgba8(ColorMap::Magma, w, h, true);
    assert_eq!(bar.len(), (w * h * 4) as usize);
    let enc = |c: [f32; 3]| [to_u8(c[0]), to_u8(c[1]), to_u8(c[2]), 255];
    let last_row = ((h - 1) * w * 4) as usize;
    assert_eq!(bar[last_row..last_row + 4], enc(ColorMap::Magma.table()[0]));
    assert_eq!(bar[bar.len() - 4..], enc(ColorMap::Magma.table()[255]));
}

#[test]
fn color_glsl_twin_declares_the_shared_interface() {
    let src = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/src/gpu/shaders/colormap.glsl"
    ))
    .expect("colormap.glsl");
    for needle in [
        "uniform vec3 u_colormap[256];",
        "vec3 colormap_sample(float t)",
        "isnan(t) ? 0.0 : clamp(t, 0.0, 1.0)",
        "tc * 255.0",
        "min(int(floor(x)), 254)",
        "x - float(i)",
        "lo + (hi - lo) * f",
    ] {
        assert!(src.contains(needle), "colormap.glsl lacks `{needle}`");
    }
}

proptest! {
    #[test]
    fn color_sample_lies_between_neighbouring_entries(t in -0.5f32..1.5) {
        for &m in ColorMap::all() {
            let c = m.sample(t);
            let x = t.clamp(0.0, 1.0) * 255.0;
            let i = (x.floor() as usize).min(254);
            for (k, &v) in c.iter().enumerate() {
                let (a, b) = (m.table()[i][k], m.table()[i + 1][k]);
                prop_assert!(v >= a.min(b) && v <= a.max(b));
            }
        }
    }

    #[test]
    fn color_to_u8_is_monotone(a in -1.0f32..2.0, b in -1.0f32..2.0) {
        let (lo, hi) = if a <= b { (a, b) } else { (b, a) };
        prop_assert!(to_u8(lo) <= to_u8(hi));
    }
}
