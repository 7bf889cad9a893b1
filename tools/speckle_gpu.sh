#!/usr/bin/env bash
# Speckles and shimmer on the GPU (docs/accuracy.md "Speckles and shimmer"): the default frame
# at 990x720 and 1920x1080 through both rasterisers, and a slow sideways camera move (4 frames,
# 0.0015 view units a frame) at 320x180 with its 640x360 supersampled version, as PNGs.
# Usage there: tools/speckle_gpu.sh OUTDIR   (expects dist/ from tools/bundle.sh and .gl/ debs)
# Then here: python3 tools/speckle_count.py OUTDIR   (isolated outliers and flicker, as the test)
set -uo pipefail
OUT=${1:-out}
mkdir -p "$OUT"
source "$(dirname "$0")/gpu_env.sh"
nvidia-smi --query-gpu=name,driver_version --format=csv,noheader > "$OUT/gpu.txt" 2>&1
R=dist/run.sh
for raster in compute hardware; do
    for size in 990x720 1920x1080; do
        timeout 60 "$R" render --size "$size" --raster "$raster" -o "$OUT/final_${raster}_${size}.png"
    done
    # The camera of core::Camera (eye 2.2,1.3,2.6, target 0,0.45,0) slid along
    # normalize(cross(target - eye, up)) = (0.7634, 0, -0.6459).
    for i in 0 1 2 3; do
        d=$(awk -v i="$i" 'BEGIN { print 0.0015 * i }')
        eye=$(awk -v d="$d" 'BEGIN { printf "%.6f,1.3,%.6f", 2.2 + 0.7634 * d, 2.6 - 0.6459 * d }')
        tgt=$(awk -v d="$d" 'BEGIN { printf "%.6f,0.45,%.6f", 0.7634 * d, -0.6459 * d }')
        timeout 60 "$R" render --size 320x180 --raster "$raster" --eye "$eye" --target "$tgt" \
            --stage final,depth -o "$OUT/move_${raster}_1x_$i.png"
        timeout 60 "$R" render --size 640x360 --raster "$raster" --eye "$eye" --target "$tgt" \
            -o "$OUT/move_${raster}_2x_$i.png"
    done
done 2>&1 | grep -v '^\[gl\]'
