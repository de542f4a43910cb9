//! Drawing what pages ask for, within bounds: at most one frame per core is drawn at a
//! time and at most [`MAX_WAITING`] more wait, so any number of requests at once (a fast
//! drag, many tabs) holds a bounded amount of memory; a frame that its page has since
//! asked to replace is dropped before and after it is drawn, so latency does not pile
//! up behind a drag.
//!
//! The files a scene reads are kept between frames ([`crate::layers::SourceMemo`]): a
//! new view costs the view's work only (placement, the patch grid, drawing, encoding).

use std::collections::HashMap;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, mpsc};
use std::time::Instant;

use base64::Engine;
use serde_json::{Value, json};

use super::catalog::{Catalog, Entry};
use super::query::{BadRequest, RenderPath, ViewQuery, absolute_files, scene_text};
use crate::compare::DiffStyle;
use crate::gpu::GlContext;
use crate::layers::{Prepared, SourceMemo, prepare_memo};
use crate::raster::Framebuffer;
use crate::scene::Scene;

/// The most requests that wait for a drawing slot; more are answered "busy" (503).
pub const MAX_WAITING: usize = 16;

/// How many pages' request numbers are remembered; more are forgotten all at once (a
/// forgotten page only loses the dropping of its overtaken frames until its next one).
const MAX_CLIENTS: usize = 1024;

/// What a request gets instead of its answer.
#[derive(Debug, thiserror::Error)]
pub enum Refusal {
    /// The request is wrong (400).
    #[error("{0}")]
    Bad(String),
    /// A newer request of the same page overtook it (409).
    #[error("superseded by a newer request")]
    Superseded,
    /// Too many requests wait (503).
    #[error("busy: {0} frames are waiting; ask again")]
    Busy(usize),
    /// The server cannot do it (500).
    #[error("{0}")]
    Internal(String),
}

impl From<BadRequest> for Refusal {
    fn from(e: BadRequest) -> Refusal {
        Refusal::Bad(e.to_string())
    }
}

/// A drawn frame, encoded.
#[derive(Debug)]
pub struct Frame {
    /// PNG bytes: those `dunetess render` writes for a full frame.
    pub png: Vec<u8>,
    /// Its size.
    pub size: [u32; 2],
    /// Milliseconds spent preparing and drawing.
    pub draw_ms: f64,
    /// Milliseconds spent encoding.
    pub encode_ms: f64,
    /// Glyphs placed for the view.
    pub glyphs: usize,
}

/// Work for the OpenGL thread.
type GlJob = Box<dyn FnOnce(&GlContext) + Send>;

/// The GLSL twins on a thread of their own: an OpenGL context belongs to the thread
/// that made it current. [`GpuWorker::stop`] ends the thread, which destroys the
/// context, and waits for it: a process that exits with the context alive on another
/// thread can crash in the driver's teardown (seen with llvmpipe: SIGSEGV after
/// "stopped", 2 runs in 8).
struct GpuWorker {
    jobs: Mutex<Option<mpsc::Sender<GlJob>>>,
    thread: Mutex<Option<std::thread::JoinHandle<()>>>,
    renderer: String,
}

impl GpuWorker {
    fn start() -> Result<GpuWorker, String> {
        let (tx, rx) = mpsc::channel::<GlJob>();
        let (ready_tx, ready_rx) = mpsc::channel();
        let thread = std::thread::Builder::new()
            .name("dunetess-gl".into())
            .spawn(move || match GlContext::new() {
                Ok(ctx) => {
                    let _ = ready_tx.send(Ok(ctx.renderer().to_string()));
                    for job in rx {
                        job(&ctx);
                    }
                }
                Err(e) => {
                    let _ = ready_tx.send(Err(e.to_string()));
                }
            })
            .map_err(|e| e.to_string())?;
        let renderer = ready_rx
            .recv()
            .map_err(|_| "the OpenGL thread ended".to_string())??;
        Ok(GpuWorker {
            jobs: Mutex::new(Some(tx)),
            thread: Mutex::new(Some(thread)),
            renderer,
        })
    }

    /// Ends the OpenGL thread once its queued jobs are done, and waits for it.
    fn stop(&self) {
        drop(self.jobs.lock().unwrap_or_else(|e| e.into_inner()).take());
        if let Some(t) = self.thread.lock().unwrap_or_else(|e| e.into_inner()).take() {
            let _ = t.join();
        }
    }

    /// Runs `f` on the OpenGL thread and waits for its answer.
    fn run<T: Send + 'static>(
        &self,
        f: impl FnOnce(&GlContext) -> T + Send + 'static,
    ) -> Result<T, Refusal> {
        let (tx, rx) = mpsc::channel();
        let job: GlJob = Box::new(move |ctx| {
            let _ = tx.send(f(ctx));
        });
        self.jobs
            .lock()
            .map_err(|_| Refusal::Internal("the OpenGL thread failed".into()))?
            .as_ref()
            .ok_or_else(|| Refusal::Internal("the server is stopping".into()))?
            .send(job)
            .map_err(|_| Refusal::Internal("the OpenGL thread ended".into()))?;
        rx.recv()
            .map_err(|_| Refusal::Internal("the OpenGL thread ended".into()))
    }
}

/// The viewer's scenes and what draws them.
pub struct Renderer {
    /// The scenes.
    pub catalog: Catalog,
    memo: Arc<SourceMemo>,
    slots: tokio::sync::Semaphore,
    waiting: AtomicUsize,
    latest: Mutex<HashMap<String, u64>>,
    gpu: Option<GpuWorker>,
}

/// A drawing slot, held while a frame is drawn.
pub struct Slot<'a> {
    _permit: tokio::sync::SemaphorePermit<'a>,
}

impl Renderer {
    /// The renderer of `catalog`; with `gpu`, an OpenGL context is made now, so that a
    /// machine without one is told at the start.
    pub fn new(catalog: Catalog, gpu: bool) -> Result<Renderer, String> {
        let slots = std::thread::available_parallelism().map_or(1, |n| n.get().min(4));
        Ok(Renderer {
            catalog,
            memo: Arc::new(SourceMemo::default()),
            slots: tokio::sync::Semaphore::new(slots),
            waiting: AtomicUsize::new(0),
            latest: Mutex::new(HashMap::new()),
            gpu: if gpu { Some(GpuWorker::start()?) } else { None },
        })
    }

    /// Ends the OpenGL thread, where there is one: call it once the server has stopped.
    pub fn stop(&self) {
        if let Some(g) = &self.gpu {
            g.stop();
        }
    }

    /// The OpenGL renderer's name, where the GPU path is on.
    #[must_use]
    pub fn gpu_renderer(&self) -> Option<&str> {
        self.gpu.as_ref().map(|g| g.renderer.as_str())
    }

    /// Notes that `q` is its page's newest request so far (if it is).
    pub fn announce(&self, q: &ViewQuery) {
        let Some(client) = &q.client else { return };
        let mut latest = self.latest.lock().unwrap_or_else(|e| e.into_inner());
        if latest.len() >= MAX_CLIENTS && !latest.contains_key(client) {
            latest.clear();
        }
        let n = latest.entry(client.clone()).or_insert(q.seq);
        *n = (*n).max(q.seq);
    }

    /// Whether a newer request of the same page has come.
    #[must_use]
    pub fn superseded(&self, q: &ViewQuery) -> bool {
        let Some(client) = &q.client else {
            return false;
        };
        let latest = self.latest.lock().unwrap_or_else(|e| e.into_inner());
        latest.get(client).is_some_and(|&n| n > q.seq)
    }

    /// Waits for a drawing slot, or refuses where too many already wait.
    pub async fn slot(&self) -> Result<Slot<'_>, Refusal> {
        let before = self.waiting.fetch_add(1, Ordering::SeqCst);
        if before >= MAX_WAITING {
            self.waiting.fetch_sub(1, Ordering::SeqCst);
            return Err(Refusal::Busy(before));
        }
        let permit = self.slots.acquire().await;
        self.waiting.fetch_sub(1, Ordering::SeqCst);
        let permit = permit.map_err(|_| Refusal::Internal("the server is stopping".into()))?;
        Ok(Slot { _permit: permit })
    }

    fn entry(&self, name: &str) -> Result<&Entry, Refusal> {
        self.catalog.get(name).ok_or_else(|| {
            let names: Vec<&str> = self
                .catalog
                .entries
                .iter()
                .map(|e| e.name.as_str())
                .collect();
            Refusal::Bad(format!(
                "scene: unknown scene {name:?}: expected one of {names:?}"
            ))
        })
    }

    /// The scene `q` shows, parsed as `dunetess render` would parse its saved file.
    pub fn scene(&self, q: &ViewQuery) -> Result<Scene, Refusal> {
        let entry = self.entry(&q.scene)?;
        let text = scene_text(&q.table(entry)?, "");
        Scene::parse(&text, &entry.path).map_err(|e| Refusal::Bad(e.to_string()))
    }

    /// The scene file of what `q` shows (the full frame, not a preview): what "save
    /// view" downloads, with its data files made absolute.
    pub fn saved_view(&self, q: &ViewQuery) -> Result<String, Refusal> {
        let entry = self.entry(&q.scene)?;
        let dir = entry
            .path
            .parent()
            .and_then(|d| {
                std::fs::canonicalize(if d.as_os_str().is_empty() {
                    ".".as_ref()
                } else {
                    d
                })
                .ok()
            })
            .ok_or_else(|| Refusal::Internal(format!("{}: no folder", entry.path.display())))?;
        let table = absolute_files(q.full().table(entry)?, &dir);
        let text = scene_text(
            &table,
            &format!(
                "A view of {}, saved by dunetess view.\n`dunetess render` of this file draws the frame that was shown.",
                entry.path.display()
            ),
        );
        // What is saved must be a scene `dunetess render` reads.
        Scene::parse(&text, &entry.path).map_err(|e| Refusal::Bad(e.to_string()))?;
        Ok(text)
    }

    fn prepared(&self, scene: &Scene) -> Result<Prepared, Refusal> {
        prepare_memo(scene, &self.memo).map_err(|e| Refusal::Bad(e.to_string()))
    }

    /// Draws `q`'s frame (blocking: call it off the server's threads, holding a slot).
    /// `scene` is [`Renderer::scene`] of `q`.
    pub fn frame(&self, q: &ViewQuery, scene: Scene) -> Result<Frame, Refusal> {
        let t0 = Instant::now();
        let prepared = self.prepared(&scene)?;
        if self.superseded(q) {
            return Err(Refusal::Superseded);
        }
        let glyphs = prepared.glyphs.as_ref().map_or(0, |g| g.instances.len());
        let fb = match q.path {
            RenderPath::Cpu => crate::render::render(&scene, prepared.layers()).framebuffer,
            RenderPath::Gpu => {
                let gpu = self.gpu.as_ref().ok_or_else(|| {
                    Refusal::Bad("path: gpu: the viewer was started without --gpu".into())
                })?;
                gpu.run(move |ctx| {
                    crate::gpu::scene::render(ctx, &scene, prepared.layers())
                        .map_err(|e| Refusal::Internal(e.to_string()))
                })??
            }
        };
        if self.superseded(q) {
            return Err(Refusal::Superseded);
        }
        let t1 = Instant::now();
        let png = encode(&fb, q.preview)?;
        Ok(Frame {
            png,
            size: [fb.width(), fb.height()],
            draw_ms: (t1 - t0).as_secs_f64() * 1e3,
            encode_ms: t1.elapsed().as_secs_f64() * 1e3,
            glyphs,
        })
    }

    /// What `dunetess pick` says of `q`'s pixel.
    /// `scene` is [`Renderer::scene`] of `q.full()`.
    pub fn pick(&self, q: &ViewQuery, scene: Scene) -> Result<Value, Refusal> {
        let [x, y] = q
            .pixel
            .ok_or_else(|| Refusal::Bad("x: missing: the pixel to pick (x and y)".into()))?;
        let (w, h) = (scene.image.width, scene.image.height);
        if x >= w || y >= h {
            return Err(Refusal::Bad(format!(
                "x: pixel {x},{y} is outside the {w}x{h} frame"
            )));
        }
        let prepared = self.prepared(&scene)?;
        Ok(crate::cli::pick(&scene, &prepared, x, y))
    }

    /// Both paths on `q`'s view, compared as `dunetess check` compares them: the
    /// verdict, the metrics and the difference image (as a PNG data URL).
    /// `scene` is [`Renderer::scene`] of a view's full frame (`ViewQuery::full`).
    pub fn check(&self, scene: Scene) -> Result<Value, Refusal> {
        let gpu = self
            .gpu
            .as_ref()
            .ok_or_else(|| Refusal::Bad("the viewer was started without --gpu".into()))?;
        let threshold = scene.check.threshold;
        // FLIP is the slowest metric: computed where the scene bounds it, as `dunetess
        // check` would.
        let flip = scene.check.tolerance.images.flip_mean_max.is_some();
        let outcome = gpu.run(move |ctx| {
            crate::check::run(ctx, &scene, flip).map_err(|e| Refusal::Internal(e.to_string()))
        })??;
        let diff = crate::compare::diff_image(
            &outcome.gpu,
            &outcome.cpu,
            DiffStyle::Highlight { threshold },
        )
        .map_err(|e| Refusal::Internal(e.to_string()))?;
        let png = crate::raster::encode_png(diff.data(), diff.width(), diff.height(), false)
            .map_err(|e| Refusal::Internal(format!("PNG encoding: {e}")))?;
        Ok(json!({
            "renderer": gpu.renderer,
            "passed": outcome.failures.is_empty(),
            "failures": outcome.failures.iter().map(ToString::to_string).collect::<Vec<_>>(),
            "ids": outcome.ids,
            "report": outcome.comparison.report,
            "diff_png": format!(
                "data:image/png;base64,{}",
                base64::engine::general_purpose::STANDARD.encode(png)
            ),
        }))
    }
}

fn encode(fb: &Framebuffer, fast: bool) -> Result<Vec<u8>, Refusal> {
    fb.png_bytes(fast)
        .map_err(|e| Refusal::Internal(format!("PNG encoding: {e}")))
}
