//! Shared by the viewer's tests: a `dunetess view` server started on a free port and
//! stopped (by SIGINT, as Ctrl-C would) when dropped, a small run folder made by the
//! pipeline, and plain HTTP requests.

#![allow(dead_code)]

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::OnceLock;
use std::time::Duration;

pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

pub fn exe() -> &'static str {
    env!("CARGO_BIN_EXE_dunetess")
}

/// A running viewer.
pub struct Viewer {
    pub child: Child,
    /// `http://127.0.0.1:PORT/`.
    pub url: String,
    /// What it printed after the address line, once stopped.
    stdout: Option<BufReader<std::process::ChildStdout>>,
}

impl Viewer {
    /// `dunetess view SOURCE --port 0 EXTRA...`, once it prints its address.
    pub fn start(source: &Path, extra: &[&str]) -> Viewer {
        let mut args = vec![
            "view",
            source.to_str().expect("a UTF-8 path"),
            "--port",
            "0",
        ];
        args.extend(extra);
        Viewer::spawn(Path::new("."), &args)
    }

    /// `dunetess ARGS...` (a `view` command line) run in `dir`, once it prints its
    /// address.
    pub fn spawn(dir: &Path, args: &[&str]) -> Viewer {
        let mut child = Command::new(exe())
            .current_dir(dir)
            .args(args)
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .expect("dunetess view starts");
        let mut out = BufReader::new(child.stdout.take().expect("stdout"));
        let mut line = String::new();
        out.read_line(&mut line).expect("the address line");
        let url = line
            .split_whitespace()
            .find(|w| w.starts_with("http://"))
            .unwrap_or_else(|| panic!("no address in {line:?}"))
            .to_string();
        Viewer {
            child,
            url,
            stdout: Some(out),
        }
    }

    pub fn get(&self, path_and_query: &str) -> Reply {
        get(&format!(
            "{}{}",
            self.url,
            path_and_query.trim_start_matches('/')
        ))
    }

    pub fn pid(&self) -> i32 {
        self.child.id() as i32
    }

    /// Sends SIGINT and waits: the exit status and what it printed after the address.
    pub fn stop(mut self) -> (std::process::ExitStatus, String) {
        // SAFETY: kill(2) with a child's pid and a signal number has no memory effects.
        unsafe { libc::kill(self.pid(), libc::SIGINT) };
        let status = wait_for(&mut self.child, Duration::from_secs(20));
        let mut rest = String::new();
        if let Some(mut out) = self.stdout.take() {
            let _ = std::io::Read::read_to_string(&mut out, &mut rest);
        }
        (status, rest)
    }
}

impl Drop for Viewer {
    fn drop(&mut self) {
        if let Ok(None) = self.child.try_wait() {
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }
}

fn wait_for(child: &mut Child, limit: Duration) -> std::process::ExitStatus {
    let start = std::time::Instant::now();
    loop {
        if let Some(s) = child.try_wait().expect("wait") {
            return s;
        }
        assert!(
            start.elapsed() < limit,
            "the viewer did not stop within {limit:?}"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// An HTTP answer.
pub struct Reply {
    pub status: u16,
    pub content_type: String,
    /// The `x-glyphs` header: glyphs placed for a frame.
    pub glyphs: Option<usize>,
    pub body: Vec<u8>,
}

impl Reply {
    pub fn text(&self) -> String {
        String::from_utf8_lossy(&self.body).into_owned()
    }
    pub fn json(&self) -> serde_json::Value {
        serde_json::from_slice(&self.body)
            .unwrap_or_else(|e| panic!("not JSON ({e}): {}", self.text()))
    }
}

pub fn get(url: &str) -> Reply {
    let agent: ureq::Agent = ureq::Agent::config_builder()
        .http_status_as_error(false)
        .timeout_global(Some(Duration::from_secs(120)))
        .build()
        .into();
    let mut r = agent
        .get(url)
        .call()
        .unwrap_or_else(|e| panic!("GET {url}: {e}"));
    let status = r.status().as_u16();
    let content_type = r
        .headers()
        .get("content-type")
        .and_then(|v| v.to_str().ok())
        .unwrap_or("")
        .to_string();
    let glyphs = r
        .headers()
        .get("x-glyphs")
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.parse().ok());
    let body = r
        .body_mut()
        .with_config()
        .limit(512 << 20)
        .read_to_vec()
        .expect("a body");
    Reply {
        status,
        content_type,
        glyphs,
        body,
    }
}

/// The query string of `pairs`, encoded.
pub fn query(pairs: &[(&str, &str)]) -> String {
    pairs
        .iter()
        .map(|(k, v)| format!("{k}={}", encode(v)))
        .collect::<Vec<_>>()
        .join("&")
}

fn encode(s: &str) -> String {
    s.bytes()
        .map(|b| match b {
            b'A'..=b'Z' | b'a'..=b'z' | b'0'..=b'9' | b'-' | b'_' | b'.' | b'~' => {
                (b as char).to_string()
            }
            _ => format!("%{b:02X}"),
        })
        .collect()
}

/// `dunetess render SCENE -o OUT` in `dir`, returning the PNG's bytes.
pub fn render(scene: &Path, dir: &Path, name: &str) -> Vec<u8> {
    draw("render", scene, dir, name)
}

/// `dunetess gpu SCENE -o OUT` in `dir`, returning the PNG's bytes.
pub fn render_gpu(scene: &Path, dir: &Path, name: &str) -> Vec<u8> {
    draw("gpu", scene, dir, name)
}

fn draw(command: &str, scene: &Path, dir: &Path, name: &str) -> Vec<u8> {
    let out = dir.join(format!("{name}.png"));
    let o = Command::new(exe())
        .arg(command)
        .arg(scene)
        .arg("-o")
        .arg(&out)
        .output()
        .expect("dunetess render runs");
    assert!(
        o.status.success(),
        "{command} {}: {}",
        scene.display(),
        String::from_utf8_lossy(&o.stderr)
    );
    std::fs::read(&out).expect("the PNG")
}

pub fn scratch(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch folder");
    dir
}

/// A small pipeline run of three epochs (about 8,000 soundings each, 300 x 200 m): its
/// folder holds surface-1..3 and glyphs-1-2, glyphs-2-3 as the pipeline writes them.
pub fn small_run() -> &'static Path {
    static RUN: OnceLock<PathBuf> = OnceLock::new();
    RUN.get_or_init(|| {
        use dunetess::terrain::synth::{Format, SynthSpec, generate, write_survey};
        use dunetess::workflow::WorkflowOptions;
        let base = scratch("view-run");
        let spec: SynthSpec = serde_json::from_str(
            r#"{"seed": 9, "extent": [300.0, 200.0], "points": 8000, "epochs": 3,
                "migration": [3.0, 8.0], "large_trains": 2, "small_trains": 0,
                "gaps": {"missing_lines": 0, "partial_lines": 0, "holes": 0}}"#,
        )
        .expect("spec");
        let files = write_survey(
            &generate(&spec).expect("survey"),
            &base.join("survey"),
            Format::Laz,
        )
        .expect("written");
        let laz: Vec<PathBuf> = files
            .into_iter()
            .filter(|p| p.extension().is_some_and(|e| e == "laz"))
            .collect();
        let out = base.join("run");
        let mut o = WorkflowOptions::new(laz, 4.0, out.clone());
        o.tolerance = 0.1;
        o.correlate.window = 11;
        o.correlate.search = 4;
        o.correlate.step = 2;
        o.correlate.levels = 2;
        dunetess::workflow::run(&o, &mut |_| {}).expect("the pipeline runs");
        out
    })
}

/// Whether a browser test may skip here: it may not where `DUNETESS_REQUIRE_BROWSER=1`.
pub fn browser_required() -> bool {
    std::env::var("DUNETESS_REQUIRE_BROWSER").is_ok_and(|v| v == "1")
}
