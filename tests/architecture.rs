//! The layers of docs/architecture.md, kept true: no module of `src/` imports one of a
//! higher layer, and the two paths (`render`, `gpu`) never import each other.
//!
//! The check reads every `crate::<module>` path in the code of each module's files, a
//! directory's files and a file directly under `src/` alike (comments are left out: a
//! doc link to a higher layer is not a dependency), against the layer table of
//! docs/architecture.md, so that the map a reader trusts is the one the code keeps.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// Pairs on one layer that must not import each other: the two paths differ only in
/// who runs the stages.
const APART: &[(&str, &str)] = &[("render", "gpu"), ("gpu", "render")];

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The rows `| `module` | layer | ... |` of the table headed `| module | layer |` in
/// `text`; an error says what is malformed.
fn parse_table(text: &str) -> Result<Vec<(String, u8)>, String> {
    let mut lines = text.lines().skip_while(|l| {
        let cells: Vec<&str> = l.split('|').map(str::trim).collect();
        !(cells.len() > 3 && cells[1] == "module" && cells[2] == "layer")
    });
    if lines.next().is_none() {
        return Err("no table headed `| module | layer |`".into());
    }
    let mut rows = Vec::new();
    for line in lines
        .skip(1)
        .take_while(|l| l.trim_start().starts_with('|'))
    {
        let cells: Vec<&str> = line.split('|').map(str::trim).collect();
        let (Some(module), Some(layer)) = (cells.get(1), cells.get(2)) else {
            return Err(format!("row `{line}`: expected | `module` | layer | ... |"));
        };
        let module = module
            .strip_prefix('`')
            .and_then(|m| m.strip_suffix('`'))
            .ok_or_else(|| format!("row `{line}`: the module is not in backticks"))?;
        let layer = layer
            .parse()
            .map_err(|_| format!("row `{line}`: layer `{layer}` is not a number"))?;
        rows.push((module.to_string(), layer));
    }
    if rows.is_empty() {
        return Err("the layer table has no rows".into());
    }
    Ok(rows)
}

/// docs/architecture.md's layers, bottom up.
fn layers() -> &'static [(String, u8)] {
    static TABLE: OnceLock<Vec<(String, u8)>> = OnceLock::new();
    TABLE.get_or_init(|| {
        let path = repo().join("docs/architecture.md");
        let text =
            std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        parse_table(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
    })
}

fn layer(module: &str) -> Option<u8> {
    layers().iter().find(|(m, _)| m == module).map(|&(_, l)| l)
}

/// The modules a path after `crate::` names: `a` of `a::b`, and each first name of a
/// group `{a::b, c, d::{e, f}}`.
fn named_modules(after: &str) -> Vec<String> {
    let ident = |s: &str| -> String {
        s.trim_start()
            .chars()
            .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
            .collect()
    };
    let Some(group) = after.strip_prefix('{') else {
        return vec![ident(after)];
    };
    // The group's items at depth 0, up to its closing brace.
    let mut names = Vec::new();
    let (mut depth, mut start) = (0usize, 0usize);
    for (i, c) in group.char_indices() {
        match c {
            '{' => depth += 1,
            '}' if depth == 0 => {
                names.push(ident(&group[start..i]));
                break;
            }
            '}' => depth -= 1,
            ',' if depth == 0 => {
                names.push(ident(&group[start..i]));
                start = i + 1;
            }
            _ => {}
        }
    }
    names.retain(|n| !n.is_empty());
    names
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
        return vec![(
            from.into(),
            "is not in docs/architecture.md's layer table".into(),
        )];
    };
    let code = code_of(source);
    let mut out = Vec::new();
    let mut rest = code.as_str();
    while let Some(at) = rest.find("crate::") {
        let after = &rest[at + "crate::".len()..];
        rest = after;
        for name in named_modules(after) {
            if name.is_empty() || name == from || name == "self" {
                continue;
            }
            match layer(&name) {
                None => out.push((name, "is not in docs/architecture.md's layer table".into())),
                Some(l) if l > own => {
                    out.push((name, format!("is on layer {l}, above {from}'s layer {own}")))
                }
                Some(_) if APART.contains(&(from, name.as_str())) => {
                    out.push((name, "is the other render path".into()))
                }
                Some(_) => {}
            }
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

/// The module a file under `src/` belongs to: its first directory, or for a file directly
/// under `src/` its stem; `None` for the crate roots `lib.rs` and `main.rs`.
fn module_of(rel: &Path) -> Option<String> {
    let first = rel.components().next()?.as_os_str().to_str()?;
    if rel.components().count() > 1 {
        return Some(first.to_string());
    }
    let stem = first.strip_suffix(".rs")?;
    (stem != "lib" && stem != "main").then(|| stem.to_string())
}

#[test]
fn no_module_imports_a_higher_layer() {
    let src = repo().join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    files.sort();
    let mut found = Vec::new();
    let mut checked = 0;
    for file in &files {
        let rel = file.strip_prefix(&src).expect("under src");
        let Some(module) = module_of(rel) else {
            // lib.rs and main.rs stand above every layer.
            continue;
        };
        let source = std::fs::read_to_string(file).expect("readable source");
        checked += 1;
        for (name, why) in violations(&module, &source) {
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
        // A group names each of its modules.
        ("scene", "use crate::{color::Map, glyph::GlyphParams};"),
        (
            "lr",
            "use crate::{\n    field::Dem,\n    terrain::{Cloud, las},\n};",
        ),
        // A file directly under src/ is a module like a directory.
        ("layers", "use crate::check::Outcome;"),
        ("numeric", "use crate::{tess, workflow::run};"),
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
        (
            "layers",
            "use crate::{glyph::GlyphLayer, surface::{self, Settings}};",
        ),
    ] {
        assert_eq!(violations(from, line), Vec::new(), "{from}: `{line}`");
    }
}

/// Every file directly under src/ but the crate roots is scanned as its own module, and
/// every module of src/ has a row in the table.
#[test]
fn top_level_files_are_modules_and_every_module_has_a_row() {
    assert_eq!(module_of(Path::new("layers.rs")).as_deref(), Some("layers"));
    assert_eq!(
        module_of(Path::new("glyph/mod.rs")).as_deref(),
        Some("glyph")
    );
    assert_eq!(module_of(Path::new("lib.rs")), None);
    assert_eq!(module_of(Path::new("main.rs")), None);
    let mut missing = Vec::new();
    for entry in std::fs::read_dir(repo().join("src")).expect("src/") {
        let rel = PathBuf::from(entry.expect("entry").file_name());
        let is_module = rel.extension().is_none_or(|e| e == "rs");
        if let Some(m) = module_of(&rel).filter(|_| is_module)
            && layer(&m).is_none()
        {
            missing.push(m);
        }
    }
    assert!(
        missing.is_empty(),
        "modules without a layer row: {missing:?}"
    );
}

#[test]
fn the_table_parser_reads_rows_and_refuses_malformed_ones() {
    let ok = "# Map\n\n| module | layer | what |\n| --- | --- | --- |\n| `tess` | 1 | x |\n| `cli` | 5 | y |\n\nafter\n";
    assert_eq!(
        parse_table(ok).unwrap(),
        vec![("tess".to_string(), 1), ("cli".to_string(), 5)]
    );
    assert!(parse_table("no table here").is_err());
    assert!(parse_table("| module | layer | w |\n| - | - | - |\n| tess | 1 | x |\n").is_err());
    assert!(parse_table("| module | layer | w |\n| - | - | - |\n| `tess` | one | x |\n").is_err());
}
