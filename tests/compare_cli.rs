//! `dunetess compare` as the integrator wires it: options parse, tolerances decide the
//! exit status, and the requested images are written.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;
use dunetess::cli::compare::{CompareArgs, CompareCliError, run};
use dunetess::compare::{Rgba8Image, read_png, write_png};

#[derive(Parser)]
struct Wrapper {
    #[command(flatten)]
    args: CompareArgs,
}

fn args(list: &[&str]) -> CompareArgs {
    Wrapper::try_parse_from(std::iter::once("compare").chain(list.iter().copied()))
        .unwrap()
        .args
}

fn dir(test: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join("compare_cli")
        .join(test);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Two 40x30 PNGs in the test's own folder, equal but for one pixel whose red channel
/// differs by 3 and that no neighbour matches either.
fn pair(test: &str) -> (String, String) {
    let d = dir(test);
    let a = Rgba8Image::from_fn(40, 30, |x, y| [(x * 6) as u8, (y * 8) as u8, 90, 255]);
    let b = Rgba8Image::from_fn(40, 30, |x, y| {
        let v = if x == 20 && y == 15 { 3 } else { 0 };
        [(x * 6) as u8 + v, (y * 8) as u8, 90, 255]
    });
    let (pa, pb) = (d.join("a.png"), d.join("b.png"));
    write_png(&pa, &a).unwrap();
    write_png(&pb, &b).unwrap();
    (pa.display().to_string(), pb.display().to_string())
}

#[test]
fn compare_cli_exit_status_follows_tolerances() {
    let (a, b) = pair("exit_status");
    assert_eq!(run(args(&[&a, &b])).unwrap(), ExitCode::SUCCESS);
    assert_eq!(
        run(args(&[&a, &b, "--max-diff", "3"])).unwrap(),
        ExitCode::SUCCESS
    );
    assert_eq!(
        run(args(&[&a, &b, "--max-diff", "2"])).unwrap(),
        ExitCode::from(1)
    );
    assert_eq!(
        run(args(&[&a, &b, "--exact-min", "1"])).unwrap(),
        ExitCode::from(1)
    );
    assert_eq!(
        run(args(&[&a, &b, "--threshold", "2", "--tolerant-max", "0"])).unwrap(),
        ExitCode::from(1)
    );
    assert_eq!(
        run(args(&[&a, &b, "--flip-max", "0.5"])).unwrap(),
        ExitCode::SUCCESS
    );
}

#[test]
fn compare_cli_writes_diff_and_flip_map() {
    let (a, b) = pair("images");
    let (diff, flip) = (dir("images").join("d.png"), dir("images").join("f.png"));
    let list = [
        &a,
        &b,
        "--diff",
        diff.to_str().unwrap(),
        "--flip-map",
        flip.to_str().unwrap(),
    ];
    assert_eq!(run(args(&list)).unwrap(), ExitCode::SUCCESS);
    assert_eq!(
        read_png(&diff).unwrap().pixel(20, 15),
        Some([255, 0, 0, 255])
    );
    assert_eq!(read_png(&flip).unwrap().width(), 40);
}

#[test]
fn compare_cli_rejects_bad_options_and_missing_files() {
    let (a, _) = pair("bad_options");
    assert!(matches!(
        run(args(&[&a, &a, "--exact-min", "1.5"])),
        Err(CompareCliError::ExactMin(v)) if v == 1.5
    ));
    assert!(matches!(
        run(args(&[&a, &a, "--flip", "--ppd", "0"])),
        Err(CompareCliError::PixelsPerDegree(v)) if v == 0.0
    ));
    let err = run(args(&[&a, "no/such.png"])).unwrap_err().to_string();
    assert!(err.contains("no/such.png"), "{err}");
    assert!(Wrapper::try_parse_from(["compare", &a, &a, "--threshold", "300"]).is_err());
}
