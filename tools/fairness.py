#!/usr/bin/env python3
"""A victim session's frame rate on a real `bodhi serve` with nothing beside it, with a busy
well-behaved stream beside it (64x64 at 240 fps, reading), and with a flooder beside it (40,000
camera messages a second, or --unpaced as fast as the socket takes them, reading its frames). Windows in the order none, busy, flood and then
reversed, --reps times; prints the victim's fps per window and the medians of flood/none and
busy/none. The CI test of the < 5 % bound is tests/server/FairnessTest.cpp (FakeRenderer); this
is the same question asked of the real renderer (docs/security.md#fairness).

  tools/fairness.py build/app/bodhi --fps 10    # a victim within its share: rate unchanged
  tools/fairness.py build/app/bodhi --fps 240   # a victim that wants the whole render thread

Frames are small (tools/soak.py's --desc small) so llvmpipe can serve them. Standard library only.
"""
import argparse
import base64
import json
import os
import re
import socket
import statistics
import struct
import subprocess
import threading
import time

ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
ap.add_argument("bodhi", help="the bodhi executable")
ap.add_argument("--fps", type=float, default=10, help="the victim's stream rate")
ap.add_argument("--reps", type=int, default=5)
ap.add_argument("--window", type=float, default=3.0, help="seconds counted per window")
ap.add_argument("--json", help="write the figures here")
ap.add_argument("--unpaced", action="store_true",
                help="flood as fast as the socket takes it, not 40,000 a second")
args = ap.parse_args()

SMALL = {"quality": {"shadow_map_size": 256, "ssao_samples": 4, "lod_pixels": 16},
         "point_lights": {"count": 2}}

srv = subprocess.Popen([args.bodhi, "serve", "--port", "0"], stdout=subprocess.PIPE,
                       stderr=subprocess.STDOUT, text=True)
port = None
while port is None:
    line = srv.stdout.readline()
    if not line:
        raise SystemExit("fairness: the server did not start")
    m = re.search(r"listening on http://[^:]+:(\d+)", line)
    if m:
        port = int(m.group(1))
threading.Thread(target=lambda: srv.stdout.read(), daemon=True).start()


def frame(obj):
    """A masked client text frame."""
    data = json.dumps(obj).encode()
    n, mask = len(data), os.urandom(4)
    hdr = bytes([0x81]) + (bytes([0x80 | n]) if n < 126 else struct.pack("!BH", 0x80 | 126, n))
    return hdr + mask + bytes(b ^ mask[i % 4] for i, b in enumerate(data))


def connect():
    s = socket.create_connection(("127.0.0.1", port))
    key = base64.b64encode(os.urandom(16)).decode()
    s.sendall((f"GET /api/v1/stream HTTP/1.1\r\nHost: 127.0.0.1\r\nUpgrade: websocket\r\n"
               f"Connection: Upgrade\r\nSec-WebSocket-Key: {key}\r\n"
               "Sec-WebSocket-Version: 13\r\n\r\n").encode())
    head = b""
    while b"\r\n\r\n" not in head:
        head += s.recv(1)
    return s


class Reader:
    """Reads a socket's server messages on a thread, noting when each binary one (frame) came."""

    def __init__(self, s):
        self.s, self.buf, self.times = s, b"", []
        threading.Thread(target=self.run, daemon=True).start()

    def need(self, n):
        while len(self.buf) < n:
            chunk = self.s.recv(65536)
            if not chunk:
                raise ConnectionError
            self.buf += chunk

    def run(self):
        try:
            while True:
                self.need(2)
                b0, n, off = self.buf[0], self.buf[1] & 0x7F, 2
                if n == 126:
                    self.need(4)
                    n, off = struct.unpack("!H", self.buf[2:4])[0], 4
                elif n == 127:
                    self.need(10)
                    n, off = struct.unpack("!Q", self.buf[2:10])[0], 10
                self.need(off + n)
                self.buf = self.buf[off + n:]
                if b0 & 0x0F == 2:
                    self.times.append(time.monotonic())
        except (ConnectionError, OSError):
            pass


victim = connect()
victim_frames = Reader(victim)
victim.sendall(frame({"type": "patch", "width": 32, "height": 32, **SMALL}) +
               frame({"type": "stream", "fps": args.fps}))
busy = connect()
Reader(busy)
busy.sendall(frame({"type": "patch", "width": 64, "height": 64, **SMALL}))
batch = b"".join(frame({"type": "camera", "camera": {"fov_deg": 20 + i % 90}}) for i in range(200))
mode = "none"
sent = 0


def flooder():
    """Each flood window gets a fresh socket (a small send buffer: a server that stops reading
    blocks it soon), reset when the window ends, so nothing it sent is still read after it."""
    global sent
    while True:
        if mode != "flood":
            time.sleep(0.005)
            continue
        s = socket.socket()
        s.setsockopt(socket.SOL_SOCKET, socket.SO_SNDBUF, 16384)
        s.connect(("127.0.0.1", port))
        key = base64.b64encode(os.urandom(16)).decode()
        s.sendall((f"GET /api/v1/stream HTTP/1.1\r\nHost: 127.0.0.1\r\nUpgrade: websocket\r\n"
                   f"Connection: Upgrade\r\nSec-WebSocket-Key: {key}\r\n"
                   "Sec-WebSocket-Version: 13\r\n\r\n").encode())
        head = b""
        while b"\r\n\r\n" not in head:
            head += s.recv(1)
        Reader(s)
        s.sendall(frame({"type": "patch", "width": 64, "height": 64, **SMALL}))
        try:
            while mode == "flood":
                s.sendall(batch)
                sent += 200
                if not args.unpaced:
                    time.sleep(0.005)  # 200 messages per 5 ms
        except OSError:
            pass
        s.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, struct.pack("ii", 1, 0))
        s.close()


threading.Thread(target=flooder, daemon=True).start()
time.sleep(3)  # first frames, shader and target set-up
fps = {"none": [], "busy": [], "flood": []}
for rep in range(args.reps):
    for m in (["none", "busy", "flood"] if rep % 2 == 0 else ["flood", "busy", "none"]):
        busy.sendall(frame({"type": "stream", "fps": 240 if m == "busy" else 0}))
        mode = m
        time.sleep(1.0)  # settle
        t0 = time.monotonic()
        sent0 = sent
        time.sleep(args.window)
        if m == "flood":
            fps.setdefault("flood_sent_per_s", []).append((sent - sent0) / args.window)
        fps[m].append(sum(1 for t in victim_frames.times if t0 <= t < t0 + args.window) / args.window)
mode = "none"
srv.terminate()
srv.wait(timeout=30)
report = {"victim_fps_asked": args.fps, "unpaced": args.unpaced, "victim_fps": fps,
          "median_fps": {m: statistics.median(v) for m, v in fps.items()},
          "flood_over_none": statistics.median(f / n for f, n in zip(fps["flood"], fps["none"]) if n),
          "busy_over_none": statistics.median(b / n for b, n in zip(fps["busy"], fps["none"]) if n)}
print(json.dumps(report, indent=1))
if args.json:
    with open(args.json, "w") as f:
        json.dump(report, f, indent=1)
