//! Dune crest lines of a DEM, for the time-series figure: drawn per epoch on one map,
//! they show the crests migrating.
//!
//! A crest is a ridge of the dune relief, so the DEM is first detrended: each cell less
//! the mean of the valid cells within [`TREND_RADIUS_M`] (a summed-area table), which
//! removes the regional floor and keeps dunes of up to about twice that wavelength. A
//! cell is a crest cell where its relief is above [`MIN_RELIEF`] times the relief's RMS
//! and it is the highest of the three cells [`PROBE_M`] apart along at least two of the
//! four grid directions (across a ridge it is a maximum; along it, not): a line a few
//! cells wide along each crest. Everything is a fixed sequence of f64 operations per
//! cell, so the result is the same on every run.

use serde_json::json;

use crate::field::Dem;

/// Version of the method, part of the `crests` stage's key.
pub const VERSION: u32 = 1;

/// Radius of the detrending mean, metres.
pub const TREND_RADIUS_M: f64 = 120.0;

/// Distance to the cells a crest cell is compared with, metres.
pub const PROBE_M: f64 = 6.0;

/// Least relief of a crest cell, in RMS of the detrended DEM.
pub const MIN_RELIEF: f64 = 0.5;

/// The crest cells of `dem`: world `(x, y)` of their centres, row by row from the top.
#[must_use]
pub fn extract(dem: &Dem) -> Vec<[f64; 2]> {
    let w = dem.width();
    mask(dem)
        .iter()
        .enumerate()
        .filter(|&(_, &m)| m)
        .map(|(i, _)| dem.cell_centre(i % w, i / w))
        .collect()
}

/// Whether each cell of `dem` (row-major from the top) is a crest cell.
#[must_use]
pub fn mask(dem: &Dem) -> Vec<bool> {
    let (w, h) = (dem.width(), dem.height());
    let g = dem.geo();
    let r = (TREND_RADIUS_M / g.cell_width).round().max(1.0) as usize;
    let relief = detrend(dem.values(), w, h, r);
    let mut out = vec![false; w * h];
    let finite: Vec<f64> = relief.iter().copied().filter(|v| v.is_finite()).collect();
    if finite.is_empty() {
        return out;
    }
    let rms = (finite.iter().map(|v| v * v).sum::<f64>() / finite.len() as f64).sqrt();
    let d = (PROBE_M / g.cell_width).round().max(1.0) as isize;
    let at = |c: isize, r: isize| -> f64 {
        if c < 0 || r < 0 || c >= w as isize || r >= h as isize {
            f64::NAN
        } else {
            relief[r as usize * w + c as usize]
        }
    };
    for row in 0..h as isize {
        for col in 0..w as isize {
            let v = at(col, row);
            // NaN (nodata) fails the test too.
            if v.is_nan() || v <= MIN_RELIEF * rms {
                continue;
            }
            let maxima = [(1, 0), (0, 1), (1, 1), (1, -1)]
                .into_iter()
                .filter(|&(dc, dr)| {
                    let (a, b) = (
                        at(col - d * dc, row - d * dr),
                        at(col + d * dc, row + d * dr),
                    );
                    a.is_finite() && b.is_finite() && v >= a && v >= b
                })
                .count();
            out[row as usize * w + col as usize] = maxima >= 2;
        }
    }
    out
}

/// Each cell less the mean of the valid cells in the `(2r + 1)²` box around it; NaN
/// where the cell is nodata.
fn detrend(values: &[f32], w: usize, h: usize, r: usize) -> Vec<f64> {
    // Summed-area tables of the valid values and of their count, (w + 1) x (h + 1).
    let stride = w + 1;
    let mut sum = vec![0.0f64; stride * (h + 1)];
    let mut count = vec![0u32; stride * (h + 1)];
    for row in 0..h {
        for col in 0..w {
            let v = values[row * w + col];
            let (s, n) = if v.is_finite() {
                (f64::from(v), 1)
            } else {
                (0.0, 0)
            };
            let i = (row + 1) * stride + col + 1;
            sum[i] = s + sum[i - 1] + sum[i - stride] - sum[i - stride - 1];
            count[i] = n + count[i - 1] + count[i - stride] - count[i - stride - 1];
        }
    }
    let mut out = vec![f64::NAN; w * h];
    for row in 0..h {
        let (r0, r1) = (row.saturating_sub(r), (row + r + 1).min(h));
        for col in 0..w {
            let v = values[row * w + col];
            if !v.is_finite() {
                continue;
            }
            let (c0, c1) = (col.saturating_sub(r), (col + r + 1).min(w));
            let box_of = |t: &dyn Fn(usize) -> f64| {
                t(r1 * stride + c1) - t(r0 * stride + c1) - t(r1 * stride + c0)
                    + t(r0 * stride + c0)
            };
            let s = box_of(&|i| sum[i]);
            let n = box_of(&|i| f64::from(count[i]));
            out[row * w + col] = f64::from(v) - s / n;
        }
    }
    out
}

/// The figures of a crest extraction per epoch: how many crest cells, and the median
/// distance from each crest cell of epoch K to the nearest crest cell of epoch K-1 (a
/// lower bound of the crests' migration: the nearest cell need not be the same crest's).
#[must_use]
pub fn summary(crests: &[Vec<[f64; 2]>]) -> serde_json::Value {
    let epochs: Vec<_> = crests
        .iter()
        .enumerate()
        .map(|(e, c)| {
            let shift = (e > 0).then(|| median_nearest(c, &crests[e - 1])).flatten();
            json!({ "epoch": e + 1, "crest_cells": c.len(), "median_nearest_crest_m": shift })
        })
        .collect();
    json!({
        "trend_radius_m": TREND_RADIUS_M,
        "probe_m": PROBE_M,
        "min_relief_rms": MIN_RELIEF,
        "epochs": epochs,
    })
}

/// The median over `a` of the distance to the nearest point of `b`.
fn median_nearest(a: &[[f64; 2]], b: &[[f64; 2]]) -> Option<f64> {
    if a.is_empty() || b.is_empty() {
        return None;
    }
    let mut d: Vec<f64> = a
        .iter()
        .map(|p| {
            b.iter()
                .map(|q| (p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2))
                .fold(f64::INFINITY, f64::min)
                .sqrt()
        })
        .collect();
    crate::numeric::percentile_of(&mut d, 0.5)
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::field::dem::GeoTransform;

    /// A 400 x 200 m DEM of straight crests every 100 m along x on a tilted floor, the
    /// first at x = 100 `offset` of a wavelength on, moved `shift` metres east.
    pub(crate) fn straight_crests(shift: f64, offset: f64) -> Dem {
        let (w, h, res) = (200usize, 100usize, 2.0);
        let values: Vec<f32> = (0..w * h)
            .map(|i| {
                let x = (i % w) as f64 * res + 1.0 - shift;
                let y = (h - i / w) as f64 * res;
                let phase = (x / 100.0 + offset).rem_euclid(1.0);
                (-40.0 + 0.01 * y + 3.0 * libm::cos(std::f64::consts::TAU * phase)) as f32
            })
            .collect();
        let geo = GeoTransform {
            left: 0.0,
            top: h as f64 * res,
            cell_width: res,
            cell_height: res,
        };
        Dem::new(w, h, values, geo, None).unwrap()
    }

    /// Straight crests every 100 m along x on a tilted floor: every crest cell found
    /// lies within half the probe distance of a true crest (cells nearer the crest
    /// than that are as high as the probes either side: the line is a few cells wide),
    /// and every true crest line is found.
    #[test]
    fn straight_crests_are_found_where_they_are() {
        let res = 2.0;
        let dem = straight_crests(0.0, 0.0);
        let cells = extract(&dem);
        assert!(!cells.is_empty());
        for p in &cells {
            let off = (p[0] / 100.0).round() * 100.0 - p[0];
            assert!(off.abs() <= PROBE_M / 2.0, "crest cell at x = {}", p[0]);
        }
        for crest in [100.0, 200.0, 300.0] {
            assert!(
                cells.iter().any(|p| (p[0] - crest).abs() <= res),
                "no crest near x = {crest}"
            );
        }
    }
}
