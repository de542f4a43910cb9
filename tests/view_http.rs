//! `dunetess view` over plain HTTP: every golden scene and a pipeline run folder are
//! served byte for byte as `dunetess render` draws them; a saved view (moved, with
//! settings changed and layers hidden) renders to the frame that was shown; bad
//! requests get a 400 with the reason and the server goes on; nothing outside the
//! scenes is served; many requests at once keep memory bounded; overtaken frames are
//! dropped; SIGINT stops the server cleanly.

mod view_support;

use std::io::{Read, Write};
use std::net::TcpStream;
use std::path::Path;

use view_support::{Viewer, get, query, render, render_gpu, repo, scratch, small_run};

/// Renders the view `q` would save and compares it with the frame served for `q`.
fn frame_is_its_saved_view(v: &Viewer, q: &str, dir: &Path, name: &str) -> Vec<u8> {
    let frame = v.get(&format!("frame?{q}"));
    assert_eq!(frame.status, 200, "{q}: {}", frame.text());
    assert_eq!(frame.content_type, "image/png");
    let saved = v.get(&format!("view.toml?{q}"));
    assert_eq!(saved.status, 200, "{q}: {}", saved.text());
    let file = dir.join(format!("{name}-view.toml"));
    std::fs::write(&file, &saved.body).unwrap();
    let drawn = render(&file, dir, name);
    assert!(
        drawn == frame.body,
        "{name}: the saved view does not render to the frame served ({q})"
    );
    frame.body
}

#[test]
fn every_golden_scene_is_served_as_render_draws_it_and_saves_as_itself() {
    let dir = scratch("view-golden");
    let golden = repo().join("golden/scenes");
    let v = Viewer::start(&golden, &[]);
    let info = v.get("api/scenes").json();
    let scenes = info["scenes"].as_array().expect("scenes");
    let on_disk = std::fs::read_dir(&golden)
        .unwrap()
        .filter(|e| {
            e.as_ref()
                .is_ok_and(|e| e.path().extension().is_some_and(|x| x == "toml"))
        })
        .count();
    assert_eq!(scenes.len(), on_disk);
    for s in scenes {
        let name = s["name"].as_str().unwrap();
        let q = query(&[("scene", name)]);
        let frame = frame_is_its_saved_view(&v, &q, &dir, name);
        let reference = render(
            &golden.join(format!("{name}.toml")),
            &dir,
            &format!("{name}-ref"),
        );
        assert!(
            frame == reference,
            "{name}: the frame is not `dunetess render`'s bytes"
        );
    }
    let (status, said) = v.stop();
    assert!(status.success(), "{status}");
    assert!(said.contains("stopped"), "{said}");
}

#[test]
fn a_moved_view_with_settings_changed_renders_from_its_saved_file() {
    let dir = scratch("view-moved");
    let v = Viewer::start(&repo().join("golden/scenes"), &[]);
    let cases: [(&str, Vec<(&str, &str)>); 4] = [
        (
            "surface-dunes",
            vec![
                ("w", "400"),
                ("h", "260"),
                ("eye", "20,-160,90"),
                ("target", "100,75,0"),
                ("up", "0,0,1"),
                ("set", "surface.tolerance_px=2"),
                ("set", "surface.overlay=[\"elements\"]"),
                ("set", "surface.color_map=\"turbo\""),
            ],
        ),
        (
            "surface-lidar",
            vec![("set", "points.threshold=0.5"), ("set", "points.size_px=5")],
        ),
        ("surface-lidar", vec![("hide", "points")]),
        (
            "vortex",
            vec![
                ("eye", "1,-6,7"),
                ("set", "glyphs.goal_spacing=20"),
                ("set", "glyphs.spacing_mode=\"power_of_two\""),
                ("set", "glyphs.range=[0, 2]"),
            ],
        ),
    ];
    for (k, (name, pairs)) in cases.iter().enumerate() {
        let mut all = vec![("scene", *name)];
        all.extend(pairs.iter().copied());
        let moved = frame_is_its_saved_view(&v, &query(&all), &dir, &format!("{name}-{k}"));
        let plain = v.get(&format!("frame?{}", query(&[("scene", name)]))).body;
        assert!(moved != plain, "{name}: the change made no difference");
    }
    // A preview is half the size each way and places the glyphs of the full frame: its
    // pixel-measured settings are halved with it.
    for mode in ["default", "power_of_two"] {
        let mode = format!("glyphs.spacing_mode=\"{mode}\"");
        let full = [
            ("scene", "vortex"),
            ("w", "602"),
            ("h", "400"),
            ("set", &mode),
        ];
        let mut small = full.to_vec();
        small.push(("preview", "1"));
        let (full, small) = (
            v.get(&format!("frame?{}", query(&full))),
            v.get(&format!("frame?{}", query(&small))),
        );
        assert_eq!(small.status, 200);
        let img = image::load_from_memory(&small.body).unwrap();
        assert_eq!((img.width(), img.height()), (301, 200));
        assert!(full.glyphs > Some(50), "{:?}", full.glyphs);
        assert_eq!(small.glyphs, full.glyphs, "{mode}: the preview's glyphs");
    }
    let q = query(&[("scene", "vortex"), ("w", "1920"), ("h", "1080")]);
    let (full, small) = (
        v.get(&format!("frame?{q}")),
        v.get(&format!("frame?{q}&preview=1")),
    );
    let img = image::load_from_memory(&small.body).unwrap();
    assert_eq!((img.width(), img.height()), (640, 360));
    assert_eq!(small.glyphs, full.glyphs, "a third of 1920 x 1080");
}

#[test]
fn a_run_folder_and_a_demo_folder_show_the_run_s_scenes_with_their_epochs() {
    let run = small_run();
    let dir = scratch("view-run-http");
    // A demo folder holds its run in pipeline/.
    let demo = dir.join("demo");
    std::fs::create_dir_all(&demo).unwrap();
    std::os::unix::fs::symlink(run, demo.join("pipeline")).unwrap();
    for source in [run, demo.as_path()] {
        let v = Viewer::start(source, &[]);
        let info = v.get("api/scenes").json();
        let names: Vec<&str> = info["scenes"]
            .as_array()
            .unwrap()
            .iter()
            .map(|s| s["name"].as_str().unwrap())
            .collect();
        assert_eq!(
            names,
            [
                "surface-1",
                "surface-2",
                "surface-3",
                "glyphs-1-2",
                "glyphs-2-3"
            ],
            "{}",
            source.display()
        );
        assert_eq!(info["scenes"][3]["epoch"]["kind"], "glyphs");
        assert_eq!(info["scenes"][3]["epoch"]["from"], 1);
        // Each scene's frame is what `dunetess render` draws of its file, and for the
        // surfaces the picture the pipeline drew (a glyph scene's picture has a colour
        // bar beside it).
        for name in &names {
            let frame = v.get(&format!("frame?{}", query(&[("scene", name)])));
            let drawn = render(&run.join(format!("{name}.toml")), &dir, name);
            assert!(frame.body == drawn, "{name}: not `dunetess render`'s bytes");
            if name.starts_with("surface-") {
                let png = std::fs::read(run.join(format!("{name}.png"))).unwrap();
                assert!(frame.body == png, "{name}: not the run's own picture");
            }
        }
        let pick = v.get(&format!(
            "pick?{}",
            query(&[("scene", "glyphs-1-2"), ("x", "480"), ("y", "320")])
        ));
        assert_eq!(pick.status, 200, "{}", pick.text());
        assert!(pick.json()["what"].is_string());
    }
}

#[test]
fn bad_requests_get_a_400_with_the_reason_and_the_server_keeps_serving() {
    let v = Viewer::start(&repo().join("golden/scenes"), &[]);
    let cases: [(&str, &str); 14] = [
        (
            "frame?scene=vortex&eye=NaN,0,0",
            "eye: expected a finite number",
        ),
        (
            "frame?scene=vortex&target=1,inf,0",
            "target: expected a finite number",
        ),
        (
            "frame?scene=vortex&w=100000&h=100000",
            "w: expected 1 to 4096",
        ),
        ("frame?scene=vortex&w=4096&h=4096", "more than"),
        ("frame?scene=vortex&w=0&h=10", "w: expected 1 to 4096"),
        ("frame?scene=vortex&bogus=1", "bogus: unknown parameter"),
        (
            "frame?scene=vortex&set=glyphs.bogus=1",
            "not a setting a page may change",
        ),
        (
            "frame?scene=vortex&set=glyphs.goal_spacing=-3",
            "goal_spacing",
        ),
        (
            "frame?scene=vortex&set=glyphs.spacing_mode=%22sideways%22",
            "spacing_mode",
        ),
        (
            "frame?scene=vortex&set=glyphs.goal_spacing=",
            "not a TOML value",
        ),
        ("frame?scene=vortex&eye=0,0,0&target=0,0,0", "camera.target"),
        ("frame?scene=vortex&fov_y=200", "camera.fov_y"),
        ("frame?scene=nowhere", "unknown scene"),
        ("pick?scene=vortex&x=100000&y=1", "outside"),
    ];
    for (q, reason) in cases {
        let r = v.get(q);
        assert_eq!(r.status, 400, "{q}: {}", r.text());
        assert!(
            r.text().contains(reason),
            "{q}: {:?} lacks {reason:?}",
            r.text()
        );
        assert_eq!(v.get("frame?scene=vortex").status, 200, "after {q}");
    }
}

/// A request written by hand: a client would tidy these paths before sending them.
fn raw_get(url: &str, path: &str) -> String {
    let addr = url.trim_start_matches("http://").trim_end_matches('/');
    let mut s = TcpStream::connect(addr).unwrap();
    write!(
        s,
        "GET {path} HTTP/1.1\r\nHost: {addr}\r\nConnection: close\r\n\r\n"
    )
    .unwrap();
    let mut out = String::new();
    let _ = s.read_to_string(&mut out);
    out
}

#[test]
fn no_file_outside_the_scenes_is_ever_served() {
    let v = Viewer::start(&repo().join("golden/scenes/vortex.toml"), &[]);
    let secret = std::fs::read_to_string(repo().join("Cargo.toml")).unwrap();
    let marker = secret.lines().find(|l| l.starts_with("name")).unwrap();
    for path in [
        "/../../../../etc/passwd",
        "/%2e%2e/%2e%2e/%2e%2e/etc/passwd",
        "/view.js/../../Cargo.toml",
        "/..%2f..%2f..%2fCargo.toml",
        "/golden/scenes/vortex.toml",
        "/frame?scene=../../../Cargo.toml",
        "/frame?scene=/etc/passwd",
        "/frame?scene=vortex&set=glyphs.field=%7B%20exr%20%3D%20%22/etc/passwd%22%20%7D",
        "/frame?scene=vortex&set=points.file=%22/etc/passwd%22",
        "/view.toml?scene=../../Cargo",
    ] {
        let reply = raw_get(&v.url, path);
        let status = reply.split_whitespace().nth(1).unwrap_or("");
        assert!(
            status == "404" || status == "400",
            "{path}: status {status}"
        );
        assert!(!reply.contains("root:x:0:0"), "{path} served /etc/passwd");
        assert!(!reply.contains(marker), "{path} served Cargo.toml");
    }
}

/// The server's peak resident memory, in MB.
fn peak_mb(pid: i32) -> f64 {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap();
    let kb: f64 = status
        .lines()
        .find_map(|l| l.strip_prefix("VmHWM:"))
        .and_then(|v| v.split_whitespace().next())
        .and_then(|v| v.parse().ok())
        .unwrap();
    kb / 1024.0
}

#[test]
fn many_requests_at_once_keep_memory_bounded_and_overtaken_frames_are_dropped() {
    let v = Viewer::start(&repo().join("golden/scenes"), &[]);
    assert_eq!(v.get("frame?scene=surface-dunes").status, 200);
    let before = peak_mb(v.pid());
    // 48 large frames at once from 48 pages (no frame overtakes another): 2304 x 2304
    // each, about 64 MB of planes apiece, 3 GB if all were drawn at once.
    let statuses: Vec<u16> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..48)
            .map(|k| {
                let url = v.url.clone();
                s.spawn(move || {
                    get(&format!(
                        "{url}frame?scene=surface-dunes&w=2304&h=2304&client=tab{k}&seq=1"
                    ))
                    .status
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    let ok = statuses.iter().filter(|&&s| s == 200).count();
    let busy = statuses.iter().filter(|&&s| s == 503).count();
    assert_eq!(ok + busy, statuses.len(), "{statuses:?}");
    assert!(ok >= 2, "{statuses:?}");
    let peak = peak_mb(v.pid());
    assert!(
        peak - before < 900.0,
        "48 requests at once grew the server from {before:.0} to {peak:.0} MB"
    );
    assert_eq!(v.get("frame?scene=vortex").status, 200, "still serving");

    // One page's drag: 12 views at once, numbered; only the newest must be drawn.
    let statuses: Vec<u16> = std::thread::scope(|s| {
        let handles: Vec<_> = (1..=12)
            .map(|seq| {
                let url = v.url.clone();
                s.spawn(move || {
                    std::thread::sleep(std::time::Duration::from_millis(seq * 3));
                    get(&format!(
                        "{url}frame?scene=surface-dunes&w=2048&h=1536&client=drag&seq={seq}&eye={},-160,90",
                        seq * 10
                    ))
                    .status
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    assert_eq!(statuses[11], 200, "the newest view is drawn: {statuses:?}");
    let dropped = statuses.iter().filter(|&&s| s == 409).count();
    assert!(
        dropped >= 6,
        "overtaken views were drawn anyway: {statuses:?}"
    );
}

#[test]
fn the_server_listens_on_loopback_unless_told_and_stops_on_sigint() {
    let v = Viewer::start(&repo().join("golden/scenes/vortex.toml"), &[]);
    assert!(v.url.starts_with("http://127.0.0.1:"), "{}", v.url);
    assert_eq!(v.get("").status, 200);
    assert!(v.get("").text().contains("dunetess view"));
    assert_eq!(v.get("view.js").status, 200);
    let (status, said) = v.stop();
    assert!(status.success(), "{status}");
    assert!(said.contains("stopped"), "{said}");
    let v = Viewer::start(
        &repo().join("golden/scenes/vortex.toml"),
        &["--listen", "0.0.0.0"],
    );
    assert!(v.url.starts_with("http://0.0.0.0:"), "{}", v.url);
}

#[test]
fn bad_command_lines_are_errors_naming_the_input() {
    let dir = scratch("view-bad");
    let run = |args: &[&str]| {
        std::process::Command::new(view_support::exe())
            .arg("view")
            .args(args)
            .output()
            .unwrap()
    };
    let o = run(&[dir.join("nowhere").to_str().unwrap()]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("nowhere"));
    let o = run(&[dir.to_str().unwrap()]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("no scene files"));
    std::fs::write(dir.join("broken.toml"), "[camera]\neye = [0, 0]\n").unwrap();
    let o = run(&[dir.to_str().unwrap()]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("broken.toml") && err.contains("eye"), "{err}");
}

#[test]
fn with_gpu_frames_come_from_the_glsl_twins_and_the_check_compares_the_paths() {
    if dunetess::gpu::context_or_skip("view_http (the --gpu path)").is_none() {
        return;
    }
    let dir = scratch("view-gpu");
    let v = Viewer::start(&repo().join("golden/scenes"), &["--gpu"]);
    let info = v.get("api/scenes").json();
    assert!(
        info["gpu"].as_str().is_some_and(|r| !r.is_empty()),
        "{info}"
    );
    for name in ["vortex", "surface-dunes"] {
        let q = query(&[("scene", name), ("eye", "3,-40,30"), ("path", "gpu")]);
        let frame = v.get(&format!("frame?{q}"));
        assert_eq!(frame.status, 200, "{}", frame.text());
        let saved = dir.join(format!("{name}-view.toml"));
        std::fs::write(&saved, v.get(&format!("view.toml?{q}")).body).unwrap();
        assert!(
            render_gpu(&saved, &dir, &format!("{name}-gpu")) == frame.body,
            "{name}: the GPU frame is not `dunetess gpu` of the saved view"
        );
        let check = v.get(&format!("check?{q}")).json();
        assert!(
            check["report"]["exact"]["total"].as_u64() > Some(0),
            "{check}"
        );
        assert!(check["failures"].is_array());
        let png = check["diff_png"].as_str().unwrap();
        assert!(png.starts_with("data:image/png;base64,"));
        // The scene's own view holds the scene's bounds, FLIP's included.
        let own = v
            .get(&format!("check?{}", query(&[("scene", name)])))
            .json();
        assert_eq!(own["passed"], true, "{name}: {}", own["failures"]);
    }
    // SIGINT ends the OpenGL thread before the process exits: with the context left
    // alive there, llvmpipe's teardown crashed 2 exits in 8.
    for _ in 0..10 {
        let g = Viewer::start(&repo().join("golden/scenes/vortex.toml"), &["--gpu"]);
        assert_eq!(g.get("frame?scene=vortex&path=gpu").status, 200);
        let (status, said) = g.stop();
        assert!(
            status.success() && said.contains("stopped"),
            "{status}: {said}"
        );
    }
    // Without --gpu, the GPU path is refused with the reason.
    let plain = Viewer::start(&repo().join("golden/scenes"), &[]);
    let r = plain.get("frame?scene=vortex&path=gpu");
    assert_eq!(r.status, 400);
    assert!(r.text().contains("--gpu"), "{}", r.text());
}

/// Ctrl-C right after the address line still stops the server cleanly: its handlers
/// are in place before it says where it listens (a handler installed when the
/// shutdown task first runs left a window, on a loaded machine, in which SIGINT killed
/// the process instead).
#[test]
fn a_sigint_as_soon_as_the_address_is_printed_stops_the_server_cleanly() {
    for k in 0..20 {
        let v = Viewer::start(&repo().join("golden/scenes/vortex.toml"), &[]);
        let (status, said) = v.stop();
        assert!(status.success(), "start {k}: {status}");
        assert!(said.contains("stopped"), "start {k}: {said}");
    }
}
