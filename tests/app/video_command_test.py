#!/usr/bin/env python3
"""`bodhi video` on real frames (llvmpipe here): every H.264 unit of a rendered orbit decodes to
within SSIM 0.95 of its lossless frame, in fewer bytes than JPEG 85, and the renderer's GPU NV12
pass converts as the CPU converter does (within one code). With temporal accumulation on, the
lossless and the video frames come from histories of their own that stay in step: the same frame
(the NV12 check again), and the knob is in the report."""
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
h264 = [row for row in r["rows"] if row["codec"].startswith("h264")]
jpeg = [row for row in r["rows"] if row["codec"].startswith("jpeg")]
assert h264 and jpeg, r["rows"]
assert h264[0]["ssim_min"] >= 0.95, h264[0]
assert h264[0]["mbit_s"] < jpeg[0]["mbit_s"], (h264[0], jpeg[0])
assert h264[0]["key_kb"] > h264[0]["kb_frame"] * 0.5, "the first unit is an IDR, the largest"
assert 0 <= r["nv12_gpu_cpu_max_diff"] <= 1, r["nv12_gpu_cpu_max_diff"]

t = video("--temporal", "taa")
assert t["quality"]["temporal"] == "taa", t["quality"]
assert 0 <= t["nv12_gpu_cpu_max_diff"] <= 1, t["nv12_gpu_cpu_max_diff"]
h264_taa = [row for row in t["rows"] if row["codec"].startswith("h264")]
assert h264_taa and h264_taa[0]["ssim_min"] >= 0.95, h264_taa
print("2 passed, 0 failed")
