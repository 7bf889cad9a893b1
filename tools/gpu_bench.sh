#!/usr/bin/env bash
# Runs on the GPU machine (see docs/benchmarks.md): unpacks glvnd, then times `bodhi render` at
# 1080p with compute and fragment screen passes and with 0 / 12 / 1000 point lights.
# Usage there: tools/gpu_bench.sh OUTDIR   (expects dist/ from tools/bundle.sh and .gl/ debs)
set -uo pipefail
OUT=${1:-out}
mkdir -p "$OUT"
source "$(dirname "$0")/gpu_env.sh"
nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv | tee "$OUT/gpu.txt"
R=dist/run.sh
run() { echo "== $*" | tee -a "$OUT/bench.txt"; "$R" "$@" 2>&1 | tee -a "$OUT/bench.txt"; }
run render --size 1920x1080 --repeat 30 -o "$OUT/final_1080p.png"
run render --size 1920x1080 --repeat 30 --raster hardware -o "$OUT/final_1080p_hardware.png"
run render --size 1920x1080 --repeat 30 --no-compute-passes
run render --size 1920x1080 --repeat 30 --point-lights 0
run render --size 1920x1080 --repeat 30 --point-lights 1000
run render --size 1920x1080 --repeat 30 --point-lights 1000 --no-compute-passes
run render --size 1920x1080 --repeat 10 --stage all -o "$OUT/stages_1080p.jpg"
run render --size 640x360 --contact-sheet "$OUT/sheet.png"
${BODHI_GPU_EXTRA:-true}
