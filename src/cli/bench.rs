//! `dunetess bench`: the oracle and the GPU path on the same scene in one run, with their
//! frame times and ratio. Frame times are medians of repeated renders, the two paths'
//! frames interleaved; the GPU frame includes the draw and the read-back (what a check
//! pays), after one warm-up frame that compiles the shaders.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::{Duration, Instant};

use clap::Args;

use super::CliError;
use crate::scene::Scene;
use crate::{gpu, render};

#[derive(Debug, Args)]
pub struct BenchArgs {
    /// The scene file (TOML).
    pub scene: PathBuf,
    /// Timed frames per path.
    #[arg(long, default_value_t = 5)]
    pub frames: usize,
    /// Time only the CPU oracle.
    #[arg(long)]
    pub cpu_only: bool,
}

fn median(mut v: Vec<Duration>) -> Duration {
    v.sort();
    v[v.len() / 2]
}

fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1e3
}

pub fn run(args: BenchArgs) -> Result<ExitCode, CliError> {
    let frames = args.frames.max(1);
    let scene = Scene::load(&args.scene)?;
    let t = Instant::now();
    let prepared = crate::layers::prepare(&scene)?;
    let layer = prepared.glyphs.as_ref();
    let placement = t.elapsed();
    let glyphs = layer.map_or(0, |g| g.instances.len());
    let gl = if args.cpu_only {
        None
    } else {
        Some(crate::gpu::GlContext::new()?)
    };
    if let Some(ctx) = &gl {
        gpu::scene::render(ctx, &scene, prepared.layers())?; // warm-up: shader compilation
    }
    // Frames alternate between the paths, so that whatever else the machine is doing
    // weighs on both alike.
    let (mut cpu, mut gpu) = (Vec::with_capacity(frames), Vec::with_capacity(frames));
    let mut stats = None;
    for _ in 0..frames {
        let t = Instant::now();
        let frame = render::render(&scene, prepared.layers());
        cpu.push(t.elapsed());
        stats = Some(frame.stats);
        if let Some(ctx) = &gl {
            let t = Instant::now();
            gpu::scene::render(ctx, &scene, prepared.layers())?;
            gpu.push(t.elapsed());
        }
    }
    let stats = stats.expect("at least one frame");
    let cpu = median(cpu);
    println!(
        "{}: {}x{}, {} glyphs, {} triangles generated, {} rasterized, {} fragments",
        args.scene.display(),
        scene.image.width,
        scene.image.height,
        glyphs,
        stats.triangles_in,
        stats.triangles_rasterized,
        stats.fragments_shaded
    );
    println!("placement            {:10.2} ms", ms(placement));
    println!(
        "oracle (CPU)         {:10.2} ms per frame, median of {frames} ({} threads)",
        ms(cpu),
        rayon::current_num_threads()
    );
    if let Some(ctx) = &gl {
        let gpu = median(gpu);
        println!(
            "GPU path             {:10.2} ms per frame, median of {frames} ({})",
            ms(gpu),
            ctx.renderer()
        );
        println!(
            "GPU / oracle         {:10.2}",
            gpu.as_secs_f64() / cpu.as_secs_f64()
        );
    }
    Ok(ExitCode::SUCCESS)
}
