//! The layers of DESIGN.md, kept true: no module of `src/` imports one of a higher layer,
//! and the two paths (`render`, `gpu`) never import each other.
//!
//! The check reads every `crate::<module>` path in the code of each module's files
//! (comments are left out: a doc link to a higher layer is not a dependency) against the
//! table below, which is DESIGN.md's.

use std::path::{Path, PathBuf};

/// DESIGN.md's layers, bottom up.
const LAYERS: &[(&str, u8)] = &[
    ("tess", 1),
    ("raster", 1),
    ("lr", 1),
    ("field", 1),
    ("color", 1),
    ("compare", 1),
    ("scene", 1),
    // src/csv_rows.rs: the reader of the crate's CSV files; it imports nothing of the
    // crate, so that terrain and figures alike read through it.
    ("csv_rows", 1),
    ("pipeline", 2),
    ("terrain", 2),
    ("correlate", 2),
    ("glyph", 3),
    ("surface", 3),
    // src/layers.rs: the programs' preparation of a scene's layers, gathered for both
    // paths; it imports the programs and nothing above them.
    ("layers", 3),
    ("render", 4),
    ("gpu", 4),
    ("check", 5),
    ("figures", 5),
    ("cli", 5),
    // src/workflow/: the whole survey-to-displacement run (`dunetess pipeline`, the
    // demo); it runs check, figures and the layers below, and `cli` only parses for it.
    ("workflow", 5),
];

/// Pairs on one layer that must not import each other: the two paths differ only in
/// who runs the stages.
const APART: &[(&str, &str)] = &[("render", "gpu"), ("gpu", "render")];

fn layer(module: &str) -> Option<u8> {
    LAYERS.iter().find(|(m, _)| *m == module).map(|&(_, l)| l)
}

/// Code without its `//` comments (line, doc and module-doc comments alike). String
/// literals holding `//` are rare enough in this crate not to matter: a cut there only
/// hides text, it never invents an import.
fn code_of(source: &str) -> String {
    source
        .lines()
        .map(|l| l.split_once("//").map_or(l, |(code, _)| code))
        .collect::<Vec<_>>()
        .join("\n")
}

/// Every module that `source`, a file of module `from`, names as `crate::<module>`
/// against the rules: `(named module, why)`.
fn violations(from: &str, source: &str) -> Vec<(String, String)> {
    let Some(own) = layer(from) else {
        return vec![(from.into(), "is not in DESIGN.md's layer table".into())];
    };
    let code = code_of(source);
    let mut out = Vec::new();
    let mut rest = code.as_str();
    while let Some(at) = rest.find("crate::") {
        let after = &rest[at + "crate::".len()..];
        let name: String = after
            .chars()
            .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
            .collect();
        // `crate::{a, b}` groups are written out one path per module in this crate.
        rest = after;
        if name.is_empty() || name == from {
            continue;
        }
        match layer(&name) {
            None => out.push((name, "is not in DESIGN.md's layer table".into())),
            Some(l) if l > own => {
                out.push((name, format!("is on layer {l}, above {from}'s layer {own}")))
            }
            Some(_) if APART.contains(&(from, name.as_str())) => {
                out.push((name, "is the other render path".into()))
            }
            Some(_) => {}
        }
    }
    out
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display())) {
        let path = entry.expect("directory entry").path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

#[test]
fn no_module_imports_a_higher_layer() {
    let src = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    files.sort();
    let mut found = Vec::new();
    let mut checked = 0;
    for file in &files {
        let rel = file.strip_prefix(&src).expect("under src");
        let Some(module) = rel
            .components()
            .next()
            .and_then(|c| c.as_os_str().to_str())
            .filter(|_| rel.components().count() > 1)
        else {
            // lib.rs and main.rs stand above every layer.
            continue;
        };
        let source = std::fs::read_to_string(file).expect("readable source");
        checked += 1;
        for (name, why) in violations(module, &source) {
            found.push(format!("{}: crate::{name} {why}", rel.display()));
        }
    }
    assert!(checked > 50, "only {checked} module files found under src/");
    assert!(found.is_empty(), "layer violations:\n{}", found.join("\n"));
}

/// The imports this test was written to keep out, each of which it must catch.
#[test]
fn the_check_catches_the_imports_it_exists_for() {
    for (from, line) in [
        ("scene", "use crate::glyph::{Field, GlyphParams};"),
        (
            "render",
            "use crate::gpu::glyph::{GpuImage, render_glyphs};",
        ),
        ("gpu", "use crate::render::Prepared;"),
        ("lr", "let x = crate::cli::run(args);"),
        ("compare", "use crate::cli::print_out;"),
        ("tess", "use crate::gpu::TessCapture;"),
        ("field", "use crate::glyph::placement::length;"),
        ("glyph", "use crate::check::Outcome;"),
        ("pipeline", "use crate::glyph::GlyphLayer;"),
    ] {
        assert!(
            !violations(from, line).is_empty(),
            "{from}: `{line}` was not caught"
        );
    }
    // Same layer, lower layer, comments, and the module itself are fine.
    for (from, line) in [
        ("scene", "use crate::compare::Tolerance;"),
        (
            "glyph",
            "use crate::pipeline::Program; use crate::field::Field;",
        ),
        ("raster", "//! driven by [`crate::pipeline`]"),
        (
            "check",
            "use crate::render; use crate::gpu::{self, GlContext};",
        ),
        ("gpu", "use crate::gpu::context::GlContext;"),
    ] {
        assert_eq!(violations(from, line), Vec::new(), "{from}: `{line}`");
    }
}
