#!/usr/bin/env bash
# Temporal accumulation's accuracy and cost at 1080p in one lease on the GPU machine. Usage
# there: tools/gpu_temporal.sh [OUTDIR] (expects dist/ from tools/bundle.sh, its assets copied,
# not linked). One path-traced direct truth is traced once; each case then renders its frames
# with `bodhi reference --spp 0` (no second trace) and `bodhi compare` scores its final against
# the truth's PNG, lossless and after JPEG 85 (about 20 s a case on an H200). Then the frame's
# cost without history, with taa, and with taa upscaled from 0.67. Beside the cases, the frame
# supersampled 2x2 without history: where the history at rest should get to.
# Writes OUTDIR/truth.txt, accuracy.txt (a line a case), cost.txt, gpu.txt and one final PNG.
# BODHI_TRUTH_SPP (64), BODHI_GPU_SECONDS (560: no case starts later than this).
set -uo pipefail
OUT=${1:-${OUT:-out}}
mkdir -p "$OUT"
START=$(date +%s)
left() { echo $((${BODHI_GPU_SECONDS:-560} - ($(date +%s) - START))); }
source "$(dirname "$0")/gpu_env.sh"
nvidia-smi --query-gpu=name,driver_version --format=csv,noheader > "$OUT/gpu.txt" 2>/dev/null
# Exported: `timeout` runs programs, not shell functions.
export LD_LIBRARY_PATH="$PWD/dist/lib${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
export BODHI_ASSETS="${BODHI_ASSETS:-$PWD/dist/assets}"
SIZE=1920x1080
timeout 300 dist/bodhi reference --size $SIZE --spp "${BODHI_TRUTH_SPP:-64}" --bounces 1 \
    --ao-rays 1 --sky-rays 2 --threads "$(nproc)" -o /tmp/bodhi_truth 2>&1 | grep -v '^\[gl\]' \
    > "$OUT/truth.txt"
TRUTH=/tmp/bodhi_truth_truth_direct.png
score() {  # score LABEL ARGS...: the final after ARGS against the truth
    local label=$1
    shift
    [ "$(left)" -gt 40 ] || { echo "$label: skipped (out of time)"; return; }
    timeout 90 dist/bodhi reference --size $SIZE --spp 0 --ao-rays 1 --sky-rays 2 \
        --threads "$(nproc)" -o "/tmp/bodhi_$label" "$@" > "/tmp/bodhi_$label.log" 2>&1
    local lossless jpeg
    lossless=$(timeout 30 dist/bodhi compare --json "$TRUTH" "/tmp/bodhi_${label}_final.png" 2>&1)
    jpeg=$(timeout 30 dist/bodhi compare --json --jpeg 85 "$TRUTH" "/tmp/bodhi_${label}_final.png" 2>&1)
    echo "$label ($*): lossless $lossless; jpeg85 $jpeg"
}
{
    score one
    score ss2 --supersample 2  # what a history at rest could approach: the frame supersampled
    score rest16 --temporal-frames 16 --orbit-deg-s 0
    score orbit5 --temporal-frames 30 --orbit-deg-s 5
    score orbit15 --temporal-frames 30 --orbit-deg-s 15
    score orbit45 --temporal-frames 30 --orbit-deg-s 45
    score rest16_067 --temporal-frames 16 --orbit-deg-s 0 --render-scale 0.67
    score orbit45_067 --temporal-frames 30 --orbit-deg-s 45 --render-scale 0.67
} > "$OUT/accuracy.txt" 2>&1
cp /tmp/bodhi_orbit45_final.png "$OUT/final_orbit45.png" 2>/dev/null
{
    for extra in "--temporal off" "--temporal taa" "--temporal taa --render-scale 0.67"; do
        [ "$(left)" -gt 15 ] || break
        echo "== $extra"
        timeout 30 dist/bodhi render --size $SIZE --repeat 60 --encoder gpu $extra \
            -o /tmp/bodhi_cost.jpg 2>&1 | grep -v '^\[gl\]' | tail -24
    done
} > "$OUT/cost.txt" 2>&1
