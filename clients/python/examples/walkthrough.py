# %% [markdown]
# # Bodhi from Python: a walkthrough
# Cells (`# %%`) run one by one in VS Code, Spyder or Jupyter (jupytext), or top to bottom as a
# script: `python3 walkthrough.py --url http://127.0.0.1:8080 --out plots/` writes the figures
# as PNG files instead of showing them.

# %% Connect
import argparse
import os
import sys

import matplotlib
import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
from bodhi_client import BodhiError, Client  # noqa: E402

ap = argparse.ArgumentParser()
ap.add_argument("--url", default=os.environ.get("BODHI_URL", "http://127.0.0.1:8080"))
ap.add_argument("--token-file")
ap.add_argument("--size", default="320x180")
ap.add_argument("--cheap", action="store_true", help="small shadow map, few SSAO taps")
ap.add_argument("--out", help="write the figures here as PNG instead of showing them")
args, _ = ap.parse_known_args()  # a notebook kernel passes arguments of its own
if args.out:
    matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

token = open(args.token_file).readline().strip() if args.token_file else None
client = Client(args.url, token=token)
info = client.info()
print(info["name"], info["version"], "on", info["gl_renderer"])

# %% What can be asked for: the server's own schema (names, ranges, defaults)
schema = client.schema()
for name in ("shadow_map_size", "ssao_samples", "ssao_method", "supersample"):
    k = schema.quality[name]
    print(f"quality.{name:16} {k.type:8} default {k.default!s:6} valid "
          f"{k.range or ', '.join(k.values or ())}")

# A bad value fails here, before any request, with the server's bound in the message.
try:
    client.render(quality={"ssao_samples": 1000})
except BodhiError as e:
    print("refused:", e)

# %% Render depth, normals and the final image as arrays
w, h = (int(v) for v in args.size.split("x"))
cheap = {"quality": {"shadow_map_size": 256, "ssao_samples": 4, "sky_occlusion_directions": 4,
                     "sky_occlusion_size": 32}, "point_lights": {"count": 2}} if args.cheap else {}
r = client.render(camera={"eye": [2.0, 1.2, 2.5], "target": [0.0, 0.5, 0.0]}, size=(w, h),
                  stages=["depth", "normals", "final"], desc=cheap)
print(r)
depth = r["depth"]                    # linear view depth, view units
surface = r.raw["depth"][..., 0] < 1  # z/w is 1 where the sky is
print(f"depth {depth[surface].min():.3f} .. {depth[surface].max():.3f} view units")

# %% Plot a stage
fig, ax = plt.subplots(1, 3, figsize=(12, 2.8))
im = ax[0].imshow(np.where(surface, depth, np.nan), cmap="viridis")
fig.colorbar(im, ax=ax[0], label="view depth")
ax[1].imshow(r["normals"] * 0.5 + 0.5)
ax[2].imshow(r["final"])
for a, title in zip(ax, ("depth", "normals", "final")):
    a.set_title(title)
    a.axis("off")
fig.tight_layout()
if args.out:
    fig.savefig(os.path.join(args.out, "depth.png"), dpi=100)
else:
    plt.show()

# %% Per-pass GPU times (X-Bodhi-Gpu-Ms, in execution order)
# Each stage was its own frame, running the passes it needs: the final stage's runs them all.
names, ms = zip(*r.gpu_ms["final"].items())
fig, ax = plt.subplots(figsize=(8, 3))
ax.barh(names[::-1], ms[::-1])
ax.set_xlabel("GPU ms")
ax.set_title(f"frame {r.frame_id['final']}: {sum(ms):.2f} ms on {info['gl_renderer'][:40]}")
fig.tight_layout()
if args.out:
    fig.savefig(os.path.join(args.out, "pass_times.png"), dpi=100)
else:
    plt.show()
