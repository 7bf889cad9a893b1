#!/usr/bin/env python3
"""A slow link, for real: `bodhi serve` (the real renderer) and a WebSocket client in a private
network namespace whose loopback is rate-limited by a token bucket (tc tbf), as a home link is.

One H.264 session and one JPEG session are measured without the limit, then on a link too slow
for the JPEG frames as asked (its rate is set from what the JPEG session sent unthrottled). Passes
when the video session keeps >= 0.8 of its unthrottled frame rate and >= 0.6 of its bitrate (the
link carries at least 1.6x it) with a bounded input-to-frame p95, and the JPEG session adapts (lower quality or scale) and keeps >= 0.6 of its rate.

Needs root and permission for `unshare -n` (CI runs as root); elsewhere it says why and exits 77,
which ctest reports as skipped.

usage: slow_link_test.py BODHI [--size WxH] [--seconds S] [--json OUT]
"""
import argparse
import asyncio
import json
import math
import os
import re
import shutil
import struct
import subprocess
import sys
import tempfile
import time

SKIP = 77
HEADER_MIN = 64


def skip(why):
    print(f"SKIP: {why}")
    return SKIP


def start_server(bodhi, log):
    proc = subprocess.Popen([bodhi, "serve", "--port", "0", "--max-sessions", "4"],
                            stdout=log, stderr=subprocess.STDOUT)
    deadline = time.time() + 90
    while time.time() < deadline:
        if proc.poll() is not None:
            raise SystemExit(f"server exited: {open(log.name).read()[-2000:]}")
        m = re.search(r"listening on http://([\d.]+):(\d+)", open(log.name).read())
        if m:
            return proc, int(m.group(2))
        time.sleep(0.1)
    raise SystemExit("server did not start")


def parse_header(buf):
    if len(buf) < HEADER_MIN or buf[:4] != b"BODH":
        raise ValueError("not a BODH frame")
    size = struct.unpack_from("<H", buf, 6)[0]
    seq = struct.unpack_from("<Q", buf, 16)[0]
    stage, fmt = buf[24], buf[25]
    width, height = struct.unpack_from("<II", buf, 28)
    flags = struct.unpack_from("<I", buf, 64)[0] if size >= 72 else 1
    return {"seq": seq, "format": fmt, "width": width, "height": height, "flags": flags,
            "bytes": len(buf) - size}


async def measure(port, fmt, size, seconds, warmup):
    """Streams `fmt` at `size` with a camera orbit of 20 inputs/s; returns frames/s, Mbit/s,
    input-to-frame percentiles and what the server's link adaptation says."""
    import websockets  # python3-websockets
    w, h = size
    # Cheap knobs: llvmpipe renders more frames, so the rates compared are steadier.
    quality = {"shadow_map_size": 512, "ssao_samples": 4, "sky_occlusion": False,
               "poisson_taps": 4}
    sent_at, latencies, frames, nbytes = {}, [], [], 0
    first_key = None
    async with websockets.connect(f"ws://127.0.0.1:{port}/api/v1/stream", subprotocols=["bodhi"],
                                  max_size=None, ping_interval=None) as ws:
        await ws.send(json.dumps({"type": "patch", "seq": 1, "width": w, "height": h,
                                  "format": fmt, "quality": quality}))
        await ws.send(json.dumps({"type": "stream", "fps": 30}))
        sent_at[1] = time.monotonic()
        t0 = time.monotonic()
        end = t0 + warmup + seconds
        seq = 1

        async def inputs():
            nonlocal seq
            while time.monotonic() < end:
                await asyncio.sleep(0.05)
                seq += 1
                angle = 0.05 * seq
                sent_at[seq] = time.monotonic()
                await ws.send(json.dumps({"type": "camera", "seq": seq, "camera": {
                    "eye": [2.6 * math.cos(angle), 1.3, 2.6 * math.sin(angle)]}}))

        feeder = asyncio.ensure_future(inputs())
        answered = 0
        stats = None
        while True:
            now = time.monotonic()
            if now >= end:
                break
            try:
                msg = await asyncio.wait_for(ws.recv(), timeout=max(0.01, end - now))
            except asyncio.TimeoutError:
                break
            if isinstance(msg, str):
                j = json.loads(msg)
                if j.get("type") == "error":
                    raise SystemExit(f"server error: {j}")
                if j.get("type") == "stats":
                    stats = j
                continue
            f = parse_header(msg)
            at = time.monotonic()
            if f["seq"] < 1:
                continue  # rendered from the socket's default desc, before the patch
            if first_key is None:
                first_key = bool(f["flags"] & 1)
            if f["format"] != (3 if fmt == "h264" else 0):
                raise SystemExit(f"asked {fmt}, got format {f['format']}")
            for s in range(answered + 1, f["seq"] + 1):
                if s in sent_at and at - t0 >= warmup:
                    latencies.append(1000.0 * (at - sent_at[s]))
            answered = max(answered, f["seq"])
            if at - t0 >= warmup:
                frames.append((at, f["width"], f["height"]))
                nbytes += f["bytes"]
        feeder.cancel()
        await ws.send(json.dumps({"type": "stats"}))
        try:
            while stats is None:
                msg = await asyncio.wait_for(ws.recv(), timeout=5)
                if isinstance(msg, str) and json.loads(msg).get("type") == "stats":
                    stats = json.loads(msg)
        except asyncio.TimeoutError:
            pass
    latencies.sort()

    def pct(p):
        return latencies[min(len(latencies) - 1, int(p * len(latencies)))] if latencies else None

    return {"format": fmt, "fps": len(frames) / seconds, "mbit_s": nbytes * 8 / seconds / 1e6,
            "kb_frame": nbytes / max(1, len(frames)) / 1000, "p50_ms": pct(0.5),
            "p95_ms": pct(0.95), "first_key": first_key,
            "smallest": min((fw * fh for _, fw, fh in frames), default=0),
            "link": (stats or {}).get("link", {}), "socket": (stats or {}).get("socket", {})}


def tc(*args):
    subprocess.run(["tc", *args], check=True)


def inside(args):
    subprocess.run(["ip", "link", "set", "lo", "mtu", "1500", "up"], check=True)
    size = tuple(int(v) for v in args.size.split("x"))
    with tempfile.NamedTemporaryFile("w+", suffix=".log") as log:
        proc, port = start_server(args.bodhi, log)
        try:
            run = lambda fmt, s=args.seconds: asyncio.run(measure(port, fmt, size, s, args.warmup))
            run("jpeg", 1.0)  # the first frames at these knobs draw the scene's maps: not measured
            free = {"h264": run("h264"), "jpeg": run("jpeg")}
            # Too slow for the JPEG frames as asked; several times what the video stream needs.
            rate = max(0.5 * free["jpeg"]["mbit_s"], 1.6 * free["h264"]["mbit_s"], 0.3)
            tc("qdisc", "add", "dev", "lo", "root", "tbf", "rate", f"{int(rate * 1000)}kbit",
               "burst", "64kbit", "latency", "100ms")
            slow = {"h264": run("h264"), "jpeg": run("jpeg")}
        finally:
            proc.terminate()
            proc.wait(timeout=20)
    result = {"size": args.size, "link_mbit_s": rate, "unthrottled": free, "throttled": slow}
    print(f"link {rate:.2f} Mbit/s (tbf), {args.size}, {args.seconds} s each")
    print(f"{'':10} {'fps':>6} {'Mbit/s':>7} {'KB/frame':>9} {'p50 ms':>7} {'p95 ms':>7}  link")
    for name, r in [(f"{k} free", free[k]) for k in free] + [(f"{k} slow", slow[k]) for k in slow]:
        print(f"{name:10} {r['fps']:6.1f} {r['mbit_s']:7.2f} {r['kb_frame']:9.1f} "
              f"{r['p50_ms'] or 0:7.0f} {r['p95_ms'] or 0:7.0f}  {json.dumps(r['link'])}")
    if args.json:
        json.dump(result, open(args.json, "w"), indent=1)
    failures = []
    if free["jpeg"]["mbit_s"] <= rate:
        failures.append("the link is not slower than the JPEG stream: nothing to adapt to")
    if slow["h264"]["fps"] < 0.8 * free["h264"]["fps"]:
        failures.append(f"h264 kept {slow['h264']['fps']:.1f} of {free['h264']['fps']:.1f} fps")
    bound = max(2.0 * (free["h264"]["p95_ms"] or 0), (free["h264"]["p95_ms"] or 0) + 250.0)
    if slow["h264"]["p95_ms"] is None or slow["h264"]["p95_ms"] > bound:
        failures.append(f"h264 input->frame p95 {slow['h264']['p95_ms']} ms over {bound:.0f}")
    # The link carries at least 1.6x the unthrottled video stream: adapting to it must not starve the
    # frames (the encoder's budget a frame follows the rate frames really come at, not 30/s).
    if slow["h264"]["mbit_s"] < 0.6 * free["h264"]["mbit_s"]:
        failures.append(f"h264 sent {slow['h264']['mbit_s']:.2f} of {free['h264']['mbit_s']:.2f}"
                        " Mbit/s through a link that carries at least 1.6x it")
    if not (free["h264"]["first_key"] and slow["h264"]["first_key"]):
        failures.append("a video stream did not start with a key frame")
    if slow["jpeg"]["fps"] < 0.6 * free["jpeg"]["fps"]:
        failures.append(f"jpeg kept {slow['jpeg']['fps']:.1f} of {free['jpeg']['fps']:.1f} fps")
    jl = slow["jpeg"]["link"]
    if not (jl.get("jpeg_quality", 85) < 85 or jl.get("scale", 1.0) < 1.0):
        failures.append(f"the JPEG session did not adapt: {jl}")
    for f in failures:
        print("FAIL:", f)
    print("1 passed, 0 failed" if not failures else "0 passed, 1 failed")
    return 1 if failures else 0


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("bodhi")
    ap.add_argument("--size", default="320x180")
    ap.add_argument("--seconds", type=float, default=5.0)
    ap.add_argument("--warmup", type=float, default=2.0)
    ap.add_argument("--json")
    ap.add_argument("--attempts", type=int, default=3,
                    help="fresh namespaces to try before failing (the last one's verdict counts)")
    args = ap.parse_args()
    if os.environ.get("BODHI_IN_NETNS") == "1":
        return inside(args)
    if os.geteuid() != 0:
        return skip("needs root for a private network namespace (unshare -n) and tc")
    for tool in ("unshare", "ip", "tc"):
        if not shutil.which(tool):
            return skip(f"{tool} is not installed")
    if subprocess.run(["unshare", "-n", "true"], capture_output=True).returncode != 0:
        return skip("network namespaces are not permitted here (unshare -n failed)")
    try:
        import websockets  # noqa: F401
    except ImportError:
        return skip("python3-websockets is not installed")
    env = dict(os.environ, BODHI_IN_NETNS="1")
    # Each attempt is a fresh namespace and server: on a busy 2-core machine the client itself can
    # read slowly enough to look like a slow link; a failure is printed and tried again.
    rc = 1
    for attempt in range(1, max(args.attempts, 1) + 1):
        rc = subprocess.run(["unshare", "-n", sys.executable, os.path.abspath(__file__),
                             *sys.argv[1:]], env=env).returncode
        if rc == 0:
            break
        print(f"attempt {attempt} of {args.attempts} failed", flush=True)
    return rc


if __name__ == "__main__":
    sys.exit(main())
