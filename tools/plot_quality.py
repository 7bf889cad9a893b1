#!/usr/bin/env python3
"""Speed-against-accuracy chart of a `bodhi quality` sweep (matplotlib).

usage: plot_quality.py quality.csv OUTDIR [FINAL_REFERENCE [MACHINE]]
FINAL_REFERENCE names what the final term was scored against (`bodhi quality` passes it: the
top-quality frame, or the path-traced truth with --truth-spp); MACHINE (e.g. the card and the
frame size) goes into the title and the cost axis, so a chart says where its costs come from.
Writes OUTDIR/quality_<scene>.svg and .png: one panel per term, milliseconds per frame on x,
error on y, one marker colour per knob, the Pareto front (no other setting is both cheaper and
more accurate) drawn as a step line, the starting (default) setting ringed.
"""
import csv
import os
import sys
from collections import defaultdict

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

TERMS = [
    ("shadow_mae", "shadow: N.L-weighted MAE vs ray-traced visibility"),
    ("ao_mae", "ssao: MAE vs ray-traced AO"),
    ("diffuse_rel_mae", "diffuse: relative MAE vs brute-force sky"),
    ("final_dssim", "final: 1 - SSIM vs {final}"),
]


def pareto(points):
    """Indices of points not dominated in (cost, error), sorted by cost."""
    order = sorted(range(len(points)), key=lambda i: (points[i][0], points[i][1]))
    front, best = [], float("inf")
    for i in order:
        if points[i][1] < best:
            front.append(i)
            best = points[i][1]
    return front


def main():
    path, outdir = sys.argv[1], sys.argv[2]
    final = sys.argv[3] if len(sys.argv) > 3 else "top-quality frame"
    machine = sys.argv[4] if len(sys.argv) > 4 else ""
    rows = defaultdict(list)
    with open(path) as f:
        for r in csv.DictReader(f):
            r["final_dssim"] = str(1.0 - float(r["final_ssim"]))
            rows[r["scene"]].append(r)
    for scene, rs in rows.items():
        cpu = all(r["cost_ms"] == r["cpu_ms"] for r in rs if r["knob"] not in ("jpeg_quality",))
        xlabel = ("ms per frame, process CPU time (llvmpipe: the GPU is the CPU)" if cpu
                  else "ms per frame, GPU timer queries")
        if machine:
            xlabel += f" ({machine.split(',')[0]})"
        knobs = sorted({r["knob"] for r in rs if r["knob"] != "default"})
        colours = {k: plt.cm.tab20(i % 20) for i, k in enumerate(knobs)}
        fig, axes = plt.subplots(2, 2, figsize=(11, 7.5))
        for ax, (term, title) in zip(axes.flat, TERMS):
            pts = [(float(r["cost_ms"]), float(r[term]), r) for r in rs
                   if r[term] not in ("", "nan")]
            for k in knobs:
                kp = [(c, e) for c, e, r in pts if r["knob"] == k]
                ax.scatter([p[0] for p in kp], [p[1] for p in kp], s=22, color=colours[k],
                           label=k, zorder=3)
            for c, e, r in pts:
                if r["knob"] == "default":
                    ax.scatter([c], [e], s=90, facecolors="none", edgecolors="black",
                               label="default", zorder=4)
            front = pareto([(c, e) for c, e, _ in pts])
            fx = [pts[i][0] for i in front]
            fy = [pts[i][1] for i in front]
            ax.step(fx, fy, where="post", color="black", lw=1.2, alpha=0.7,
                    label="Pareto front", zorder=2)
            ax.set_title(title.format(final=final), fontsize=10)
            ax.set_xlabel(xlabel, fontsize=9)
            ax.set_ylabel("error")
            ax.grid(alpha=0.3)
        handles, labels = axes.flat[0].get_legend_handles_labels()
        seen = {}
        for h, lab in zip(handles, labels):
            seen.setdefault(lab, h)
        fig.legend(seen.values(), seen.keys(), loc="lower center", ncol=5, fontsize=9)
        fig.suptitle(f"bodhi quality sweep, scene '{scene}'" + (f", {machine}" if machine else ""))
        fig.tight_layout(rect=(0, 0.1, 1, 0.96))
        for ext in ("svg", "png"):
            out = os.path.join(outdir, f"quality_{scene}.{ext}")
            fig.savefig(out, dpi=80)
            print("wrote", out)
        plt.close(fig)


if __name__ == "__main__":
    main()
