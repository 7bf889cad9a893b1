#!/usr/bin/env python3
"""Soak test of `bodhi serve`: N clients (64) for a while, each mixing what real and careless
clients do: WebSocket streams with camera input, REST renders, REST sessions joined over a
WebSocket and patched, resizes, and abrupt disconnects (no close frame, mid-frame). Measures the
server's memory (RSS) growth, its open descriptors before and after, and every unexpected answer.

  tools/soak.py --serve 'build/tests/loadtest/bodhi_fake_serve serve' --duration 25  # CI (ctest)
  tools/soak.py --serve 'build/app/bodhi serve' --desc small --duration 30           # CI (ctest)
  tools/soak.py --serve 'build/app/bodhi serve' --desc small --duration 600          # the long one

The server is started by the script (on a free port, with limits raised for 64 local clients) so
that its /proc entries can be read. Exit status 1 when a threshold is missed:
  --max-errors (0): answers other than the expected ones (2xx, 404 after a delete, 429/503 limits)
  --max-rss-growth (0.05): RSS once the clients left vs its floor just after the warm-up
                           (--warmup-fraction of the run), as a fraction
  --max-leaked-fds (0): open descriptors after every client left vs before the first came
Standard library only (a minimal WebSocket client is below)."""
import argparse
import base64
import http.client
import json
import os
import random
import re
import shlex
import socket
import struct
import subprocess
import sys
import threading
import time

ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
ap.add_argument("--serve", required=True, help="server command line (without --port)")
ap.add_argument("--clients", type=int, default=64)
ap.add_argument("--duration", type=float, default=30)
ap.add_argument("--max-errors", type=int, default=0)
ap.add_argument("--max-rss-growth", type=float, default=0.05)
ap.add_argument("--max-leaked-fds", type=int, default=0)
ap.add_argument("--warmup-fraction", type=float, default=1 / 3,
                help="RSS growth is measured from this fraction of the run to its end")
ap.add_argument("--size", type=int, default=64, help="largest image side the clients ask for")
# Small frames a software renderer (llvmpipe, 2 cores) draws ~100 a second of for 64 clients.
SMALL_DESC = {"quality": {"shadow_map_size": 256, "ssao_samples": 4, "lod_pixels": 16},
              "point_lights": {"count": 2}}
ap.add_argument("--desc", default="{}",
                help="FrameDesc fields (a JSON object) every render, session and stream asks for, "
                     f"or 'small': {json.dumps(SMALL_DESC)}")
ap.add_argument("--timeout", type=float, default=30,
                help="seconds a client waits for an answer or a frame before it counts an error")
ap.add_argument("--json", help="write the figures here")
args = ap.parse_args()
desc = SMALL_DESC if args.desc == "small" else json.loads(args.desc)
if not isinstance(desc, dict) or {"width", "height"} & desc.keys():
    sys.exit("soak: --desc must be a JSON object without width/height (the clients pick sizes)")


# --- a minimal WebSocket client (RFC 6455, client side) -----------------------------------------
class Ws:
    def __init__(self, port, target):
        self.s = socket.create_connection(("127.0.0.1", port), timeout=args.timeout)
        key = base64.b64encode(os.urandom(16)).decode()
        self.s.sendall((f"GET {target} HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nUpgrade: websocket\r\n"
                        f"Connection: Upgrade\r\nSec-WebSocket-Key: {key}\r\n"
                        "Sec-WebSocket-Version: 13\r\n\r\n").encode())
        head = b""
        while b"\r\n\r\n" not in head:
            chunk = self.s.recv(4096)
            if not chunk:
                raise ConnectionError("closed during the handshake")
            head += chunk
        self.status = int(head.split(b" ", 2)[1])
        self.buf = head.split(b"\r\n\r\n", 1)[1]

    def send(self, obj):
        data = json.dumps(obj).encode()
        mask = os.urandom(4)
        n = len(data)
        hdr = bytes([0x81]) + (bytes([0x80 | n]) if n < 126 else struct.pack("!BH", 0x80 | 126, n))
        self.s.sendall(hdr + mask + bytes(b ^ mask[i % 4] for i, b in enumerate(data)))

    def _read(self, n):
        while len(self.buf) < n:
            chunk = self.s.recv(65536)
            if not chunk:
                raise ConnectionError("closed")
            self.buf += chunk
        out, self.buf = self.buf[:n], self.buf[n:]
        return out

    def recv(self):
        """(opcode, payload) of the next whole message."""
        payload, opcode = b"", None
        while True:
            b0, b1 = self._read(2)
            n = b1 & 0x7F
            if n == 126:
                n = struct.unpack("!H", self._read(2))[0]
            elif n == 127:
                n = struct.unpack("!Q", self._read(8))[0]
            data = self._read(n)
            op = b0 & 0x0F
            if op >= 8:  # control frames may come between fragments
                if op == 8:
                    return 8, data
                continue
            opcode = op if opcode is None else opcode
            payload += data
            if b0 & 0x80:
                return opcode, payload

    def abort(self):
        # No close frame: what a crashed tab or a lost network looks like.
        self.s.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, struct.pack("ii", 1, 0))
        self.s.close()

    def close(self):
        self.s.close()


# --- the server ----------------------------------------------------------------------------------
cmd = shlex.split(args.serve) + ["--port", "0", "--max-sessions", str(4 * args.clients),
                                 "--max-connections-per-client", str(8 * args.clients),
                                 "--session-idle", "30"]
server = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
port = None
t_end = time.time() + 60
while time.time() < t_end:
    line = server.stdout.readline()
    if not line:
        break
    m = re.search(r"listening on http://[^:]+:(\d+)", line)
    if m:
        port = int(m.group(1))
        break
if port is None:
    server.kill()
    sys.exit("soak: the server did not start")
threading.Thread(target=lambda: server.stdout.read(), daemon=True).start()


def rss_kb():
    with open(f"/proc/{server.pid}/status") as f:
        return int(re.search(r"VmRSS:\s+(\d+)", f.read()).group(1))


def fds():
    return len(os.listdir(f"/proc/{server.pid}/fd"))


lock = threading.Lock()
counts = {"streams": 0, "frames": 0, "renders": 0, "joins": 0, "resizes": 0, "aborts": 0,
          "limited": 0, "errors": 0}
error_samples = []


def note(key, n=1):
    with lock:
        counts[key] += n


def error(what):
    with lock:
        counts["errors"] += 1
        if len(error_samples) < 20:
            error_samples.append(what)


def rest(method, path, body=None):
    c = http.client.HTTPConnection("127.0.0.1", port, timeout=args.timeout)
    try:
        c.request(method, path, json.dumps(body) if body is not None else None,
                  {"Content-Type": "application/json"})
        r = c.getresponse()
        return r.status, r.read()
    finally:
        c.close()


def expect(status, body, ok, what):
    if status in ok:
        return True
    if status in (429, 503):  # a limit answered as documented: not a failure
        note("limited")
        return False
    error(f"{what}: HTTP {status} {body[:120]!r}")
    return False


def size():
    return random.randint(16, args.size), random.randint(16, args.size)


def stream(rng, target="/api/v1/stream", frames=None):
    ws = Ws(port, target)
    if ws.status != 101:
        if ws.status not in (429, 503):
            error(f"upgrade: HTTP {ws.status}")
        else:
            note("limited")
        ws.close()
        return
    note("streams")
    w, h = size()
    # Size and desc in one message, so no frame renders at the default (costly) quality first.
    ws.send({"type": "patch", "seq": 1, "width": w, "height": h, **desc})
    if rng.random() < 0.5:
        ws.send({"type": "stream", "fps": rng.choice([10, 30, 60])})
    if rng.random() < 0.3:
        ws.send({"type": "stages", "stages": rng.sample(["final", "depth", "normals", "ssao"], 2)})
    seq = 1
    for _ in range(frames or rng.randint(3, 15)):
        seq += 1
        if rng.random() < 0.2:
            w, h = size()
            ws.send({"type": "resize", "seq": seq, "width": w, "height": h})
            note("resizes")
        else:
            ws.send({"type": "camera", "seq": seq,
                     "camera": {"eye": [rng.uniform(1, 4), rng.uniform(0.5, 2), rng.uniform(1, 4)]}})
        while True:
            op, data = ws.recv()
            if op == 2:
                note("frames")
                break
            if op == 8:
                error("server closed a stream")
                ws.close()
                return
            msg = json.loads(data)
            if msg.get("type") == "error":
                error(f"stream error: {msg}")
        if rng.random() < 0.05:
            note("aborts")
            ws.abort()  # mid-stream, frames possibly in flight
            return
    if rng.random() < 0.3:
        note("aborts")
        ws.abort()
    else:
        ws.close()


def joined_stream(rng, count=None, **kw):
    """A session made over REST with the desc, streamed over a WebSocket that joins it, deleted."""
    w, h = size()
    st, body = rest("POST", "/api/v1/sessions", {"desc": {**desc, "width": w, "height": h}})
    if not expect(st, body, (201,), "create session"):
        return
    sid = json.loads(body)["id"]
    if count:
        note(count)
    if kw.pop("patch", False):
        st, body = rest("PATCH", f"/api/v1/sessions/{sid}", {"desc": {"exposure": 1.0}})
        expect(st, body, (200,), "patch")
    stream(rng, f"/api/v1/stream?session={sid}", **kw)
    st, body = rest("DELETE", f"/api/v1/sessions/{sid}")
    expect(st, body, (204,), "delete")


def client(i, stop):
    rng = random.Random(i)
    while not stop.is_set():
        try:
            r = rng.random()
            if r < 0.4:
                # A stream that makes its own session renders it at the server's default desc
                # (1280x720, full quality) before the client's first message can arrive, and the
                # renderer keeps render targets of the largest frames it drew: with a --desc
                # (a software renderer) streams join a session made with it instead, so every
                # frame is small and RSS measures leaks, not which frame sizes came last.
                if desc:
                    joined_stream(rng)
                else:
                    stream(rng)
            elif r < 0.7:
                w, h = size()
                st, body = rest("POST", "/api/v1/render", {**desc, "width": w, "height": h,
                                                            "exposure": rng.uniform(0.1, 2)})
                if expect(st, body, (200,), "render"):
                    note("renders")
            else:
                joined_stream(rng, count="joins", patch=True, frames=rng.randint(2, 6))
        except (ConnectionError, socket.timeout, OSError) as e:
            error(f"client {i}: {e!r}")


fds_before = fds()
rss_start = rss_kb()
stop = threading.Event()
threads = [threading.Thread(target=client, args=(i, stop), daemon=True) for i in range(args.clients)]
t0 = time.time()
for t in threads:
    t.start()
samples = []
while time.time() - t0 < args.duration:
    time.sleep(min(1.0, args.duration / 30))
    samples.append((round(time.time() - t0, 1), rss_kb(), fds()))
# Under load RSS jumps by whole render targets for a moment (a frame at a new size or stage set),
# so the warm figure is the floor of a window after the warm-up, not one sample that may be a
# peak and hide a leak; the end figure is taken once the clients have left and the load is gone.
t_warm = args.duration * args.warmup_fraction
window = [r for t, r, _ in samples if t_warm <= t <= t_warm + max(3.0, args.duration / 10)]
rss_warm = min(window) if window else None
stop.set()
for t in threads:
    t.join(timeout=60)
time.sleep(1.0)  # sockets the clients aborted are noticed and closed by the server
fds_after = fds()
rss_end = rss_kb()
st, metrics = rest("GET", "/metrics")
sessions_left = int(re.search(rb"^bodhi_sessions (\d+)", metrics, re.M).group(1))
server.terminate()
exit_code = server.wait(timeout=30)

growth = (rss_end - rss_warm) / rss_warm if rss_warm else 0.0
report = {"clients": args.clients, "duration_s": args.duration, **counts,
          "rss_start_kb": rss_start, "rss_warm_kb": rss_warm, "rss_end_kb": rss_end,
          "rss_growth": round(growth, 4), "fds_before": fds_before, "fds_after": fds_after,
          "sessions_left": sessions_left, "server_exit": exit_code, "errors_seen": error_samples,
          "samples": samples}
print(json.dumps({k: v for k, v in report.items() if k != "samples"}, indent=1))
if args.json:
    with open(args.json, "w") as f:
        json.dump(report, f, indent=1)
failed = []
if counts["errors"] > args.max_errors:
    failed.append(f"{counts['errors']} errors")
if growth > args.max_rss_growth:
    failed.append(f"RSS grew {growth:.1%} after the warm-up")
if fds_after - fds_before > args.max_leaked_fds:
    failed.append(f"{fds_after - fds_before} descriptors left open")
if sessions_left:
    failed.append(f"{sessions_left} sessions left")
if exit_code != 0:
    failed.append(f"server exited {exit_code}")
if counts["frames"] == 0 or counts["renders"] == 0:
    failed.append("no traffic")
print("soak: " + ("FAILED: " + "; ".join(failed) if failed else "ok"))
sys.exit(1 if failed else 0)
