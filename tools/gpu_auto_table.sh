#!/usr/bin/env bash
# Runs on the GPU machine: chooses the quality=auto table by size from the GPU sweeps kept in
# accuracy/quality_gpu_h100_WxH.csv (no re-sweep: `bodhi quality --from-sweep`), each size with
# its own SSIM bound (the defaults' own final SSIM after JPEG 85 at that size, rounded down; the
# other bounds are ErrorTarget's defaults), then merges the entries into OUTDIR/auto_default.json,
# the file shipped as accuracy/auto_default.json. Usage there: tools/gpu_auto_table.sh OUTDIR
# (expects dist/ from tools/bundle.sh and .gl/ debs; a few minutes on 16 cores).
set -uo pipefail
OUT=${1:-out}
mkdir -p "$OUT"
source "$(dirname "$0")/gpu_env.sh"
nvidia-smi --query-gpu=name,driver_version --format=csv,noheader > "$OUT/card.txt"
parts=()
for spec in 640x360:0.86 1280x720:0.89 1920x1080:0.90; do
    size=${spec%%:*} ssim=${spec##*:}
    sweep="$OUT/sweep_$size"
    mkdir -p "$sweep"
    cp "accuracy/quality_gpu_h100_$size.csv" "$sweep/quality.csv"
    timeout 200 dist/run.sh quality --scenes default --size "$size" --threads "$(nproc)" \
        --cost gpu --truth-spp 64 --target-ssim "$ssim" --no-plot --from-sweep "$sweep" \
        --out "$OUT/auto_$size" > "$OUT/auto_$size.log" 2>&1 ||
        { echo "gpu_auto_table: $size failed, no table written (see $OUT/auto_$size.log)" >&2; exit 1; }
    parts+=("$OUT/auto_$size/auto_default.json")
done
python3 - "$OUT/auto_default.json" "${parts[@]}" <<'PY'
import json, sys
entries = []
for path in sys.argv[2:]:
    entries += json.load(open(path))
json.dump(entries, open(sys.argv[1], "w"), indent=2)
open(sys.argv[1], "a").write("\n")
PY
