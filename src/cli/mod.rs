//! The `dunetess` binary's subcommands, one file each. Every subcommand has `--help` with
//! an example; errors name the input and what was expected, and exit non-zero.

mod bench;
mod check;
pub mod compare;
mod correlate;
mod demo;
mod figures;
mod fit;
mod grid;
mod levels;
mod lr;
mod pick;
mod pipeline;
mod render;
mod synth;
mod terrain_models;
mod tess;
mod tiles;
mod trim;
mod view;

use std::process::ExitCode;

pub use pick::pick;

use clap::{Parser, Subcommand};

/// A deterministic CPU reference renderer for GPU tessellation of LR B-spline terrain
/// and displacement glyphs, with the OpenGL paths it checks.
#[derive(Debug, Parser)]
#[command(name = "dunetess", version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Run the whole workflow on the embedded synthetic survey (known migration) and
    /// write its figures and report to out/.
    #[command(after_help = "Example:\n  dunetess demo -o out/demo")]
    Demo(demo::DemoArgs),
    /// Surveys to DEMs, displacement fields and the scenes that show them, in one
    /// folder; stages whose inputs are unchanged are kept.
    #[command(after_help = pipeline::EXAMPLES)]
    Pipeline(pipeline::PipelineArgs),
    /// Fit a survey's points with an LR B-spline surface to a tolerance.
    #[command(after_help = fit::EXAMPLES)]
    Fit(fit::FitArgs),
    /// Run the tessellation primitive generator on one patch, or check it against OpenGL.
    #[command(after_help = tess::EXAMPLES, args_conflicts_with_subcommands = true)]
    Tess(tess::TessArgs),
    /// Render a scene with the CPU oracle.
    #[command(
        after_help = "Examples:\n  dunetess render golden/scenes/vortex.toml -o out/vortex.png --depth out/vortex-depth.exr --ids out/vortex-ids.png\n  dunetess render golden/scenes/surface-dunes.toml -o out/surface-dunes.png"
    )]
    Render(render::RenderArgs),
    /// Render a scene with the GLSL twins through OpenGL (EGL, headless).
    #[command(
        after_help = "Example:\n  dunetess gpu golden/scenes/vortex.toml -o out/vortex-gpu.png --ids out/vortex-gpu-ids.png"
    )]
    Gpu(render::GpuArgs),
    /// Render a scene on both paths and compare them against the scene's tolerances.
    #[command(
        after_help = "Examples:\n  dunetess check golden/scenes/vortex.toml -o out/check\n  dunetess check --all golden/scenes --report out/check/gpu.json"
    )]
    Check(check::CheckArgs),
    /// LR B-spline surfaces: inspect, evaluate, refine and Bezier-extract .lr files;
    /// make the built-in dune and DEM surfaces.
    #[command(
        after_help = "Examples:\n  dunetess lr info tests/data/lr/corner_o3_d1.lr\n  dunetess lr eval golden/surfaces/dunes.lr --uv 100,75 --derivs 1 --format json\n  dunetess lr dunes --elements 500 -o out/dunes.lr\n  dunetess lr refine out/dunes.lr --elements 0,1,2 -o out/dunes-refined.lr\n  dunetess lr bezier tests/data/lr/corner_o3_d1.lr --element 0\n  dunetess lr from-dem tests/data/lidar-dem-minnesota-1m.tif --knot-spacing 16 --refine 3 -o out/lidar.lr"
    )]
    Lr(lr::LrArgs),
    /// What the oracle drew at one pixel: a survey point with its error, the surface's
    /// parameter, element and height, a glyph, or nothing.
    #[command(
        after_help = "Example:\n  dunetess pick golden/scenes/surface-lidar.toml --px 160,120 --format json"
    )]
    Pick(pick::PickArgs),
    /// Time the oracle and the GPU path on the same scene, in one run.
    #[command(
        after_help = "Examples:\n  dunetess bench benches/scenes/glyphs-10k.toml --frames 5\n  dunetess bench benches/scenes/surface-lidar.toml --tolerance-sweep out/surface-tradeoff-lidar.csv\n  dunetess bench --terrain-models out/terrain-models.csv"
    )]
    Bench(bench::BenchArgs),
    /// Compare two PNG images: exact, per-channel, position-tolerant and FLIP metrics.
    #[command(after_help = compare::EXAMPLES)]
    Compare(compare::CompareArgs),
    /// Regenerate the documentation figures into docs/figures/.
    #[command(after_help = "Example:\n  dunetess figures -o out/figures --data docs")]
    Figures(figures::FiguresArgs),
    /// Make a synthetic multibeam survey of a migrating dune field, with its truth.
    #[command(after_help = synth::EXAMPLES)]
    Synth(synth::SynthArgs),
    /// The outline of a point cloud (a concave hull with holes where the data has
    /// gaps) as GeoJSON.
    #[command(after_help = trim::EXAMPLES)]
    Trim(trim::TrimArgs),
    /// The displacement between two DEMs (epoch 2 minus epoch 1) as an EXR field, each
    /// pyramid level written as it is done.
    #[command(after_help = correlate::EXAMPLES)]
    Correlate(correlate::CorrelateArgs),
    /// Sample a fitted surface to a DEM (GeoTIFF or EXR) on a grid aligned to the
    /// resolution, nodata outside the surface and the trim extent.
    #[command(after_help = grid::EXAMPLES)]
    Grid(grid::GridArgs),
    /// A survey of any size as a grid of tiles: plan, fit (one Slurm task per tile),
    /// status, stitch to C1, grid.
    #[command(after_help = tiles::EXAMPLES)]
    Tiles(tiles::TilesArgs),
    /// Explore scenes in a browser: a local server draws each frame for the camera and
    /// settings the page asks for; any view saves as a scene file.
    #[command(after_help = view::EXAMPLES)]
    View(view::ViewArgs),
}

/// What can go wrong in a subcommand, said so that a user can act on it.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// A `--outer`/`--inner` list that does not parse or fit the domain.
    #[error("{0}")]
    Levels(#[from] levels::LevelsError),
    /// No OpenGL 4.5 context, or GL work on it failed (a shader that does not compile
    /// is not a missing OpenGL: the GL error says which it is).
    #[error("OpenGL: {0}")]
    Gpu(#[from] crate::gpu::GpuError),
    /// A documentation figure could not be drawn or written.
    #[error("figures: {0}")]
    Figures(#[from] crate::figures::FigureError),
    /// A file or directory could not be created or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file or directory.
        path: std::path::PathBuf,
        /// The file system's error.
        source: std::io::Error,
    },
    /// `check --all` on a folder without a `*.toml` scene.
    #[error("{}: no scene files (*.toml) to check", .0.display())]
    NoScenes(std::path::PathBuf),
    /// The command's output could not be written (a closed pipe is no error).
    #[error("standard output: {0}")]
    Stdout(std::io::Error),
    /// The scene file could not be read or is invalid.
    #[error("{0}")]
    Scene(#[from] crate::scene::SceneError),
    /// A layer of the scene could not be interpreted or placed.
    #[error("{0}")]
    Layer(#[from] crate::glyph::GlyphLayerError),
    /// A scene's layers could not be prepared.
    #[error(transparent)]
    Prepare(#[from] crate::layers::PrepareError),
    /// The CPU/GPU comparison of a scene failed to run.
    #[error("{0}")]
    Check(#[from] crate::check::CheckError),
    /// An output image could not be written.
    #[error("{0}")]
    Framebuffer(#[from] crate::raster::FramebufferError),
    /// The `--threads` pool could not be built.
    #[error("--threads {threads}: {source}")]
    Threads {
        /// The thread count asked for.
        threads: usize,
        /// rayon's error.
        source: rayon::ThreadPoolBuildError,
    },
    /// The demo failed (boxed: the workflow's errors are large, and every command
    /// returns this type).
    #[error(transparent)]
    Demo(Box<crate::workflow::demo::DemoError>),
    /// A pipeline run failed (boxed, as `Demo`).
    #[error(transparent)]
    Workflow(Box<crate::workflow::WorkflowError>),
    /// Two images could not be read or compared.
    #[error("{0}")]
    Image(#[from] crate::compare::CompareError),
    /// An `lr` subcommand failed.
    #[error("{0}")]
    Lr(#[from] lr::LrCliError),
    /// A `pick` could not be answered.
    #[error("{0}")]
    Pick(#[from] pick::PickError),
    /// A `bench --tolerance-sweep` could not run.
    #[error("{0}")]
    Sweep(#[from] bench::SweepError),
    /// A `fit` failed.
    #[error("{0}")]
    Fit(#[from] fit::FitCliError),
    /// The `compare` subcommand failed.
    #[error("{0}")]
    Compare(#[from] compare::CompareCliError),
    /// A synthetic survey could not be made or written.
    #[error("{0}")]
    Synth(#[from] crate::terrain::synth::SynthError),
    /// The `trim` subcommand failed.
    #[error("{0}")]
    Trim(#[from] trim::TrimCliError),
    /// The `grid` subcommand failed.
    #[error("{0}")]
    Grid(#[from] grid::GridCliError),
    /// The `correlate` subcommand failed.
    #[error("{0}")]
    Correlate(#[from] correlate::CorrelateCliError),
    /// A `tiles` subcommand failed.
    #[error("{0}")]
    Tiles(#[from] crate::tiles::TilesError),
    /// `view` could not start.
    #[error("{0}")]
    View(#[from] crate::view::ViewError),
    /// `bench --terrain-models` failed.
    #[error("{0}")]
    TerrainModels(#[from] terrain_models::TerrainModelsError),
}

/// Runs the parsed command line; the exit code says whether a check held.
pub fn run(cli: Cli) -> Result<ExitCode, CliError> {
    match cli.command {
        Command::Demo(args) => demo::run(args),
        Command::Tess(args) => tess::run(args),
        Command::Fit(args) => fit::run(args),
        Command::Figures(args) => figures::run(args),
        Command::Render(args) => render::run_render(args),
        Command::Gpu(args) => render::run_gpu(args),
        Command::Check(args) => check::run(args),
        Command::Lr(args) => Ok(lr::run(args)?),
        Command::Bench(args) => bench::run(args),
        Command::Pick(args) => pick::run(args),
        Command::Compare(args) => Ok(compare::run(args)?),
        Command::Synth(args) => synth::run(args),
        Command::Trim(args) => Ok(trim::run(args)?),
        Command::Grid(args) => Ok(grid::run(args)?),
        Command::Correlate(args) => correlate::run(args),
        Command::Pipeline(args) => pipeline::run_cli(args),
        Command::Tiles(args) => Ok(tiles::run(args)?),
        Command::View(args) => view::run(args),
    }
}

impl From<crate::workflow::demo::DemoError> for CliError {
    fn from(e: crate::workflow::demo::DemoError) -> CliError {
        CliError::Demo(Box::new(e))
    }
}

impl From<crate::workflow::WorkflowError> for CliError {
    fn from(e: crate::workflow::WorkflowError) -> CliError {
        CliError::Workflow(Box::new(e))
    }
}

/// Writes `bytes` to `path` through a temporary file beside it and a rename, so that a
/// failed run leaves no partial file ([`crate::atomic_file`]).
fn write_atomically(path: &std::path::Path, bytes: &[u8]) -> Result<(), CliError> {
    crate::atomic_file::write(path, bytes).map_err(|source| CliError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// Writes a command's output to stdout. A closed pipe (`dunetess tess ... | head`) is the
/// reader's choice, not an error.
fn print_out(text: &str) -> Result<ExitCode, CliError> {
    use std::io::Write;
    match std::io::stdout().lock().write_all(text.as_bytes()) {
        Ok(()) => Ok(ExitCode::SUCCESS),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(ExitCode::SUCCESS),
        Err(e) => Err(CliError::Stdout(e)),
    }
}
