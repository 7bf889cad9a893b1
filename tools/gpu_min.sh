#!/usr/bin/env bash
# The shortest GPU run (~3 min), for a lease with under 7 minutes left: the 1080p frame through
# both rasterisers (per-pass table and PNG), `bodhi bench` at 1080p, and the GPU JPEG encoder
# against TurboJPEG. Usage there: tools/gpu_min.sh OUTDIR (dist/ from tools/bundle.sh, .gl/ debs).
set -uo pipefail
OUT=${1:-out}
mkdir -p "$OUT"
source "$(dirname "$0")/gpu_env.sh"
nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv | tee "$OUT/gpu.txt"
R=dist/run.sh
step() { echo "== $*"; timeout "$1" "${@:2}" 2>&1 | grep -v '^\[gl\]'; }
step 30 "$R" render --size 1920x1080 --repeat 20 -o "$OUT/final_1080p.png"
step 30 "$R" render --size 1920x1080 --repeat 20 --raster hardware -o "$OUT/final_1080p_hardware.png"
step 90 "$R" bench --frames 10 --sizes 1920x1080 --out "$OUT"
step 30 "$R" render --size 1920x1080 --repeat 20 --encoder gpu
