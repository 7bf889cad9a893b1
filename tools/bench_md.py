#!/usr/bin/env python3
"""Markdown tables for docs/benchmarks.md from `bodhi bench`'s bench.json.

    tools/bench_md.py bench.json [GPU name]  > table.md

One table per scene and size: GPU total, frame to JPEG and the heaviest passes for both
scenarios (orbiting camera, light moving), baseline against fast, and their ratio; then a
summary of the issue's targets. Only what the JSON holds is printed.
"""
import json
import sys


def med(block):
    return block["median_ms"] if block and block.get("frames") else None


def fmt(v):
    return "-" if v is None else f"{v:.3f}"


def main():
    data = json.load(open(sys.argv[1]))
    card = sys.argv[2] if len(sys.argv) > 2 else data.get("gl_renderer", "?")
    runs = data["runs"]
    print(f"GPU: {card}; `raster=auto` chose **{data.get('raster_auto', '?')}**; "
          f"{data.get('frames', '?')} measured frames per run (median; p95 in bench.json).\n")
    keys = []
    for r in runs:
        k = (r["scene"], r["width"], r["height"])
        if k not in keys:
            keys.append(k)
    for scene, w, h in keys:
        sel = [r for r in runs if (r["scene"], r["width"], r["height"]) == (scene, w, h)]
        tris = max(r.get("triangles_drawn", 0) for r in sel)
        print(f"### {scene}, {w}x{h} ({tris:,} triangles drawn)\n")
        print("| | orbit baseline | orbit fast | ratio | light-sweep baseline | light-sweep fast | ratio |")
        print("|---|---|---|---|---|---|---|")

        def get(scenario, path):
            for r in sel:
                if r["scenario"] == scenario and r["path"] == path:
                    return r
            return None

        names = []
        for r in sel:
            for p in r["passes"]:
                if p["name"] not in names:
                    names.append(p["name"])

        def row(label, pick):
            cells = []
            for scenario in ("orbit", "light"):
                b, f = get(scenario, "baseline"), get(scenario, "fast")
                vb, vf = (pick(b) if b else None), (pick(f) if f else None)
                ratio = f"{vb / vf:.1f}x" if vb and vf else "-"
                cells += [fmt(vb), fmt(vf), ratio]
            print(f"| {label} | " + " | ".join(cells) + " |")

        def pass_ms(name):
            def pick(r):
                for p in r["passes"]:
                    if p["name"] == name:
                        # A pass that ran in k of n frames counts k/n of its median.
                        g = p["gpu"]
                        return g["median_ms"] * g["frames"] / max(r["frames"], 1)
                return None
            return pick

        for n in names:
            row(n, pass_ms(n))
        row("**GPU total**", lambda r: med(r["gpu_total"]))
        row("readback (CPU)", lambda r: med(r["readback"]))
        row("encode (CPU side)", lambda r: med(r["encode"]))
        row("**frame to JPEG**", lambda r: med(r["frame_to_jpeg"]))
        print()


if __name__ == "__main__":
    main()
