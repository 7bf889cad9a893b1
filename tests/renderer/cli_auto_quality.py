#!/usr/bin/env python3
"""quality=auto on the CLI for a scene with no table entry: as on the server
(tests/server/AutoQualityServeTest.cpp, ASceneWithoutATableEntryFallsBackToTheDefaultScenesAndSaysSo),
it renders with the default scene's entry (exit 0) and says so, naming the scene."""
import json, os, subprocess, sys, tempfile

bodhi, scene, table = sys.argv[1], sys.argv[2], sys.argv[3]
# The compiled-in table's entry for the default scene (re-measured tables change its values).
entry = next(e for e in json.load(open(table)) if e["scene"] == "default" and e["target"] == "asked")
want = f"shadow_map_size={entry['quality']['shadow_map_size']}"
stem = os.path.splitext(os.path.basename(scene))[0]
with tempfile.TemporaryDirectory() as d:
    out = os.path.join(d, "auto.png")
    r = subprocess.run([bodhi, "render", "--scene", scene, "--quality", "auto", "--size", "32x32",
                        "-o", out], capture_output=True, text=True, timeout=240)
    ok = True
    def check(cond, what):
        global ok
        if not cond:
            ok = False
            print("FAIL:", what)
    check(r.returncode == 0, f"exit {r.returncode} (stderr: {r.stderr.strip()})")
    check(os.path.exists(out), "no image written")
    note = [l for l in r.stderr.splitlines() if "quality=auto:" in l]
    check(note and stem in note[0], f"no fallback note naming '{stem}' in: {r.stderr.strip()}")
    # The default scene's entry.
    check(want in r.stdout, f"not the default entry's settings ({want}): {r.stdout.strip()}")
    sys.exit(0 if ok else 1)
