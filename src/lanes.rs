//! The oracle's stages several pixels at a time, bit-identical to one at a time.
//!
//! A lane value ([`F32s`]) is [`LANES`] f32 side by side; every operation on it is the
//! scalar operation applied lane by lane, written as a loop over the array. Each lane
//! therefore computes exactly what the scalar code computes, in f32, in the same order:
//! IEEE addition, multiplication, division and square root are correctly rounded
//! whether one value or eight go through the instruction, and neither Rust nor LLVM
//! contracts `a * b + c` into a fused multiply-add. The loops are what LLVM's vectoriser
//! turns into SIMD instructions, so no intrinsic appears anywhere.
//!
//! Which instructions: the hot band loop is compiled once per instruction set
//! ([`Isa`]): the x86-64 baseline (SSE2, four lanes per instruction), AVX2 (eight) and
//! AVX-512 (sixteen, of which a lane value uses eight); the draw picks the clone at run
//! time from what the processor reports ([`Isa::best`]). The portable-SIMD crates were measured first:
//! `wide`'s `f32x8` chooses its instructions when the crate is compiled, so inside an
//! AVX2 function it stays two 128-bit halves; `pulp`'s `min`/`max` are the instructions'
//! (the second operand on a NaN) rather than `f32::min`/`max`'s, which would break the
//! identity with the scalar code on NaN lanes.
//!
//! [`width`] says whether the lane code runs at all. The default is the one-lane code:
//! on every bench frame the lanes were measured slower (docs/performance.md, "Eight
//! lanes"), so they are not yet worth their instructions. `DUNETESS_LANES=8` runs the
//! lanes on the best instruction set there is and `DUNETESS_LANES=1` forces one lane;
//! [`with_width`] sets the width for a thread's draws, which is how the tests draw every
//! image both ways and how `dunetess bench --other-width` times both.

// Lane loops index several fixed-size arrays by the lane number: that is the shape
// the vectoriser turns into one instruction per operation.
#![allow(clippy::needless_range_loop)]

use std::cell::Cell;
use std::ops::{Add, BitAnd, Div, Mul, Neg, Sub};
use std::sync::OnceLock;

/// Pixels a lane value holds.
pub const LANES: usize = 8;

/// [`LANES`] f32 values, each the value of one pixel.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
#[repr(C, align(32))]
pub struct F32s(pub [f32; LANES]);

/// The larger of `x` and `y`, the other where one is NaN, as `f32::max`, and `x` of two
/// equal values. `f32::max` may return either zero of `-0.0` and `0.0`, and the scalar
/// and the vector instructions LLVM picks for it need not pick the same: written as a
/// comparison, every width gives the same bits.
#[inline(always)]
#[must_use]
pub fn max(x: f32, y: f32) -> f32 {
    if x.is_nan() || y > x { y } else { x }
}

/// The smaller of `x` and `y`, the other where one is NaN, and `x` of two equal values
/// (see [`max`]).
#[inline(always)]
#[must_use]
pub fn min(x: f32, y: f32) -> f32 {
    if x.is_nan() || y < x { y } else { x }
}

/// One flag per lane.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct Mask(pub [bool; LANES]);

impl F32s {
    /// Every lane `v`.
    #[inline(always)]
    #[must_use]
    pub fn splat(v: f32) -> F32s {
        F32s([v; LANES])
    }

    /// `f` of every lane.
    #[inline(always)]
    #[must_use]
    pub fn map(self, f: impl Fn(f32) -> f32) -> F32s {
        // A loop, not `array::map`, which is not inlined and hides the lanes from the
        // vectoriser.
        let mut r = [0.0; LANES];
        for i in 0..LANES {
            r[i] = f(self.0[i]);
        }
        F32s(r)
    }

    /// `f` of every pair of lanes.
    #[inline(always)]
    #[must_use]
    pub fn zip(self, o: F32s, f: impl Fn(f32, f32) -> f32) -> F32s {
        let mut r = [0.0; LANES];
        for i in 0..LANES {
            r[i] = f(self.0[i], o.0[i]);
        }
        F32s(r)
    }

    /// `f32::sqrt` of every lane (correctly rounded, as `libm::sqrtf` is).
    #[inline(always)]
    #[must_use]
    pub fn sqrt(self) -> F32s {
        self.map(f32::sqrt)
    }

    /// [`max`] lane by lane.
    #[inline(always)]
    #[must_use]
    pub fn max(self, o: F32s) -> F32s {
        self.zip(o, max)
    }

    /// [`min`] lane by lane.
    #[inline(always)]
    #[must_use]
    pub fn min(self, o: F32s) -> F32s {
        self.zip(o, min)
    }

    /// `f32::clamp` of every lane.
    #[inline(always)]
    #[must_use]
    pub fn clamp(self, lo: f32, hi: f32) -> F32s {
        self.map(|v| v.clamp(lo, hi))
    }

    /// `self > o` lane by lane.
    #[inline(always)]
    #[must_use]
    pub fn gt(self, o: F32s) -> Mask {
        let mut m = [false; LANES];
        for i in 0..LANES {
            m[i] = self.0[i] > o.0[i];
        }
        Mask(m)
    }

    /// `a` where `m` is set, else `b`.
    #[inline(always)]
    #[must_use]
    pub fn select(m: Mask, a: F32s, b: F32s) -> F32s {
        let mut r = [0.0; LANES];
        for i in 0..LANES {
            r[i] = if m.0[i] { a.0[i] } else { b.0[i] };
        }
        F32s(r)
    }
}

impl Mask {
    /// Whether any lane is set.
    #[inline(always)]
    #[must_use]
    pub fn any(self) -> bool {
        self.0.iter().any(|&b| b)
    }

    /// How many lanes are set.
    #[inline(always)]
    #[must_use]
    pub fn count(self) -> u32 {
        self.0.iter().map(|&b| u32::from(b)).sum()
    }
}

impl BitAnd for Mask {
    type Output = Mask;
    #[inline(always)]
    fn bitand(self, o: Mask) -> Mask {
        let mut m = [false; LANES];
        for i in 0..LANES {
            m[i] = self.0[i] & o.0[i];
        }
        Mask(m)
    }
}

macro_rules! lane_op {
    ($trait:ident, $method:ident, $op:tt) => {
        impl $trait for F32s {
            type Output = F32s;
            #[inline(always)]
            fn $method(self, o: F32s) -> F32s {
                let mut r = [0.0; LANES];
                for i in 0..LANES {
                    r[i] = self.0[i] $op o.0[i];
                }
                F32s(r)
            }
        }
        impl $trait<f32> for F32s {
            type Output = F32s;
            #[inline(always)]
            fn $method(self, o: f32) -> F32s {
                self $op F32s::splat(o)
            }
        }
        impl $trait<F32s> for f32 {
            type Output = F32s;
            #[inline(always)]
            fn $method(self, o: F32s) -> F32s {
                F32s::splat(self) $op o
            }
        }
    };
}

lane_op!(Add, add, +);
lane_op!(Sub, sub, -);
lane_op!(Mul, mul, *);
lane_op!(Div, div, /);

impl Neg for F32s {
    type Output = F32s;
    #[inline(always)]
    fn neg(self) -> F32s {
        self.map(|v| -v)
    }
}

/// The arithmetic a stage written once runs on: `f32` for the one-lane code, [`F32s`]
/// for the lanes. A function generic over it is the scalar code and the lane code at
/// once, so the two cannot drift apart.
pub trait Real:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + Add<f32, Output = Self>
    + Sub<f32, Output = Self>
    + Mul<f32, Output = Self>
{
    /// One flag per lane.
    type Mask: Copy + BitAnd<Output = Self::Mask>;
    /// Every lane `v`.
    fn splat(v: f32) -> Self;
    /// `f32::sqrt`.
    fn sqrt(self) -> Self;
    /// [`max`] (`f32::max` but for the sign of a zero).
    fn max(self, o: Self) -> Self;
    /// `f32::clamp`.
    fn clamp(self, lo: f32, hi: f32) -> Self;
    /// `self > o`.
    fn gt(self, o: Self) -> Self::Mask;
    /// `a` where `m` holds, else `b`.
    fn select(m: Self::Mask, a: Self, b: Self) -> Self;
}

impl Real for f32 {
    type Mask = bool;
    #[inline(always)]
    fn splat(v: f32) -> f32 {
        v
    }
    #[inline(always)]
    fn sqrt(self) -> f32 {
        f32::sqrt(self)
    }
    #[inline(always)]
    fn max(self, o: f32) -> f32 {
        max(self, o)
    }
    #[inline(always)]
    fn clamp(self, lo: f32, hi: f32) -> f32 {
        f32::clamp(self, lo, hi)
    }
    #[inline(always)]
    fn gt(self, o: f32) -> bool {
        self > o
    }
    #[inline(always)]
    fn select(m: bool, a: f32, b: f32) -> f32 {
        if m { a } else { b }
    }
}

impl Real for F32s {
    type Mask = Mask;
    #[inline(always)]
    fn splat(v: f32) -> F32s {
        F32s::splat(v)
    }
    #[inline(always)]
    fn sqrt(self) -> F32s {
        F32s::sqrt(self)
    }
    #[inline(always)]
    fn max(self, o: F32s) -> F32s {
        F32s::max(self, o)
    }
    #[inline(always)]
    fn clamp(self, lo: f32, hi: f32) -> F32s {
        F32s::clamp(self, lo, hi)
    }
    #[inline(always)]
    fn gt(self, o: F32s) -> Mask {
        F32s::gt(self, o)
    }
    #[inline(always)]
    fn select(m: Mask, a: F32s, b: F32s) -> F32s {
        F32s::select(m, a, b)
    }
}

/// The instruction set the lane code is compiled for.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Isa {
    /// What every x86-64 processor (or any other target) has: SSE2 on x86-64.
    Baseline,
    /// AVX2 (x86-64).
    Avx2,
    /// AVX-512 F, BW, DQ and VL (x86-64).
    Avx512,
}

impl Isa {
    /// Whether this processor runs it.
    #[must_use]
    pub fn available(self) -> bool {
        match self {
            Isa::Baseline => true,
            #[cfg(target_arch = "x86_64")]
            Isa::Avx2 => std::arch::is_x86_feature_detected!("avx2"),
            #[cfg(target_arch = "x86_64")]
            Isa::Avx512 => {
                std::arch::is_x86_feature_detected!("avx512f")
                    && std::arch::is_x86_feature_detected!("avx512bw")
                    && std::arch::is_x86_feature_detected!("avx512dq")
                    && std::arch::is_x86_feature_detected!("avx512vl")
            }
            #[cfg(not(target_arch = "x86_64"))]
            _ => false,
        }
    }

    /// The widest this processor runs.
    #[must_use]
    pub fn best() -> Isa {
        [Isa::Avx512, Isa::Avx2]
            .into_iter()
            .find(|i| i.available())
            .unwrap_or(Isa::Baseline)
    }

    /// Every instruction set this processor runs, narrowest first.
    #[must_use]
    pub fn all_available() -> Vec<Isa> {
        [Isa::Baseline, Isa::Avx2, Isa::Avx512]
            .into_iter()
            .filter(|i| i.available())
            .collect()
    }

    /// The name `dunetess bench` prints.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Isa::Baseline => "baseline (SSE2)",
            Isa::Avx2 => "AVX2",
            Isa::Avx512 => "AVX-512",
        }
    }
}

/// Whether the stages run one pixel at a time or [`LANES`] at a time, and on which
/// instructions.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Width {
    /// The one-lane code.
    One,
    /// The lane code on the given instruction set.
    Lanes(Isa),
}

impl Width {
    /// What `DUNETESS_LANES` asks for (read once): `8` the lanes on [`Isa::best`];
    /// unset or `1` the one-lane code. Another value is reported once on standard error
    /// and read as unset.
    #[must_use]
    pub fn from_env() -> Width {
        static ENV: OnceLock<Width> = OnceLock::new();
        *ENV.get_or_init(|| match std::env::var("DUNETESS_LANES").as_deref() {
            Ok("8") => Width::Lanes(Isa::best()),
            Ok("1") | Err(_) => Width::One,
            Ok(other) => {
                eprintln!("warning: DUNETESS_LANES={other:?} is neither 1 nor 8; using 1 lane");
                Width::One
            }
        })
    }

    /// The width [`dunetess bench --other-width`](crate::cli) compares with this one: the
    /// lanes on [`Isa::best`] for one lane, one lane for the lanes.
    #[must_use]
    pub fn other(self) -> Width {
        match self {
            Width::One => Width::Lanes(Isa::best()),
            Width::Lanes(_) => Width::One,
        }
    }

    /// The name `dunetess bench` prints.
    #[must_use]
    pub fn describe(self) -> String {
        match self {
            Width::One => "1 lane".into(),
            Width::Lanes(isa) => format!("{LANES} lanes, {}", isa.name()),
        }
    }
}

thread_local! {
    static OVERRIDE: Cell<Option<Width>> = const { Cell::new(None) };
}

/// The width the calling thread's draws use: [`with_width`]'s where one is set, else
/// [`Width::from_env`]. Its instruction set is always one the processor runs.
#[must_use]
pub fn width() -> Width {
    OVERRIDE.with(Cell::get).unwrap_or_else(Width::from_env)
}

/// Runs `f` with the calling thread's draws at `w` (an instruction set this processor
/// lacks is replaced by the baseline).
pub fn with_width<T>(w: Width, f: impl FnOnce() -> T) -> T {
    let w = match w {
        Width::Lanes(isa) if !isa.available() => Width::Lanes(Isa::Baseline),
        w => w,
    };
    let before = OVERRIDE.with(|o| o.replace(Some(w)));
    let out = f();
    OVERRIDE.with(|o| o.set(before));
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_lane_is_the_scalar_operation() {
        let a = F32s([1.0, -2.5, 0.0, f32::NAN, 3.0e38, -0.0, 1e-45, 7.0]);
        let b = F32s([3.0, 0.1, -0.0, 1.0, 10.0, 0.0, 2.0, f32::NAN]);
        for i in 0..LANES {
            let (x, y) = (a.0[i], b.0[i]);
            let same = |p: f32, q: f32| p.to_bits() == q.to_bits() || (p.is_nan() && q.is_nan());
            assert!(same((a + b).0[i], x + y));
            assert!(same((a - b).0[i], x - y));
            assert!(same((a * b).0[i], x * y));
            assert!(same((a / b).0[i], x / y));
            assert!(same(a.max(b).0[i], max(x, y)));
            assert!(same(a.min(b).0[i], min(x, y)));
            assert!(same(Real::max(x, y), max(x, y)));
            // `f32::max` but for which zero of two.
            assert!(x == 0.0 && y == 0.0 || same(max(x, y), x.max(y)));
            assert!(x == 0.0 && y == 0.0 || same(min(x, y), x.min(y)));
            assert!(same(a.sqrt().0[i], libm::sqrtf(x)));
            assert!(same(a.clamp(0.0, 1.0).0[i], x.clamp(0.0, 1.0)));
        }
    }

    #[test]
    fn a_thread_override_ends_with_its_closure() {
        let outer = width();
        with_width(Width::One, || assert_eq!(width(), Width::One));
        assert_eq!(width(), outer);
    }
}
