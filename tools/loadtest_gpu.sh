#!/usr/bin/env bash
# On the GPU machine: how many sessions one `bodhi serve` sustains at 30 frames/s at 720p and at
# 1080p (default quality), with their p99 input-to-frame latency and the aggregate frames/s.
# Each session sends 30 camera inputs/s (render on change, as an interactive client does); a step
# passes when every session gets >= 28.5 frames/s. Steps grow until one fails.
#   tools/loadtest_gpu.sh OUTDIR      (expects dist/ from tools/bundle.sh, like gpu_bench.sh)
# Writes OUTDIR/lt-<res>-<n>.json per step, OUTDIR/lt-<res>-<n>.svg for the last passing and
# the first failing one when matplotlib is there, and OUTDIR/loadtest.md: the table for
# docs/benchmarks.md, with the encoder the server used, the CPU cores it kept busy per step
# (from /proc/<pid>/stat) and, unless BODHI_LT_REST=0, a REST hammer line (1080p, default quality).
# BODHI_ENCODER=auto|cpu picks the server's JPEG encoder; BODHI_LT_SIZES the resolutions;
# BODHI_LT_FORMAT=h264 streams H.264 instead of JPEG (the server codes it on its CPUs here);
# BODHI_LT_EXTRA: more loadtest flags (e.g. --no-adapt).
# Each step's row also splits its latency on the server's side (means over the step, from the
# differences of /metrics' histogram sums and counts): the frame's GPU time, submit to done on
# the render thread, and input received to frame handed to the socket; and the GPU's median SM
# clock over the step (nvidia-smi, read only), which tells a GPU clocked down between frames.
# Jitter: a step fails when its client p99 exceeds 2 x its p50 + 5 ms (a stall now and then that
# the mean hides); the script exits 1 if any passing capacity step or open-loop step does.
# Open loop: then the steps of BODHI_LT_OPEN ("SESSIONS SIZE HZ" separated by ";"), each with
# inputs on a timer (`--open-loop`, every input measured to the first frame echoing it), with the
# server's split of the same frames from their headers (the input's receipt in the server's
# kernel -> the frame's last byte in it) and how much of the client's latency it accounts for;
# BODHI_LT_SPIN=1 has the client's threads poll (`--spin`), so their own wake-up is not in it.
# Durations, sizes and steps all have env overrides
# (BODHI_LT_DURATION, BODHI_LT_SIZES, BODHI_LT_STEPS, BODHI_LT_OPEN, BODHI_LT_REST=0), so a CPU
# machine can try the script at a tiny size with BODHI_RUN=build/app/bodhi.
set -uo pipefail
OUT=${1:-out}
mkdir -p "$OUT"
source "$(dirname "$0")/gpu_env.sh"
R=${BODHI_RUN:-dist/run.sh}
PORT=${BODHI_PORT:-18080}
STEPS=${BODHI_LT_STEPS:-"1 2 4 6 8 12 16 24 32 48 64"}
OPEN=${BODHI_LT_OPEN-"1 1920x1080 30;1 1920x1080 60;1 1280x720 30;1 1280x720 60;4 1920x1080 30;32 1920x1080 30"}
jitter_failed=0
# "ok" when the report's client p99 <= 2 x p50 + 5 ms, else "FAIL p99 X > 2 x p50 + 5 = Y".
jitter() {
    python3 -c 'import json, sys
l = json.load(open(sys.argv[1]))["aggregate"]["ws"]["latency_ms"]; bound = 2 * l["p50"] + 5
print("ok" if l["count"] and l["p99"] <= bound else "FAIL p99 %.1f > 2 x p50 + 5 = %.1f" % (l["p99"], bound))' "$1" 2>/dev/null || echo "FAIL (no report)"
}
DURATION=${BODHI_LT_DURATION:-10}
gpu=$(nvidia-smi --query-gpu=name,driver_version --format=csv,noheader 2>/dev/null | head -1)

# A bare GPU image may lack curl: fall back to python3.
get() {
    if command -v curl > /dev/null; then curl -sf --max-time 3 "$1"
    else python3 -c 'import sys, urllib.request; sys.stdout.write(urllib.request.urlopen(sys.argv[1], timeout=3).read().decode())' "$1" 2> /dev/null
    fi
}
"$R" serve --port "$PORT" --max-sessions 128 --encode-threads "${BODHI_ENCODE_THREADS:-0}" \
    --io-threads 4 --encoder "${BODHI_ENCODER:-auto}" > "$OUT/serve.log" 2>&1 &
server=$!
trap 'kill -TERM $server 2>/dev/null; wait $server 2>/dev/null' EXIT
for _ in $(seq 300); do
    get "http://127.0.0.1:$PORT/api/v1/health" > /dev/null && break
    kill -0 $server 2>/dev/null || { cat "$OUT/serve.log"; exit 1; }
    sleep 0.2
done
get "http://127.0.0.1:$PORT/api/v1/info" > "$OUT/info.json"

# "sum count" of each histogram the latency split reads, on one line.
server_sums() {
    get "http://127.0.0.1:$PORT/metrics" | awk '
        /^bodhi_frame_gpu_seconds_sum/ {g = $2} /^bodhi_frame_gpu_seconds_count/ {gc = $2}
        /^bodhi_frame_latency_seconds_sum/ {l = $2} /^bodhi_frame_latency_seconds_count/ {lc = $2}
        /^bodhi_input_to_frame_seconds_sum/ {i = $2} /^bodhi_input_to_frame_seconds_count/ {ic = $2}
        END {print g + 0, gc + 0, l + 0, lc + 0, i + 0, ic + 0}'
}
plot() { /usr/bin/python3 tools/plot_loadtest.py "$1" > /dev/null 2>&1 || true; }
# CPU seconds (user + system) the server process has used so far.
cpu_s() { awk -v hz="$(getconf CLK_TCK)" '{ print ($14 + $15) / hz }' "/proc/$server/stat"; }
encoder=$(python3 -c 'import json,sys; e=json.load(open(sys.argv[1])).get("encoder",{}); print(e.get("jpeg","?"), "-", e.get("gpu_jpeg_note",""), "-", e.get("cpu_threads","?"), "encode threads")' "$OUT/info.json" 2>/dev/null)
{
    echo "GPU: ${gpu:-unknown}; encoder: ${encoder:-unknown}"
    echo
    echo "| size | sessions | every session >= 28.5 fps | min / mean session fps | aggregate fps | p50 ms | p99 ms | p99 <= 2 p50 + 5 | first frame p50 / max ms | MB/s | server cores busy | server GPU / submit-done / input-sent ms | SM MHz | errors |"
    echo "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
} > "$OUT/loadtest.md"
for res in ${BODHI_LT_SIZES:-1280x720 1920x1080}; do
    last=
    for n in $STEPS; do
        j="$OUT/lt-$res-$n.json"
        c0=$(cpu_s); t0=$(date +%s.%N); m0=$(server_sums)
        clocks="$OUT/clocks-$res-$n.txt"
        nvidia-smi --query-gpu=clocks.sm --format=csv,noheader,nounits -lms 200 > "$clocks" 2> /dev/null &
        smi=$!
        "$R" loadtest --url "http://127.0.0.1:$PORT" --sessions "$n" --rate 30 --size "$res" \
            ${BODHI_LT_FORMAT:+--format "$BODHI_LT_FORMAT"} ${BODHI_LT_EXTRA:-} \
            --ramp 1 --warmup 2 --duration "$DURATION" --threads 4 --min-fps 28.5 --quiet \
            --json "$j" | tee "$OUT/lt-$res-$n.txt" | tail -8
        rc=${PIPESTATUS[0]}
        kill $smi 2> /dev/null; wait $smi 2> /dev/null
        cores=$(python3 -c 'import sys; print(f"{(float(sys.argv[2]) - float(sys.argv[1])) / (float(sys.argv[4]) - float(sys.argv[3])):.1f}")' "$c0" "$(cpu_s)" "$t0" "$(date +%s.%N)")
        jit=$(jitter "$j")
        # Past capacity latency grows anyway: only a step that kept its frame rate is held to it.
        [ "$rc" -eq 0 ] && [ "$jit" != ok ] && { jitter_failed=1; echo "  jitter: $jit"; }
        python3 - "$j" "$res" "$n" "$rc" "$cores" "$m0" "$(server_sums)" "$clocks" "$jit" >> "$OUT/loadtest.md" <<'PY'
import json, statistics, sys
r = json.load(open(sys.argv[1])); ws = r["aggregate"]["ws"]; l = ws["latency_ms"]
ff = ws.get("first_frame_ms", {})
a, b = [float(x) for x in sys.argv[6].split()], [float(x) for x in sys.argv[7].split()]
def mean_ms(k):  # histogram k's mean over the step: difference of sums over difference of counts
    n = b[2 * k + 1] - a[2 * k + 1]
    return f"{(b[2 * k] - a[2 * k]) / n * 1e3:.2f}" if n > 0 else "-"
split = " / ".join(mean_ms(k) for k in range(3))
try:
    mhz = [float(x) for x in open(sys.argv[8]) if x.strip().replace(".", "").isdigit()]
    clock = f"{statistics.median(mhz):.0f}" if mhz else "-"
except OSError:
    clock = "-"
print(f"| {sys.argv[2]} | {sys.argv[3]} | {'yes' if sys.argv[4] == '0' else 'no'} | "
      f"{ws['session_fps']['min']:.1f} / {ws['session_fps']['mean']:.1f} | {ws['fps']:.0f} | "
      f"{l['p50']:.1f} | {l['p99']:.1f} | {sys.argv[9]} | {ff.get('p50', 0):.0f} / {ff.get('max', 0):.0f} | "
      f"{ws['bytes_per_s'] / 1e6:.1f} | {sys.argv[5]} | {split} | {clock} | "
      f"{r['aggregate']['errors']} |")
PY
        if [ "$rc" -ne 0 ]; then
            [ -n "$last" ] && plot "$last"
            plot "$j"
            break
        fi
        last=$j
    done
done
# Open loop: inputs on a timer, every input measured, beside the server's split of its frames.
if [ -n "$OPEN" ]; then
    {
        echo
        echo "Open loop (inputs on a timer; latency of input N = first frame echoing a seq >= N):"
        echo
        echo "| sessions | size | inputs/s | client p50 / p95 / p99 ms | p99 <= 2 p50 + 5 | server kernel->kernel p50 / p99 ms | server stages p50 ms (read / applied / submitted / gpu_done / encoded / queued / write_start / written) | client - server p50 / p99 ms | server share of client latency | errors |"
        echo "|---|---|---|---|---|---|---|---|---|---|"
    } >> "$OUT/loadtest.md"
    IFS=';' read -ra open_steps <<< "$OPEN"
    for step in "${open_steps[@]}"; do
        read -r n res hz <<< "$step"
        j="$OUT/open-$res-$n-$hz.json"
        "$R" loadtest --url "http://127.0.0.1:$PORT" --sessions "$n" --open-loop --input-hz "$hz" \
            --size "$res" ${BODHI_LT_FORMAT:+--format "$BODHI_LT_FORMAT"} ${BODHI_LT_EXTRA:-} \
            --ramp 1 --warmup 2 --duration "$DURATION" --threads 4 ${BODHI_LT_SPIN:+--spin} --quiet \
            --json "$j" | tee "$OUT/open-$res-$n-$hz.txt" | tail -6
        jit=$(jitter "$j")
        [ "$jit" != ok ] && { jitter_failed=1; echo "  jitter: $jit"; }
        python3 - "$j" "$n" "$res" "$hz" "$jit" >> "$OUT/loadtest.md" <<'PY'
import json, sys
r = json.load(open(sys.argv[1])); ws = r["aggregate"]["ws"]; l = ws["latency_ms"]
sp = ws.get("server_split", {}); st = sp.get("stages_ms", {})
marks = ["read", "applied", "submitted", "gpu_done", "encoded", "queued", "write_start", "written"]
stages = " / ".join(f"{st[m]['p50']:.2f}" if m in st else "-" for m in marks)
srv, unacc = sp.get("server_ms", {}), sp.get("unaccounted_ms", {})
print(f"| {sys.argv[2]} | {sys.argv[3]} | {sys.argv[4]} | {l['p50']:.1f} / {l['p95']:.1f} / {l['p99']:.1f} | "
      f"{sys.argv[5]} | {srv.get('p50', 0):.2f} / {srv.get('p99', 0):.2f} | {stages} | "
      f"{unacc.get('p50', 0):.2f} / {unacc.get('p99', 0):.2f} | {100 * sp.get('coverage', 0):.0f}% "
      f"({sp.get('frames', 0)} frames) | {r['aggregate']['errors']} |")
PY
    done
fi
# REST throughput of the same server: 1080p, default quality, a new camera per request.
if [ "${BODHI_LT_REST:-32}" != 0 ]; then
    c0=$(cpu_s); t0=$(date +%s.%N)
    "$R" loadtest --url "http://127.0.0.1:$PORT" --rest "${BODHI_LT_REST:-32}" --size "${BODHI_LT_REST_SIZE:-1920x1080}" \
        --ramp 1 --warmup 2 --duration "$DURATION" --threads 4 --quiet --json "$OUT/rest.json" \
        > "$OUT/rest.txt" 2>&1
    cores=$(python3 -c 'import sys; print(f"{(float(sys.argv[2]) - float(sys.argv[1])) / (float(sys.argv[4]) - float(sys.argv[3])):.1f}")' "$c0" "$(cpu_s)" "$t0" "$(date +%s.%N)")
    python3 - "$OUT/rest.json" "$cores" "${BODHI_LT_REST_SIZE:-1920x1080}" >> "$OUT/loadtest.md" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))["aggregate"]["rest"]; l = r["latency_ms"]
print(f"\nREST hammer, {sys.argv[3]}, default quality: {r['rps']:.0f} frames/s, p50 {l['p50']:.1f} ms, "
      f"p99 {l['p99']:.1f} ms, {r['bytes_per_s'] / 1e6:.1f} MB/s, {r['busy']} busy, "
      f"server cores busy {sys.argv[2]}")
PY
fi
get "http://127.0.0.1:$PORT/metrics" | grep '^bodhi_encoded_total\|^bodhi_encode_seconds\|^bodhi_frame_latency_seconds\|^bodhi_input_to_frame\|^bodhi_input_to_socket\|^bodhi_input_stage\|^bodhi_video_' > "$OUT/metrics_encoders.txt"
cat "$OUT/metrics_encoders.txt" >> "$OUT/loadtest.md"
cat "$OUT/loadtest.md"
if [ "$jitter_failed" -ne 0 ]; then
    echo "loadtest_gpu: a step's client p99 exceeded 2 x its p50 + 5 ms (see the tables)" >&2
    exit 1
fi
