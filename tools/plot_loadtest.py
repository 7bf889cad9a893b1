#!/usr/bin/env python3
"""Draws a `bodhi loadtest --json` report as one SVG: aggregate frames/s and connected sessions
over time, per-second input-to-frame latency (p50/p99), and each session's frames/s.

    /usr/bin/python3 tools/plot_loadtest.py report.json [out.svg]

Needs matplotlib (Debian: apt-get install python3-matplotlib; use the system python3 if a pyenv
one lacks it).
"""
import json
import sys

import matplotlib

matplotlib.use("Agg")  # headless: no display on the servers this runs on
import matplotlib.pyplot as plt  # noqa: E402


def main():
    if len(sys.argv) < 2:
        print(__doc__, file=sys.stderr)
        return 2
    src = sys.argv[1]
    out = sys.argv[2] if len(sys.argv) > 2 else src.rsplit(".", 1)[0] + ".svg"
    r = json.load(open(src))
    o, agg, tl = r["options"], r["aggregate"], r["timeline"]
    t = [p["t"] for p in tl]
    window0 = o["ramp_s"] + o["warmup_s"]

    fig, (ax1, ax2, ax3) = plt.subplots(3, 1, figsize=(9, 10), constrained_layout=True)
    title = (f"bodhi loadtest: {o['sessions']} sessions {o['width']}x{o['height']} @ "
             f"{o['rate_hz']:g} inputs/s, REST x{o['rest']}\n{r.get('server') or o['url']}")
    fig.suptitle(title, fontsize=10)

    ax1.plot(t, [p["fps"] for p in tl], label="frames/s (WebSocket, all sessions)")
    if o["rest"]:
        ax1.plot(t, [p["rest_rps"] for p in tl], label="REST responses/s")
    ax1.set_ylabel("per second")
    ax1.set_ylim(bottom=0)
    ax1b = ax1.twinx()
    ax1b.step(t, [p["connected"] for p in tl], where="post", color="grey", alpha=0.6,
              label="connected")
    ax1b.set_ylabel("connected")
    ax1.axvspan(window0, window0 + o["duration_s"], color="green", alpha=0.06,
                label="measured window")
    lines = ax1.get_legend_handles_labels()[0] + ax1b.get_legend_handles_labels()[0]
    ax1.legend(lines, [h.get_label() for h in lines], fontsize=8, loc="lower right")
    ax1.set_xlabel("s")

    ax2.plot(t, [p["p50_ms"] for p in tl], label="p50")
    ax2.plot(t, [p["p99_ms"] for p in tl], label="p99")
    lat = agg["ws"]["latency_ms"]
    ax2.set_title(f"input-to-frame latency, window: p50 {lat['p50']:.1f}  p95 {lat['p95']:.1f}  "
                  f"p99 {lat['p99']:.1f} ms", fontsize=9)
    if o.get("max_p99_ms", -1) >= 0:
        ax2.axhline(o["max_p99_ms"], color="red", linestyle="--", label="--max-p99-ms")
    ax2.set_ylabel("ms")
    ax2.set_ylim(bottom=0)
    ax2.set_xlabel("s")
    ax2.legend(fontsize=8)

    sessions = r["sessions"]
    ax3.bar([s["index"] for s in sessions], [s["fps"] for s in sessions],
            color=["tab:red" if s["errors"] else "tab:blue" for s in sessions])
    if o.get("min_fps", -1) >= 0:
        ax3.axhline(o["min_fps"], color="red", linestyle="--", label="--min-fps")
        ax3.legend(fontsize=8)
    ax3.set_title(f"frames/s per session (red: had errors); aggregate "
                  f"{agg['ws']['fps']:.1f} frames/s, {agg['ws']['bytes_per_s'] / 1e6:.2f} MB/s",
                  fontsize=9)
    ax3.set_xlabel("session")
    ax3.set_ylabel("frames/s")
    fig.savefig(out)
    print(out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
