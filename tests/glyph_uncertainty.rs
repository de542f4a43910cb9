//! The paper's future work for glyphs (section 5) on the oracle: certainty shown by
//! opacity or saturation, and vertical change (glyphs tilted by dz, standing at z). The
//! GPU path's agreement is the goldens' (`golden/scenes/opacity.toml`, `saturation.toml`,
//! `seabed.toml`, checked stage by stage in tests/golden_scenes.rs).

use dunetess::color::ColorMap;
use dunetess::field::Field;
use dunetess::glyph::placement::PlacementError;
use dunetess::glyph::{
    ColorSource, GlyphLayer, GlyphParams, RangeSpec, SpacingMode, UncertaintyMode, UncertaintySpec,
    place,
};
use dunetess::pipeline::{self, State};
use dunetess::raster::{Framebuffer, blend_src_over};
use glam::{Mat4, Vec3};

const VIEWPORT: [u32; 2] = [320, 240];
const BACKGROUND: [u8; 4] = [40, 44, 52, 255];

fn camera(eye: Vec3) -> (Mat4, Mat4) {
    let view = Mat4::look_at_rh(eye, Vec3::ZERO, Vec3::Z);
    let proj = Mat4::perspective_rh_gl(50f32.to_radians(), 4.0 / 3.0, 0.5, 200.0);
    (view, proj)
}

fn render(layer: &GlyphLayer) -> Framebuffer {
    let mut fb = Framebuffer::new(VIEWPORT[0], VIEWPORT[1], BACKGROUND).unwrap();
    dunetess::render::draw_glyphs(&mut fb, layer);
    fb
}

fn seabed() -> Field {
    Field::analytic("seabed", 64, 64, [-8.0, -8.0, 8.0, 8.0]).unwrap()
}

fn with_uncertainty(mode: UncertaintyMode, range: [f32; 2]) -> GlyphParams {
    GlyphParams {
        goal_spacing: 24.0,
        uncertainty: Some(UncertaintySpec {
            channel: "correlation".into(),
            mode,
            range: RangeSpec::Fixed {
                min: range[0],
                max: range[1],
            },
        }),
        ..GlyphParams::default()
    }
}

/// Long tails over their neighbours' cells: glyphs overlap on screen, so the order in
/// which they are drawn could matter.
fn overlapping(mode: UncertaintyMode) -> GlyphParams {
    GlyphParams {
        length_scale: 6.0,
        max_length: Some(8.0),
        ..with_uncertainty(mode, [0.2, 1.0])
    }
}

#[test]
fn opacity_blends_each_pixels_front_most_glyph_once_in_any_order() {
    let field = seabed();
    let (view, proj) = camera(Vec3::new(2.0, -12.0, 9.0));
    let layer = place(
        &field,
        &overlapping(UncertaintyMode::Opacity),
        view,
        proj,
        VIEWPORT,
    )
    .unwrap();
    assert!(layer.instances.len() > 100);
    assert_eq!(layer.states().len(), 2, "a depth pre-pass, then the blend");
    let fb = render(&layer);
    let mut reversed = layer.clone();
    reversed.instances.reverse();
    let rb = render(&reversed);
    assert_eq!(
        fb.color(),
        rb.color(),
        "the blended picture depends on the order"
    );
    assert_eq!(fb.depth(), rb.depth());
    // The same front-most surfaces as the opaque layer: depth and ids agree to the bit.
    let mut opaque = layer.clone();
    opaque.uniforms.uncertainty = None;
    let ob = render(&opaque);
    assert_eq!(fb.depth(), ob.depth());
    assert_eq!(fb.ids(), ob.ids());
    let covered = fb.ids().iter().filter(|&&id| id > 0).count();
    assert!(covered > 5000, "{covered} pixels covered");
    // Without the pre-pass, one blended pass shows hidden faces and overlapping glyphs
    // in drawing order: the scene is one where the order would matter.
    let single = |l: &GlyphLayer| {
        let mut fb = Framebuffer::new(VIEWPORT[0], VIEWPORT[1], BACKGROUND).unwrap();
        let state = State {
            blend: true,
            ..State::default()
        };
        pipeline::draw(&mut fb, &state, &l.draw(&l.program()));
        fb
    };
    assert_ne!(single(&layer).color(), single(&reversed).color());
}

#[test]
fn full_certainty_is_opaque_and_none_is_the_floor_over_the_background() {
    let field = seabed();
    let (view, proj) = camera(Vec3::new(0.0, -12.0, 12.0));
    let plain = GlyphParams {
        goal_spacing: 24.0,
        ..GlyphParams::default()
    };
    let opaque = render(&place(&field, &plain, view, proj, VIEWPORT).unwrap());
    // Every correlation is at or above 0 and at or below 1.
    let all_certain = with_uncertainty(UncertaintyMode::Opacity, [-1.0, 0.0]);
    let layer = place(&field, &all_certain, view, proj, VIEWPORT).unwrap();
    let certain = render(&layer);
    assert_eq!(
        certain.color(),
        opaque.color(),
        "alpha 1 blends to the colour itself"
    );
    let none_certain = with_uncertainty(UncertaintyMode::Opacity, [1.0, 2.0]);
    let faint = render(&place(&field, &none_certain, view, proj, VIEWPORT).unwrap());
    // Where a glyph is the front-most, the floor's blend of the shaded colour over the
    // background: recomputed from the opaque colour it is within one step.
    let mut checked = 0;
    for (i, (&f, &o)) in faint.color().iter().zip(opaque.color()).enumerate() {
        if opaque.ids()[i] == 0 {
            assert_eq!(f, BACKGROUND);
            continue;
        }
        let want = blend_src_over(
            [
                f32::from(o[0]) / 255.0,
                f32::from(o[1]) / 255.0,
                f32::from(o[2]) / 255.0,
                dunetess::glyph::shading::OPACITY_FLOOR,
            ],
            BACKGROUND,
        );
        for c in 0..3 {
            assert!(
                f[c].abs_diff(want[c]) <= 1,
                "pixel {i}: {f:?} against {want:?}"
            );
        }
        checked += 1;
    }
    assert!(checked > 2000);
}

#[test]
fn saturation_greys_the_uncertain_and_keeps_the_certain() {
    let field = seabed();
    let (view, proj) = camera(Vec3::new(0.0, -12.0, 12.0));
    let plain = GlyphParams {
        goal_spacing: 24.0,
        color_map: ColorMap::Turbo,
        ..GlyphParams::default()
    };
    let opaque = render(&place(&field, &plain, view, proj, VIEWPORT).unwrap());
    let certain = GlyphParams {
        color_map: ColorMap::Turbo,
        ..with_uncertainty(UncertaintyMode::Saturation, [-1.0, 0.0])
    };
    let full = render(&place(&field, &certain, view, proj, VIEWPORT).unwrap());
    assert_eq!(full.color(), opaque.color());
    let uncertain = GlyphParams {
        color_map: ColorMap::Turbo,
        ..with_uncertainty(UncertaintyMode::Saturation, [1.0, 2.0])
    };
    let grey = render(&place(&field, &uncertain, view, proj, VIEWPORT).unwrap());
    let mut coloured = 0;
    for (i, c) in grey.color().iter().enumerate() {
        if grey.ids()[i] > 0 {
            // Grey, and lit like the colour it replaces (same luma, same Phong).
            assert!(
                c[0].abs_diff(c[1]) <= 1 && c[1].abs_diff(c[2]) <= 1,
                "pixel {i}: {c:?}"
            );
            let o = opaque.color()[i];
            coloured += usize::from(o[0].abs_diff(o[2]) > 20);
        }
    }
    assert!(
        coloured > 1000,
        "the plain picture is coloured ({coloured} pixels)"
    );
}

#[test]
fn glyphs_stand_on_the_z_channel_and_tilt_with_dz() {
    let field = seabed();
    let (view, proj) = camera(Vec3::new(3.0, -13.0, 7.0));
    let params = GlyphParams {
        spacing_mode: SpacingMode::PowerOfTwo,
        goal_spacing: 20.0,
        dz: Some("dz".into()),
        z: Some("z".into()),
        ..GlyphParams::default()
    };
    let layer = place(&field, &params, view, proj, VIEWPORT).unwrap();
    assert!(layer.instances.len() > 100);
    let (z, dz) = (field.channel("z").unwrap(), field.channel("dz").unwrap());
    let mut tilted = 0;
    for g in &layer.instances {
        let [x, y] = [g.center.x, g.center.y];
        assert_eq!(g.center.z.to_bits(), field.sample(z, x, y).to_bits());
        assert_eq!(
            g.dir_and_scale.z.to_bits(),
            field.sample(dz, x, y).to_bits()
        );
        tilted += usize::from(g.dir_and_scale.z.abs() > 0.2);
        // Coloured by the length of all three components.
        let d = g.dir_and_scale;
        assert!((g.color_value - d.length()).abs() <= 1e-6 * d.length().max(1.0));
    }
    assert!(tilted > 20, "{tilted} glyphs tilted by more than 0.2");
    // The same centres as the flat layer where the seabed is flat enough not to change
    // the local scale's levels: the heights move glyphs only up and down.
    let flat = place(
        &field,
        &GlyphParams {
            dz: None,
            z: None,
            ..params.clone()
        },
        view,
        proj,
        VIEWPORT,
    )
    .unwrap();
    let xy = |l: &GlyphLayer| -> std::collections::BTreeSet<[u32; 2]> {
        l.instances
            .iter()
            .map(|g| [g.center.x.to_bits(), g.center.y.to_bits()])
            .collect()
    };
    let (a, b) = (xy(&layer), xy(&flat));
    let shared = a.intersection(&b).count();
    assert!(
        shared * 10 >= 9 * a.len().min(b.len()),
        "{shared} of {} and {}",
        a.len(),
        b.len()
    );
}

#[test]
fn a_seabed_far_above_the_view_places_no_glyph() {
    let rect = [-8.0, -8.0, 8.0, 8.0];
    let f = seabed();
    let mut channels = f.channels().to_vec();
    for (name, v) in &mut channels {
        if name == "z" {
            v.iter_mut().for_each(|z| *z += 500.0);
        }
    }
    let high = Field::new(64, 64, rect, f.dx().to_vec(), f.dy().to_vec(), channels).unwrap();
    let (view, proj) = camera(Vec3::new(0.0, -12.0, 12.0));
    let params = GlyphParams {
        z: Some("z".into()),
        ..GlyphParams::default()
    };
    let layer = place(&high, &params, view, proj, VIEWPORT).unwrap();
    assert!(
        layer.instances.is_empty(),
        "{} glyphs",
        layer.instances.len()
    );
    let low = place(&f, &params, view, proj, VIEWPORT).unwrap();
    assert!(!low.instances.is_empty());
}

#[test]
fn channels_that_the_field_lacks_are_errors_naming_them() {
    let field = Field::analytic("dunes", 16, 16, [0.0, 0.0, 1.0, 1.0]).unwrap();
    let (view, proj) = camera(Vec3::new(0.5, -2.0, 2.0));
    for (params, name) in [
        (
            GlyphParams {
                dz: Some("dz".into()),
                ..GlyphParams::default()
            },
            "dz dz",
        ),
        (
            GlyphParams {
                z: Some("height".into()),
                ..GlyphParams::default()
            },
            "z height",
        ),
        (
            GlyphParams {
                uncertainty: Some(UncertaintySpec {
                    channel: "sigma".into(),
                    mode: UncertaintyMode::Opacity,
                    range: RangeSpec::Auto,
                }),
                color_source: ColorSource::Length,
                ..GlyphParams::default()
            },
            "uncertainty sigma",
        ),
    ] {
        let e = place(&field, &params, view, proj, VIEWPORT).unwrap_err();
        assert!(matches!(e, PlacementError::UnknownChannel { .. }));
        let (role, name) = name.split_once(' ').unwrap();
        assert_eq!(
            e.to_string(),
            format!("{role} channel `{name}` is not in the field (it has dx, dy, correlation)")
        );
    }
}
