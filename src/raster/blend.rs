//! Per-fragment colour arithmetic: conversion between 8-bit unsigned normalized values
//! and f32, and src-over blending.
//!
//! - unorm8 -> f32: `c / 255` (GL 4.6 section 2.3.5.1).
//! - f32 -> unorm8: clamp to [0, 1], then `floor(c * 255 + 0.5)` (GL 4.6 section
//!   2.3.5.2 asks for round-to-nearest and leaves ties open; halves round up here).
//!   NaN becomes 0.
//! - Blending `glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA)` with
//!   `GL_FUNC_ADD` on all four channels (GL 4.6 section 17.3.6): the fragment's colour is
//!   first clamped to [0, 1], as GL requires for a fixed-point colour buffer, the
//!   destination converted to f32, then `s * sa + d * (1 - sa)` in f32, in that order,
//!   without fused multiply-add.

use crate::lanes::{F32s, LANES};

/// `c / 255` for every byte, computed once (the same bits as dividing each time).
const UNORM8: [f32; 256] = {
    let mut t = [0.0f32; 256];
    let mut i = 0;
    while i < 256 {
        t[i] = i as f32 / 255.0;
        i += 1;
    }
    t
};

/// 8-bit unsigned normalized to f32.
#[inline]
#[must_use]
pub fn from_unorm8(c: u8) -> f32 {
    UNORM8[c as usize]
}

/// f32 to 8-bit unsigned normalized: clamp to [0, 1], `floor(c * 255 + 0.5)`; NaN is 0.
#[inline]
#[must_use]
pub fn to_unorm8(c: f32) -> u8 {
    // The value is in [0.5, 255.5]: truncation is floor there, and the cast saturates.
    (clamp_unit(c) * 255.0 + 0.5) as u8
}

/// [`to_unorm8`] of every lane, in vector instructions: `max(c, 0)` is 0 for NaN as
/// the NaN test is, `min(.., 1)` then clamps (a signed zero may come out as either
/// zero, which converts to 0 all the same), and on [0.5, 255.5] the conversion through
/// i32 truncates as the saturating one does.
#[inline(always)]
#[must_use]
pub fn to_unorm8_lanes(c: F32s) -> [u8; LANES] {
    let v = c.max(F32s::splat(0.0)).min(F32s::splat(1.0)) * 255.0 + 0.5;
    let mut out = [0; LANES];
    for (o, x) in out.iter_mut().zip(v.0) {
        *o = x as i32 as u8;
    }
    out
}

/// Clamps a fragment colour to [0, 1] per channel; NaN becomes 0.
#[inline]
#[must_use]
pub fn clamp_color(c: [f32; 4]) -> [f32; 4] {
    c.map(clamp_unit)
}

/// [0, 1], NaN to 0 (where `f32::clamp` would keep the NaN).
#[inline]
fn clamp_unit(c: f32) -> f32 {
    if c.is_nan() { 0.0 } else { c.clamp(0.0, 1.0) }
}

/// Src-over blending of a straight-alpha fragment colour onto an RGBA8 pixel.
#[inline]
#[must_use]
pub fn blend_src_over(src: [f32; 4], dst: [u8; 4]) -> [u8; 4] {
    let s = clamp_color(src);
    let sa = s[3];
    let one_minus = 1.0 - sa;
    let mut out = [0u8; 4];
    for i in 0..4 {
        let d = from_unorm8(dst[i]);
        out[i] = to_unorm8(s[i] * sa + d * one_minus);
    }
    out
}

/// What a fragment writes to a pixel: blended, or its converted colour.
#[inline]
#[must_use]
pub fn resolve(src: [f32; 4], dst: [u8; 4], blend: bool) -> [u8; 4] {
    if blend {
        blend_src_over(src, dst)
    } else {
        src.map(to_unorm8)
    }
}
