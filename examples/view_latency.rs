//! The latency a `dunetess view` user feels: from the page's request to the image decoded
//! in the browser, over a scripted orbit of N frames (default 100), for each scene of a
//! run folder named on the command line, at 960x540 and 1920x1080, while dragging
//! (previews) and at rest (full frames). Headless Chromium through chromedriver, the
//! server in this process, as `dunetess view` runs it.
//!
//! ```sh
//! cargo run --release -- demo -o out/demo
//! cargo run --release --example view_latency -- out/demo surface-1 glyphs-1-2 [--frames 100]
//! ```
//!
//! Prints one line per case: scene, size, mode, p50 and p95 in ms, and the slowest frame.

use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::time::Duration;

use fantoccini::ClientBuilder;
use hyper_util::client::legacy::connect::HttpConnector;
use serde_json::{Value, json};

fn main() {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let mut frames = 100usize;
    if let Some(k) = args.iter().position(|a| a == "--frames") {
        frames = args[k + 1].parse().expect("--frames N");
        args.drain(k..k + 2);
    }
    let source = PathBuf::from(args.first().expect("a run folder"));
    let scenes: Vec<String> = args[1..].to_vec();

    let (tx, rx) = std::sync::mpsc::channel();
    let opts = dunetess::view::ViewOptions::local(&source, 0);
    std::thread::spawn(move || {
        dunetess::view::serve(&opts, |addr, _| tx.send(addr).unwrap()).expect("the viewer");
    });
    let addr = rx.recv().expect("the viewer listens");
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let mut driver = Command::new("/usr/bin/chromedriver")
        .arg(format!("--port={port}"))
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("chromedriver");
    while std::net::TcpStream::connect(("127.0.0.1", port)).is_err() {
        std::thread::sleep(Duration::from_millis(50));
    }
    let profile = std::env::temp_dir().join(format!("dunetess-latency-{}", std::process::id()));
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .unwrap();
    rt.block_on(async {
        let caps = json!({ "goog:chromeOptions": {
            "binary": "/usr/bin/chromium",
            "args": ["--headless=new", "--no-sandbox", "--disable-gpu", "--disable-quic",
                "--no-first-run", "--disable-background-networking",
                "--disable-component-update", "--disable-sync", "--window-size=1280,800",
                format!("--user-data-dir={}", profile.display())],
        }});
        let Value::Object(caps) = caps else {
            unreachable!()
        };
        let c = ClientBuilder::new(HttpConnector::new())
            .capabilities(caps)
            .connect(&format!("http://127.0.0.1:{port}"))
            .await
            .expect("a browser");
        // A hundred full frames at 1920 x 1080 take longer than WebDriver's default
        // script timeout of 30 s.
        c.update_timeouts(fantoccini::wd::TimeoutConfiguration::new(
            Some(Duration::from_secs(600)),
            None,
            None,
        ))
        .await
        .unwrap();
        c.goto(&format!("http://{addr}/")).await.unwrap();
        let wait = "const done = arguments[arguments.length - 1]; dunetess.settled().then(done);";
        c.execute_async(wait, vec![]).await.unwrap();
        println!("scene        size       mode   p50 ms  p95 ms  max ms");
        for scene in &scenes {
            c.execute(
                "const s = dunetess.S.info.scenes.find((e) => e.name === arguments[0]); \
                 document.getElementById('scene').value = s.name; \
                 document.getElementById('scene').dispatchEvent(new Event('change'));",
                vec![json!(scene)],
            )
            .await
            .unwrap();
            c.execute_async(wait, vec![]).await.unwrap();
            for (w, h) in [(960, 540), (1920, 1080)] {
                for preview in [true, false] {
                    // One orbit unmeasured: the memo and the page warm up.
                    let run = |n: usize| {
                        c.execute_async(
                            "const done = arguments[arguments.length - 1]; \
                             dunetess.orbitBench(arguments[0], arguments[1], arguments[2], arguments[3]).then(done);",
                            vec![json!(n), json!(w), json!(h), json!(preview)],
                        )
                    };
                    run(5).await.unwrap();
                    let mut times: Vec<f64> =
                        serde_json::from_value(run(frames).await.unwrap()).unwrap();
                    let mut p = |q: f64| {
                        dunetess::numeric::percentile_of(&mut times, q).unwrap_or(f64::NAN)
                    };
                    let (p50, p95, max) = (p(0.5), p(0.95), p(1.0));
                    println!(
                        "{scene:<12} {:<10} {:<6} {:>6.1}  {:>6.1}  {:>6.1}",
                        format!("{w}x{h}"),
                        if preview { "drag" } else { "still" },
                        p50,
                        p95,
                        max
                    );
                }
            }
        }
        c.close().await.unwrap();
    });
    let _ = driver.kill();
    let _ = driver.wait();
    let _ = std::fs::remove_dir_all(&profile);
}
