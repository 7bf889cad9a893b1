#!/usr/bin/env python3
"""Counts what tests/renderer/SpeckleTest.cpp measures, on PNGs written by tools/speckle_gpu.sh:
isolated outlier pixels of each final_*.png (linear luminance outside the range of all 8
neighbours by more than 0.1) and, per raster path, the distant ground's flicker over the camera
move (mean |e_t - e_(t-1)|, e_t = 1x frame minus the 2x frame box-filtered down, over the
farthest tenth of the covered pixels by the depth view). Usage: speckle_count.py DIR"""
import glob
import os
import sys

import numpy as np
from PIL import Image


def luminance(path):
    a = np.asarray(Image.open(path).convert("RGB")).astype(np.float64) / 255
    a = np.where(a <= 0.04045, a / 12.92, ((a + 0.055) / 1.055) ** 2.4)
    return a @ np.array([0.2126, 0.7152, 0.0722])


def outliers(lum, margin=0.1):
    h, w = lum.shape
    c = lum[1:-1, 1:-1]
    nb = np.stack([lum[1 + dy:h - 1 + dy, 1 + dx:w - 1 + dx]
                   for dy in (-1, 0, 1) for dx in (-1, 0, 1) if (dy, dx) != (0, 0)])
    return int((c < nb.min(0) - margin).sum()), int((c > nb.max(0) + margin).sum())


def main(d):
    for f in sorted(glob.glob(os.path.join(d, "final_*.png"))):
        dark, bright = outliers(luminance(f))
        print(f"{os.path.basename(f)}: {dark} dark, {bright} bright isolated outliers")
    for raster in ("compute", "hardware"):
        ones = sorted(glob.glob(os.path.join(d, f"move_{raster}_1x_*_final.png")))
        if not ones:
            continue
        err = []
        for i in range(len(ones)):
            one = luminance(os.path.join(d, f"move_{raster}_1x_{i}_final.png"))
            big = luminance(os.path.join(d, f"move_{raster}_2x_{i}.png"))
            ss = 0.25 * (big[0::2, 0::2] + big[1::2, 0::2] + big[0::2, 1::2] + big[1::2, 1::2])
            err.append(one - ss)
        depth = np.asarray(Image.open(os.path.join(d, f"move_{raster}_1x_0_depth.png")).convert("L"))
        covered = depth < 255
        far = covered & (depth >= np.quantile(depth[covered], 0.9))
        flicker = np.mean([np.abs(err[i] - err[i - 1])[far].mean() for i in range(1, len(err))])
        print(f"{raster}: distant-ground flicker {flicker:.5f} over {int(far.sum())} px (test bound 0.01)")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "out")
