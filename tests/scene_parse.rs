//! Scene files: defaults, errors that name the file, line and field, and mutated files
//! that never panic. A scene is read as its users meet it: the file, then its layers as
//! their programs interpret them (the `[glyphs]` table by `glyph::GlyphSettings`).

use std::path::Path;

use dunetess::glyph::GlyphSettings;
use dunetess::scene::Scene;
use proptest::prelude::*;

const GOOD: &str = include_str!("../golden/scenes/vortex.toml");

fn parse(text: &str) -> Result<Scene, String> {
    let scene = Scene::parse(text, Path::new("test.toml")).map_err(|e| e.to_string())?;
    GlyphSettings::from_scene(&scene).map_err(|e| e.to_string())?;
    Ok(scene)
}

#[test]
fn an_empty_scene_takes_the_documented_defaults() {
    let s = parse("").unwrap();
    assert_eq!(
        (s.image.width, s.image.height, s.image.background),
        (640, 480, [255; 4])
    );
    assert_eq!(s.camera.fov_y, 45.0);
    assert!(s.glyphs.is_none());
    assert_eq!(s.check.threshold, 1);
}

#[test]
fn unknown_fields_are_errors_naming_the_field_and_line() {
    let e = parse("[image]\nwidth = 10\nwidht = 12\n").unwrap_err();
    assert!(
        e.contains("test.toml") && e.contains("widht") && e.contains("line 3"),
        "{e}"
    );
    let e = parse(&format!("{GOOD}\nspacing = 3\n")).unwrap_err();
    assert!(e.contains("spacing"), "{e}");
    let e = parse("[camera]\nfov = 30\n").unwrap_err();
    assert!(e.contains("fov"), "{e}");
}

#[test]
fn bad_values_say_what_was_expected() {
    let cases = [
        ("[image]\nwidth = 0\n", "width and height"),
        ("[image]\nwidth = -3\n", "width"),
        ("[camera]\neye = [0.0, 0.0, 0.0]\n", "must differ from eye"),
        ("[camera]\nnear = 10.0\nfar = 1.0\n", "near"),
        ("[camera]\nfov_y = 200.0\n", "fov_y"),
        ("[glyphs]\ngoal_spacing = 10.0\n", "missing 'field'"),
        (
            "[glyphs]\nfield = { analytic = \"spiral\", size = [4, 4], rect = [0.0, 0.0, 1.0, 1.0] }\n",
            "spiral",
        ),
        (
            "[glyphs]\nfield = { exr = \"missing.exr\", rect = [0.0, 0.0, 1.0, 1.0] }\n",
            "missing.exr",
        ),
        (
            "[glyphs]\nfield = { analytic = \"vortex\", size = [4, 4], rect = [1.0, 0.0, 0.0, 1.0] }\n",
            "field",
        ),
        (
            "[glyphs]\nfield = { analytic = \"vortex\", size = [4, 4], rect = [0.0, 0.0, 1.0, 1.0] }\ncolor_map = \"rainbow\"\n",
            "rainbow",
        ),
    ];
    for (text, want) in cases {
        let e = parse(text).unwrap_err();
        assert!(e.contains("test.toml") && e.contains(want), "{text:?}: {e}");
    }
}

proptest! {
    /// Any mutation of a real scene file parses or fails with an error, never panics.
    #[test]
    fn mutated_scenes_never_panic(cut in 0..GOOD.len(), insert in "[ -~\n]{0,12}", drop in 0usize..20) {
        let mut text = GOOD.to_string();
        let cut = (0..=cut).rev().find(|&i| text.is_char_boundary(i)).unwrap_or(0);
        let end = (cut + drop).min(text.len());
        let end = (end..=text.len()).find(|&i| text.is_char_boundary(i)).unwrap_or(text.len());
        text.replace_range(cut..end, &insert);
        let _ = parse(&text);
    }
}
