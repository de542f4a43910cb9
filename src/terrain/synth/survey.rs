//! Sampling the true seabed as a multibeam echo sounder does: parallel survey lines,
//! a fan of beams across the track at every ping, and the flaws of a real survey.
//!
//! The plan of an epoch (each epoch is a survey of its own, drawn from its own stream):
//!
//! - Lines run at `line_heading`, spaced so that neighbouring swaths overlap by
//!   `swath_overlap` of the nominal swath width `2 D tan(swath_angle)`, `D` the mean
//!   water depth; the whole set of lines is shifted across by a random fraction of the
//!   spacing, so no two epochs sample the same places. The ship wanders 1 to 4 m off
//!   each line (a slow sine) and rolls by up to 0.5°.
//! - Pings are `Δ = sqrt(A / ((1 - overlap) N))` apart along the track (`A` the extent's
//!   area, `N` the points asked for), and each has `B = 2 D tan(swath_angle) / Δ` beams,
//!   so that the mean spacing is about `Δ` both ways. Beams are equiangular: the
//!   footprints are dense at nadir and up to `1 / cos²(swath_angle)` times sparser at the
//!   swath's edges, and the swath narrows over shallow crests. A beam lands where its
//!   ray meets the seabed (two fixed-point steps from the nadir depth), at the true
//!   height there.
//! - Flaws: whole missing lines and missing stretches of lines (`gaps`), circular holes,
//!   beams dropped at random (1 % at nadir, up to 9 % at the edges), vertical Gaussian
//!   noise of `noise_sigma · (D_beam / 50 m) · (1 + 1.5 (θ / swath_angle)²)` (θ the beam
//!   angle: the outer beams are 2.5 times noisier), and spikes: a `spike_fraction` of
//!   the points moved by 1 to 10 m, 70 % of them upwards (fish, bubbles), the rest down
//!   (multipath).
//!
//! Points come out line by line, ping by ping, beam by beam from port to starboard, as a
//! survey file holds them. Lines are sampled in parallel, each from its own seeded
//! stream, and joined in order, so the points are the same for any thread count.

use rand::RngExt;
use rayon::prelude::*;
use serde::Serialize;

use super::{Purpose, SynthSpec, Truth, rng_for};

/// A circular hole in an epoch's coverage.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Hole {
    /// Local coordinates, metres.
    pub centre: [f64; 2],
    /// Metres.
    pub radius: f64,
}

/// One survey line of an epoch's plan.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Line {
    /// Offset across the heading from the local origin, metres.
    pub across: f64,
    /// The ship's wander off the line: amplitude m, wavelength m, phase rad.
    pub wander: [f64; 3],
    /// The roll: amplitude rad, wavelength m, phase rad.
    pub roll: [f64; 3],
    /// Left out entirely.
    pub missing: bool,
    /// A stretch left out: along-track distances from the local origin, metres.
    pub gap: Option<[f64; 2]>,
}

/// How an epoch was surveyed.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Plan {
    /// Heading of the lines, degrees counter-clockwise from +x.
    pub heading: f64,
    /// Distance between neighbouring lines, metres.
    pub line_spacing: f64,
    /// Distance between pings along a line, metres.
    pub ping_spacing: f64,
    /// Beams per ping.
    pub beams: usize,
    /// The lines, in survey order.
    pub lines: Vec<Line>,
    /// Holes without returns.
    pub holes: Vec<Hole>,
}

/// The points of one epoch in the local frame, with what the survey does not know.
#[derive(Clone, Debug, PartialEq)]
pub struct Sampled {
    /// Local coordinates (metres from the spec's origin); z is the measured height.
    pub points: Vec<[f64; 3]>,
    /// Whether each point is a spike.
    pub spike: Vec<bool>,
    /// The noise standard deviation each point was drawn with, metres.
    pub sigma: Vec<f32>,
    /// The line each point was measured from (its index in the plan).
    pub line: Vec<u16>,
}

/// Beams lost at nadir and, added, at the swath's edge.
const DROP_NADIR: f64 = 0.01;
const DROP_EDGE: f64 = 0.08;
/// Share of spikes that point upwards.
const SPIKES_UP: f64 = 0.7;
/// The depth at which `noise_sigma` holds at nadir, metres.
const NOISE_DEPTH: f64 = 50.0;

/// The along-track and across-track unit vectors of a heading in degrees.
fn axes(heading: f64) -> ([f64; 2], [f64; 2]) {
    let h = heading.to_radians();
    let (s, c) = (libm::sin(h), libm::cos(h));
    ([c, s], [-s, c])
}

/// The range of `t` for which `p + t d` lies in `[0, w] x [0, h]` (slab clipping), or
/// `None`.
fn clip(p: [f64; 2], d: [f64; 2], extent: [f64; 2]) -> Option<[f64; 2]> {
    let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
    for k in 0..2 {
        if d[k].abs() < 1e-12 {
            if p[k] < 0.0 || p[k] > extent[k] {
                return None;
            }
        } else {
            let (a, b) = ((0.0 - p[k]) / d[k], (extent[k] - p[k]) / d[k]);
            lo = lo.max(a.min(b));
            hi = hi.min(a.max(b));
        }
    }
    (lo <= hi).then_some([lo, hi])
}

/// The nominal depth (positive, metres) that sets the swath width.
fn mean_depth(truth: &Truth) -> f64 {
    -truth.floor.mean
}

/// The survey plan of `epoch`.
#[must_use]
pub fn plan(spec: &SynthSpec, truth: &Truth, epoch: usize) -> Plan {
    let mut rng = rng_for(spec.seed, Purpose::Plan, epoch, 0);
    let [w, h] = spec.extent;
    let (along, across) = axes(spec.line_heading);
    let half = mean_depth(truth) * libm::tan(spec.swath_angle.to_radians());
    let spacing = 2.0 * half * (1.0 - spec.swath_overlap);
    let corners = [[0.0, 0.0], [w, 0.0], [0.0, h], [w, h]];
    let cs = corners.map(|p| p[0] * across[0] + p[1] * across[1]);
    let (cmin, cmax) = (
        cs.iter().copied().fold(f64::INFINITY, f64::min),
        cs.iter().copied().fold(f64::NEG_INFINITY, f64::max),
    );
    let shift = rng.random_range(0.0..spacing);
    let mut lines = Vec::new();
    let mut c = cmin - half + shift;
    while c - half < cmax {
        lines.push(Line {
            across: c,
            wander: [
                rng.random_range(1.0..=4.0),
                rng.random_range(300.0..=800.0),
                rng.random_range(0.0..std::f64::consts::TAU),
            ],
            roll: [
                rng.random_range(0.0..=0.5f64).to_radians(),
                rng.random_range(100.0..=300.0),
                rng.random_range(0.0..std::f64::consts::TAU),
            ],
            missing: false,
            gap: None,
        });
        c += spacing;
    }
    // Gaps go on interior lines whose track crosses the extent, so each one shows.
    let mut candidates: Vec<usize> = (1..lines.len().saturating_sub(1))
        .filter(|&i| track(&lines[i], along, across, spec.extent).is_some())
        .collect();
    for _ in 0..spec.gaps.missing_lines {
        if candidates.is_empty() {
            break;
        }
        let i = candidates.remove(rng.random_range(0..candidates.len()));
        lines[i].missing = true;
    }
    for _ in 0..spec.gaps.partial_lines {
        if candidates.is_empty() {
            break;
        }
        let i = candidates.remove(rng.random_range(0..candidates.len()));
        if let Some([a0, a1]) = track(&lines[i], along, across, spec.extent) {
            let len = rng.random_range(0.15..=0.30) * (a1 - a0);
            let start = rng.random_range(a0..=a1 - len);
            lines[i].gap = Some([start, start + len]);
        }
    }
    let [r0, r1] = spec.gaps.hole_radius;
    let holes = (0..spec.gaps.holes)
        .map(|_| Hole {
            centre: [rng.random_range(0.0..=w), rng.random_range(0.0..=h)],
            radius: rng.random_range(r0..=r1),
        })
        .collect();
    let area = w * h;
    let ping = libm::sqrt(area / ((1.0 - spec.swath_overlap) * spec.points as f64));
    let beams = ((2.0 * half / ping).round() as usize).clamp(8, 4096);
    Plan {
        heading: spec.line_heading,
        line_spacing: spacing,
        ping_spacing: ping,
        beams,
        lines,
        holes,
    }
}

/// The along-track range in which a line's nominal track is inside the extent.
fn track(line: &Line, along: [f64; 2], across: [f64; 2], extent: [f64; 2]) -> Option<[f64; 2]> {
    let p = [line.across * across[0], line.across * across[1]];
    clip(p, along, extent)
}

/// Samples `epoch` of `truth` by `plan`.
#[must_use]
pub fn sample(spec: &SynthSpec, truth: &Truth, plan: &Plan, epoch: usize) -> Sampled {
    let parts: Vec<Sampled> = plan
        .lines
        .par_iter()
        .enumerate()
        .map(|(i, line)| sample_line(spec, truth, plan, epoch, i, line))
        .collect();
    // Sized once: growing by doubling would hold up to twice the points at the end.
    let n: usize = parts.iter().map(|p| p.points.len()).sum();
    let mut all = Sampled {
        points: Vec::with_capacity(n),
        spike: Vec::with_capacity(n),
        sigma: Vec::with_capacity(n),
        line: Vec::with_capacity(n),
    };
    for p in parts {
        all.points.extend(p.points);
        all.spike.extend(p.spike);
        all.sigma.extend(p.sigma);
        all.line.extend(p.line);
    }
    all
}

fn sample_line(
    spec: &SynthSpec,
    truth: &Truth,
    plan: &Plan,
    epoch: usize,
    index: usize,
    line: &Line,
) -> Sampled {
    let mut out = Sampled {
        points: Vec::new(),
        spike: Vec::new(),
        sigma: Vec::new(),
        line: Vec::new(),
    };
    if line.missing {
        return out;
    }
    let mut rng = rng_for(spec.seed, Purpose::Line, epoch, index);
    let extent = spec.extent;
    let (along, across) = axes(plan.heading);
    let max_angle = spec.swath_angle.to_radians();
    // The widest a swath can be: over the deepest seabed the spec allows, with margin.
    let reach = 1.5 * (-spec.depth[0] + 5.0) * libm::tan(max_angle) + 10.0;
    let start = [line.across * across[0], line.across * across[1]];
    let Some([a0, a1]) = clip_band(start, along, across, reach, extent) else {
        return out;
    };
    let delta = plan.ping_spacing;
    let pings = ((a1 - a0) / delta).ceil() as usize;
    let tau = std::f64::consts::TAU;
    let step = 2.0 * max_angle / plan.beams as f64;
    for j in 0..pings {
        let a = a0 + (j as f64 + 0.5 + rng.random_range(-0.1..=0.1)) * delta;
        if let Some([g0, g1]) = line.gap
            && (g0..=g1).contains(&a)
        {
            continue;
        }
        let [wa, wl, wp] = line.wander;
        let off = line.across + wa * libm::sin(tau * a / wl + wp);
        let nadir = [
            a * along[0] + off * across[0],
            a * along[1] + off * across[1],
        ];
        let [ra, rl, rp] = line.roll;
        let roll = ra * libm::sin(tau * a / rl + rp);
        let depth0 = -truth.height(epoch, nadir[0], nadir[1]);
        for k in 0..plan.beams {
            let theta = -max_angle + (k as f64 + 0.5) * step;
            let tan = libm::tan(theta + roll);
            let at = |t: f64| [nadir[0] + t * across[0], nadir[1] + t * across[1]];
            let mut p = at(depth0 * tan);
            let depth1 = -truth.height(epoch, p[0], p[1]);
            p = at(depth1 * tan);
            // Draws happen for every beam in the same order, so the stream of a line does
            // not depend on which beams fall outside.
            let u: f64 = rng.random();
            let n = standard_normal(&mut rng);
            let spike_draw: f64 = rng.random();
            let spike_size = rng.random_range(1.0..=10.0);
            let spike_up = rng.random_bool(SPIKES_UP);
            let inside = (0.0..=extent[0]).contains(&p[0]) && (0.0..=extent[1]).contains(&p[1]);
            let edge = (theta / max_angle).abs();
            if !inside
                || u < DROP_NADIR + DROP_EDGE * edge.powi(4)
                || plan.holes.iter().any(|hole| {
                    let (dx, dy) = (p[0] - hole.centre[0], p[1] - hole.centre[1]);
                    dx * dx + dy * dy < hole.radius * hole.radius
                })
            {
                continue;
            }
            let z_true = truth.height(epoch, p[0], p[1]);
            let sigma = spec.noise_sigma * (-z_true / NOISE_DEPTH) * (1.0 + 1.5 * edge * edge);
            let mut z = z_true + sigma * n;
            let spike = spike_draw < spec.spike_fraction;
            if spike {
                z += if spike_up { spike_size } else { -spike_size };
            }
            out.points.push([p[0], p[1], z]);
            out.spike.push(spike);
            out.sigma.push(sigma as f32);
            out.line.push(index as u16);
        }
    }
    out
}

/// The along-track range in which a swath of half-width `reach` around the line through
/// `p` along `d` can touch the extent: the union of the clips of its two edges and its
/// centre line, which covers the band since the extent is convex.
fn clip_band(
    p: [f64; 2],
    d: [f64; 2],
    n: [f64; 2],
    reach: f64,
    extent: [f64; 2],
) -> Option<[f64; 2]> {
    let mut range: Option<[f64; 2]> = None;
    // A band across a rectangle is clipped where its edges or the rectangle's corners
    // are; the corners' along-track positions cover the cases the edges miss.
    let corners = [[0.0, 0.0], [extent[0], 0.0], [0.0, extent[1]], extent];
    for c in corners {
        let (dx, dy) = (c[0] - p[0], c[1] - p[1]);
        if (dx * n[0] + dy * n[1]).abs() <= reach {
            let a = dx * d[0] + dy * d[1];
            range = Some(range.map_or([a, a], |[lo, hi]| [lo.min(a), hi.max(a)]));
        }
    }
    for off in [-reach, 0.0, reach] {
        let q = [p[0] + off * n[0], p[1] + off * n[1]];
        if let Some([lo, hi]) = clip(q, d, extent) {
            range = Some(range.map_or([lo, hi], |[a, b]| [a.min(lo), b.max(hi)]));
        }
    }
    range
}

/// A standard normal draw by the Box-Muller transform, with `libm`'s logarithm and
/// cosine so that the noise is the same bits on every machine (the determinism contract;
/// a sampler through the platform's `exp`/`ln` would not promise that).
fn standard_normal(rng: &mut impl rand::Rng) -> f64 {
    // `1 - u` is in (0, 1], so the logarithm is finite.
    let u1: f64 = 1.0 - rng.random::<f64>();
    let u2: f64 = rng.random();
    libm::sqrt(-2.0 * libm::log(u1)) * libm::cos(std::f64::consts::TAU * u2)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clipping_a_line_to_the_extent() {
        assert_eq!(
            clip([-1.0, 5.0], [1.0, 0.0], [10.0, 10.0]),
            Some([1.0, 11.0])
        );
        assert_eq!(clip([0.0, 11.0], [1.0, 0.0], [10.0, 10.0]), None);
        let band = clip_band([0.0, 12.0], [1.0, 0.0], [0.0, 1.0], 3.0, [10.0, 10.0]);
        assert_eq!(band, Some([0.0, 10.0]));
        assert_eq!(
            clip_band([0.0, 14.0], [1.0, 0.0], [0.0, 1.0], 3.0, [10.0, 10.0]),
            None
        );
    }

    #[test]
    fn plan_covers_the_extent_with_overlap() {
        let spec = SynthSpec::default();
        let truth = Truth::new(&spec);
        let p = plan(&spec, &truth, 0);
        assert!(p.lines.len() >= 5, "{}", p.lines.len());
        assert!(p.beams >= 32, "{}", p.beams);
        assert_eq!(p.lines.iter().filter(|l| l.gap.is_some()).count(), 1);
        assert_eq!(p.holes.len(), 2);
        assert_ne!(p, plan(&spec, &truth, 1));
    }
}
