#!/usr/bin/env bash
# Everything measured on the GPU machine in one lease: renderer benchmarks, then the serving
# load test. Usage there: tools/gpu_all.sh OUTDIR (carry dist/ from tools/bundle.sh and .gl/).
set -uo pipefail
OUT=${1:-out}
mkdir -p "$OUT"
bash tools/gpu_bench.sh "$OUT" 2>&1 | grep -v '^\[gl\]'
# Baseline vs fast path on both dragons at three sizes (docs/benchmarks.md is made from this).
timeout "${BODHI_BENCH_TIMEOUT:-240}" dist/run.sh bench --frames "${BODHI_BENCH_FRAMES:-40}" --out "$OUT" 2>&1 \
    | grep -v '^\[gl\]' | tee "$OUT/bench.txt"
# The GPU JPEG encoder against TurboJPEG on the 1080p frame (tools/gpu_deliver.sh does more).
timeout 60 dist/run.sh render --size 1920x1080 --repeat 30 --encoder gpu 2>&1 | grep -v '^\[gl\]' \
    | tee "$OUT/encoders.txt" | tail -6
timeout 60 dist/run.sh render --size 1920x1080 --repeat 30 --encoder gpu --jpeg-chroma 444 2>&1 \
    | grep -v '^\[gl\]' | tee -a "$OUT/encoders.txt" | tail -6
# What sky occlusion and supersampling cost per pass at 1080p (the first frame draws the maps).
for extra in "--no-sky-occlusion" "" "--supersample 2"; do
    echo "== render 1080p $extra"
    timeout 40 dist/run.sh render --size 1920x1080 --repeat 10 $extra -o "$OUT/ss.png" 2>&1 \
        | grep -v '^\[gl\]' | tail -24
done | tee "$OUT/sky_ss.txt"
# Every stage at 1080p three times, byte for byte: passes without a barrier between them that
# should have one (Pipeline's BarrierTracker) would race and differ here, not on llvmpipe.
for i in 1 2 3; do
    timeout 30 dist/run.sh render --size 1920x1080 --stage all -o "/tmp/bodhi_det$i.png" > /dev/null 2>&1
done
for f in /tmp/bodhi_det1_*.png; do
    cmp -s "$f" "${f/det1/det2}" && cmp -s "$f" "${f/det1/det3}" && echo "same ${f##*_}" || echo "DIFFERENT ${f##*_}"
done | tee "$OUT/determinism.txt"
BODHI_LT_STEPS=${BODHI_LT_STEPS:-"1 4 8 16 24 32 48"} BODHI_LT_DURATION=${BODHI_LT_DURATION:-6} \
    bash tools/loadtest_gpu.sh "$OUT/loadtest" 2>&1 | grep -v '^\[gl\]' | tail -40
# The accuracy sweep with GPU timer costs, the final against the path tracer (the references
# are traced on the CPUs there). BODHI_QUALITY_ARGS: more flags (sizes, the error target).
if [ -z "${BODHI_SKIP_QUALITY:-}" ]; then
    timeout "${BODHI_QUALITY_TIMEOUT:-170}" dist/run.sh quality --scenes default --size 640x360 \
        --threads "$(nproc)" --cost gpu --truth-spp 64 ${BODHI_QUALITY_ARGS:-} --out "$OUT/quality" 2>&1 | grep -v '^\[gl\]\|^bodhi:' | tail -40
fi
