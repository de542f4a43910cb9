//! How the surface program grows with the surface: preparation (Bezier extraction and
//! lookup, then the view's patch grid), the oracle's frame, and peak memory, for tensor
//! dune surfaces of 10^3 to 10^6 elements seen at 1920x1080.
//!
//! `cargo bench --bench surface_scale -- [ELEMENTS...]` prints one row per size; run one
//! size per process for its own peak memory (`VmHWM`). Tensor meshes are used because
//! building a locally refined surface of a million elements by refinement takes far
//! longer than drawing it, and the program does not care how the mesh was made.

use std::path::Path;
use std::sync::Arc;
use std::time::Instant;

use dunetess::layers::Layers;
use dunetess::lr::LrSurface;
use dunetess::render;
use dunetess::scene::Scene;
use dunetess::surface::samples::{DUNE_DOMAIN, dune_height};
use dunetess::surface::settings::prepare_layer;
use dunetess::surface::{SurfaceBuffers, SurfaceParams};

fn tensor_dunes(elements: usize) -> LrSurface {
    let side = (elements as f64).sqrt().round().max(1.0) as usize;
    let p = 3;
    let knots = |lo: f64, hi: f64| {
        let mut k = vec![lo; p];
        k.extend((1..side).map(|i| lo + (hi - lo) * i as f64 / side as f64));
        k.extend(vec![hi; p]);
        k
    };
    let d = DUNE_DOMAIN;
    let (ku, kv) = (knots(d[0], d[1]), knots(d[2], d[3]));
    let g = |k: &[f64], i: usize| (k[i + 1] + k[i + 2]) / 2.0;
    let n = ku.len() - p;
    let mut c = Vec::with_capacity(n * n);
    for j in 0..n {
        for i in 0..n {
            c.push(dune_height(g(&ku, i), g(&kv, j)));
        }
    }
    LrSurface::from_tensor([p, p], &ku, &kv, &c, 1).expect("tensor")
}

fn peak_kb() -> u64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmHWM"))
                .and_then(|l| l.split_whitespace().nth(1)?.parse().ok())
        })
        .unwrap_or(0)
}

fn main() {
    let sizes: Vec<usize> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let sizes = if sizes.is_empty() {
        vec![1_000, 10_000, 100_000]
    } else {
        sizes
    };
    let scene = Scene::parse(
        "[image]\nwidth = 1920\nheight = 1080\n[camera]\neye = [100, -60, 40]\ntarget = [100, 75, -25]\nnear = 1\nfar = 1000\n",
        Path::new("<bench>/surface_scale.toml"),
    )
    .expect("scene");
    println!(
        "elements,build_s,extract_s,grid_s,patches,triangles,frame_ms,peak_after_build_mb,peak_mb"
    );
    for n in sizes {
        let t = Instant::now();
        let s = tensor_dunes(n);
        let build = t.elapsed().as_secs_f64();
        let built_kb = peak_kb();
        let t = Instant::now();
        let b = Arc::new(SurfaceBuffers::new(&s).expect("buffers"));
        let extract = t.elapsed().as_secs_f64();
        drop(s);
        let t = Instant::now();
        let layer = prepare_layer(&b, &SurfaceParams::default(), &scene);
        let grid = t.elapsed().as_secs_f64();
        let layers = Layers {
            surface: Some(&layer),
            ..Layers::default()
        };
        let _ = render::render(&scene, layers);
        let mut times = Vec::new();
        let mut tris = 0;
        for _ in 0..3 {
            let t = Instant::now();
            let f = render::render(&scene, layers);
            times.push(t.elapsed().as_secs_f64() * 1e3);
            tris = f.stats.triangles_in;
        }
        times.sort_by(f64::total_cmp);
        println!(
            "{},{build:.3},{extract:.3},{grid:.3},{},{tris},{:.1},{:.0},{:.0}",
            b.num_elements(),
            layer.num_patches(),
            times[1],
            built_kb as f64 / 1024.0,
            peak_kb() as f64 / 1024.0
        );
    }
}
