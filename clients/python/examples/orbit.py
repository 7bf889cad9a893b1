#!/usr/bin/env python3
"""Renders an orbit of N views around the scene with depth and normals into one .npz.

    python3 orbit.py --url http://127.0.0.1:8080 --views 36 --size 320x180 -o orbit.npz

The .npz holds, for view i: depth[i] (H, W) float32 linear view depth in view units, normals[i]
(H, W, 3) float32 world normals in [-1, 1], final[i] (H, W, 3) float32 display colour in [0, 1],
eye[i] the camera position, gpu_ms[i] the GPU time of each pass of the final stage's frame
(names in `passes`), frame_id[i] that frame's id.
"""
import argparse
import math
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
from bodhi_client import Client  # noqa: E402

# A cheap frame for llvmpipe and quick previews: a small shadow map, few SSAO taps and sky
# occlusion directions, two point lights.
CHEAP = {"quality": {"shadow_map_size": 256, "ssao_samples": 4, "poisson_taps": 4,
                     "sky_occlusion_directions": 4, "sky_occlusion_size": 32},
         "point_lights": {"count": 2}}


def progress(done, total, started, out=sys.stderr):
    """[#########-----------]  9/20  1.3 s/view  ETA 14 s"""
    width = 30
    filled = width * done // total
    per = (time.monotonic() - started) / done if done else 0.0
    eta = per * (total - done)
    out.write(f"\r[{'#' * filled}{'-' * (width - filled)}] {done:>{len(str(total))}}/{total}"
              f"  {per:.2f} s/view  ETA {eta:.0f} s ")
    if done == total:
        out.write("\n")
    out.flush()


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--url", default="http://127.0.0.1:8080")
    ap.add_argument("--token", help="bearer token (or --token-file)")
    ap.add_argument("--token-file", help="a file whose first line is the token")
    ap.add_argument("--views", type=int, default=12)
    ap.add_argument("--size", default="320x180", help="WxH")
    ap.add_argument("--radius", type=float, default=3.0, help="orbit radius, view units")
    ap.add_argument("--height", type=float, default=1.2, help="eye height")
    ap.add_argument("--target", type=float, nargs=3, default=[0.0, 0.5, 0.0])
    ap.add_argument("--scene", default=None)
    ap.add_argument("--cheap", action="store_true", help="small shadow map, few SSAO taps")
    ap.add_argument("-o", "--out", default="orbit.npz")
    a = ap.parse_args()
    token = a.token
    if a.token_file:
        with open(a.token_file) as f:
            token = f.readline().strip()
    w, h = (int(v) for v in a.size.lower().split("x"))

    client = Client(a.url, token=token)
    stages = ["depth", "normals", "final"]
    depth, normals, final, eyes, times, ids = [], [], [], [], [], []
    passes = None
    started = time.monotonic()
    progress(0, a.views, started)
    for i in range(a.views):
        t = 2 * math.pi * i / a.views
        eye = [a.target[0] + a.radius * math.cos(t), a.height, a.target[2] + a.radius * math.sin(t)]
        r = client.render(camera={"eye": eye, "target": a.target}, size=(w, h), stages=stages,
                          scene=a.scene, desc=CHEAP if a.cheap else None)
        depth.append(r["depth"])
        normals.append(r["normals"])
        final.append(r["final"])
        eyes.append(eye)
        passes = passes or list(r.gpu_ms["final"])  # the final stage's frame runs every pass
        times.append([r.gpu_ms["final"].get(p, float("nan")) for p in passes])
        ids.append(r.frame_id["final"])
        progress(i + 1, a.views, started)
    np.savez_compressed(a.out, depth=np.stack(depth), normals=np.stack(normals),
                        final=np.stack(final), eye=np.array(eyes, np.float32),
                        target=np.array(a.target, np.float32), gpu_ms=np.array(times, np.float32),
                        passes=np.array(passes), frame_id=np.array(ids, np.int64))
    print(f"wrote {a.out}: {a.views} views of {w}x{h} (depth, normals, final)")


if __name__ == "__main__":
    main()
