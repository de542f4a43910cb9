//! `dunetess view`: the scenes explored in a browser. A local web server draws each
//! frame with the oracle (or the GLSL twins) for the camera and settings a page asks
//! for; the page orbits, pans and zooms, shows what a pixel is, and saves the view it
//! shows as a scene file that `dunetess render` draws to the same bytes.
//!
//! - [`catalog`]: the scenes offered, read at the start.
//! - [`query`]: a page's request, checked and turned into scene-file text.
//! - [`settings`]: the keys a page may change.
//! - [`frames`]: drawing within bounds, dropping overtaken frames.
//! - [`server`]: the routes.

pub mod catalog;
pub mod frames;
pub mod query;
pub mod server;
pub mod settings;

use std::net::{IpAddr, Ipv4Addr, SocketAddr};
use std::path::{Path, PathBuf};
use std::sync::Arc;

pub use catalog::{Catalog, Entry, Epoch};
pub use frames::Renderer;

/// How a viewer is started.
#[derive(Clone, Debug)]
pub struct ViewOptions {
    /// A scene file, a folder of them, or a run folder.
    pub source: PathBuf,
    /// The address listened on: loopback unless the user says otherwise.
    pub listen: IpAddr,
    /// The port; 0 takes a free one.
    pub port: u16,
    /// Whether the GLSL twins draw too.
    pub gpu: bool,
}

impl ViewOptions {
    /// Loopback, on `port`, oracle only.
    #[must_use]
    pub fn local(source: &Path, port: u16) -> ViewOptions {
        ViewOptions {
            source: source.to_path_buf(),
            listen: IpAddr::V4(Ipv4Addr::LOCALHOST),
            port,
            gpu: false,
        }
    }
}

/// Why a viewer could not start.
#[derive(Debug, thiserror::Error)]
pub enum ViewError {
    /// A file or folder could not be read.
    #[error("{path}: {source}")]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// The system's error.
        source: std::io::Error,
    },
    /// A folder without scene files.
    #[error("{path}: no scene files (.toml) here, nor in its pipeline/ folder")]
    NoScenes {
        /// The folder.
        path: PathBuf,
    },
    /// A scene file is invalid.
    #[error(transparent)]
    Scene(#[from] crate::scene::SceneError),
    /// `--gpu` without a working OpenGL.
    #[error("--gpu: {0}")]
    Gpu(String),
    /// The Ctrl-C and SIGTERM handlers could not be installed.
    #[error("installing the Ctrl-C handler: {0}")]
    Signal(std::io::Error),
    /// The address could not be listened on.
    #[error("{addr}: {source}")]
    Listen {
        /// The address.
        addr: SocketAddr,
        /// The system's error.
        source: std::io::Error,
    },
}

/// The command that views `dir`, as `demo` and `pipeline` print it.
#[must_use]
pub fn command_for(dir: &Path) -> String {
    format!("dunetess view {}", dir.display())
}

/// Serves `opts.source` until Ctrl-C (or SIGTERM); `on_ready` is told the address
/// listened on once the port is open.
pub fn serve(
    opts: &ViewOptions,
    on_ready: impl FnOnce(SocketAddr, &Renderer),
) -> Result<(), ViewError> {
    let catalog = Catalog::open(&opts.source)?;
    let renderer = Arc::new(Renderer::new(catalog, opts.gpu).map_err(ViewError::Gpu)?);
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .map_err(|source| ViewError::Io {
            path: opts.source.clone(),
            source,
        })?;
    let addr = SocketAddr::new(opts.listen, opts.port);
    runtime.block_on(async move {
        let listener = tokio::net::TcpListener::bind(addr)
            .await
            .map_err(|source| ViewError::Listen { addr, source })?;
        let bound = listener
            .local_addr()
            .map_err(|source| ViewError::Listen { addr, source })?;
        // The handlers are installed before the address is announced: a Ctrl-C that
        // follows it at once must stop the server, not kill it (axum polls the
        // shutdown future on a task of its own, which may not have run yet).
        let stop = stop_signal().map_err(ViewError::Signal)?;
        on_ready(bound, &renderer);
        let served = axum::serve(listener, server::router(Arc::clone(&renderer)))
            .with_graceful_shutdown(stop)
            .await
            .map_err(|source| ViewError::Listen {
                addr: bound,
                source,
            });
        // The OpenGL context is destroyed on its own thread before the process exits.
        renderer.stop();
        served
    })
}

/// Ctrl-C, or SIGTERM where there is one: the handlers are installed now, the future
/// resolves at the first signal.
fn stop_signal() -> std::io::Result<impl std::future::Future<Output = ()>> {
    #[cfg(unix)]
    {
        use tokio::signal::unix::{SignalKind, signal};
        let mut interrupt = signal(SignalKind::interrupt())?;
        let mut terminate = signal(SignalKind::terminate())?;
        Ok(async move {
            tokio::select! {
                _ = interrupt.recv() => {}
                _ = terminate.recv() => {}
            }
        })
    }
    #[cfg(not(unix))]
    {
        Ok(async {
            let _ = tokio::signal::ctrl_c().await;
        })
    }
}
