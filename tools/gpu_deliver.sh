#!/usr/bin/env bash
# The encoder and serving measurements on the GPU machine, in one call (< 4 minutes): the GPU JPEG
# encoder against TurboJPEG on the real 1080p frame (ms, bytes, PSNR/SSIM against the RGBA8
# frame), the ten stages' render-thread cost at 1080p (submit + completion), then serving steps
# at 720p30 and 1080p30 up to 48 sessions with the GPU encoder and a REST hammer.
#   tools/gpu_deliver.sh OUTDIR     (expects dist/ from tools/bundle.sh and .gl/, like gpu_all.sh)
set -uo pipefail
OUT=${1:-out}
mkdir -p "$OUT"
source "$(dirname "$0")/gpu_env.sh"
R=${BODHI_RUN:-dist/run.sh}
nvidia-smi --query-gpu=name,driver_version --format=csv,noheader 2>/dev/null | tee "$OUT/gpu.txt"
run() { echo "== $*" | tee -a "$OUT/encoders.txt"; timeout 60 "$R" "$@" 2>&1 | grep -v '^\[gl\]' | tee -a "$OUT/encoders.txt"; }
# Encoders: the table compares both on the same frame; the pass table shows the "jpeg" pass.
run render --size 1920x1080 --repeat 30 --encoder gpu -o "$OUT/final_gpu_1080p.jpg"
run render --size 1920x1080 --repeat 30 --encoder gpu --jpeg-quality 95
# The ten stages at 1080p: "(render cpu)" is what the render thread pays per frame.
run render --size 1920x1080 --repeat 10 --stage all
BODHI_LT_STEPS=${BODHI_LT_STEPS:-"8 16 32 48"} BODHI_LT_DURATION=${BODHI_LT_DURATION:-5} \
    timeout 200 bash tools/loadtest_gpu.sh "$OUT/loadtest" 2>&1 | grep -v '^\[gl\]' | tail -30
