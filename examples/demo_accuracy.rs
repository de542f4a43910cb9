//! The demo's displacement against its truth, for options the demo does not use: the
//! measurements of docs/workflow.md ("The demo" and "The earlier demo scene").
//!
//! `cargo run --release --example demo_accuracy -- DIR [key=value ...]` correlates the
//! DEMs `DIR/dem-K.tif` of a `dunetess demo` run (its `pipeline/` folder) again for
//! each interval the demo reports, and prints the share of the truth nodes kept valid
//! and of those more than one DEM cell (2 m) off; the share giving at least the
//! component across the crests (valid or along-crest unresolved) with that component's
//! RMS error and share a cell off; and where the other truth nodes go, by reason. With
//! no keys it reproduces the report's figures. Keys:
//! - `window`, `search`, `levels`, `p1`, `p2`, `ambiguity`: the correlation's options;
//! - `spread=P`: the precision split at P pixels of standard deviation (`max_spread`);
//! - `min_valid=S`: the least share of a window that must be data (`min_valid`);
//! - `truth=window`: each large train's migration weighted by the plane-removed energy
//!   of its own change over the node's window (what the window can see), instead of
//!   by its squared amplitude at the node;
//! - `share=S` (with `truth=window`): count only nodes whose window change is at least
//!   the share S one train's;
//! - `seabed=true`: the synth's true seabed on the DEMs' cells and nodata mask instead
//!   of the DEMs, with `noise=SIGMA` metres of white noise per cell and epoch.

use dunetess::correlate::{CorrelateOptions, Reason, correlate};
use dunetess::field::Dem;
use dunetess::terrain::synth::{SynthSpec, TrainKind, Truth, displacement_field};

/// Options of one run.
struct Args {
    dir: String,
    opts: CorrelateOptions,
    window_truth: bool,
    share: Option<f64>,
    seabed: bool,
    noise: f64,
}

fn parse() -> Result<Args, String> {
    let mut it = std::env::args().skip(1);
    let dir = it
        .next()
        .ok_or("usage: demo_accuracy DIR [key=value ...]")?;
    let mut a = Args {
        dir,
        opts: dunetess::workflow::stages::default_correlate(),
        window_truth: false,
        share: None,
        seabed: false,
        noise: 0.0,
    };
    for kv in it {
        let (k, v) = kv
            .split_once('=')
            .ok_or(format!("{kv}: expected key=value"))?;
        let f = || v.parse::<f64>().map_err(|e| format!("{k}: {e}"));
        let n = || v.parse::<usize>().map_err(|e| format!("{k}: {e}"));
        match k {
            "window" => a.opts.window = n()?,
            "search" => a.opts.search = n()?,
            "levels" => a.opts.levels = n()?,
            "p1" => a.opts.p1 = f()? as f32,
            "p2" => a.opts.p2 = f()? as f32,
            "ambiguity" => a.opts.ambiguity = f()?,
            "spread" => a.opts.max_spread = Some(f()?),
            "min_valid" => a.opts.min_valid = f()?,
            "truth" => a.window_truth = v == "window",
            "share" => a.share = Some(f()?),
            "seabed" => a.seabed = v == "true",
            "noise" => a.noise = f()?,
            _ => return Err(format!("unknown key {k}")),
        }
    }
    Ok(a)
}

/// Roughly Gaussian noise of standard deviation `sigma`, a hash of the cell and epoch.
fn noise(sigma: f64, epoch: usize, c: usize, r: usize) -> f64 {
    let mut h = (c as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ (r as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F)
        ^ (epoch as u64 + 1).wrapping_mul(0x1656_67B1_9E37_79F9);
    let mut sum = 0.0;
    for _ in 0..12 {
        h ^= h >> 33;
        h = h.wrapping_mul(0xFF51_AFD7_ED55_8CCD);
        h ^= h >> 29;
        sum += (h >> 11) as f64 / (1u64 << 53) as f64;
    }
    sigma * (sum - 6.0)
}

/// The true seabed of `epoch` on `dem`'s cells where `dem` has data.
fn true_seabed(dem: &Dem, truth: &Truth, spec: &SynthSpec, epoch: usize, sigma: f64) -> Dem {
    let g = dem.geo();
    let [ox, oy] = spec.origin;
    let mut v = Vec::with_capacity(dem.width() * dem.height());
    for r in 0..dem.height() {
        for c in 0..dem.width() {
            let x = g.left + (c as f64 + 0.5) * g.cell_width - ox;
            let y = g.top - (r as f64 + 0.5) * g.cell_height - oy;
            let z = truth.height(epoch, x, y) + noise(sigma, epoch, c, r);
            let data = dem.value(c, r).is_some_and(|z| !z.is_nan());
            v.push(if data { z as f32 } else { f32::NAN });
        }
    }
    Dem::new(dem.width(), dem.height(), v, g, dem.crs().map(String::from)).expect("same grid")
}

/// The migration of what a `side`-cell window at `(x, y)` sees change from epoch `k` to
/// `l` (each train weighted by the plane-removed energy of its own change there), and
/// the largest share of that energy one train has.
fn window_truth(
    singles: &[Truth],
    k: usize,
    l: usize,
    x: f64,
    y: f64,
    side: usize,
    cell: f64,
) -> ([f64; 2], f64) {
    let hw = (side / 2) as i32;
    let n = (side * side) as f64;
    let su2: f64 = (-hw..=hw).map(|t| f64::from(t * t)).sum::<f64>() * side as f64;
    let (mut sw, mut sx, mut sy, mut most) = (0.0, 0.0, 0.0, 0.0f64);
    for t in singles {
        let mut change = Vec::with_capacity(side * side);
        let (mut s0, mut su, mut sv) = (0.0, 0.0, 0.0);
        for j in -hw..=hw {
            for i in -hw..=hw {
                let (px, py) = (x + cell * f64::from(i), y + cell * f64::from(j));
                let d = t.height(l, px, py) - t.height(k, px, py);
                s0 += d;
                su += d * f64::from(i);
                sv += d * f64::from(j);
                change.push((i, j, d));
            }
        }
        let (c0, cu, cv) = (s0 / n, su / su2, sv / su2);
        let e: f64 = change
            .iter()
            .map(|&(i, j, d)| {
                let r = d - c0 - cu * f64::from(i) - cv * f64::from(j);
                r * r
            })
            .sum();
        let m = t.trains[0].migration;
        let steps = (l - k) as f64;
        sw += e;
        sx += e * m[0] * steps;
        sy += e * m[1] * steps;
        most = most.max(e);
    }
    if sw > 0.0 {
        ([sx / sw, sy / sw], most / sw)
    } else {
        ([f64::NAN; 2], 0.0)
    }
}

fn main() -> Result<(), String> {
    let args = parse()?;
    let spec: SynthSpec =
        serde_json::from_str(dunetess::workflow::demo::SPEC).map_err(|e| e.to_string())?;
    let truth = Truth::new(&spec);
    let singles: Vec<Truth> = truth
        .trains
        .iter()
        .filter(|t| t.kind == TrainKind::Large)
        .map(|t| Truth {
            trains: vec![t.clone()],
            ..truth.clone()
        })
        .collect();
    let read = |k: usize| {
        let path = format!("{}/dem-{k}.tif", args.dir);
        Dem::read(&path).map_err(|e| format!("{path}: {e}"))
    };
    for (k, l) in [(1usize, 2usize), (2, 3), (1, 3)] {
        let (mut a, mut b) = (read(k)?, read(l)?);
        if args.seabed {
            a = true_seabed(&a, &truth, &spec, k - 1, args.noise);
            b = true_seabed(&b, &truth, &spec, l - 1, args.noise);
        }
        let d = correlate(&a, &b, &args.opts, |_| {}).map_err(|e| e.to_string())?;
        let tf =
            displacement_field(&truth, k - 1, l - 1, spec.truth_cell).map_err(|e| e.to_string())?;
        let [ox, oy] = spec.origin;
        let (mut nodes, mut valid, mut off) = (0usize, 0usize, 0usize);
        let mut sq = 0.0;
        let (mut across, mut across_off, mut across_sq) = (0usize, 0usize, 0.0);
        let mut reasons = std::collections::BTreeMap::new();
        for j in 0..d.height {
            for i in 0..d.width {
                let x = d.origin[0] + i as f64 * d.node_step_m[0] - ox;
                let y = d.origin[1] - j as f64 * d.node_step_m[1] - oy;
                let mut t = [
                    f64::from(tf.sample(tf.dx(), x as f32, y as f32)),
                    f64::from(tf.sample(tf.dy(), x as f32, y as f32)),
                ];
                if !(t[0].is_finite() && t[1].is_finite()) {
                    continue;
                }
                if args.window_truth {
                    let (w, most) =
                        window_truth(&singles, k - 1, l - 1, x, y, args.opts.window, d.pixel_m[0]);
                    if args.share.is_some_and(|s| most < s) {
                        continue;
                    }
                    t = w;
                }
                nodes += 1;
                let n = j * d.width + i;
                *reasons.entry(d.reason(i, j).name()).or_insert(0usize) += 1;
                if matches!(d.reason(i, j), Reason::Valid | Reason::AlongCrest) {
                    // The truth seen along the node's normal.
                    let a = f64::from(d.normal_angle[n]).to_radians();
                    let e = f64::from(d.normal[n]) - (t[0] * a.cos() + t[1] * a.sin());
                    across += 1;
                    across_sq += e * e;
                    across_off += usize::from(e.abs() > d.pixel_m[0]);
                }
                if d.reason(i, j) != Reason::Valid {
                    continue;
                }
                let (de, dn) = (f64::from(d.east[n]) - t[0], f64::from(d.north[n]) - t[1]);
                valid += 1;
                sq += de * de + dn * dn;
                off += usize::from(de.hypot(dn) > d.pixel_m[0]);
            }
        }
        let v = valid.max(1) as f64;
        println!(
            "{k} to {l}: {nodes} truth nodes, {valid} valid ({:.1}%), RMS {:.3} m, {:.1}% more than 1 px off",
            100.0 * valid as f64 / nodes.max(1) as f64,
            (sq / v).sqrt(),
            100.0 * off as f64 / v
        );
        let c = across.max(1) as f64;
        println!(
            "  across the crests: {across} ({:.1}%), RMS {:.3} px, {:.1}% more than 1 px off; by reason {reasons:?}",
            100.0 * across as f64 / nodes.max(1) as f64,
            (across_sq / c).sqrt() / d.pixel_m[0],
            100.0 * across_off as f64 / c
        );
    }
    Ok(())
}
