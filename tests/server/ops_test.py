#!/usr/bin/python3
"""What operators and API clients rely on, against a real `serve` process (bodhi_fake_serve: the
real serveCommand, sockets and routes with FakeRenderer).

  ops_test.py lint                          Redocly's recommended lint of protocol/openapi.yaml
                                            (tools/openapi/redocly.yaml): no error, no warning
  ops_test.py openapi FAKE_SERVE            every endpoint's live answers, errors included,
                                            validated against protocol/openapi.yaml as served
  ops_test.py metrics FAKE_SERVE PROMTOOL   `promtool check metrics` on a live /metrics; the
                                            Grafana dashboard's queries name metrics that exist
  ops_test.py logs FAKE_SERVE               --log-format json: every line JSON, one access line
                                            per request and per WebSocket session, no secrets
Debian's python3 (python3-yaml, python3-jsonschema): run as /usr/bin/python3."""
import base64
import copy
import http.client
import json
import os
import re
import socket
import subprocess
import sys
import tempfile
import threading
import time

import jsonschema
import yaml

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
failures = []


def check(ok, what):
    print(("PASS " if ok else "FAIL ") + what)
    if not ok:
        failures.append(what)


def start(fake, *flags, env=None):
    e = dict(os.environ, **(env or {}))
    proc = subprocess.Popen([fake, "serve", "--port", "0", *flags], stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, env=e, text=True)
    lines = []
    deadline = time.time() + 20
    while time.time() < deadline:
        line = proc.stdout.readline()
        if not line:
            break
        lines.append(line)
        m = re.search(r"listening on http://[^:]+:(\d+)", line)
        if m:
            def drain():
                for l in proc.stdout:
                    lines.append(l)
            t = threading.Thread(target=drain, daemon=True)
            t.start()
            return proc, int(m.group(1)), lines, t
    proc.kill()
    sys.exit("server did not start:\n" + "".join(lines))


def request(port, method, path, body=None, headers=None):
    c = http.client.HTTPConnection("127.0.0.1", port, timeout=20)
    h = {"Content-Type": "application/json"} if body is not None else {}
    h.update(headers or {})
    c.request(method, path, None if body is None else json.dumps(body) if not isinstance(
        body, str) else body, h)
    r = c.getresponse()
    data = r.read()
    c.close()
    return r.status, {k.lower(): v for k, v in r.getheaders()}, data


# --- openapi ---------------------------------------------------------------------------------

def openapi_to_jsonschema(node):
    """OpenAPI 3.0 schemas are draft-4 JSON Schema but for `nullable`; response objects are made
    strict (additionalProperties false where properties are listed), so a field the server sends
    that the spec does not name fails the test."""
    if isinstance(node, list):
        return [openapi_to_jsonschema(n) for n in node]
    if not isinstance(node, dict):
        return node
    out = {k: openapi_to_jsonschema(v) for k, v in node.items()}
    if out.pop("nullable", False) and "type" in out:
        out = {"anyOf": [out, {"type": "null"}]}
    if out.get("type") == "object" and "properties" in out and "additionalProperties" not in out:
        out["additionalProperties"] = False
    return out


class Spec:
    def __init__(self, text):
        self.doc = yaml.safe_load(text)
        self.schema_root = openapi_to_jsonschema(self.doc)
        self.resolver = jsonschema.RefResolver.from_schema(self.schema_root)
        self.seen = set()

    def deref(self, node):
        while isinstance(node, dict) and "$ref" in node:
            node = self.resolver.resolve(node["$ref"])[1]
        return node

    def template(self, path):
        for t in self.doc["paths"]:
            if re.fullmatch(re.sub(r"\{[^}]+\}", "[^/]+", t), path):
                return t
        return None

    def validate_body(self, schema, value, what):
        try:
            jsonschema.Draft4Validator(schema, resolver=self.resolver).validate(value)
            return True
        except jsonschema.ValidationError as e:
            check(False, f"{what}: {e.message} at {list(e.absolute_path)}")
            return False

    def check_response(self, method, path, status, headers, body, what):
        t = self.template(path.split("?")[0])
        if t is None:
            return check(False, f"{what}: {path} is not in the spec")
        ops = self.doc["paths"][t]
        op = ops.get(method.lower())
        if op is None:
            # A method the path does not have: 405 with Allow naming exactly the spec's methods.
            resp = self.deref(self.doc["components"]["responses"]["MethodNotAllowed"])
            documented = {m.upper() for m in ops if m in ("get", "post", "patch", "delete", "put")}
            allow = {m.strip() for m in headers.get("allow", "").split(",") if m.strip()}
            check(status == 405 and allow == documented,
                  f"{what}: 405 with Allow {sorted(allow)} = the spec's {sorted(documented)}")
        else:
            self.seen.add((t, method.lower()))
            resp = op["responses"].get(str(status))
            if resp is None:
                return check(False, f"{what}: status {status} not documented for {method} {t}")
            resp = self.deref(resp)
        for name, h in resp.get("headers", {}).items():
            if self.deref(h).get("required"):
                check(name.lower() in headers, f"{what}: required header {name}")
        content = resp.get("content")
        if not content:
            return check(len(body) == 0, f"{what}: {status} has no body, as documented")
        ctype = headers.get("content-type", "").split(";")[0].strip()
        media = content.get(ctype)
        if media is None:
            return check(False, f"{what}: content type {ctype!r} not in {list(content)}")
        if ctype == "application/json":
            schema = openapi_to_jsonschema(media.get("schema", {}))
            if self.validate_body(schema, json.loads(body), what):
                check(True, f"{what}: {status} {ctype} matches the spec")
        else:
            check(len(body) > 0, f"{what}: {status} {ctype} as documented")


def run_openapi(fake):
    proc, port, lines, _ = start(fake, env={"BODHI_FAKE_FAIL_EXPOSURE": "7"})
    try:
        st, h, served = request(port, "GET", "/api/v1/openapi.yaml")
        with open(os.path.join(ROOT, "protocol", "openapi.yaml"), "rb") as f:
            check(st == 200 and served == f.read(), "GET /api/v1/openapi.yaml serves the spec")
        spec = Spec(served.decode())

        # The schema refuses `stage` with `stages`, as the server does.
        fd = spec.resolver.resolve("#/components/schemas/FrameDesc")[1]
        both = {"stage": "final", "stages": ["final"]}
        try:
            jsonschema.Draft4Validator(fd, resolver=spec.resolver).validate(both)
            check(False, "FrameDesc schema refuses stage with stages")
        except jsonschema.ValidationError:
            check(True, "FrameDesc schema refuses stage with stages")
        jsonschema.Draft4Validator(fd, resolver=spec.resolver).validate({"stage": "final"})

        def call(method, path, body=None, headers=None, expect=None):
            st, h, data = request(port, method, path, body, headers)
            what = f"{method} {path}" + (f" {json.dumps(body)[:60]}" if body is not None else "")
            if expect is not None and st != expect:
                check(False, f"{what}: status {st}, expected {expect}: {data[:200]!r}")
            spec.check_response(method, path, st, h, data, what)
            return st, h, data

        small = {"width": 32, "height": 32}
        _, h, _ = call("POST", "/api/v1/render", small, expect=200)
        call("POST", "/api/v1/render", small, {"If-None-Match": h.get("etag", "")}, expect=304)
        call("POST", "/api/v1/render", {"width": "wide"}, expect=400)
        call("POST", "/api/v1/render", dict(small, **both), expect=400)
        call("POST", "/api/v1/render", {"stage": "nope"}, expect=404)
        call("POST", "/api/v1/render", {"width": 8192, "height": 8192}, expect=413)
        call("POST", "/api/v1/render", dict(small, exposure=7), expect=500)
        call("POST", "/api/v1/render", small, {"Origin": "http://evil.example"}, expect=403)
        call("GET", "/api/v1/render", expect=405)
        for p in ("/api/v1/stages", "/api/v1/schema", "/api/v1/scenes", "/api/v1/info",
                  "/api/v1/health", "/metrics", "/api/v1/openapi.yaml"):
            call("GET", p, expect=200)
        call("GET", "/api/v1/info", headers={"Host": "evil.example"}, expect=403)
        call("DELETE", "/api/v1/info", expect=405)
        call("GET", "/api/v1/stream", expect=426)
        st, _, data = call("POST", "/api/v1/sessions", {"desc": small, "fps": 0}, expect=201)
        sid = json.loads(data)["id"]
        call("POST", "/api/v1/sessions", {"bogus": 1}, expect=400)
        call("GET", "/api/v1/sessions", expect=200)
        call("GET", f"/api/v1/sessions/{sid}", expect=200)
        call("PATCH", f"/api/v1/sessions/{sid}", {"desc": {"exposure": 0.5}, "seq": 3},
             expect=200)
        call("PATCH", f"/api/v1/sessions/{sid}", {"desc": {"exposure": -1}}, expect=400)
        call("PUT", f"/api/v1/sessions/{sid}", {}, expect=405)
        call("DELETE", f"/api/v1/sessions/{sid}", expect=204)
        call("DELETE", f"/api/v1/sessions/{sid}", expect=404)
        call("GET", "/api/v1/sessions/missing", expect=404)
    finally:
        proc.kill()
        proc.wait()

    # 401 from a server that wants tokens.
    with tempfile.NamedTemporaryFile("w", suffix=".tokens", delete=False) as f:
        f.write("s3cret-token-for-the-test\n")
    proc, port, lines, _ = start(fake, "--token-file", f.name)
    try:
        for method, path in (("GET", "/api/v1/info"), ("GET", "/metrics"),
                             ("POST", "/api/v1/render"), ("GET", "/api/v1/sessions")):
            st, h, data = request(port, method, path, {} if method == "POST" else None)
            check(st == 401, f"{method} {path} without a token is 401")
            spec.check_response(method, path, st, h, data, f"{method} {path} (no token)")
    finally:
        proc.kill()
        proc.wait()
        os.unlink(f.name)

    ops = {(t, m) for t, item in spec.doc["paths"].items() for m in item
           if m in ("get", "post", "patch", "delete", "put")}
    missing = sorted(ops - spec.seen)
    check(not missing, f"every operation of the spec was called (missing: {missing})")


# --- metrics ---------------------------------------------------------------------------------

def run_metrics(fake, promtool):
    proc, port, lines, _ = start(fake, "--public-metrics", "1")
    try:
        request(port, "POST", "/api/v1/render", {"width": 32, "height": 32})
        request(port, "GET", "/api/v1/nope")
        st, _, data = request(port, "POST", "/api/v1/sessions", {"desc": {"width": 32,
                                                                          "height": 32}})
        sid = json.loads(data)["id"]
        request(port, "PATCH", f"/api/v1/sessions/{sid}", {"desc": {"exposure": 0.6}})
        st, h, body = request(port, "GET", "/metrics")
    finally:
        proc.kill()
        proc.wait()
    check(st == 200, "GET /metrics answers 200")
    text = body.decode()
    r = subprocess.run([promtool, "check", "metrics"], input=text, capture_output=True,
                       text=True)
    check(r.returncode == 0, "promtool check metrics passes: " + (r.stdout + r.stderr).strip())
    for needed in ("bodhi_frame_gpu_seconds_bucket", "bodhi_frame_readback_seconds_bucket",
                   "bodhi_encode_seconds_bucket", "bodhi_input_to_frame_seconds_bucket",
                   'bodhi_http_request_duration_seconds_bucket{route="/api/v1/render"',
                   'route="unknown_api",method="GET",code="404"', "bodhi_build_info{",
                   "process_cpu_seconds_total", "process_resident_memory_bytes",
                   "process_open_fds", "process_start_time_seconds", "bodhi_encoded_total{"):
        check(needed in text, f"/metrics has {needed}")

    # Every metric a dashboard query names is one the server exposes (histograms by their
    # _bucket/_sum/_count series).
    names = set()
    for line in text.splitlines():
        if line and not line.startswith("#"):
            names.add(re.match(r"[a-zA-Z_:][a-zA-Z0-9_:]*", line).group(0))
    dash_path = os.path.join(ROOT, "deploy", "grafana", "bodhi-dashboard.json")
    with open(dash_path) as f:
        dash = json.load(f)
    exprs = [t["expr"] for p in dash["panels"] for t in p.get("targets", [])]
    exprs += [v["query"] for v in dash.get("templating", {}).get("list", []) if "query" in v]
    promql = {"sum", "rate", "by", "le", "histogram_quantile", "count", "label_values", "job",
              "instance", "pass", "encoder", "route", "code", "version", "method"}
    unknown = set()
    for e in exprs:
        e = re.sub(r'"[^"]*"', "", e)  # label values
        e = re.sub(r"\[[^\]]*\]", "", e)  # range selectors
        for word in re.findall(r"[a-zA-Z_:][a-zA-Z0-9_:]*", e):
            if word not in promql and word not in names:
                unknown.add(word)
    check(len(exprs) > 10 and not unknown,
          f"the dashboard's {len(exprs)} queries name only exposed metrics (unknown: "
          f"{sorted(unknown)})")


# --- logs ------------------------------------------------------------------------------------

def run_logs(fake):
    secret = "s3cret-token-never-logged"
    with tempfile.NamedTemporaryFile("w", suffix=".tokens", delete=False) as f:
        f.write(secret + "\n")
    proc, port, lines, drain = start(fake, "--token-file", f.name, "--log-format", "json",
                                     "--log-level", "info")
    try:
        auth = {"Authorization": "Bearer " + secret}
        request(port, "GET", "/api/v1/info", headers=auth)
        request(port, "GET", "/api/v1/info")  # 401
        request(port, "POST", "/api/v1/render", {"width": 32, "height": 32}, auth)
        # One WebSocket session, token in the subprotocol as a browser sends it.
        s = socket.create_connection(("127.0.0.1", port), timeout=10)
        key = base64.b64encode(os.urandom(16)).decode()
        s.sendall((f"GET /api/v1/stream HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\n"
                   "Upgrade: websocket\r\nConnection: Upgrade\r\n"
                   f"Sec-WebSocket-Key: {key}\r\nSec-WebSocket-Version: 13\r\n"
                   f"Sec-WebSocket-Protocol: bodhi, bodhi.bearer.{secret}\r\n\r\n").encode())
        got = s.recv(4096).decode(errors="replace")
        check(got.startswith("HTTP/1.1 101"), "WebSocket upgrade with the token accepted")
        time.sleep(0.3)
        s.close()
        deadline = time.time() + 5
        while time.time() < deadline and not any('"event":"ws"' in l for l in lines):
            time.sleep(0.05)
    finally:
        proc.terminate()  # SIGTERM: the drain lines are logged too
        try:
            proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
        drain.join(timeout=5)
        os.unlink(f.name)
    parsed = []
    for l in lines:
        try:
            parsed.append(json.loads(l))
        except ValueError:
            check(False, f"log line is JSON: {l!r}")
    check(parsed and all({"ts", "level", "event"} <= set(p) for p in parsed),
          "every log line has ts, level and event")
    http_lines = [p for p in parsed if p["event"] == "http"]
    check(len(http_lines) == 3, f"one access line per HTTP request ({len(http_lines)} of 3)")
    check(sorted(p["status"] for p in http_lines) == [200, 200, 401],
          "access lines carry each request's status")
    check(all({"remote", "method", "path", "bytes", "seconds"} <= set(p) for p in http_lines),
          "access lines carry remote, method, path, bytes and seconds")
    ws = [p for p in parsed if p["event"] == "ws"]
    check(len(ws) == 1 and ws[0].get("session"), "one line per WebSocket session, with its id")
    check(any("listening on http://" in p.get("message", "") for p in parsed),
          "the start-up banner is a JSON line too")
    check(not any(secret in l for l in lines), "no line holds the token")


def run_lint():
    cli = os.path.join(ROOT, "tools/openapi/node_modules/@redocly/cli/bin/cli.js")
    if not os.path.exists(cli):
        sys.exit(f"no {cli}: tools/setup.sh build installs it (npm ci in tools/openapi)")
    r = subprocess.run(["node", cli, "lint", "--config", "tools/openapi/redocly.yaml",
                        "--format=json", "protocol/openapi.yaml"], cwd=ROOT, capture_output=True,
                       text=True, timeout=120)
    report = json.loads(r.stdout)
    for p in report["problems"]:
        print(f"  {p['severity']} {p['ruleId']}: {p['message']} at "
              f"{[l.get('pointer') for l in p.get('location', [])]}")
    t = report["totals"]
    check(t["errors"] == 0 and t["warnings"] == 0,
          f"redocly lint: {t['errors']} errors, {t['warnings']} warnings")


if __name__ == "__main__":
    mode = sys.argv[1]
    fake = sys.argv[2] if len(sys.argv) > 2 else ""
    if mode == "lint":
        run_lint()
    elif mode == "openapi":
        run_openapi(fake)
    elif mode == "metrics":
        run_metrics(fake, sys.argv[3])
    elif mode == "logs":
        run_logs(fake)
    else:
        sys.exit("usage: ops_test.py lint | openapi|metrics|logs FAKE_SERVE [PROMTOOL]")
    print(f"{len(failures)} failure(s)")
    sys.exit(1 if failures else 0)
