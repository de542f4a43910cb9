//! The HTTP side of the viewer: one embedded page and its script, the scene list, and
//! the frames, picks, saved views and checks the page asks for. Only these routes
//! exist; no request path or parameter is ever joined to a file path, so nothing outside
//! the scenes' own data can be served.

use std::sync::Arc;

use axum::Router;
use axum::extract::{Query, State};
use axum::http::{HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use serde_json::{Value, json};

use super::frames::{Refusal, Renderer};
use super::query::ViewQuery;
use super::settings;

const PAGE: &str = include_str!("page/index.html");
const SCRIPT: &str = include_str!("page/view.js");
const STYLE: &str = include_str!("page/view.css");

type Pairs = Query<Vec<(String, String)>>;

/// The routes, over `renderer`.
pub fn router(renderer: Arc<Renderer>) -> Router {
    Router::new()
        .route(
            "/",
            get(|| async { asset(PAGE, "text/html; charset=utf-8") }),
        )
        .route(
            "/view.js",
            get(|| async { asset(SCRIPT, "text/javascript; charset=utf-8") }),
        )
        .route(
            "/view.css",
            get(|| async { asset(STYLE, "text/css; charset=utf-8") }),
        )
        .route("/api/scenes", get(scenes))
        .route("/frame", get(frame))
        .route("/pick", get(pick))
        .route("/view.toml", get(saved_view))
        .route("/check", get(check))
        .with_state(renderer)
}

fn asset(body: &'static str, kind: &'static str) -> Response {
    ([(header::CONTENT_TYPE, kind)], body).into_response()
}

impl IntoResponse for Refusal {
    fn into_response(self) -> Response {
        let status = match &self {
            Refusal::Bad(_) => StatusCode::BAD_REQUEST,
            Refusal::Superseded => StatusCode::CONFLICT,
            Refusal::Busy(_) => StatusCode::SERVICE_UNAVAILABLE,
            Refusal::Internal(_) => StatusCode::INTERNAL_SERVER_ERROR,
        };
        (
            status,
            [(header::CONTENT_TYPE, "text/plain; charset=utf-8")],
            format!("{self}\n"),
        )
            .into_response()
    }
}

/// Runs blocking work holding a drawing slot.
async fn drawn<T: Send + 'static>(
    r: &Arc<Renderer>,
    work: impl FnOnce(&Renderer) -> Result<T, Refusal> + Send + 'static,
) -> Result<T, Refusal> {
    let _slot = r.slot().await?;
    let r2 = Arc::clone(r);
    tokio::task::spawn_blocking(move || work(&r2))
        .await
        .map_err(|e| Refusal::Internal(format!("the drawing failed: {e}")))?
}

async fn scenes(State(r): State<Arc<Renderer>>) -> Response {
    let scenes: Vec<Value> = r
        .catalog
        .entries
        .iter()
        .map(|e| {
            let c = &e.scene.camera;
            json!({
                "name": e.name,
                "file": e.path.display().to_string(),
                "epoch": e.epoch,
                "width": e.scene.image.width,
                "height": e.scene.image.height,
                "camera": {
                    "projection": match c.projection {
                        crate::scene::Projection::Perspective => "perspective",
                        crate::scene::Projection::Orthographic => "orthographic",
                    },
                    "eye": c.eye, "target": c.target, "up": c.up,
                    "fov_y": c.fov_y, "height": c.height, "near": c.near, "far": c.far,
                },
                "layers": settings::LAYERS.iter().filter(|l| e.table.contains_key(**l)).collect::<Vec<_>>(),
                "values": settings::values(&e.table),
            })
        })
        .collect();
    axum::Json(json!({
        "source": r.catalog.source.display().to_string(),
        "gpu": r.gpu_renderer(),
        "settings": settings::all(),
        "scenes": scenes,
    }))
    .into_response()
}

async fn frame(State(r): State<Arc<Renderer>>, Query(pairs): Pairs) -> Result<Response, Refusal> {
    let q = ViewQuery::parse(&pairs)?;
    r.announce(&q);
    // The scene is parsed here, once, so that a bad view is refused before it queues.
    let scene = r.scene(&q)?;
    if r.superseded(&q) {
        return Err(Refusal::Superseded);
    }
    let seq = q.seq;
    let f = drawn(&r, move |r| r.frame(&q, scene)).await?;
    let mut resp = ([(header::CONTENT_TYPE, "image/png")], f.png).into_response();
    let h = resp.headers_mut();
    h.insert(header::CACHE_CONTROL, HeaderValue::from_static("no-store"));
    for (name, value) in [
        ("x-frame-size", format!("{}x{}", f.size[0], f.size[1])),
        ("x-draw-ms", format!("{:.1}", f.draw_ms)),
        ("x-encode-ms", format!("{:.1}", f.encode_ms)),
        ("x-seq", seq.to_string()),
        ("x-glyphs", f.glyphs.to_string()),
    ] {
        if let Ok(v) = HeaderValue::from_str(&value) {
            h.insert(name, v);
        }
    }
    Ok(resp)
}

async fn pick(State(r): State<Arc<Renderer>>, Query(pairs): Pairs) -> Result<Response, Refusal> {
    let q = ViewQuery::parse(&pairs)?;
    let scene = r.scene(&q.full())?;
    let v = drawn(&r, move |r| r.pick(&q, scene)).await?;
    Ok(axum::Json(v).into_response())
}

async fn check(State(r): State<Arc<Renderer>>, Query(pairs): Pairs) -> Result<Response, Refusal> {
    let q = ViewQuery::parse(&pairs)?;
    let scene = r.scene(&q.full())?;
    let v = drawn(&r, move |r| r.check(scene)).await?;
    Ok(axum::Json(v).into_response())
}

async fn saved_view(
    State(r): State<Arc<Renderer>>,
    Query(pairs): Pairs,
) -> Result<Response, Refusal> {
    let q = ViewQuery::parse(&pairs)?;
    let text = r.saved_view(&q)?;
    let disposition = format!("attachment; filename=\"{}-view.toml\"", q.scene);
    let mut resp = (
        [(header::CONTENT_TYPE, "application/toml; charset=utf-8")],
        text,
    )
        .into_response();
    if let Ok(v) = HeaderValue::from_str(&disposition) {
        resp.headers_mut().insert(header::CONTENT_DISPOSITION, v);
    }
    Ok(resp)
}
