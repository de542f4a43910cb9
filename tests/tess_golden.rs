//! Recorded captures of llvmpipe's primitive generator (`golden/tess/llvmpipe.txt`), so
//! that a machine without OpenGL still checks the oracle against real GL output.
//!
//! One line per patch: the configuration, the levels as f32 bits, the primitive count
//! and a digest of the emission (`tess::cases::digest`). `DUNETESS_BLESS=1 cargo test`
//! re-records the file from the GL implementation (which must be llvmpipe); otherwise
//! tests only read it, and a missing file fails.

use std::path::PathBuf;

use dunetess::gpu::{TessCapture, context_or_skip};
use dunetess::tess::cases::{describe, digest, edge_cases, random_cases, sweep};
use dunetess::tess::{Domain, Mode, Order, Spacing, TessParams, tessellate};

struct Record {
    params: TessParams,
    primitives: usize,
    digest: String,
}

fn blessing() -> bool {
    std::env::var("DUNETESS_BLESS").is_ok_and(|v| v == "1")
}

fn golden_path() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("golden/tess/llvmpipe.txt")
}

fn recorded_params() -> Vec<TessParams> {
    let mut levels = edge_cases();
    levels.extend(random_cases(20, 4242));
    sweep(&levels)
}

fn hex_list<const N: usize>(v: &[f32; N]) -> String {
    v.iter()
        .map(|x| format!("{:08x}", x.to_bits()))
        .collect::<Vec<_>>()
        .join(",")
}

fn line(r: &Record) -> String {
    let p = &r.params;
    format!(
        "{} {} {} {} {} {} {} {}",
        p.domain,
        p.spacing,
        p.order,
        p.point_mode as u8,
        hex_list(&p.outer),
        hex_list(&p.inner),
        r.primitives,
        r.digest
    )
}

fn parse_line(n: usize, text: &str) -> Record {
    let f: Vec<&str> = text.split_whitespace().collect();
    assert_eq!(
        f.len(),
        8,
        "golden line {n}: expected 8 fields, got {}",
        f.len()
    );
    let bits = |s: &str| -> Vec<f32> {
        s.split(',')
            .map(|h| f32::from_bits(u32::from_str_radix(h, 16).expect("hex level bits")))
            .collect()
    };
    let (outer, inner) = (bits(f[4]), bits(f[5]));
    Record {
        params: TessParams {
            domain: f[0].parse::<Domain>().unwrap(),
            spacing: f[1].parse::<Spacing>().unwrap(),
            order: f[2].parse::<Order>().unwrap(),
            point_mode: f[3] == "1",
            outer: outer.try_into().expect("4 outer levels"),
            inner: inner.try_into().expect("2 inner levels"),
        },
        primitives: f[6].parse().expect("primitive count"),
        digest: f[7].to_string(),
    }
}

fn read_golden() -> (String, Vec<Record>) {
    let path = golden_path();
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| {
        panic!(
            "{}: {e} (record it with DUNETESS_BLESS=1 cargo test)",
            path.display()
        )
    });
    let mut renderer = String::new();
    let mut records = Vec::new();
    for (n, l) in text.lines().enumerate() {
        if let Some(r) = l.strip_prefix("# renderer: ") {
            renderer = r.to_string();
        } else if !l.starts_with('#') && !l.trim().is_empty() {
            records.push(parse_line(n + 1, l));
        }
    }
    (renderer, records)
}

fn bless() {
    let ctx = context_or_skip("bless golden/tess/llvmpipe.txt").expect("blessing needs OpenGL");
    assert!(
        ctx.renderer().starts_with("llvmpipe"),
        "record from llvmpipe, not {}",
        ctx.renderer()
    );
    let mut cap = TessCapture::new(&ctx).expect("capture programs");
    let mut out = format!(
        "# Captures of llvmpipe's tessellation primitive generator, one patch per line:\n\
         # domain spacing order point_mode outer-bits inner-bits primitives digest\n\
         # renderer: {}\n# version: {}\n",
        ctx.renderer(),
        ctx.version()
    );
    for params in recorded_params() {
        let prims = cap.capture(&params).expect("capture");
        let r = Record {
            params,
            primitives: prims.len(),
            digest: digest(&prims),
        };
        out.push_str(&line(&r));
        out.push('\n');
    }
    let path = golden_path();
    let tmp = path.with_extension("txt.tmp");
    std::fs::write(&tmp, out).expect("write golden");
    std::fs::rename(&tmp, &path).expect("rename golden");
}

#[test]
fn oracle_reproduces_the_recorded_llvmpipe_captures() {
    if blessing() {
        bless();
    }
    let (renderer, records) = read_golden();
    assert_eq!(
        records.len(),
        recorded_params().len(),
        "golden has a different case list"
    );
    let mut failures = Vec::new();
    for r in &records {
        let prims = tessellate(&r.params, Mode::D3d11).primitives();
        if prims.len() != r.primitives || digest(&prims) != r.digest {
            failures.push(format!(
                "{}: {} primitives (recorded {})",
                describe(&r.params),
                prims.len(),
                r.primitives
            ));
        }
    }
    assert!(
        failures.is_empty(),
        "{} differ from {renderer}:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

/// The recording still describes the installed llvmpipe (a Mesa upgrade that changed
/// the tessellator would show here first).
#[test]
fn llvmpipe_still_emits_the_recorded_captures() {
    if blessing() {
        return; // the other test is recording right now, from this very GL
    }
    let Some(mut ctx) = context_or_skip("llvmpipe_still_emits_the_recorded_captures") else {
        return;
    };
    if !ctx.renderer().starts_with("llvmpipe") {
        // The context prefers a hardware device; the recording is llvmpipe's, which Mesa
        // still offers on its surfaceless platform beside the device's driver.
        let device = ctx.renderer().to_string();
        drop(ctx);
        match dunetess::gpu::GlContext::surfaceless() {
            Ok(sw) if sw.renderer().starts_with("llvmpipe") => ctx = sw,
            other => {
                let found = match &other {
                    Ok(sw) => sw.renderer().to_string(),
                    Err(e) => e.to_string(),
                };
                let text = format!(
                    "NOT CHECKED: llvmpipe_still_emits_the_recorded_captures\n\
                     The recording is of llvmpipe; this machine's GL is {device}, and the\n\
                     surfaceless platform gave: {found}.\n\
                     The live tests (tests/tess_gpu.rs) compare {device} with the oracle."
                );
                dunetess::gpu::say_loudly(&text);
                assert!(
                    !dunetess::gpu::gl_required(),
                    "{text}\n(install Mesa's llvmpipe, or unset DUNETESS_REQUIRE_GL)"
                );
                return;
            }
        }
    }
    let mut cap = TessCapture::new(&ctx).expect("capture programs");
    let (_, records) = read_golden();
    for r in &records {
        let prims = cap.capture(&r.params).expect("capture");
        assert_eq!(
            (prims.len(), digest(&prims)),
            (r.primitives, r.digest.clone()),
            "{} on {}",
            describe(&r.params),
            ctx.renderer()
        );
    }
}
