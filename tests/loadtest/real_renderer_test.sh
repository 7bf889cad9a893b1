#!/usr/bin/env bash
# One short `bodhi loadtest` against `bodhi serve` with the real renderer (llvmpipe here) at a tiny
# size: frames arrive, the percentiles are ordered, a threshold nobody can meet exits 1.
#   real_renderer_test.sh path/to/bodhi
set -euo pipefail
bodhi=$1
dir=$(mktemp -d "${TMPDIR:-/tmp}/bodhi-lt-real.XXXXXX")
server_pid=
cleanup() {
    if [ -n "$server_pid" ]; then
        kill -TERM "$server_pid" 2>/dev/null || true
        for _ in $(seq 50); do kill -0 "$server_pid" 2>/dev/null || break; sleep 0.1; done
        kill -KILL "$server_pid" 2>/dev/null || true
        wait "$server_pid" 2>/dev/null || true
    fi
    rm -rf "$dir"
}
trap cleanup EXIT

: > "$dir/serve.log"  # before the background job opens it: the loop below reads it at once
"$bodhi" serve --port 0 --max-sessions 4 > "$dir/serve.log" 2>&1 &
server_pid=$!
url=
for _ in $(seq 600); do
    url=$(sed -n 's/^bodhi serve: listening on \(http:[^ ]*\).*/\1/p' "$dir/serve.log" || true)
    [ -n "$url" ] && curl -sf -o /dev/null "$url/api/v1/health" && break
    kill -0 "$server_pid" 2>/dev/null || { cat "$dir/serve.log"; echo "server exited"; exit 1; }
    sleep 0.1
done
[ -n "$url" ] || { cat "$dir/serve.log"; echo "server did not start"; exit 1; }
echo "server at $url"

small='{"quality":{"shadow_map_size":256,"ssao_samples":4},"point_lights":{"count":2}}'
"$bodhi" loadtest --url "$url" --sessions 2 --rate 10 --size 160x90 --desc "$small" \
    --duration 4 --warmup 2 --rest 1 --json "$dir/r.json" --quiet
python3 - "$dir/r.json" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
ws, rest = r["aggregate"]["ws"], r["aggregate"]["rest"]
lat = ws["latency_ms"]
print("frames", ws["frames"], "fps", round(ws["fps"], 2), "latency", lat, "rest ok", rest["ok"])
assert ws["frames"] > 0, "no frames"
assert lat["count"] > 0 and 0 < lat["p50"] <= lat["p95"] <= lat["p99"] <= lat["max"], lat
rl = rest["latency_ms"]
assert rest["ok"] > 0 and rl["p50"] <= rl["p95"] <= rl["p99"], rest
assert r["aggregate"]["errors"] == 0, r["aggregate"]["errors"]
assert all(s["frames"] > 0 and s["session"] for s in r["sessions"]), r["sessions"]
PY
set +e
"$bodhi" loadtest --url "$url" --sessions 1 --size 160x90 --desc "$small" --duration 1 \
    --warmup 0.5 --quiet --min-fps 10000 > "$dir/fail.txt"
rc=$?
set -e
[ $rc -eq 1 ] || { cat "$dir/fail.txt"; echo "--min-fps 10000 should exit 1, got $rc"; exit 1; }
grep -q "FAIL: session 0" "$dir/fail.txt"
echo "PASSED"
