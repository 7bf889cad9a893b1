#!/usr/bin/env python3
"""`bodhi video` on real frames (llvmpipe here): every H.264 unit of a rendered orbit decodes to
within SSIM 0.95 of its lossless frame, in fewer bytes than JPEG 85, and the renderer's GPU NV12
pass converts as the CPU converter does (within one code). By default (quality.temporal auto) a
session's video frames accumulate, and so do the orbit's: the lossless and the video frames come
from histories of their own that stay in step (the NV12 check again), and the report says taa;
--temporal off is honoured. Given a truth of the framing view, the
orbit ends at it: the renderer's own frame of that view as the truth scores its last lossless
frame 1, each coded row's last frame less; a truth of another size is refused."""
import json
import subprocess
import sys
import tempfile

bodhi = sys.argv[1]


def video(*extra):
    with tempfile.TemporaryDirectory() as d:
        out = f"{d}/video.json"
        subprocess.run([bodhi, "video", "--size", "192x108", "--frames", "10", "--jpeg-qualities",
                        "85", "--json", out, *extra], check=True, timeout=240)
        return json.load(open(out))


r = video()
# quality.temporal is auto by default, which accumulates a session's video frames: so does this.
assert r["quality"]["temporal"] == "taa", r["quality"]
h264 = [row for row in r["rows"] if row["codec"].startswith("h264")]
jpeg = [row for row in r["rows"] if row["codec"].startswith("jpeg")]
assert h264 and jpeg, r["rows"]
assert h264[0]["ssim_min"] >= 0.95, h264[0]
assert h264[0]["mbit_s"] < jpeg[0]["mbit_s"], (h264[0], jpeg[0])
assert h264[0]["key_kb"] > h264[0]["kb_frame"] * 0.5, "the first unit is an IDR, the largest"
assert 0 <= r["nv12_gpu_cpu_max_diff"] <= 1, r["nv12_gpu_cpu_max_diff"]

t = video("--temporal", "off")
assert t["quality"]["temporal"] == "off", t["quality"]
assert 0 <= t["nv12_gpu_cpu_max_diff"] <= 1, t["nv12_gpu_cpu_max_diff"]
h264_off = [row for row in t["rows"] if row["codec"].startswith("h264")]
assert h264_off and h264_off[0]["ssim_min"] >= 0.95, h264_off
with tempfile.TemporaryDirectory() as d:
    truth = f"{d}/truth.png"
    subprocess.run([bodhi, "render", "--size", "192x108", "-o", truth], check=True, timeout=120,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    v = video("--truth", truth, "--temporal", "off")  # the render's frame is not accumulated
    assert v["truth"] == truth and v["lossless_ssim_truth"] > 0.999, v.get("lossless_ssim_truth")
    for row in v["rows"]:
        assert 0.8 < row["ssim_truth"] < 0.9999, row
    # A truth of another size than the orbit's is refused, and the message names its size.
    p = subprocess.run([bodhi, "video", "--size", "192x110", "--frames", "10", "--truth", truth],
                       capture_output=True, text=True, timeout=120)
    assert p.returncode != 0 and "192x108" in p.stderr, (p.returncode, p.stderr)
print("3 passed, 0 failed")
