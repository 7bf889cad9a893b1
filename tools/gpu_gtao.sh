#!/usr/bin/env bash
# GTAO and quality=auto by size, on the GPU machine (docs/accuracy.md, "GTAO beside Crytek SSAO"):
# the SSAO passes' GPU ms at 1080p for the default GTAO, 8 taps, a 4-tap blur and Crytek; AO MAE
# against the ray-traced AO from 640x360 to 1080p (the reference traces on the CPUs); and the
# by-size quality sweep of the default scene, whose auto_default.json is the table by size.
# Usage there: tools/gpu_gtao.sh OUTDIR   (expects dist/ from tools/bundle.sh and .gl/ debs);
# about 10 min in all: BODHI_QUALITY_SIZES=640x360 (etc.) splits the sweep over several calls.
set -uo pipefail
OUT=${1:-out}
mkdir -p "$OUT"
source "$(dirname "$0")/gpu_env.sh"
R=dist/run.sh
for v in "" "--ssao-samples 8" "--ssao-blur-taps 4" "--ssao-samples 8 --ssao-blur-taps 4" \
    "--ssao-method crytek --ssao-samples 10"; do
    echo "== render --size 1920x1080 --repeat 30 $v"
    # shellcheck disable=SC2086  # $v is a list of flags
    timeout 90 "$R" render --size 1920x1080 --repeat 30 $v 2>&1 | grep -E "ssao|total"
done | tee "$OUT/gtao_passes.txt"
for s in 640x360 1280x720 1920x1080; do
    echo "== reference --size $s"
    timeout 150 "$R" reference --size "$s" --spp 0 --threads "$(nproc)" -o "$OUT/ref_$s" 2>&1 \
        | grep -E "ssao|standard error"
done | tee "$OUT/gtao_ao.txt"
timeout "${BODHI_QUALITY_TIMEOUT:-420}" "$R" quality --scenes default --sizes \
    "${BODHI_QUALITY_SIZES:-640x360,1280x720,1920x1080}" --threads "$(nproc)" --cost gpu \
    --out "$OUT/quality_sizes" 2>&1 | grep -v '^\[gl\]\|^bodhi:' | tail -20
