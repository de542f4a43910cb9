//! `dunetess view` in a real browser: headless Chromium driven through WebDriver
//! (chromedriver, fantoccini). On a small pipeline run and on the golden scenes: the page
//! loads without script errors; a drag orbits and a new frame arrives; a right-drag pans
//! and the wheel zooms; the frame's bytes equal `dunetess render` of the saved view
//! (downloaded by the "save view" button); a click shows `dunetess pick`'s answer for
//! that pixel; a changed setting and a hidden layer re-render with them; the epoch slider
//! and the scene list switch scenes. A screenshot of each step is kept in
//! `target/tmp/view-browser/`.
//!
//! Without Chromium and chromedriver the test says so loudly and passes, unless
//! `DUNETESS_REQUIRE_BROWSER=1` (as in CI) makes that a failure.

mod view_support;

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use base64::Engine;
use fantoccini::actions::{
    InputSource, MOUSE_BUTTON_LEFT, MOUSE_BUTTON_RIGHT, MouseActions, PointerAction, WheelAction,
    WheelActions,
};
use fantoccini::{Client, ClientBuilder, Locator};
use hyper_util::client::legacy::connect::HttpConnector;
use serde_json::{Value, json};

use view_support::{Viewer, browser_required, exe, render, render_gpu, repo, scratch, small_run};

const CHROMIUM: &str = "/usr/bin/chromium";
const CHROMEDRIVER: &str = "/usr/bin/chromedriver";

struct Driver(Child);

impl Drop for Driver {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

/// chromedriver on a free port, once it answers.
fn start_driver() -> (Driver, String) {
    let port = free_port();
    let child = Command::new(CHROMEDRIVER)
        .arg(format!("--port={port}"))
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("chromedriver starts");
    let start = Instant::now();
    while std::net::TcpStream::connect(("127.0.0.1", port)).is_err() {
        assert!(
            start.elapsed() < Duration::from_secs(20),
            "chromedriver did not listen"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    (Driver(child), format!("http://127.0.0.1:{port}"))
}

async fn browser(driver: &str, downloads: &Path, profile: &Path) -> Client {
    let caps = json!({
        "goog:chromeOptions": {
            "binary": CHROMIUM,
            "args": [
                "--headless=new", "--no-sandbox", "--disable-gpu", "--disable-quic",
                "--no-first-run", "--disable-background-networking",
                "--disable-component-update", "--disable-sync",
                "--window-size=1100,700", "--force-device-scale-factor=1",
                format!("--user-data-dir={}", profile.display()),
            ],
            "prefs": {
                "download.default_directory": downloads.display().to_string(),
                "download.prompt_for_download": false,
            },
        }
    });
    let Value::Object(caps) = caps else {
        unreachable!()
    };
    ClientBuilder::new(HttpConnector::new())
        .capabilities(caps)
        .connect(driver)
        .await
        .expect("a browser session")
}

/// One browser session's steps, with their screenshots.
struct Session<'a> {
    c: Client,
    viewer: &'a Viewer,
    dir: PathBuf,
    shots: PathBuf,
    step: usize,
}

impl Session<'_> {
    async fn js(&self, script: &str) -> Value {
        self.c
            .execute(script, vec![])
            .await
            .unwrap_or_else(|e| panic!("{script}: {e}"))
    }

    async fn js_async(&self, script: &str) -> Value {
        self.c
            .execute_async(script, vec![])
            .await
            .unwrap_or_else(|e| panic!("{script}: {e}"))
    }

    /// Waits for the newest view's full frame; the page must have raised no error.
    async fn settled(&self) {
        self.js_async(
            "const done = arguments[arguments.length - 1]; dunetess.settled().then(done);",
        )
        .await;
        let errors = self
            .js("return [dunetess.errors, dunetess.S.lastError];")
            .await;
        assert_eq!(errors, json!([[], null]), "the page reported errors");
    }

    async fn shot(&mut self, name: &str) {
        self.step += 1;
        let png = self.c.screenshot().await.expect("a screenshot");
        std::fs::write(self.shots.join(format!("{:02}-{name}.png", self.step)), png).unwrap();
    }

    async fn state(&self) -> Value {
        self.js("return { cam: dunetess.S.cam, scene: dunetess.S.scene.name, frames: dunetess.S.frames, sets: dunetess.S.sets };")
            .await
    }

    /// The shown full frame's bytes equal `dunetess render` of its saved view.
    async fn frame_is_saved_view(&self, name: &str) -> Vec<u8> {
        let query = self.js("return dunetess.S.lastFull.query;").await;
        let query = query.as_str().expect("a query");
        let b64 = self
            .js_async("const done = arguments[arguments.length - 1]; dunetess.lastFullBase64().then(done);")
            .await;
        let frame = base64::engine::general_purpose::STANDARD
            .decode(b64.as_str().expect("base64"))
            .expect("base64");
        let saved = self.viewer.get(&format!("view.toml?{query}"));
        assert_eq!(saved.status, 200, "{}", saved.text());
        // The camera drawn is the page's camera.
        let table: toml::Table = saved.text().parse().expect("a scene file");
        let cam = self.js("return dunetess.S.cam;").await;
        for key in ["eye", "target", "up"] {
            let drawn: Vec<f64> = table["camera"][key]
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_float().unwrap())
                .collect();
            let page: Vec<f64> = serde_json::from_value(cam[key].clone()).unwrap();
            assert_eq!(drawn, page, "{name}: camera.{key} drawn is not the page's");
        }
        let file = self.dir.join(format!("{name}-view.toml"));
        std::fs::write(&file, &saved.body).unwrap();
        let drawn = render(&file, &self.dir, name);
        assert!(
            drawn == frame,
            "{name}: the frame in the browser is not `dunetess render` of its saved view"
        );
        frame
    }

    async fn drag(&self, button: u64, from: (f64, f64), by: (f64, f64)) {
        let mut m = MouseActions::new("mouse".into())
            .then(PointerAction::MoveTo {
                duration: None,
                x: from.0,
                y: from.1,
            })
            .then(PointerAction::Down { button });
        for _ in 0..6 {
            m = m.then(PointerAction::MoveBy {
                duration: Some(Duration::from_millis(60)),
                x: by.0 / 6.0,
                y: by.1 / 6.0,
            });
        }
        m = m.then(PointerAction::Up { button });
        self.c.perform_actions(m).await.expect("a drag");
    }

    async fn click_at(&self, x: f64, y: f64) {
        let m = MouseActions::new("mouse".into())
            .then(PointerAction::MoveTo {
                duration: None,
                x,
                y,
            })
            .then(PointerAction::Down {
                button: MOUSE_BUTTON_LEFT,
            })
            .then(PointerAction::Up {
                button: MOUSE_BUTTON_LEFT,
            });
        self.c.perform_actions(m).await.expect("a click");
    }

    async fn wheel(&self, x: i64, y: i64, delta_y: i64) {
        let mut w = WheelActions::new("wheel".into());
        w.push(WheelAction::Scroll {
            duration: None,
            x,
            y,
            delta_x: 0,
            delta_y,
        });
        self.c.perform_actions(w).await.expect("a wheel turn");
    }

    /// A click's pick, against `dunetess pick` of the saved view at that pixel.
    async fn pick_matches_the_cli(&mut self, x: f64, y: f64, name: &str) -> Value {
        self.js("dunetess.S.lastPick = null;").await;
        self.click_at(x, y).await;
        let start = Instant::now();
        let pick = loop {
            let p = self.js("return dunetess.S.lastPick;").await;
            if !p.is_null() {
                break p;
            }
            assert!(start.elapsed() < Duration::from_secs(60), "no pick shown");
            tokio::time::sleep(Duration::from_millis(50)).await;
        };
        let answer = &pick["answer"];
        let shown = self
            .c
            .find(Locator::Id("pick"))
            .await
            .unwrap()
            .text()
            .await
            .unwrap();
        let px = answer["pixel"].as_array().expect("the pixel");
        assert!(
            shown.contains(&format!("pixel {},{}", px[0], px[1])),
            "{shown}"
        );
        let saved = self
            .viewer
            .get(&format!("view.toml?{}", pick["query"].as_str().unwrap()));
        let file = self.dir.join(format!("{name}-pick.toml"));
        std::fs::write(&file, &saved.body).unwrap();
        let o = Command::new(exe())
            .arg("pick")
            .arg(&file)
            .args(["--px", &format!("{},{}", px[0], px[1]), "--format", "json"])
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let cli: Value = serde_json::from_slice(&o.stdout).unwrap();
        assert_eq!(answer, &cli, "the page's pick is not `dunetess pick`'s");
        self.shot(&format!("{name}-pick")).await;
        answer.clone()
    }
}

fn available() -> bool {
    let found = Path::new(CHROMIUM).exists() && Path::new(CHROMEDRIVER).exists();
    if !found {
        let text = format!(
            "view_browser: NOT RUN: no {CHROMIUM} or {CHROMEDRIVER} (Debian's chromium and \
             chromium-driver); DUNETESS_REQUIRE_BROWSER=1 makes this a failure"
        );
        assert!(!browser_required(), "{text}");
        dunetess::gpu::say_loudly(&text);
    }
    found
}

/// The folder of a test's screenshots, emptied.
fn shots(name: &str) -> PathBuf {
    let shots = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&shots);
    std::fs::create_dir_all(&shots).unwrap();
    shots
}

/// A browser on `viewer`'s page, once its first frame is shown; downloads go to
/// `dir/downloads`.
async fn open<'a>(driver: &str, viewer: &'a Viewer, dir: &Path, shots: PathBuf) -> Session<'a> {
    let downloads = dir.join("downloads");
    std::fs::create_dir_all(&downloads).unwrap();
    let c = browser(driver, &downloads, &dir.join("profile")).await;
    let s = Session {
        c,
        viewer,
        dir: dir.to_path_buf(),
        shots,
        step: 0,
    };
    s.c.goto(&viewer.url).await.unwrap();
    s.settled().await;
    s
}

fn runtime() -> tokio::runtime::Runtime {
    tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .unwrap()
}

#[test]
fn a_run_folder_explored_in_a_browser() {
    if !available() {
        return;
    }
    let run = small_run();
    let dir = scratch("view-browser-run");
    let downloads = dir.join("downloads");
    let viewer = Viewer::start(run, &[]);
    let (_driver, url) = start_driver();
    runtime().block_on(async {
        let mut s = open(&url, &viewer, &dir, shots("view-browser")).await;
        s.shot("loaded").await;
        let first = s.state().await;
        assert_eq!(first["scene"], "surface-1");
        let first_frame = s.frame_is_saved_view("loaded").await;

        // Orbit: the camera moves and a new frame arrives.
        s.drag(MOUSE_BUTTON_LEFT, (300.0, 350.0), (120.0, 40.0))
            .await;
        s.settled().await;
        s.shot("orbit").await;
        let orbited = s.state().await;
        assert_ne!(orbited["cam"]["eye"], first["cam"]["eye"]);
        assert_eq!(orbited["cam"]["target"], first["cam"]["target"]);
        assert!(orbited["frames"].as_u64() > first["frames"].as_u64());
        let orbit_frame = s.frame_is_saved_view("orbit").await;
        assert!(
            orbit_frame != first_frame,
            "the orbit did not change the frame"
        );

        // Pan: the target moves with the eye.
        s.drag(MOUSE_BUTTON_RIGHT, (300.0, 350.0), (-60.0, 30.0))
            .await;
        s.settled().await;
        let panned = s.state().await;
        assert_ne!(panned["cam"]["target"], orbited["cam"]["target"]);
        // Zoom toward the cursor: nearer the target.
        s.wheel(250, 300, -300).await;
        s.settled().await;
        s.shot("pan-zoom").await;
        let zoomed = s.state().await;
        let dist = |v: &Value| {
            let e: Vec<f64> = serde_json::from_value(v["cam"]["eye"].clone()).unwrap();
            let t: Vec<f64> = serde_json::from_value(v["cam"]["target"].clone()).unwrap();
            ((e[0] - t[0]).powi(2) + (e[1] - t[1]).powi(2) + (e[2] - t[2]).powi(2)).sqrt()
        };
        assert!(dist(&zoomed) < dist(&panned), "{zoomed} {panned}");
        let zoom_frame = s.frame_is_saved_view("zoom").await;
        assert!(zoom_frame != orbit_frame);

        // A click shows the pick of that pixel.
        let answer = s.pick_matches_the_cli(320.0, 330.0, "surface").await;
        assert_eq!(answer["what"], "surface", "{answer}");
        // The frame fills the page at one device pixel per CSS pixel: the pixel picked
        // is the one under the pointer.
        assert_eq!(answer["pixel"], json!([320, 330]), "{answer}");

        // "save view" downloads the scene file of what is shown.
        s.c.find(Locator::Id("save"))
            .await
            .unwrap()
            .click()
            .await
            .unwrap();
        let start = Instant::now();
        let saved = loop {
            let found = std::fs::read_dir(&downloads)
                .unwrap()
                .filter_map(|e| e.ok().map(|e| e.path()))
                .find(|p| p.extension().is_some_and(|x| x == "toml"));
            if let Some(f) = found {
                break f;
            }
            assert!(start.elapsed() < Duration::from_secs(30), "no download");
            tokio::time::sleep(Duration::from_millis(100)).await;
        };
        let drawn = render(&saved, &dir, "downloaded");
        let query = s.js("return dunetess.S.lastFull.query;").await;
        let served = viewer.get(&format!("frame?{}", query.as_str().unwrap()));
        assert!(
            drawn == served.body,
            "the downloaded view does not render to the frame"
        );

        // A changed setting re-renders with it.
        let tol =
            s.c.find(Locator::Id("set-surface-tolerance_px"))
                .await
                .unwrap();
        tol.clear().await.unwrap();
        tol.send_keys("3\u{e004}").await.unwrap();
        s.settled().await;
        s.shot("tolerance").await;
        let state = s.state().await;
        assert_eq!(state["sets"]["surface.tolerance_px"], "3");
        let coarse = s.frame_is_saved_view("tolerance").await;
        assert!(coarse != zoom_frame);
        let map =
            s.c.find(Locator::Id("set-surface-color_map"))
                .await
                .unwrap();
        map.select_by_value("magma").await.unwrap();
        s.settled().await;
        assert!(s.frame_is_saved_view("magma").await != coarse);

        // A hidden layer is left out.
        s.c.find(Locator::Id("layer-points"))
            .await
            .unwrap()
            .click()
            .await
            .unwrap();
        s.settled().await;
        s.shot("points-hidden").await;
        let q = s.js("return dunetess.S.lastFull.query;").await;
        assert!(q.as_str().unwrap().contains("hide=points"), "{q}");
        s.frame_is_saved_view("points-hidden").await;

        // The epoch slider steps to the next survey, keeping the view.
        let before = s.state().await;
        let slider = s.c.find(Locator::Id("epoch")).await.unwrap();
        slider.send_keys("\u{e014}").await.unwrap();
        s.settled().await;
        s.shot("epoch-2").await;
        let after = s.state().await;
        assert_eq!(after["scene"], "surface-2");
        assert_eq!(after["cam"], before["cam"]);
        s.frame_is_saved_view("epoch-2").await;

        // The scene list opens a displacement; the wheel places the glyphs again.
        let scenes = s.c.find(Locator::Id("scene")).await.unwrap();
        scenes.select_by_value("glyphs-1-2").await.unwrap();
        s.settled().await;
        s.shot("glyphs").await;
        assert_eq!(s.state().await["scene"], "glyphs-1-2");
        let glyphs = s.frame_is_saved_view("glyphs").await;
        s.wheel(300, 330, -400).await;
        s.settled().await;
        s.shot("glyphs-zoomed").await;
        assert!(s.frame_is_saved_view("glyphs-zoomed").await != glyphs);
        s.c.close().await.unwrap();
    });
    let (status, _) = viewer.stop();
    assert!(status.success());
}

#[test]
fn the_golden_scenes_explored_in_a_browser() {
    if !available() {
        return;
    }
    let dir = scratch("view-browser-golden");
    // With OpenGL, the viewer also draws with the GLSL twins.
    let gl = dunetess::gpu::context_or_skip("view_browser (the --gpu toggles)").is_some();
    let viewer = Viewer::start(
        &repo().join("golden/scenes"),
        if gl { &["--gpu"] } else { &[] },
    );
    let (_driver, url) = start_driver();
    runtime().block_on(async {
        let mut s = open(&url, &viewer, &dir, shots("view-browser-golden")).await;
        let scenes = s.c.find(Locator::Id("scene")).await.unwrap();
        for name in ["vortex", "surface-lidar", "surface-overlay"] {
            scenes.select_by_value(name).await.unwrap();
            s.settled().await;
            s.frame_is_saved_view(name).await;
            s.drag(MOUSE_BUTTON_LEFT, (300.0, 300.0), (-90.0, 25.0))
                .await;
            s.settled().await;
            s.shot(name).await;
            s.frame_is_saved_view(&format!("{name}-orbit")).await;
        }
        // The lidar scene's survey points: a click on one reports it with its error.
        scenes.select_by_value("surface-lidar").await.unwrap();
        s.settled().await;
        let hit = s
            .js("const S = dunetess.S; return [S.scene.width, S.scene.height];")
            .await;
        assert!(hit.is_array());
        let answer = s.pick_matches_the_cli(400.0, 300.0, "lidar").await;
        assert!(
            answer["what"] == "surface" || answer["what"] == "point",
            "{answer}"
        );
        if gl {
            // Frames from the GPU path: the bytes `dunetess gpu` draws of the saved view.
            s.c.find(Locator::Id("path-gpu")).await.unwrap().click().await.unwrap();
            s.settled().await;
            let query = s.js("return dunetess.S.lastFull.query;").await;
            let query = query.as_str().unwrap().to_string();
            assert!(query.contains("path=gpu"), "{query}");
            let b64 = s
                .js_async("const done = arguments[arguments.length - 1]; dunetess.lastFullBase64().then(done);")
                .await;
            let frame = base64::engine::general_purpose::STANDARD
                .decode(b64.as_str().unwrap())
                .unwrap();
            let saved = dir.join("gpu-view.toml");
            std::fs::write(&saved, viewer.get(&format!("view.toml?{query}")).body).unwrap();
            assert!(
                render_gpu(&saved, &dir, "gpu") == frame,
                "the GPU frame is not `dunetess gpu`'s"
            );
            // The difference against the oracle, with the check's figures.
            s.c.find(Locator::Id("show-diff")).await.unwrap().click().await.unwrap();
            let start = Instant::now();
            let check = loop {
                let c = s.js("return dunetess.S.lastCheck;").await;
                if !c.is_null() {
                    break c;
                }
                assert!(start.elapsed() < Duration::from_secs(120), "no check shown");
                tokio::time::sleep(Duration::from_millis(100)).await;
            };
            assert!(check["report"]["exact"]["total"].as_u64() > Some(0), "{check}");
            let shown = s.c.find(Locator::Id("check")).await.unwrap().text().await.unwrap();
            assert!(shown.contains("bounds") && shown.contains("exact"), "{shown}");
            let visible = s.js("return !document.getElementById('diff').hidden;").await;
            assert_eq!(visible, json!(true));
            s.shot("gpu-difference").await;
        }
        s.c.close().await.unwrap();
    });
}
