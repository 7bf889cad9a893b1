#!/usr/bin/env python3
"""Two bodhi backends (FakeRenderer) behind nginx from deploy/run-local.sh, on loopback.

New sessions land on both backends; a session's REST and WebSocket requests stay on the backend
that created it; killing one backend gives its clients a clean error (a closed stream, then
502 backend_unavailable as JSON) while new sessions go to the survivor. Exit 77 (ctest: skipped)
when nginx is not installed. Every process started here is stopped in every path.
"""
import argparse
import http.client
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time

FAILURES = []


def check(cond, what):
    print(("ok   " if cond else "FAIL ") + what, flush=True)
    if not cond:
        FAILURES.append(what)
    return cond


def free_ports(n):
    socks, ports = [], []
    for _ in range(n):
        s = socket.socket()
        s.bind(("127.0.0.1", 0))
        socks.append(s)
        ports.append(s.getsockname()[1])
    for s in socks:
        s.close()
    return ports


def request(port, method, path, body=None, timeout=5):
    c = http.client.HTTPConnection("127.0.0.1", port, timeout=timeout)
    try:
        c.request(method, path, body=json.dumps(body) if body is not None else None,
                  headers={"Content-Type": "application/json"})
        r = c.getresponse()
        data = r.read()
        return r.status, dict(r.getheaders()), data
    finally:
        c.close()


def upgrade(port, target):
    """A raw WebSocket upgrade: the status line and headers of the answer, then hang up."""
    s = socket.create_connection(("127.0.0.1", port), timeout=5)
    try:
        s.sendall((f"GET {target} HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nUpgrade: websocket\r\n"
                   "Connection: Upgrade\r\nSec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n"
                   "Sec-WebSocket-Version: 13\r\n\r\n").encode())
        data = b""
        while b"\r\n\r\n" not in data:
            chunk = s.recv(4096)
            if not chunk:
                break
            data += chunk
        head = data.split(b"\r\n\r\n")[0].decode(errors="replace").split("\r\n")
        status = int(head[0].split()[1])
        headers = {k.strip().lower(): v.strip() for k, v in
                   (line.split(":", 1) for line in head[1:] if ":" in line)}
        return status, headers
    finally:
        s.close()


def backend_port(headers):
    addr = headers.get("X-Bodhi-Backend") or headers.get("x-bodhi-backend") or ""
    # With a retry nginx lists every address it tried: "a:1, b:2"; the last one answered.
    return int(addr.split(",")[-1].strip().rsplit(":", 1)[1]) if ":" in addr else None


def loadtest(args, lb, out, duration, sessions=4):
    return subprocess.Popen(
        [args.bodhi, "loadtest", "--url", f"http://127.0.0.1:{lb}", "--sessions", str(sessions),
         "--rate", "20", "--size", "64x36", "--duration", str(duration), "--warmup", "0.3",
         "--quiet", "--json", out], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bodhi", required=True)
    ap.add_argument("--fake-serve", required=True)
    ap.add_argument("--run-local", required=True)
    args = ap.parse_args()
    nginx = shutil.which("nginx") or ("/usr/sbin/nginx" if os.path.exists("/usr/sbin/nginx") else None)
    if not nginx:
        print("nginx not installed (tools/setup.sh deps installs nginx-light): skipped")
        return 77

    tmp = tempfile.mkdtemp(prefix="bodhi-nginx-test.")
    lb, base = free_ports(1)[0], None
    # Two consecutive free ports for the backends.
    for _ in range(50):
        p = free_ports(1)[0]
        if p + 1 < 65536 and p != lb and p + 1 != lb:
            try:
                s = socket.socket()
                s.bind(("127.0.0.1", p + 1))
                s.close()
                base = p
                break
            except OSError:
                pass
    env = dict(os.environ, BODHI_BIN=args.fake_serve, BODHI_LB_PORT=str(lb),
               BODHI_BACKEND_PORT=str(base), BODHI_RUN_DIR=os.path.join(tmp, "run"),
               BODHI_NGINX=nginx, BODHI_FAKE_SLEEP_MS="3", BODHI_READY_TIMEOUT="20")
    os.makedirs(env["BODHI_RUN_DIR"])
    lb_proc = subprocess.Popen(["bash", args.run_local, "2"], env=env, stdout=subprocess.PIPE,
                               stderr=subprocess.STDOUT, text=True, start_new_session=True)
    children = []
    try:
        deadline = time.time() + 30
        ready = False
        while time.time() < deadline:
            line = lb_proc.stdout.readline()
            if not line:
                break
            print("  | " + line.rstrip())
            if line.startswith("bodhi-lb: ready"):
                ready = True
                break
        if not check(ready, "run-local.sh started 2 backends and nginx"):
            return 1
        backends = {}
        with open(os.path.join(env["BODHI_RUN_DIR"], "backends")) as f:
            for line in f:
                tag, port, pid = line.split()
                backends[tag] = (int(port), int(pid))
        port_of = {tag: port for tag, (port, _) in backends.items()}

        # 1. New sessions land on both backends.
        ids = []
        for _ in range(6):
            st, h, body = request(lb, "POST", "/api/v1/sessions", {"fps": 0})
            if st == 201:
                ids.append(json.loads(body)["id"])
        check(len(ids) == 6, "6 sessions created through nginx")
        tags = {i.split("-")[0] for i in ids}
        check(tags == {"b0", "b1"}, f"new sessions landed on both backends ({sorted(tags)})")

        # 2. A session's requests stay on its backend: REST GET/PATCH and the WebSocket join.
        stayed = True
        for sid in ids:
            tag = sid.split("-")[0]
            for _ in range(3):
                st, h, _ = request(lb, "GET", f"/api/v1/sessions/{sid}")
                stayed &= st == 200 and backend_port(h) == port_of[tag]
            st, h, _ = request(lb, "PATCH", f"/api/v1/sessions/{sid}", {"desc": {"exposure": 1.5}})
            stayed &= st == 200 and backend_port(h) == port_of[tag]
            st, h = upgrade(lb, f"/api/v1/stream?session={sid}")
            stayed &= st == 101 and backend_port(h) == port_of[tag]
        check(stayed, "every GET, PATCH and WebSocket join reached the session's own backend")
        st, _, body = request(lb, "GET", "/api/v1/sessions/b9-0123456789abcdef")
        check(st == 404 and b"unknown_session" in body, "a tag no backend has: 404 unknown_session")

        # 3. Streams through nginx: bodhi loadtest sees frames on both backends.
        out = os.path.join(tmp, "steady.json")
        p = loadtest(args, lb, out, 1.5)
        children.append(p)
        text, _ = p.communicate(timeout=30)
        r = json.load(open(out)) if os.path.exists(out) else {}
        ok = p.returncode == 0 and r.get("aggregate", {}).get("errors", 1) == 0
        check(ok, "loadtest through nginx: exit 0, no errors" + ("" if ok else "\n" + text))
        stags = {s["session"].split("-")[0] for s in r.get("sessions", []) if s["session"]}
        check(stags == {"b0", "b1"} and all(s["frames"] > 0 for s in r.get("sessions", [])),
              f"streamed sessions on both backends, every one got frames ({sorted(stags)})")

        # 4. Kill b0 while sessions stream.
        out = os.path.join(tmp, "kill.json")
        p = loadtest(args, lb, out, 4)
        children.append(p)
        time.sleep(2.0)
        os.kill(backends["b0"][1], signal.SIGKILL)  # a crash, not a clean stop
        t_kill = time.time()
        text, _ = p.communicate(timeout=30)
        r = json.load(open(out)) if os.path.exists(out) else {"sessions": []}
        on0 = [s for s in r["sessions"] if s["session"].startswith("b0-")]
        on1 = [s for s in r["sessions"] if s["session"].startswith("b1-")]
        check(on0 and all(s["errors"] >= 1 and s["last_error"] for s in on0),
              "streams on the killed backend ended with an error: " +
              "; ".join(s["last_error"] for s in on0))
        check(on1 and all(s["errors"] == 0 and s["frames"] > 0 for s in on1),
              "streams on the survivor carried on without error")
        check(time.time() - t_kill < 10, "the loadtest finished on time after the kill")

        t0 = time.time()
        dead = [i for i in ids if i.startswith("b0-")]
        st, h, body = request(lb, "GET", f"/api/v1/sessions/{dead[0]}")
        err = json.loads(body).get("error", {}) if body.startswith(b"{") else {}
        check(st == 502 and err.get("code") == "backend_unavailable" and time.time() - t0 < 3,
              f"a REST call for a session of the dead backend: 502 backend_unavailable ({st})")
        st, h = upgrade(lb, f"/api/v1/stream?session={dead[0]}")
        check(st == 502, f"joining a stream of the dead backend: 502 ({st})")
        landed = []
        for _ in range(4):
            st, h, body = request(lb, "POST", "/api/v1/sessions", {})
            landed.append(json.loads(body)["id"].split("-")[0] if st == 201 else str(st))
        check(landed == ["b1"] * 4, f"new sessions go to the survivor ({landed})")
        st, h = upgrade(lb, "/api/v1/stream")
        check(st == 101 and backend_port(h) == port_of["b1"], "a new stream goes to the survivor")
        for sid in (i for i in ids if i.startswith("b1-")):
            st, _, _ = request(lb, "GET", f"/api/v1/sessions/{sid}")
            check(st == 200, f"the survivor's session {sid} is still there")
    finally:
        for c in children:
            if c.poll() is None:
                c.kill()
                c.wait()
        if lb_proc.poll() is None:
            lb_proc.send_signal(signal.SIGTERM)  # run-local.sh stops nginx and the backends
            try:
                lb_proc.wait(timeout=15)
            except subprocess.TimeoutExpired:
                os.killpg(lb_proc.pid, signal.SIGKILL)  # the group this test created
                lb_proc.wait()
        rest = lb_proc.stdout.read() if lb_proc.stdout else ""
        if rest:
            print("  | " + rest.rstrip().replace("\n", "\n  | "))
        shutil.rmtree(tmp, ignore_errors=True)
    print("FAILED: " + "; ".join(FAILURES) if FAILURES else "PASSED")
    return 1 if FAILURES else 0


if __name__ == "__main__":
    sys.exit(main())
