#!/usr/bin/env bash
# Two builds' frame cost in one lease on the GPU machine, interleaved so clocks and heat fall on
# both alike: each round renders ROUNDS x FRAMES frames at SIZE with each binary (default
# quality, GPU JPEG) and keeps the median "(total)" GPU ms and "(latency)" wall ms `bodhi render`
# prints. Usage there: tools/gpu_compare_binaries.sh OLD NEW [OUTDIR]  (each binary finds its
# libraries through LD_LIBRARY_PATH, e.g. dist/lib from tools/bundle.sh, and its assets through
# BODHI_ASSETS). Writes OUTDIR/compare.txt: a line a render, then each binary's median of
# rounds and NEW / OLD. BODHI_CMP_SIZE (1920x1080), BODHI_CMP_FRAMES (120), BODHI_CMP_ROUNDS (3).
set -uo pipefail
OLD=$1 NEW=$2 OUT=${3:-out}
mkdir -p "$OUT"
source "$(dirname "$0")/gpu_env.sh"
SIZE=${BODHI_CMP_SIZE:-1920x1080}
FRAMES=${BODHI_CMP_FRAMES:-120}
: > "$OUT/compare.txt"
for round in $(seq "${BODHI_CMP_ROUNDS:-3}"); do
    for which in old new; do
        bin=$OLD
        [ "$which" = new ] && bin=$NEW
        timeout 60 "$bin" render --size "$SIZE" --repeat "$FRAMES" --encoder gpu -o /tmp/bodhi_cmp.jpg 2>&1 |
            awk -v w="$which" -v r="$round" '/^  \(total\)/ {t = $2} /^  \(latency\)/ {l = $2}
                END {print w, r, t + 0, l + 0}' >> "$OUT/compare.txt"
    done
done
python3 - "$OUT/compare.txt" <<'PY' | tee -a "$OUT/compare.txt"
import statistics, sys
# A render that failed or timed out printed no total (0): it is reported, not averaged in.
rows = [r for r in (line.split() for line in open(sys.argv[1])) if len(r) == 4]
ok = {w: [r for r in rows if r[0] == w and float(r[2]) > 0] for w in ("old", "new")}
if not ok["old"] or not ok["new"]:
    sys.exit(f"no ratio: renders that printed a total: old {len(ok['old'])}, new {len(ok['new'])}")
med = {w: [statistics.median(float(r[k]) for r in ok[w]) for k in (2, 3)] for w in ok}
for w in ("old", "new"):
    print(f"{w}: GPU total {med[w][0]:.3f} ms, latency {med[w][1]:.3f} ms "
          f"(median of {len(ok[w])} of {sum(r[0] == w for r in rows)} rounds)")
print(f"new / old: GPU {med['new'][0] / med['old'][0]:.3f}, latency {med['new'][1] / med['old'][1]:.3f}")
PY
