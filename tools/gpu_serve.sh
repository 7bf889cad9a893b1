#!/usr/bin/env bash
# Serving on the GPU machine in one lease: the load test's capacity steps and open-loop latency
# steps at the default quality, then capacity at 1080p30 with temporal upscaling from 0.67
# (quality.temporal taa, render_scale 0.67). Usage there: tools/gpu_serve.sh [OUTDIR] (expects
# dist/ from tools/bundle.sh). Writes OUTDIR/native.md and OUTDIR/taa067.md (tools/loadtest_gpu.sh's
# tables) and OUTDIR/gpu.txt; the per-step reports stay in /tmp.
set -uo pipefail
OUT=${1:-${OUT:-out}}
mkdir -p "$OUT"
source "$(dirname "$0")/gpu_env.sh"
nvidia-smi --query-gpu=name,driver_version --format=csv,noheader > "$OUT/gpu.txt" 2>/dev/null
BODHI_LT_SIZES=1920x1080 BODHI_LT_STEPS="${BODHI_NATIVE_STEPS:-32 40}" BODHI_LT_DURATION=6 \
    BODHI_LT_REST=0 bash tools/loadtest_gpu.sh /tmp/lt_native > /tmp/lt_native.log 2>&1
cp /tmp/lt_native/loadtest.md "$OUT/native.md"
BODHI_LT_SIZES=1920x1080 BODHI_LT_STEPS="${BODHI_TAA_STEPS:-32 48 64 72}" BODHI_LT_DURATION=6 \
    BODHI_LT_REST=0 BODHI_LT_OPEN="1 1920x1080 30;32 1920x1080 30" \
    BODHI_LT_EXTRA='--desc {"quality":{"temporal":"taa","render_scale":0.67}}' \
    bash tools/loadtest_gpu.sh /tmp/lt_taa > /tmp/lt_taa.log 2>&1
cp /tmp/lt_taa/loadtest.md "$OUT/taa067.md"
tail -5 /tmp/lt_native.log /tmp/lt_taa.log
cat "$OUT/native.md" "$OUT/taa067.md"
