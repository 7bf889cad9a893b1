#!/usr/bin/env bash
# GPU cost of the shadow filters: per-pass GPU ms of VSM and EVSM at 1080p
# through both rasterisers (the shadow_moments and shadow passes are the ones that differ), then
# the accuracy sweep of both filters with timer-query costs and the chart of docs/accuracy.md
# ("EVSM beside VSM").
# Usage on the GPU machine: tools/gpu_shadow_filters.sh OUTDIR
# (expects dist/ from tools/bundle.sh, as tools/gpu_quick.sh).
set -uo pipefail
source "$(dirname "$0")/gpu_env.sh"
OUT=${1:-out}
mkdir -p "$OUT"
R=dist/run.sh
for raster in compute hardware; do
    for filter in vsm evsm; do
        echo "== $filter $raster"
        timeout 60 "$R" render --size 1920x1080 --repeat 30 --raster "$raster" \
            --shadow-filter "$filter" -o "$OUT/${filter}_$raster.jpg" 2>&1 |
            grep -v '^\[gl\]' | tee "$OUT/${filter}_$raster.txt"
    done
done
# Within the device's 10 minutes a command: each sweep is 4 scenes x 14-17 settings x 3 repeats.
Q=(timeout 250 "$R" quality --cost gpu --no-plot --threads "$(nproc)")
"${Q[@]}" --knobs shadow_map_size,bleed_reduction,shadow_filter --out "$OUT/vsm" 2>&1 | tail -5
"${Q[@]}" --shadow-filter evsm --knobs shadow_map_size,bleed_reduction,evsm_exponent \
    --out "$OUT/evsm" 2>&1 | tail -5
if python3 -c 'import matplotlib' 2> /dev/null; then
    python3 tools/plot_shadow_filters.py "$OUT" "$OUT/vsm/quality.csv" "$OUT/evsm/quality.csv" \
        > "$OUT/tables.md"
fi
