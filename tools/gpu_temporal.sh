#!/usr/bin/env bash
# The pass table's frame cost against a previous binary, and temporal accumulation's cost and
# accuracy, in one lease on the GPU machine. Usage there: tools/gpu_temporal.sh [OUTDIR]
# (expects dist/ from tools/bundle.sh, optionally dist/bodhi_old: the binary to compare with).
# Writes OUTDIR/cost.txt (median GPU ms per pass, old and new alternating, 1080p), taa_cost.txt
# (the temporal frame's passes, native and at render_scale 0.67), accuracy.txt (the final against
# the path-traced direct truth: one frame, after 30 frames orbiting at 45 deg/s, after 16 at
# rest, and upscaled from 0.67 while orbiting) and accuracy.csv.
set -uo pipefail
OUT=${1:-${OUT:-out}}
mkdir -p "$OUT"
source "$(dirname "$0")/gpu_env.sh"
nvidia-smi --query-gpu=name,driver_version --format=csv,noheader > "$OUT/gpu.txt" 2>/dev/null
# A binary of dist/ runs with the bundle's libraries and assets (exported: `timeout` runs
# programs, not shell functions).
export LD_LIBRARY_PATH="$PWD/dist/lib${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
export BODHI_ASSETS="${BODHI_ASSETS:-$PWD/dist/assets}"
{
    for round in 1 2; do
        for bin in bodhi_old bodhi; do
            [ -x "dist/$bin" ] || continue
            echo "== $bin round $round"
            timeout 60 "dist/$bin" render --size 1920x1080 --repeat 40 --encoder gpu \
                -o /tmp/cost.jpg 2>&1 | grep -v '^\[gl\]' | tail -22
        done
    done
} | tee "$OUT/cost.txt"
{
    for extra in "" "--render-scale 0.67"; do
        echo "== temporal taa $extra"
        timeout 60 dist/bodhi render --size 1920x1080 --repeat 40 --encoder gpu --temporal taa \
            $extra -o /tmp/taa.jpg 2>&1 | grep -v '^\[gl\]' | tail -24
    done
} | tee "$OUT/taa_cost.txt"
ref() {  # ref LABEL ARGS...: one reference run, its summary lines into accuracy.txt
    local label=$1
    shift
    echo "== $label: $*"
    timeout "${BODHI_REF_TIMEOUT:-150}" dist/bodhi reference --size 1920x1080 --spp \
        "${BODHI_TRUTH_SPP:-64}" --bounces 1 --ao-rays 1 --sky-rays 2 --threads "$(nproc)" \
        -o "/tmp/ref_$label" "$@" 2>&1 | grep -v '^\[gl\]' | grep -i 'ssim\|temporal\|final\|wall'
    case $label in one | orbit30) cp "/tmp/ref_${label}_final.png" "$OUT/final_$label.png" ;; esac
}
{
    ref one
    ref orbit30 --temporal-frames 30 --orbit-deg-s 45
    ref rest16 --temporal-frames 16 --orbit-deg-s 0
    ref orbit30_067 --temporal-frames 30 --orbit-deg-s 45 --render-scale 0.67
} | tee "$OUT/accuracy.txt"
