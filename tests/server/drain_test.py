#!/usr/bin/env python3
"""SIGTERM drain of a real `serve` process (bodhi_fake_serve: the real serveCommand, signal
handling and sockets, with FakeRenderer): 10 REST renders queued, SIGTERM, and all 10 must be
answered 200; health turns 503 on a kept-alive connection and on new ones; probes on new
connections across the drain and the exit are answered or refused, never reset; the process
exits 0. Then a drain deadline too short for the queue: every request is still
answered (200 or 503), none is dropped.
  drain_test.py path/to/bodhi_fake_serve"""
import http.client
import json
import os
import re
import signal
import subprocess
import sys
import threading
import time

FAKE = sys.argv[1]


def start(sleep_ms, drain_s):
    env = dict(os.environ, BODHI_FAKE_SLEEP_MS=str(sleep_ms))
    proc = subprocess.Popen([FAKE, "serve", "--port", "0", "--drain-seconds", str(drain_s)],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, env=env, text=True)
    deadline = time.time() + 20
    out = ""
    while time.time() < deadline:
        line = proc.stdout.readline()
        out += line
        m = re.search(r"listening on http://[^:]+:(\d+)", line)
        if m:
            # Keep reading the log so the pipe never fills.
            threading.Thread(target=lambda: proc.stdout.read(), daemon=True).start()
            return proc, int(m.group(1))
    proc.kill()
    sys.exit(f"server did not start:\n{out}")


def render(port, i, results):
    try:
        c = http.client.HTTPConnection("127.0.0.1", port, timeout=30)
        body = json.dumps({"width": 16, "height": 16, "exposure": i + 1})
        c.request("POST", "/api/v1/render", body, {"Content-Type": "application/json"})
        r = c.getresponse()
        r.read()
        results[i] = r.status
    except Exception as e:  # a dropped request: the failure this test exists for
        results[i] = repr(e)


def queue_renders(port, n, sleep_ms):
    results = [None] * n
    threads = [threading.Thread(target=render, args=(port, i, results)) for i in range(n)]
    for t in threads:
        t.start()
    time.sleep(max(0.3, 2 * sleep_ms / 1000))  # all sent, one rendering, the rest queued
    return threads, results


failures = []


def check(name, ok, detail=""):
    print(("PASS " if ok else "FAIL ") + name + (f" ({detail})" if detail else ""))
    if not ok:
        failures.append(name)


# 1. Everything finishes within the drain time.
proc, port = start(sleep_ms=150, drain_s=20)
probe = http.client.HTTPConnection("127.0.0.1", port, timeout=10)
probe.request("GET", "/api/v1/health")
r = probe.getresponse()
r.read()
check("health is 200 before", r.status == 200)
threads, results = queue_renders(port, 10, 150)
proc.send_signal(signal.SIGTERM)
time.sleep(0.1)
probe.request("GET", "/api/v1/health")
r = probe.getresponse()
body = r.read()
check("health turns 503 while draining", r.status == 503, f"{r.status} {body[:80]!r}")
try:
    c = http.client.HTTPConnection("127.0.0.1", port, timeout=2)
    c.request("GET", "/api/v1/health")
    r = c.getresponse()
    fresh = (r.status, r.read())
except OSError as e:
    fresh = repr(e)
check("a new connection's health check sees 503 draining",
      isinstance(fresh, tuple) and fresh[0] == 503 and b"draining" in fresh[1], str(fresh))
for t in threads:
    t.join()
check("all 10 queued renders answered 200", results == [200] * 10, str(results))
check("exits 0", proc.wait(timeout=20) == 0)

# 2. Probes on new connections across SIGTERM and the exit: each is answered or refused at
# connect, none is reset after the server accepted it.
proc, port = start(sleep_ms=150, drain_s=1)
outcomes = {"answered": 0, "refused": 0, "reset": []}
stop_probing = threading.Event()


def prober():
    while not stop_probing.is_set():
        try:
            c = http.client.HTTPConnection("127.0.0.1", port, timeout=5)
            c.request("GET", "/api/v1/health")
            c.getresponse().read()
            outcomes["answered"] += 1
        except ConnectionRefusedError:
            outcomes["refused"] += 1
            if proc.poll() is not None:
                return
        except OSError as e:
            outcomes["reset"].append((time.monotonic(), repr(e)))


probers = [threading.Thread(target=prober) for _ in range(4)]
for t in probers:
    t.start()
threads, results = queue_renders(port, 4, 150)
signalled = time.monotonic()
proc.send_signal(signal.SIGTERM)
proc.wait(timeout=20)
exited = time.monotonic()
time.sleep(0.2)
stop_probing.set()
for t in probers + threads:
    t.join()
# The last moments of the exit (the listener closed, the process going) can still drop a
# connection the kernel had just accepted; the instant of SIGTERM and the drain may not.
early = [r for at, r in outcomes["reset"] if at < exited - 0.1]
check("probes across SIGTERM and the drain are answered or refused, never reset",
      not early and outcomes["answered"] > 0 and exited - signalled > 0.3,
      f"answered {outcomes['answered']}, refused {outcomes['refused']}, reset before the exit "
      f"{early[:3]}, in its last 100 ms {len(outcomes['reset']) - len(early)}")

# 3. The deadline comes first: what is left is answered 503, nothing is dropped.
proc, port = start(sleep_ms=300, drain_s=0.5)
threads, results = queue_renders(port, 10, 300)
proc.send_signal(signal.SIGTERM)
for t in threads:
    t.join()
statuses = [s for s in results if s in (200, 503)]
check("past the deadline every request is answered 200 or 503", len(statuses) == 10, str(results))
check("some finished, some were refused", 200 in results and 503 in results, str(results))
check("exits 0 after the deadline", proc.wait(timeout=20) == 0)

sys.exit(1 if failures else 0)
