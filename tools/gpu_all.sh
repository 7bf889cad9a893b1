#!/usr/bin/env bash
# Everything measured on the GPU machine in one lease: renderer benchmarks, then the serving
# load test. Usage there: tools/gpu_all.sh OUTDIR (carry dist/ from tools/bundle.sh and .gl/).
set -uo pipefail
OUT=${1:-out}
mkdir -p "$OUT"
bash tools/gpu_bench.sh "$OUT" 2>&1 | grep -v '^\[gl\]'
BODHI_LT_STEPS=${BODHI_LT_STEPS:-"1 2 4 8 12 16 24"} BODHI_LT_DURATION=${BODHI_LT_DURATION:-6} \
    bash tools/loadtest_gpu.sh "$OUT/loadtest" 2>&1 | grep -v '^\[gl\]' | tail -40
