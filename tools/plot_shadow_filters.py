#!/usr/bin/env python3
"""VSM beside EVSM: charts and markdown tables from `bodhi quality` sweeps (matplotlib).

usage: plot_shadow_filters.py OUTDIR quality.csv [quality.csv ...]
The CSVs are sweeps of shadow_map_size, bleed_reduction (and evsm_exponent) started once from
each filter (`bodhi quality --shadow-filter vsm|evsm --knobs ...`). Writes
OUTDIR/shadow_filters.svg and .png (per scene: shadow MAE and misclassified fraction against
map size, misclassified against bleeding reduction and against the EVSM exponent) and prints
the tables docs/accuracy.md quotes.
"""
import csv
import sys
from collections import defaultdict

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def load(paths):
    rows = []
    for p in paths:
        with open(p) as f:
            for r in csv.DictReader(f):
                for k in ("value", "cost_ms", "shadow_mae", "shadow_lit_but_dark",
                          "shadow_dark_but_lit", "shadow_map_size", "bleed_reduction",
                          "evsm_exponent"):
                    r[k] = float(r[k])
                r["miscl"] = r["shadow_lit_but_dark"] + r["shadow_dark_but_lit"]
                rows.append(r)
    return rows


def series(rows, scene, filt, knob):
    """(value, row) of one knob's sweep for one scene and starting filter, plus its default."""
    pts = [r for r in rows if r["scene"] == scene and r["shadow_filter"] == filt
           and r["knob"] in (knob, "default")]
    by = {}
    for r in pts:
        by[r[knob]] = r  # the swept row and the default coincide at the default value
    return sorted(by.items())


def main():
    outdir, paths = sys.argv[1], sys.argv[2:]
    rows = load(paths)
    scenes = list(dict.fromkeys(r["scene"] for r in rows))
    filters = [f for f in ("vsm", "evsm") if any(r["shadow_filter"] == f for r in rows)]
    colour = {"vsm": "tab:blue", "evsm": "tab:red"}
    panels = [("shadow_map_size", "shadow_mae", "shadow MAE (N.L-wt)"),
              ("shadow_map_size", "miscl", "misclassified, % of lit"),
              ("bleed_reduction", "miscl", "misclassified, % of lit"),
              ("evsm_exponent", "miscl", "misclassified, % of lit")]
    fig, axes = plt.subplots(len(panels), len(scenes), figsize=(3.2 * len(scenes), 10),
                             squeeze=False)
    for j, scene in enumerate(scenes):
        for i, (knob, term, label) in enumerate(panels):
            ax = axes[i][j]
            for f in filters:
                s = series(rows, scene, f, knob)
                if knob == "evsm_exponent" and f != "evsm":
                    continue
                if len(s) < 2:
                    continue
                scale = 100.0 if term == "miscl" else 1.0
                ax.plot([v for v, _ in s], [r[term] * scale for _, r in s], "o-", ms=3,
                        color=colour[f], label=f)
            if term == "miscl":
                ax.axhline(0.5, color="black", lw=0.8, ls="--", label="bound 0.5 %")
            if knob == "shadow_map_size":
                ax.set_xscale("log", base=2)
            ax.set_xlabel(knob, fontsize=8)
            ax.set_ylabel(label, fontsize=8)
            ax.tick_params(labelsize=7)
            ax.grid(alpha=0.3)
            if i == 0:
                ax.set_title(scene, fontsize=10)
    handles, labels = axes[1][0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=3, fontsize=9)
    fig.suptitle("VSM beside EVSM against the ray-traced sun visibility (320x180)")
    fig.tight_layout(rect=(0, 0.04, 1, 0.97))
    for ext in ("svg", "png"):
        fig.savefig(f"{outdir}/shadow_filters.{ext}", dpi=70)
        print("wrote", f"{outdir}/shadow_filters.{ext}", file=sys.stderr)

    # Tables: each filter at the defaults (its own run's default row), and per map size.
    print("| scene | filter | shadow MAE | lit-but-dark | dark-but-lit | misclassified | "
          "frame ms (CPU) |")
    print("|---|---|---|---|---|---|---|")
    for scene in scenes:
        for f in filters:
            d = [r for r in rows if r["scene"] == scene and r["shadow_filter"] == f
                 and r["knob"] == "default"]
            if not d:
                continue
            r = d[0]
            print(f"| {scene} | {f} | {r['shadow_mae']:.4f} | "
                  f"{100 * r['shadow_lit_but_dark']:.2f}% | {100 * r['shadow_dark_but_lit']:.2f}% |"
                  f" {100 * r['miscl']:.2f}% | {r['cost_ms']:.0f} |")
    # The filter knob within one run (same process, same load): the fairest cost comparison.
    same = [r for r in rows if r["knob"] == "shadow_filter"]
    if same:
        print()
        print("the shadow_filter rows of one run (same process and load):")
        print()
        print("| scene | filter | shadow MAE | misclassified | frame ms (CPU) |")
        print("|---|---|---|---|---|")
        for r in same:
            print(f"| {r['scene']} | {r['shadow_filter']} | {r['shadow_mae']:.4f} | "
                  f"{100 * r['miscl']:.2f}% | {r['cost_ms']:.0f} |")
    for knob, fmt in (("shadow_map_size", "{:.0f}"), ("bleed_reduction", "{:g}"),
                      ("evsm_exponent", "{:g}")):
        values = sorted({r[knob] for r in rows if r["knob"] == knob})
        if not values:
            continue
        print()
        print(f"misclassified % (shadow MAE) by {knob}:")
        print()
        print("| scene | filter | " + " | ".join(fmt.format(v) for v in values) + " |")
        print("|---|---|" + "---|" * len(values))
        for scene in scenes:
            for f in filters:
                s = dict(series(rows, scene, f, knob))
                if len(s) < 2:
                    continue
                cells = [f"{100 * s[v]['miscl']:.2f} ({s[v]['shadow_mae']:.4f})" if v in s
                         else "" for v in values]
                print(f"| {scene} | {f} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
