#!/usr/bin/env bash
# The 1080p default final (rendered on the GPU) against the independent path-traced truth
# (glTF BRDF, traced sky light; docs/accuracy.md, "Independent truths"), traced on every core,
# with the truth's convergence: the final's SSIM and the truth's half-vs-half PSNR at each of
# BODHI_TRUTH_STEPS samples a pixel and the SSIM extrapolated to infinitely many. Each term's
# error (shadow over the whole frame, the shadowed pixels and the penumbra band; sky occlusion;
# diffuse; SSAO, labelled as not in the default frame) comes with it. About 4 minutes on 16
# cores at the defaults. Usage on the GPU machine: tools/gpu_truth.sh [OUTDIR] (OUTDIR defaults
# to $OUT, then ./out; expects dist/ from tools/bundle.sh and .gl/ debs).
# Writes OUTDIR/truth_1080p_errors.json (everything), OUTDIR/truth_1080p_convergence.csv,
# OUTDIR/truth_1080p.txt (the log), the final and the truth as PNG.
set -uo pipefail
OUT=${1:-${OUT:-out}}
mkdir -p "$OUT"
source "$(dirname "$0")/gpu_env.sh"
nvidia-smi --query-gpu=name,driver_version --format=csv,noheader > "$OUT/gpu.txt" 2>/dev/null
nproc > "$OUT/cores.txt"
SPP=${BODHI_TRUTH_SPP:-128}
STEPS=${BODHI_TRUTH_STEPS:-32,64,$SPP}
TMP=$(mktemp -d)
# Stdout is line-buffered: a run cut off by the timeout still leaves every convergence step it
# finished in the log.
timeout "${BODHI_TRUTH_TIMEOUT:-270}" dist/run.sh reference --size 1920x1080 --spp "$SPP" \
    --convergence "$STEPS" --bounces 1 --ao-rays "${BODHI_TRUTH_AO_RAYS:-64}" \
    --sky-rays "${BODHI_TRUTH_SKY_RAYS:-64}" --threads "$(nproc)" --progress -o "$TMP/ref" 2>&1 \
    | grep -v '^\[gl\]' | tee "$OUT/truth_1080p.txt"
cp "$TMP/ref_errors.json" "$OUT/truth_1080p_errors.json" 2>/dev/null
cp "$TMP/ref_final.png" "$OUT/truth_1080p_final.png" 2>/dev/null
cp "$TMP/ref_truth_direct.png" "$OUT/truth_1080p_truth_direct.png" 2>/dev/null
# The convergence table as CSV, from the log (present even when the run was cut off).
{
    echo "spp,half_vs_half_psnr_db,lossless_ssim,lossless_psnr_db,jpeg_ssim,seconds"
    sed -n 's/^  convergence: *\([0-9]*\) spp  half-vs-half \([0-9.]*\) dB  final lossless SSIM \([0-9.]*\) PSNR \([0-9.]*\) dB  JPEG SSIM \([0-9.]*\)  (\([0-9.]*\) s)$/\1,\2,\3,\4,\5,\6/p' \
        "$OUT/truth_1080p.txt"
} > "$OUT/truth_1080p_convergence.csv"
cat "$OUT/truth_1080p_convergence.csv"
grep 'extrapolated' "$OUT/truth_1080p.txt"
rm -rf "$TMP"  # the EXRs stay behind: too large to ship
