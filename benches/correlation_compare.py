#!/usr/bin/env python3
"""The same DEM pairs through `dunetess correlate`, OpenPIV and scikit-image's
phase_cross_correlation at the same window, search and node step: accuracy against the
known displacement, and time. Writes a CSV (one row per pair and method).

    pip install openpiv scikit-image OpenEXR tifffile
    python3 benches/correlation_compare.py --dunetess target/release/dunetess \
        --out /tmp/correlation-compare --csv docs/correlation-compare.csv

Pairs: the synthetic dunes of tests/correlate.rs (150x150 cells of 8 m) moved by a
smooth field of sub-pixel shifts, and the Minnesota lidar DEM of tests/data (400x400,
1 m) warped by a smooth field (Lanczos-4 resampling). Each method is run `--runs`
times (scikit-image, the slowest, a fifth as often); the CSV holds the median time.
Errors are over the nodes each method reports as valid (dunetess: valid code 0;
OpenPIV and scikit-image flag nothing: every node with a finite vector).
"""

import argparse
import csv
import math
import os
import subprocess
import time

import numpy as np
import tifffile
import OpenEXR
from openpiv import pyprocess
from skimage.registration import phase_cross_correlation

WINDOW, SEARCH, STEP = 15, 8, 2


def dunes(x, y):
    theta = 2 * math.pi * x / 24 + 0.8 * np.sin(2 * math.pi * y / 61)
    return (40 + 0.01 * x - 0.005 * y + np.sin(theta) + 0.25 * np.sin(2 * theta)
            + 0.15 * np.sin(2 * math.pi * (0.6 * x + 0.8 * y) / 9)
            + 0.1 * np.sin(2 * math.pi * (-0.5 * x + 0.87 * y) / 13))


def field_dunes(x, y, w):
    return 2.0 + 0.8 * np.sin(2 * math.pi * y / w), -0.5 + 0.6 * np.cos(2 * math.pi * x / w)


def lanczos_warp(img, dx, dy, a=4):
    """img sampled at (x - dx, y - dy) per pixel, Lanczos-a."""
    h, w = img.shape
    yy, xx = np.mgrid[0:h, 0:w].astype(float)
    sx, sy = xx - dx, yy - dy
    fx, fy = np.floor(sx).astype(int), np.floor(sy).astype(int)
    out = np.zeros_like(img, dtype=float)
    ws = np.zeros_like(out)

    def k(t):
        t = np.asarray(t)
        r = np.where(np.abs(t) < a, a * np.sin(np.pi * t) * np.sin(np.pi * t / a)
                     / np.maximum((np.pi * t) ** 2, 1e-300), 0.0)
        return np.where(np.abs(t) < 1e-12, 1.0, r)
    for j in range(-a + 1, a + 1):
        for i in range(-a + 1, a + 1):
            cx, cy = np.clip(fx + i, 0, w - 1), np.clip(fy + j, 0, h - 1)
            wt = k(sx - (fx + i)) * k(sy - (fy + j))
            out += wt * img[cy, cx]
            ws += wt
    return out / ws


def truth_at(field, x, y, w):
    """d(p') with p' = p + d(p'), by fixed point (the warp is defined on epoch 2's grid)."""
    qx, qy = x.astype(float), y.astype(float)
    for _ in range(30):
        dx, dy = field(qx, qy, w)
        qx, qy = x + dx, y + dy
    return field(qx, qy, w)


def write_geotiff(path, z, cell, left, top):
    tags = [(33550, 'd', 3, (cell, cell, 0.0), False),
            (33922, 'd', 6, (0.0, 0.0, 0.0, left, top, 0.0), False)]
    tifffile.imwrite(path, z.astype(np.float32), extratags=tags)


def read_exr(path):
    with OpenEXR.File(path) as f:
        ch = f.channels()
        return {k: np.asarray(v.pixels, dtype=float) for k, v in ch.items()}


def nodes(w, h):
    ks, ls = np.arange(w // STEP), np.arange(h // STEP)
    return ks * STEP + STEP // 2, ls * STEP + STEP // 2


def run_dunetess(exe, a, b, out):
    t = time.perf_counter()
    subprocess.run([exe, "correlate", a, b, "-o", out, "--window", str(WINDOW), "--search",
                    str(SEARCH), "--step", str(STEP)], check=True, capture_output=True)
    dt = time.perf_counter() - t
    ch = read_exr(out)
    # The reason code, 0 for a valid node ("valid" in files written before the rename).
    reason = ch["reason"] if "reason" in ch else ch["valid"]
    return ch["dx"], ch["dy"], reason == 0, dt


def run_openpiv(za, zb):
    t = time.perf_counter()
    a, b = za - za.mean(), zb - za.mean()
    u, v, s2n = pyprocess.extended_search_area_piv(
        a, b, window_size=WINDOW, overlap=WINDOW + 2 * SEARCH - STEP, dt=1.0,
        search_area_size=WINDOW + 2 * SEARCH, sig2noise_method="peak2peak")
    x, y = pyprocess.get_coordinates(a.shape, search_area_size=WINDOW + 2 * SEARCH,
                                     overlap=WINDOW + 2 * SEARCH - STEP)
    dt = time.perf_counter() - t
    # OpenPIV flags nothing itself: every finite vector counts as valid.
    return x, y, u, v, np.isfinite(u) & np.isfinite(v), dt


def run_skimage(za, zb, xs, ys):
    t = time.perf_counter()
    half = (WINDOW + 2 * SEARCH) // 2
    h, w = za.shape
    # The same plane removal as dunetess's windows (a regional slope would otherwise
    # dominate the phase correlation's wrap-around edges).
    side = 2 * half + 1
    vv, uu = np.mgrid[0:side, 0:side].astype(float)
    basis = np.stack([np.ones(side * side), uu.ravel(), vv.ravel()], axis=1)
    proj = basis @ np.linalg.pinv(basis)

    def flat(win):
        return (win.ravel() - proj @ win.ravel()).reshape(win.shape)
    dx = np.full((len(ys), len(xs)), np.nan)
    dy = np.full_like(dx, np.nan)
    for j, y in enumerate(ys):
        for i, x in enumerate(xs):
            if x - half < 0 or y - half < 0 or x + half >= w or y + half >= h:
                continue
            wa = za[y - half:y + half + 1, x - half:x + half + 1]
            wb = zb[y - half:y + half + 1, x - half:x + half + 1]
            # normalization=None (plain cross-correlation): with the default phase
            # normalisation the windows' non-periodic edges win and the shift is ~0.
            shift, _, _ = phase_cross_correlation(flat(wa), flat(wb), upsample_factor=20,
                                                  normalization=None)
            # The shift registers epoch 2 onto epoch 1: the displacement's opposite.
            dy[j, i], dx[j, i] = -shift[0], -shift[1]
    return dx, dy, np.isfinite(dx), time.perf_counter() - t


def stats(ex, ey, ok):
    e = np.hypot(ex[ok], ey[ok])
    if e.size == 0:
        return float("nan"), 0.0, 0.0
    return float(np.sqrt(np.mean(e ** 2))), float(np.mean(e > 1.0)), float(ok.mean())


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--dunetess", default="target/release/dunetess")
    ap.add_argument("--out", default="/tmp/correlation-compare")
    ap.add_argument("--csv", default="/tmp/correlation-compare/correlation-compare.csv")
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--lidar", default="tests/data/lidar-dem-minnesota-1m.tif")
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)

    pairs = []
    w = 150
    yy, xx = np.mgrid[0:w, 0:w].astype(float)
    za = dunes(xx, yy)
    # Epoch 2 at p' shows epoch 1 at p' - d(p'): analytic, no resampling error.
    fdx, fdy = field_dunes(xx, yy, w)
    zb = dunes(xx - fdx, yy - fdy)
    pairs.append(("dunes", za, zb, field_dunes, 8.0))
    lidar = tifffile.imread(args.lidar).astype(float)
    lw = lidar.shape[1]

    def field_lidar(x, y, w):
        return 1.1 + 0.5 * np.sin(2 * math.pi * y / w), -0.6 + 0.4 * np.cos(2 * math.pi * x / w)
    ldx, ldy = field_lidar(*np.mgrid[0:lw, 0:lw][::-1].astype(float), lw)
    pairs.append(("lidar", lidar, lanczos_warp(lidar, ldx, ldy), field_lidar, 1.0))

    rows = []
    for name, za, zb, field, cell in pairs:
        h, w = za.shape
        a, b = os.path.join(args.out, f"{name}-a.tif"), os.path.join(args.out, f"{name}-b.tif")
        write_geotiff(a, za, cell, 0.0, h * cell)
        write_geotiff(b, zb, cell, 0.0, h * cell)
        xs, ys = nodes(w, h)
        gx, gy = np.meshgrid(xs, ys)
        tx, ty = truth_at(field, gx, gy, w)

        times = []
        for _ in range(args.runs):
            dx, dy, ok, dt = run_dunetess(args.dunetess, a, b, os.path.join(args.out, f"{name}.exr"))
            times.append(dt)
        rms, far, valid = stats(dx - tx, dy - ty, ok)
        rows.append([name, "dunetess", rms, far, valid, float(np.median(times))])

        times = []
        for _ in range(args.runs):
            px, py, u, v, ok, dt = run_openpiv(za, zb)
            times.append(dt)
        # OpenPIV's coordinates are pixel edges (a centre at +0.5), rows down; its v's
        # sign convention has changed between versions, so the better of the two is kept.
        cx, cy = px - 0.5, py - 0.5
        ptx, pty = truth_at(field, cx, cy, w)
        best = min((stats(u - ptx, s * v - pty, ok), s) for s in (1, -1))
        rows.append([name, "openpiv", *best[0], float(np.median(times))])

        times = []
        for _ in range(max(1, args.runs // 5)):
            sdx, sdy, ok, dt = run_skimage(za, zb, xs, ys)
            times.append(dt)
        rms, far, valid = stats(sdx - tx, sdy - ty, ok)
        rows.append([name, "skimage", rms, far, valid, float(np.median(times))])
        for r in rows[-3:]:
            print(f"{r[0]:6} {r[1]:9} rms {r[2]:.4f} px  >1px {100 * r[3]:.2f}%  "
                  f"valid {100 * r[4]:.1f}%  {r[5]:.2f} s")

    os.makedirs(os.path.dirname(os.path.abspath(args.csv)), exist_ok=True)
    with open(args.csv, "w", newline="") as f:
        wr = csv.writer(f)
        wr.writerow(["pair", "method", "rms_px", "share_over_1px", "valid_fraction", "seconds"])
        for r in rows:
            wr.writerow([r[0], r[1], f"{r[2]:.5f}", f"{r[3]:.5f}", f"{r[4]:.4f}", f"{r[5]:.3f}"])


if __name__ == "__main__":
    main()
