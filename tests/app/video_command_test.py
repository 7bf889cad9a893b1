#!/usr/bin/env python3
"""`bodhi video` on real frames (llvmpipe here): every H.264 unit of a rendered orbit decodes to
within SSIM 0.95 of its lossless frame, in fewer bytes than JPEG 85, and the renderer's GPU NV12
pass converts as the CPU converter does (within one code)."""
import json
import subprocess
import sys
import tempfile

bodhi = sys.argv[1]
with tempfile.TemporaryDirectory() as d:
    out = f"{d}/video.json"
    subprocess.run([bodhi, "video", "--size", "192x108", "--frames", "10", "--jpeg-qualities", "85",
                    "--json", out], check=True, timeout=240)
    r = json.load(open(out))
h264 = [row for row in r["rows"] if row["codec"].startswith("h264")]
jpeg = [row for row in r["rows"] if row["codec"].startswith("jpeg")]
assert h264 and jpeg, r["rows"]
assert h264[0]["ssim_min"] >= 0.95, h264[0]
assert h264[0]["mbit_s"] < jpeg[0]["mbit_s"], (h264[0], jpeg[0])
assert h264[0]["key_kb"] > h264[0]["kb_frame"] * 0.5, "the first unit is an IDR, the largest"
assert 0 <= r["nv12_gpu_cpu_max_diff"] <= 1, r["nv12_gpu_cpu_max_diff"]
print("1 passed, 0 failed")
