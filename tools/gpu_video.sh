#!/usr/bin/env bash
# On the GPU machine, the H.264 stream's figures in one call (docs/benchmarks.md, "Video"):
#   1. `bodhi video` at 1080p: Mbit/s and SSIM against the lossless frame on a 45 deg/s orbit at
#      30 frames/s, by preset and bitrate, JPEG beside it; the GPU NV12 pass's cost;
#   2. how many H.264 sessions one server holds at 1080p30 (coded on its CPUs);
#   3. JPEG sessions at 1080p30, 32 and 40 of them (the GPU JPEG path, unchanged);
#   4. one session over a 20 Mbit/s link (a network namespace whose loopback tc's tbf limits),
#      H.264 and JPEG, with link adaptation.
# Usage there: tools/gpu_video.sh OUTDIR   (expects dist/ from tools/bundle.sh and .gl/ debs)
set -uo pipefail
OUT=${1:-out}
mkdir -p "$OUT"
source "$(dirname "$0")/gpu_env.sh"
R=dist/run.sh
nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv | tee "$OUT/gpu.txt"
echo "== bodhi video 1080p"
timeout 200 "$R" video --size 1920x1080 --frames 45 --bitrates 0,20000 --crfs 18,20,23 \
    --presets superfast,veryfast --jpeg-qualities 85,70,50 --threads 4 \
    --json "$OUT/video_1080p.json" 2>&1 | grep -v '^\[gl\]' | tee "$OUT/video.txt"
# What one stream's coding costs with fewer slice threads (the CPU a session takes).
for t in 1 2; do
    timeout 60 "$R" video --size 1920x1080 --frames 30 --crfs 20 --presets superfast --threads $t \
        --jpeg-qualities 85 2>&1 | grep 'libx264 ' | sed "s/^/threads $t: /" | tee -a "$OUT/video.txt"
done
echo "== H.264 sessions at 1080p30"
BODHI_LT_FORMAT=h264 BODHI_LT_SIZES=1920x1080 BODHI_LT_STEPS=${BODHI_VIDEO_STEPS:-"1 4 8 12 16 20 24"} \
    BODHI_LT_DURATION=6 BODHI_LT_REST=0 BODHI_PORT=18081 \
    bash tools/loadtest_gpu.sh "$OUT/lt_h264" 2>&1 | grep -v '^\[gl\]' | tail -14
echo "== JPEG sessions at 1080p30"
BODHI_LT_SIZES=1920x1080 BODHI_LT_STEPS="32 40" BODHI_LT_DURATION=6 BODHI_LT_REST=0 BODHI_PORT=18082 \
    bash tools/loadtest_gpu.sh "$OUT/lt_jpeg" 2>&1 | grep -v '^\[gl\]' | tail -8
echo "== one session over a 20 Mbit/s link"
# The bundle's tc, ip and unshare where the image has none (BODHI_BUNDLE_NETNS=1 tools/bundle.sh).
if [ -d dist/bin ]; then
    mkdir -p /tmp/netns-bin
    for tool in tc ip unshare; do
        command -v "$tool" > /dev/null && continue
        printf '#!/bin/sh\nLD_LIBRARY_PATH=%s exec %s "$@"\n' "$PWD/dist/lib" "$PWD/dist/bin/$tool" \
            > "/tmp/netns-bin/$tool"
        chmod +x "/tmp/netns-bin/$tool"
    done
    export PATH="/tmp/netns-bin:$PATH"
fi
if command -v unshare > /dev/null && command -v tc > /dev/null; then
    unshare -n bash -c '
        set -u
        ip link set lo mtu 1500 up
        tc qdisc add dev lo root tbf rate 20mbit burst 64kbit latency 100ms || exit 3
        R=$1; OUT=$2
        "$R" serve --port 18083 > "$OUT/slow_serve.log" 2>&1 &
        server=$!
        for _ in $(seq 300); do
            "$R" loadtest --url http://127.0.0.1:18083 --sessions 1 --duration 0.2 --warmup 0 \
                --size 64x36 --quiet > /dev/null 2>&1 && break
            sleep 0.2
        done
        for fmt in h264 jpeg; do
            echo "-- $fmt"
            "$R" loadtest --url http://127.0.0.1:18083 --sessions 1 --rate 30 --size 1920x1080 \
                --format $fmt --ramp 0 --warmup 3 --duration 10 --quiet \
                --json "$OUT/slow_$fmt.json" | tail -9
        done
        kill -TERM $server; wait $server
    ' _ "$R" "$OUT" 2>&1 | grep -v '^\[gl\]' | tee "$OUT/slow_link.txt"
else
    echo "no unshare or tc here: the 20 Mbit/s link was not measured" | tee "$OUT/slow_link.txt"
fi
