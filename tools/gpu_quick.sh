#!/usr/bin/env bash
# The short GPU run for a lease with little device time left (~5 min): the 1080p frame through
# both rasterisers (images kept for comparison), `bodhi bench` at 1080p and 2160p, the GPU JPEG
# encoder against TurboJPEG, and the 1080p serving steps. tools/gpu_all.sh is the full run.
# Usage there: tools/gpu_quick.sh OUTDIR   (expects dist/ from tools/bundle.sh and .gl/ debs)
# BODHI_GPU_MIN=1: the shortest run (~3 min, for under 7 minutes of lease): both rasterisers'
# 1080p frames, the bench at 1080p only with 10 frames, the GPU encoder; nothing else.
# BODHI_GPU_TINY=1: the four 1080p renders (per-pass GPU ms) and the GPU encoder only (~1-2 min).
set -uo pipefail
OUT=${1:-out}
mkdir -p "$OUT"
source "$(dirname "$0")/gpu_env.sh"
nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv | tee "$OUT/gpu.txt"
R=dist/run.sh
step() { echo "== $*"; timeout "$1" "${@:2}" 2>&1 | grep -v '^\[gl\]'; }
step 40 "$R" render --size 1920x1080 --repeat 20 -o "$OUT/final_1080p.png"
step 40 "$R" render --size 1920x1080 --repeat 20 --raster hardware -o "$OUT/final_1080p_hardware.png"
step 40 "$R" render --size 1920x1080 --repeat 10 --no-sky-occlusion -o "$OUT/nosky_1080p.png"
step 40 "$R" render --size 1920x1080 --repeat 10 --supersample 2 -o "$OUT/ss2_1080p.png"
if [ -n "${BODHI_GPU_TINY:-}" ]; then
    step 30 "$R" render --size 1920x1080 --repeat 20 --encoder gpu -o "$OUT/final_1080p.jpg"
    exit 0
fi
if [ -n "${BODHI_GPU_MIN:-}" ]; then
    step 90 "$R" bench --frames 10 --sizes 1920x1080 --out "$OUT"
    step 30 "$R" render --size 1920x1080 --repeat 20 --encoder gpu
    exit 0
fi
step 150 "$R" bench --frames "${BODHI_BENCH_FRAMES:-20}" --sizes 1920x1080,3840x2160 --out "$OUT"
step 40 "$R" render --size 1920x1080 --repeat 30 --encoder gpu
step 40 "$R" render --size 1920x1080 --repeat 30 --encoder cpu
step 40 "$R" render --size 1920x1080 --repeat 30 --encoder gpu --jpeg-chroma 444
# What the request that meets SSIM 0.95 after JPEG (docs/accuracy.md, Supersampling) costs.
step 40 "$R" render --size 1920x1080 --repeat 10 --supersample 2 --jpeg-quality 95 --jpeg-chroma 444 \
    --encoder gpu -o "$OUT/ss2_q95_444_1080p.jpg"
BODHI_LT_SIZES=1920x1080 BODHI_LT_STEPS=${BODHI_LT_STEPS:-"16 32"} BODHI_LT_DURATION=5 BODHI_LT_REST=0 \
    timeout 120 bash tools/loadtest_gpu.sh "$OUT/loadtest" 2>&1 | grep -v '^\[gl\]' | tail -20
cat "$OUT/loadtest/loadtest.md" 2>/dev/null
# Optional: the final image against the path-traced truth at a production size, on all cores
# (e.g. BODHI_REF_SIZE=1920x1080: ~2-3 min on 16 cores at 128 spp, direct lighting only).
if [ -n "${BODHI_REF_SIZE:-}" ]; then
    mkdir -p /tmp/bodhi-ref
    step "${BODHI_REF_TIMEOUT:-240}" "$R" reference --size "$BODHI_REF_SIZE" --spp "${BODHI_REF_SPP:-128}" \
        --bounces 1 --ao-rays 1 --threads "$(nproc)" -o /tmp/bodhi-ref/ref
    cp /tmp/bodhi-ref/ref_final.png /tmp/bodhi-ref/ref_truth_direct.png \
        /tmp/bodhi-ref/ref_errors.json "$OUT/" 2>/dev/null  # the EXRs stay: too large to ship
fi
