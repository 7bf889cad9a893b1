#!/usr/bin/env python3
"""`bodhi quality --from-sweep DIR` chooses quality=auto from an earlier run's rows instead of
sweeping: a row edited in DIR's CSV (one Poisson tap made far cheaper than the start) must
decide the choice, the rows written back are DIR's, and a folder with no sweep is refused."""
import csv, json, os, subprocess, sys, tempfile

bodhi = sys.argv[1]
# Every error target open: this checks where the rows come from, not which ones meet a bound
# (against the ray-only AO and sky-light truths no setting meets the default AO and diffuse ones).
common = ["quality", "--scenes", "default", "--size", "48x27", "--ao-rays", "4",
          "--cost-warmup-ms", "0", "--progress", "--target-psnr", "-1", "--target-ssim", "-1",
          "--target-ao", "1", "--target-diffuse", "10", "--no-plot"]
failures = []


def check(cond, what):
    failures.extend([] if cond else [what])


def run(*args):
    return subprocess.run([bodhi, *common, *args], capture_output=True, text=True, timeout=240)


with tempfile.TemporaryDirectory() as d:
    first, second = os.path.join(d, "first"), os.path.join(d, "second")
    r = run("--knobs", "poisson_taps", "--out", first)
    check(r.returncode == 0, f"sweep: exit {r.returncode}: {r.stderr[-400:]}")
    path = os.path.join(first, "quality.csv")
    rows = list(csv.DictReader(open(path)))
    fields = list(rows[0].keys())
    one = [x for x in rows if x["knob"] == "poisson_taps" and x["value"] == "1"]
    check(len(one) == 1, "no poisson_taps=1 row")
    for x in rows:  # the start costs 1000 ms everywhere, one tap 1 ms: a saving past any noise
        x["cost_ms"] = x["gpu_ms"] = "1000"
    one[0]["cost_ms"] = one[0]["gpu_ms"] = "1"
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=fields, lineterminator="\n")
        w.writeheader()
        w.writerows(rows)
    r = run("--from-sweep", first, "--out", second)
    check(r.returncode == 0, f"--from-sweep: exit {r.returncode}: {r.stderr[-400:]}")
    check("sweep default [" not in r.stderr, "it swept again")
    table = json.load(open(os.path.join(second, "auto_default.json")))
    asked = next(e for e in table if e["target"] == "asked")
    check(asked["quality"]["poisson_taps"] == 1, f"not the edited row's choice: {asked['quality']}")
    check(abs(asked["predicted_cost_ms"] - 1) < 1e-6, f"predicted {asked['predicted_cost_ms']}")
    check((asked["width"], asked["height"]) == (48, 27), "size not written")
    again = list(csv.DictReader(open(os.path.join(second, "quality.csv"))))
    check([float(x["cost_ms"]) for x in again] == [float(x["cost_ms"]) for x in rows],
          "rows not DIR's")
    empty = os.path.join(d, "empty")
    os.makedirs(empty)
    r = run("--from-sweep", empty, "--out", os.path.join(d, "third"))
    check(r.returncode == 1 and "no sweep at" in r.stderr, f"empty folder: {r.returncode} {r.stderr[-300:]}")
for what in failures:
    print("FAIL:", what)
sys.exit(1 if failures else 0)
