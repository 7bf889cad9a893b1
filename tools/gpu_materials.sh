#!/usr/bin/env bash
# GPU cost of the glTF material model: per-pass GPU ms at 1080p through both
# rasterisers, for the default scene (no emissive/occlusion: its G-buffer stays 20 bytes a pixel,
# so gbuffer/composite/post_grade cost what they cost without the material model) and, when given,
# a glTF scene with masked/metallic/emissive materials (e.g. ClearCoatTest.gltf from
# assimp-testmodels copied next to dist/).
# Usage on the GPU machine: tools/gpu_materials.sh OUTDIR [SCENE.gltf|.glb]
# (expects dist/ from tools/bundle.sh, as tools/gpu_quick.sh).
set -uo pipefail
OUT=${1:-out}
SCENE=${2:-}
mkdir -p "$OUT"
R=dist/run.sh
run() { echo "== $*"; timeout 60 "$R" render "$@" 2>&1 | grep -v '^\[gl\]'; }
for raster in compute hardware; do
    run --size 1920x1080 --repeat 30 --raster "$raster" -o "$OUT/default_$raster.png" \
        | tee "$OUT/default_$raster.txt"
    if [ -n "$SCENE" ]; then
        run --scene "$SCENE" --size 1920x1080 --repeat 30 --raster "$raster" \
            -o "$OUT/scene_$raster.png" | tee "$OUT/scene_$raster.txt"
    fi
done
