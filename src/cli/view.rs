//! `dunetess view`: the scenes explored in a browser ([`crate::view`]).

use std::net::IpAddr;
use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;

use super::CliError;
use crate::view::{ViewOptions, serve};

pub const EXAMPLES: &str = "Examples:
  dunetess view golden/scenes/surface-dunes.toml
  dunetess view golden/scenes --port 8766
  dunetess view out/run
  dunetess view out/demo --gpu

Then open the address it prints. Drag orbits, shift-drag (or right-drag) pans, the wheel
zooms toward the cursor, a click shows what `dunetess pick` says of the pixel, and \"save
view\" downloads a scene file that `dunetess render` draws to the frame shown. Ctrl-C
stops the server.";

#[derive(Debug, Args)]
pub struct ViewArgs {
    /// A scene file, a folder of scene files, or the folder of a `pipeline` or `demo`
    /// run (its scenes, with an epoch slider).
    pub source: PathBuf,
    /// The port (0: any free one; the address is printed).
    #[arg(long, default_value_t = 8765)]
    pub port: u16,
    /// The address to listen on. Loopback by default: anyone who can reach the port can
    /// make the server draw.
    #[arg(long, default_value = "127.0.0.1")]
    pub listen: IpAddr,
    /// Frames may also come from the GLSL twins (OpenGL), with the difference against
    /// the oracle for the view shown.
    #[arg(long)]
    pub gpu: bool,
}

pub fn run(args: ViewArgs) -> Result<ExitCode, CliError> {
    let opts = ViewOptions {
        source: args.source,
        listen: args.listen,
        port: args.port,
        gpu: args.gpu,
    };
    serve(&opts, |addr, renderer| {
        let n = renderer.catalog.entries.len();
        let gpu = renderer
            .gpu_renderer()
            .map_or(String::new(), |r| format!(", GPU path on {r}"));
        println!(
            "dunetess view: {n} scene{} of {}{gpu} at http://{addr}/ (Ctrl-C stops)",
            if n == 1 { "" } else { "s" },
            opts.source.display()
        );
        use std::io::Write;
        let _ = std::io::stdout().flush();
    })?;
    println!("dunetess view: stopped");
    Ok(ExitCode::SUCCESS)
}
