#!/usr/bin/env python3
"""Render time and memory on the real renderer (llvmpipe in CI), small sizes.

1. --max-render-ms: after a few 64x64 frames have calibrated the cost model, a 2048x2048 frame
   with a 64x64 shadow map (seconds on llvmpipe) is refused 413 too_costly, the prediction and
   the budget in the message, without rendering; a 128x128 frame is predicted within a factor
   of 5 of what it took; sky occlusion and EXR encoding raise the prediction.
2. Memory returns: the server's RSS after a 1024x1024 frame and a few small ones is back within
   35 % of the growth the large frame caused.

  render_budget_test.py build/app/bodhi
Standard library only."""
import json
import re
import subprocess
import sys
import threading
import time
import urllib.error
import urllib.request

CHEAP = {"point_lights": {"count": 0},
         "quality": {"shadow_map_size": 64, "sky_occlusion": False, "ssao_samples": 1,
                     "ssao_blur_taps": 0}}
failures = []


def check(ok, what):
    print(("ok   " if ok else "FAIL ") + what, flush=True)
    if not ok:
        failures.append(what)


class Server:
    def __init__(self, exe, *args):
        self.proc = subprocess.Popen([exe, "serve", "--port", "0", *args], stdout=subprocess.PIPE,
                                     stderr=subprocess.STDOUT, text=True)
        self.port = None
        deadline = time.monotonic() + 60
        while self.port is None and time.monotonic() < deadline:
            line = self.proc.stdout.readline()
            if not line:
                raise SystemExit("render_budget_test: the server did not start")
            m = re.search(r"listening on http://[^:]+:(\d+)", line)
            if m:
                self.port = int(m.group(1))
        threading.Thread(target=self.proc.stdout.read, daemon=True).start()
        self.n = 0

    def rss_mb(self):
        with open(f"/proc/{self.proc.pid}/status") as f:
            for line in f:
                if line.startswith("VmRSS"):
                    return int(line.split()[1]) / 1024
        return 0

    def render(self, desc):
        """(status, headers or error JSON); each desc differs, so the frame cache answers none."""
        self.n += 1
        d = {"exposure": 0.3 + 0.001 * self.n, **desc}
        req = urllib.request.Request(f"http://127.0.0.1:{self.port}/api/v1/render",
                                     data=json.dumps(d).encode(),
                                     headers={"Content-Type": "application/json"})
        try:
            with urllib.request.urlopen(req, timeout=120) as r:
                r.read()
                return r.status, r.headers
        except urllib.error.HTTPError as e:
            return e.code, json.loads(e.read())

    def stop(self):
        self.proc.terminate()
        self.proc.wait(timeout=30)


def cheap(side, **more):
    d = {"width": side, "height": side, **CHEAP}
    d["quality"] = {**CHEAP["quality"], **more.pop("quality", {})}
    d.update(more)
    return d


exe = sys.argv[1]

# 1. The budget.
srv = Server(exe, "--max-render-ms", "4000")
try:
    for _ in range(3):
        srv.render(cheap(64))
    status, h = srv.render(cheap(128))
    check(status == 200, f"a 128x128 frame renders ({status})")
    if status == 200:
        predicted = float(h["X-Bodhi-Predicted-Ms"])
        took = float(h["X-Bodhi-Frame-Latency-Ms"]) + float(h["X-Bodhi-Encode-Ms"])
        check(0.2 <= predicted / took <= 5,
              f"128x128: predicted {predicted:.0f} ms, took {took:.0f} ms")
    _, jpeg = srv.render(cheap(64))
    _, sky = srv.render(cheap(64, quality={"sky_occlusion": True, "sky_occlusion_directions": 4,
                                           "sky_occlusion_size": 32}))
    p = {k: float(v["X-Bodhi-Predicted-Ms"]) for k, v in (("jpeg", jpeg), ("sky", sky))}
    check(p["sky"] > p["jpeg"], f"sky occlusion is counted: {p['sky']:.1f} > {p['jpeg']:.1f} ms")
    # Refused at once, so the encode part of the prediction can be read: EXR's is counted.
    encode = {}
    for fmt in ("jpeg", "exr"):
        _, body = srv.render(cheap(2048, format=fmt))
        m = re.search(r"encode (\d+)", body["error"]["message"])
        encode[fmt] = int(m.group(1)) if m else -1
    check(encode["exr"] > encode["jpeg"] > 0, f"the encoders are counted: {encode}")
    t0 = time.monotonic()
    status, body = srv.render(cheap(2048))
    answered = time.monotonic() - t0
    message = body["error"]["message"] if status != 200 else ""
    check(status == 413 and body["error"]["code"] == "too_costly",
          f"2048x2048 with a 64x64 shadow map: {status} {message}")
    m = re.search(r"predicted (\d+) ms", message)
    check(bool(m) and int(m.group(1)) > 4000 and "budget of 4000 ms" in message,
          "the message gives the prediction and the budget")
    check(answered < 1.0, f"refused before rendering ({answered:.2f} s)")
finally:
    srv.stop()

# 2. Memory after a large frame.
srv = Server(exe, "--max-render-ms", "1000000")
try:
    for _ in range(2):
        srv.render(cheap(64))
    before = srv.rss_mb()
    status, _ = srv.render(cheap(1024))
    peak = srv.rss_mb()
    for _ in range(4):
        srv.render(cheap(64))
    time.sleep(0.5)
    after = srv.rss_mb()
    print(f"RSS: {before:.0f} MB before, {peak:.0f} after 1024x1024, {after:.0f} after 64x64 ones")
    check(status == 200 and peak - before >= 20, "the large frame took memory")
    check(after <= before + 0.35 * (peak - before), "it was given back")
finally:
    srv.stop()

sys.exit(1 if failures else 0)
