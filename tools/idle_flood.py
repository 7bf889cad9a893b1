#!/usr/bin/env python3
"""Holds N idle TCP connections (default 20000, over several processes: one process may not open
that many descriptors) against a running server and checks that GET /api/v1/health still
answers, and how fast, while they are open.
  tools/idle_flood.py --port 8080 --connections 20000"""
import argparse
import http.client
import multiprocessing
import socket
import sys
import time

ap = argparse.ArgumentParser()
ap.add_argument("--port", type=int, required=True)
ap.add_argument("--connections", type=int, default=20000)
ap.add_argument("--per-process", type=int, default=9000)
ap.add_argument("--hold", type=float, default=15.0, help="seconds to keep them open")
args = ap.parse_args()


def hold(n, ready):
    socks = []
    for _ in range(n):
        try:
            socks.append(socket.create_connection(("127.0.0.1", args.port), timeout=5))
        except OSError:
            break
    ready.put(len(socks))
    time.sleep(args.hold)


if __name__ == "__main__":
    ready = multiprocessing.Queue()
    procs = []
    left = args.connections
    while left > 0:
        n = min(left, args.per_process)
        p = multiprocessing.Process(target=hold, args=(n, ready))
        p.start()
        procs.append(p)
        left -= n
    opened = sum(ready.get(timeout=120) for _ in procs)
    print(f"idle connections opened: {opened}")
    worst, fails = 0.0, 0
    for _ in range(10):
        t0 = time.time()
        try:
            c = http.client.HTTPConnection("127.0.0.1", args.port, timeout=5)
            c.request("GET", "/api/v1/health")
            status = c.getresponse().status
        except OSError as e:
            status = repr(e)
        dt = time.time() - t0
        worst = max(worst, dt)
        fails += status != 200
        print(f"health: {status} in {dt * 1000:.0f} ms")
        time.sleep(0.5)
    for p in procs:
        p.terminate()
    print(f"health failures: {fails}/10, slowest {worst * 1000:.0f} ms")
    sys.exit(1 if fails else 0)
