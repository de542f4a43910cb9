//! The synthetic seabed: a tilted regional floor with trains of asymmetric dunes on it,
//! each train moving by its own vector between epochs. [`Truth`] answers the two
//! questions the later steps are checked against: the true height at any point of any
//! epoch, and the true displacement between two epochs.
//!
//! The model, in the local frame (metres from [`super::SynthSpec::origin`]):
//!
//! - **Floor**: `depth` at one corner to the other end of the range at the opposite
//!   corner along a random direction, plus a 1 m undulation of kilometres' wavelength.
//!   It never moves.
//! - **A train** has a crest-normal direction `k`, a wavelength `λ` and a trough-to-crest
//!   height `h`. Its phase at a point `p` is `u = (p·k)/λ + φ0 - c(p·k⊥)/λ + defects`:
//!   `c` is a sum of two sines along the crest (the crests curve), and each defect is a
//!   phase dislocation `±atan2(.)/2π` that starts a new crest (the crests fork). The
//!   profile of `frac(u)` rises over the stoss fraction `s` of the wavelength (a gentle
//!   half-cosine) and falls over the rest (a steep one), so the lee face, looking along
//!   `+k`, is the steep one; it is C1 with flat crests and troughs. Near a defect the
//!   height fades to zero (over 0.4 λ), where the phase is undefined.
//! - **Heights and wavelengths**: large trains draw λ log-uniformly in the spec's
//!   `large_wavelength` (250 m to 1 km by default),
//!   small trains in 100 to 200 m; `h = 0.0677 λ^0.8098` (the empirical height of marine
//!   dunes) times a random factor, clamped to 2 to 30 m.
//! - **Dune fields and flat patches**: each large train lives in an elliptical field
//!   (with a wavy rim) outside which its amplitude fades to zero; the fields are drawn
//!   again (a bounded number of times) until at least 8 % of the extent has no large dune
//!   and each train dominates somewhere. A small train rides on one large train (its
//!   host) and takes the host's field as its own.
//! - **Migration**: a train at epoch `e` is its epoch-0 self translated by `t_e·m` (field,
//!   crests, forks and all), `m` its migration vector: large trains draw |m| from the
//!   lower 60 % of the spec's migration range, small trains from the upper 60 %, and the
//!   direction is `k` turned by up to the spec's `obliquity` (35° by default) either
//!   way, so part of the motion runs along the crests. A small train's field moves with its host.
//!
//! **The true displacement** between epochs `a` and `b` at `p` is what a correlation of
//! the two DEMs measures where it works: the motion of the large dunes there. With
//! `A_t(p)` the local amplitude of large train `t` (its height times its field and fade
//! at `p`, taken at the mid epoch `(a+b)/2`), it is `Σ A_t² (b-a) m_t / Σ A_t²`: the
//! migration of the dominant train, blended by energy where fields overlap. Small dunes
//! are left out: they are a few metres on tens and a correlation window spans many of
//! them. Where `Σ A_t` is under 1 m (flat seabed, nothing to correlate) it is NaN.

use std::f64::consts::{PI, TAU};

use rand::RngExt;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::{Purpose, SynthSpec, rng_for};

/// Where the summed large-dune amplitude is below this (metres), the displacement truth
/// is NaN.
pub const MIN_AMPLITUDE: f64 = 1.0;

/// The share of the extent that must be free of large dunes.
const MIN_FLAT_SHARE: f64 = 0.08;

/// Tries at drawing the dune fields before settling for the last draw.
const FIELD_TRIES: usize = 64;

/// A phase dislocation: a crest that forks at `at`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Defect {
    /// Local coordinates at epoch 0, metres.
    pub at: [f64; 2],
    /// +1 or -1: which side gains a crest.
    pub charge: f64,
}

/// Where a train's dunes are: an ellipse with a wavy rim, amplitude 1 inside and a
/// smooth fade to 0 over the outer part.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DuneField {
    /// Centre at epoch 0, local metres.
    pub centre: [f64; 2],
    /// Semi-axes, metres.
    pub radii: [f64; 2],
    /// Orientation of the first axis, radians from +x.
    pub angle: f64,
    /// Amplitude and phase of the rim's three-lobed wobble (a fraction of the radius).
    pub wobble: [f64; 2],
}

impl DuneField {
    /// 1 well inside, 0 outside, smooth between (from 0.65 to 1 of the radius).
    fn weight(&self, p: [f64; 2]) -> f64 {
        let (dx, dy) = (p[0] - self.centre[0], p[1] - self.centre[1]);
        let (s, c) = (libm::sin(self.angle), libm::cos(self.angle));
        let u = (dx * c + dy * s) / self.radii[0];
        let v = (-dx * s + dy * c) / self.radii[1];
        let theta = libm::atan2(v, u);
        let rim = 1.0 + self.wobble[0] * libm::cos(3.0 * theta + self.wobble[1]);
        let r = libm::sqrt(u * u + v * v) / rim;
        1.0 - smoothstep(0.65, 1.0, r)
    }
}

/// One train of dunes; see the module docs for what each number means.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Train {
    /// `large` or `small`.
    pub kind: TrainKind,
    /// Crest-normal direction (towards the lee faces), degrees counter-clockwise from +x.
    pub direction: f64,
    /// Crest-to-crest distance, metres.
    pub wavelength: f64,
    /// Trough-to-crest height, metres.
    pub height: f64,
    /// Fraction of the wavelength taken by the gentle stoss side.
    pub stoss: f64,
    /// Phase at the extent's centre, in wavelengths.
    pub phase: f64,
    /// Crest curvature: (amplitude m, wavelength along the crest m, phase rad), twice.
    pub sinuosity: [[f64; 3]; 2],
    /// Forks of the crests (large trains only).
    pub defects: Vec<Defect>,
    /// The train's field (for a small train: its host's, which it follows).
    pub field: DuneField,
    /// For a small train, the index of its host among the trains.
    pub host: Option<usize>,
    /// Translation per year (between consecutive epochs of an undated spec), metres
    /// (x, y).
    pub migration: [f64; 2],
}

/// The two sizes of dune.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TrainKind {
    /// The spec's `large_wavelength` (250 m to 1 km by default); they set the
    /// displacement truth.
    Large,
    /// Wavelengths of 100 to 200 m, riding on a large train.
    Small,
}

/// The regional floor under the dunes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Floor {
    /// Height at the extent's centre, metres.
    pub mean: f64,
    /// Tilt: metres per metre along x and y.
    pub gradient: [f64; 2],
    /// The undulation: amplitude m, wavelength m, direction rad, phase rad.
    pub undulation: [f64; 4],
}

/// The true seabed of a synthetic survey at every epoch (see the module docs).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Truth {
    /// The extent, metres: heights are defined everywhere, but drawn for this rectangle.
    pub extent: [f64; 2],
    /// The regional floor.
    pub floor: Floor,
    /// Large trains first, then small ones.
    pub trains: Vec<Train>,
    /// Each epoch's time in years after the first ([`super::SynthSpec::epoch_times`]);
    /// an epoch past its end (or a truth read back without it) is that many years on.
    #[serde(skip)]
    pub times: Vec<f64>,
}

fn smoothstep(lo: f64, hi: f64, x: f64) -> f64 {
    let t = ((x - lo) / (hi - lo)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// The dune profile of the phase fraction `f` in [0, 1): 0 at the trough, 1 at the crest.
fn profile(f: f64, stoss: f64) -> f64 {
    if f < stoss {
        0.5 * (1.0 - libm::cos(PI * f / stoss))
    } else {
        0.5 * (1.0 + libm::cos(PI * (f - stoss) / (1.0 - stoss)))
    }
}

/// The marine dune height of a wavelength (Flemming's fit, metres).
fn typical_height(wavelength: f64) -> f64 {
    0.0677 * libm::pow(wavelength, 0.8098)
}

fn log_uniform(rng: &mut ChaCha8Rng, lo: f64, hi: f64) -> f64 {
    libm::exp(rng.random_range(libm::log(lo)..=libm::log(hi)))
}

impl Train {
    fn normal(&self) -> [f64; 2] {
        let a = self.direction.to_radians();
        [libm::cos(a), libm::sin(a)]
    }

    /// Height above the floor at `p`, with the train at epoch-0 position `q` (`p` minus
    /// its migration so far) and its field at `f` (the host's shift for a small train).
    fn height_at(&self, q: [f64; 2], f: [f64; 2], centre: [f64; 2]) -> f64 {
        let amplitude = self.height * self.field.weight(f) * self.fade(q);
        if amplitude == 0.0 {
            return 0.0;
        }
        let u = self.phase_at(q, centre);
        amplitude * profile(u - libm::floor(u), self.stoss)
    }

    /// The fade to zero around the forks, where the phase has no value.
    fn fade(&self, q: [f64; 2]) -> f64 {
        let core = 0.4 * self.wavelength;
        self.defects.iter().fold(1.0, |acc, d| {
            let (dx, dy) = (q[0] - d.at[0], q[1] - d.at[1]);
            acc * (1.0 - libm::exp(-(dx * dx + dy * dy) / (core * core)))
        })
    }

    fn phase_at(&self, q: [f64; 2], centre: [f64; 2]) -> f64 {
        let [kx, ky] = self.normal();
        let (dx, dy) = (q[0] - centre[0], q[1] - centre[1]);
        let along = dx * kx + dy * ky;
        let across = -dx * ky + dy * kx;
        let bend: f64 = self
            .sinuosity
            .iter()
            .map(|[a, l, ph]| a * libm::sin(TAU * across / l + ph))
            .sum();
        let mut u = (along - bend) / self.wavelength + self.phase;
        for d in &self.defects {
            let (ex, ey) = (q[0] - d.at[0], q[1] - d.at[1]);
            let s = ex * kx + ey * ky;
            let c = -ex * ky + ey * kx;
            u += d.charge * libm::atan2(c, s) / TAU;
        }
        u
    }
}

impl Truth {
    /// The seabed a spec describes; the same spec always gives the same seabed.
    #[must_use]
    pub fn new(spec: &SynthSpec) -> Truth {
        let mut rng = rng_for(spec.seed, Purpose::Truth, 0, 0);
        let floor = draw_floor(&mut rng, spec);
        let regional = rng.random_range(0.0..360.0);
        let mut trains = Vec::new();
        let [m0, m1] = spec.migration;
        let span = m1 - m0;
        for _ in 0..spec.large_trains {
            let [lo, hi] = spec.large_wavelength;
            let wavelength = log_uniform(&mut rng, lo, hi);
            let direction: f64 = regional + rng.random_range(-40.0..=40.0);
            trains.push(draw_train(
                &mut rng,
                TrainKind::Large,
                wavelength,
                direction,
                [m0, m0 + 0.6 * span],
                None,
                spec,
            ));
        }
        let fields = draw_fields(&mut rng, spec, &trains);
        for (t, f) in trains.iter_mut().zip(fields) {
            t.field = f;
        }
        for i in 0..spec.small_trains {
            let host = i % spec.large_trains;
            let wavelength = log_uniform(&mut rng, 100.0, 200.0);
            let direction = trains[host].direction + rng.random_range(-30.0..=30.0);
            let mut t = draw_train(
                &mut rng,
                TrainKind::Small,
                wavelength,
                direction,
                [m0 + 0.4 * span, m1],
                Some(host),
                spec,
            );
            t.field = trains[host].field.clone();
            trains.push(t);
        }
        Truth {
            extent: spec.extent,
            floor,
            trains,
            times: spec.epoch_times(),
        }
    }

    fn centre(&self) -> [f64; 2] {
        [0.5 * self.extent[0], 0.5 * self.extent[1]]
    }

    /// The regional floor's height at `(x, y)`, which does not move.
    #[must_use]
    pub fn floor_height(&self, x: f64, y: f64) -> f64 {
        let f = &self.floor;
        let c = self.centre();
        let [a, l, dir, ph] = f.undulation;
        let s = x * libm::cos(dir) + y * libm::sin(dir);
        f.mean
            + f.gradient[0] * (x - c[0])
            + f.gradient[1] * (y - c[1])
            + a * libm::sin(TAU * s / l + ph)
    }

    /// The time of `epoch` (0 the first survey) in years after the first survey.
    #[must_use]
    pub fn time_of(&self, epoch: usize) -> f64 {
        self.times.get(epoch).copied().unwrap_or(epoch as f64)
    }

    /// The true seabed height (negative, metres) at local `(x, y)` at epoch `epoch`
    /// (0 is the first survey, written as `epoch-1`). Defined for any epoch and point.
    #[must_use]
    pub fn height(&self, epoch: usize, x: f64, y: f64) -> f64 {
        self.height_at_time(self.time_of(epoch), x, y)
    }

    /// [`Truth::height`] at a time in years after the first survey (the trains move
    /// linearly).
    #[must_use]
    pub fn height_at_time(&self, time: f64, x: f64, y: f64) -> f64 {
        let centre = self.centre();
        let mut z = self.floor_height(x, y);
        for t in &self.trains {
            let q = shifted(x, y, t.migration, time);
            let f = match t.host {
                Some(h) => shifted(x, y, self.trains[h].migration, time),
                None => q,
            };
            z += t.height_at(q, f, centre);
        }
        z
    }

    /// The local amplitude (metres) of every large train at `(x, y)` at time `time`: its
    /// height times its field and the fade around its forks.
    #[must_use]
    pub fn amplitudes(&self, time: f64, x: f64, y: f64) -> Vec<f64> {
        self.trains
            .iter()
            .filter(|t| t.kind == TrainKind::Large)
            .map(|t| {
                let q = shifted(x, y, t.migration, time);
                t.height * t.field.weight(q) * t.fade(q)
            })
            .collect()
    }

    /// The true displacement `[dx, dy]` (metres) of the seabed at local `(x, y)` from
    /// epoch `a` to epoch `b`, as the module docs define it; NaN on flat seabed.
    #[must_use]
    pub fn displacement(&self, a: usize, b: usize, x: f64, y: f64) -> [f64; 2] {
        let (ta, tb) = (self.time_of(a), self.time_of(b));
        let steps = tb - ta;
        match self.weighted_migration(0.5 * (ta + tb), x, y) {
            Some((dx, dy, wsum)) => [steps * dx / wsum, steps * dy / wsum],
            None => [f64::NAN; 2],
        }
    }

    /// The large trains' migrations at `(x, y)` at `time`, each weighted by its squared
    /// local amplitude, and the sum of the weights; `None` on flat seabed.
    fn weighted_migration(&self, time: f64, x: f64, y: f64) -> Option<(f64, f64, f64)> {
        let amps = self.amplitudes(time, x, y);
        if amps.iter().sum::<f64>() < MIN_AMPLITUDE {
            return None;
        }
        let (mut wsum, mut dx, mut dy) = (0.0, 0.0, 0.0);
        for (t, amp) in self.trains.iter().zip(&amps) {
            let w = amp * amp;
            wsum += w;
            dx += w * t.migration[0];
            dy += w * t.migration[1];
        }
        Some((dx, dy, wsum))
    }

    /// Which crest is nearest local `(x, y)` at `time`: the index of the large train
    /// with the largest amplitude there and the number of its crest (the crest of phase
    /// `n + stoss` is number `n`); `None` on flat seabed. Two points on one crest line
    /// have the same answer, away from the forks (where the phase jumps).
    #[must_use]
    pub fn crest_at(&self, time: f64, x: f64, y: f64) -> Option<(usize, i64)> {
        let amps = self.amplitudes(time, x, y);
        if amps.iter().sum::<f64>() < MIN_AMPLITUDE {
            return None;
        }
        let (k, _) = amps.iter().enumerate().max_by(|a, b| a.1.total_cmp(b.1))?;
        let t = &self.trains[k];
        let q = shifted(x, y, t.migration, time);
        let u = t.phase_at(q, self.centre());
        Some((k, libm::round(u - t.stoss) as i64))
    }

    /// The true migration rate `[east, north]` (metres per year) at local `(x, y)` at
    /// time `time` (years after the first survey): the energy-weighted migration of the
    /// large trains, as [`Truth::displacement`] per year; NaN on flat seabed.
    #[must_use]
    pub fn rate(&self, time: f64, x: f64, y: f64) -> [f64; 2] {
        match self.weighted_migration(time, x, y) {
            Some((dx, dy, wsum)) => [dx / wsum, dy / wsum],
            None => [f64::NAN; 2],
        }
    }
}

fn shifted(x: f64, y: f64, m: [f64; 2], time: f64) -> [f64; 2] {
    [x - time * m[0], y - time * m[1]]
}

fn draw_floor(rng: &mut ChaCha8Rng, spec: &SynthSpec) -> Floor {
    let [d0, d1] = spec.depth;
    let [w, h] = spec.extent;
    // The range spans the half-diagonal either side of the centre along `dir`.
    let dir = rng.random_range(0.0..TAU);
    let half = 0.5 * libm::hypot(w, h);
    let g = 0.5 * (d1 - d0) / half;
    Floor {
        mean: 0.5 * (d0 + d1),
        gradient: [g * libm::cos(dir), g * libm::sin(dir)],
        undulation: [
            1.0,
            rng.random_range(2000.0..4000.0),
            rng.random_range(0.0..TAU),
            rng.random_range(0.0..TAU),
        ],
    }
}

fn draw_train(
    rng: &mut ChaCha8Rng,
    kind: TrainKind,
    wavelength: f64,
    direction: f64,
    speed: [f64; 2],
    host: Option<usize>,
    spec: &SynthSpec,
) -> Train {
    let factor = match kind {
        TrainKind::Large => rng.random_range(0.8..=1.6),
        TrainKind::Small => rng.random_range(0.6..=1.0),
    };
    let height = (typical_height(wavelength) * factor).clamp(2.0, 30.0);
    let stoss = rng.random_range(0.7..=0.85);
    let phase = rng.random_range(0.0..1.0);
    let mut sinuosity = [[0.0; 3]; 2];
    for s in &mut sinuosity {
        *s = [
            rng.random_range(0.03..=0.12) * wavelength,
            rng.random_range(2.0..=6.0) * wavelength,
            rng.random_range(0.0..TAU),
        ];
    }
    let [w, h] = spec.extent;
    let defects = match kind {
        TrainKind::Large => vec![Defect {
            at: [
                rng.random_range(0.2..=0.8) * w,
                rng.random_range(0.2..=0.8) * h,
            ],
            charge: if rng.random_bool(0.5) { 1.0 } else { -1.0 },
        }],
        TrainKind::Small => Vec::new(),
    };
    let magnitude = rng.random_range(speed[0]..=speed[1]);
    let turn = direction + rng.random_range(-spec.obliquity..=spec.obliquity);
    let t = turn.to_radians();
    Train {
        kind,
        direction,
        wavelength,
        height,
        stoss,
        phase,
        sinuosity,
        defects,
        field: DuneField {
            centre: [0.0; 2],
            radii: [1.0; 2],
            angle: 0.0,
            wobble: [0.0; 2],
        },
        host,
        migration: [magnitude * libm::cos(t), magnitude * libm::sin(t)],
    }
}

/// Fields for the large trains: redrawn until part of the extent is flat and each train
/// dominates somewhere (checked on a coarse grid), or the tries run out.
fn draw_fields(rng: &mut ChaCha8Rng, spec: &SynthSpec, trains: &[Train]) -> Vec<DuneField> {
    let [w, h] = spec.extent;
    let n = trains.len();
    let mut fields = Vec::new();
    for _ in 0..FIELD_TRIES {
        fields = (0..n)
            .map(|_| {
                let scale = libm::sqrt(w * h / n as f64);
                DuneField {
                    centre: [
                        rng.random_range(0.1..=0.9) * w,
                        rng.random_range(0.1..=0.9) * h,
                    ],
                    radii: [
                        rng.random_range(0.5..=0.9) * scale,
                        rng.random_range(0.35..=0.7) * scale,
                    ],
                    angle: rng.random_range(0.0..PI),
                    wobble: [rng.random_range(0.0..=0.15), rng.random_range(0.0..TAU)],
                }
            })
            .collect();
        if fields_acceptable(&fields, spec) {
            break;
        }
    }
    fields
}

fn fields_acceptable(fields: &[DuneField], spec: &SynthSpec) -> bool {
    const GRID: usize = 48;
    let [w, h] = spec.extent;
    let mut flat = 0usize;
    let mut dominates = vec![false; fields.len()];
    for j in 0..GRID {
        for i in 0..GRID {
            let p = [
                (i as f64 + 0.5) * w / GRID as f64,
                (j as f64 + 0.5) * h / GRID as f64,
            ];
            let weights: Vec<f64> = fields.iter().map(|f| f.weight(p)).collect();
            let total: f64 = weights.iter().sum();
            if total < 0.02 {
                flat += 1;
            }
            for (k, &wk) in weights.iter().enumerate() {
                if wk > 0.9 && wk > 0.95 * total {
                    dominates[k] = true;
                }
            }
        }
    }
    flat as f64 >= MIN_FLAT_SHARE * (GRID * GRID) as f64 && dominates.iter().all(|&d| d)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn profile_is_asymmetric_and_continuous() {
        let s = 0.8;
        assert_eq!(profile(0.0, s), 0.0);
        assert!((profile(s, s) - 1.0).abs() < 1e-12);
        assert!(profile(1.0 - 1e-12, s) < 1e-9);
        // The lee side falls over 0.2 of the wavelength, the stoss side rises over 0.8.
        let stoss_slope = (profile(0.41, s) - profile(0.39, s)) / 0.02;
        let lee_slope = (profile(0.89, s) - profile(0.91, s)) / 0.02;
        assert!(lee_slope > 3.5 * stoss_slope, "{lee_slope} {stoss_slope}");
    }

    #[test]
    fn truth_is_reproducible_and_trains_are_in_range() {
        let spec = SynthSpec::default();
        let a = Truth::new(&spec);
        assert_eq!(a, Truth::new(&spec));
        assert_eq!(a.trains.len(), 5);
        for t in &a.trains {
            assert!((2.0..=30.0).contains(&t.height), "{t:?}");
            assert!((100.0..=1000.0).contains(&t.wavelength), "{t:?}");
            let m = libm::hypot(t.migration[0], t.migration[1]);
            assert!((3.0..=20.0).contains(&m), "{m}");
        }
        let other = Truth::new(&SynthSpec {
            seed: 2,
            ..spec.clone()
        });
        assert_ne!(a, other);
        assert!(fields_acceptable(
            &a.trains[..3]
                .iter()
                .map(|t| t.field.clone())
                .collect::<Vec<_>>(),
            &spec
        ));
    }

    #[test]
    fn a_lone_train_moves_rigidly() {
        let spec = SynthSpec::default();
        let truth = Truth::new(&spec);
        let t = &truth.trains[0];
        let c = truth.centre();
        let p = t.field.centre;
        let m = t.migration;
        let q = [p[0] + m[0], p[1] + m[1]];
        let at0 = t.height_at(p, p, c);
        let moved = shifted(q[0], q[1], m, 1.0);
        assert_eq!(t.height_at(moved, moved, c), at0);
    }
}
