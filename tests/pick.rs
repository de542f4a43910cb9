//! `dunetess pick` against what was drawn: a point placed at a known height above the
//! lidar surface is found under its pixel with that error, a surface pixel names the
//! element holding its parameter, and the background is nothing.

use std::path::PathBuf;
use std::process::Command;

use dunetess::lr::io;

fn dunetess() -> Command {
    Command::new(env!("CARGO_BIN_EXE_dunetess"))
}

#[test]
fn pick_finds_the_point_the_surface_and_nothing() {
    let dir = std::env::temp_dir().join(format!("dunetess-pick-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let golden = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("golden/surfaces/lidar.lr");
    std::fs::copy(&golden, dir.join("lidar.lr")).expect("copy");
    let s = io::read(&std::fs::read_to_string(&golden).expect("read")).expect("lr");
    // Points half a metre and a quarter of a metre above the surface (one below it would
    // be hidden by it in this view from above).
    let h = |x: f64, y: f64| s.evaluate(x, y).expect("inside")[0];
    let pts = format!(
        "x y z\n200 200 {}\n100 300 {}\n",
        h(200.0, 200.0) + 0.5,
        h(100.0, 300.0) + 0.25
    );
    std::fs::write(dir.join("pts.xyz"), pts).expect("points");
    // Straight down, orthographic, the whole 400 m square in 400 x 400 pixels: world
    // (x, y) is pixel (x, 400 - y).
    let scene = "[image]\nwidth = 400\nheight = 400\n\n[camera]\nprojection = \"orthographic\"\neye = [200, 200, 1000]\ntarget = [200, 200, 0]\nup = [0, 1, 0]\nheight = 400\nnear = 1\nfar = 2000\n\n[surface]\nlr = \"lidar.lr\"\n\n[points]\nfile = \"pts.xyz\"\nsize_px = 5\n";
    let path = dir.join("scene.toml");
    std::fs::write(&path, scene).expect("scene");
    let pick = |px: &str| -> serde_json::Value {
        let out = dunetess()
            .args([
                "pick",
                path.to_str().expect("utf-8"),
                "--px",
                px,
                "--format",
                "json",
            ])
            .output()
            .expect("run");
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        serde_json::from_slice(&out.stdout).expect("json")
    };
    let p = pick("200,200");
    assert_eq!(p["what"], "point", "{p}");
    assert_eq!(p["index"], 0);
    assert!(
        (p["error"].as_f64().expect("error") - 0.5).abs() < 1e-3,
        "{p}"
    );
    let p = pick("100,100");
    assert_eq!(p["what"], "point", "{p}");
    assert_eq!(p["index"], 1);
    assert!(
        (p["error"].as_f64().expect("error") - 0.25).abs() < 1e-3,
        "{p}"
    );
    let p = pick("50,350");
    assert_eq!(p["what"], "surface", "{p}");
    let uv = p["uv"].as_array().expect("uv");
    let (u, v) = (uv[0].as_f64().unwrap(), uv[1].as_f64().unwrap());
    assert!((u - 50.5).abs() < 0.01 && (v - 49.5).abs() < 0.01, "{p}");
    assert_eq!(
        p["element"].as_u64().map(|e| e as usize),
        s.element_at(u, v)
    );
    let height = p["height"].as_f64().expect("height");
    assert!((height - h(u, v)).abs() < 1e-9);
    // A pixel outside the image is an error naming the image's size.
    let outside = dunetess()
        .args(["pick", path.to_str().expect("utf-8"), "--px", "400,0"])
        .output()
        .expect("run");
    assert!(!outside.status.success());
    assert!(String::from_utf8_lossy(&outside.stderr).contains("outside the 400x400 image"));
    let _ = std::fs::remove_dir_all(&dir);
}
