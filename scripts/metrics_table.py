#!/usr/bin/env python3
"""The crown metrics of every shared scan, both methods, as a Markdown table (docs/METRICS.md).

    python3 scripts/metrics_table.py [--bin target/release/crownshape] [--data ../shared/data]
        [-- extra reconstruct flags, default: --crown-base auto --outliers]
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile

here = os.path.dirname(os.path.abspath(__file__))
ap = argparse.ArgumentParser()
ap.add_argument("--bin", default=os.path.join(here, "..", "target", "release", "crownshape"))
ap.add_argument("--data", default=os.environ.get("CROWNSHAPE_DATA", os.path.join(here, "..", "..", "shared", "data")))
ap.add_argument("flags", nargs="*", default=["--crown-base", "auto", "--outliers"])
a = ap.parse_args()

scans = sorted(f for f in os.listdir(a.data) if f.rsplit(".", 1)[-1] in ("txt", "xyz", "las", "laz"))
print("flags: `" + " ".join(a.flags) + "`\n")
print("| scan | method | points in | used | classes | outliers | stem | crown base | tree height | crown length | alpha | volume | area | projected | diam max | diam mean | hull volume | hull projected |")
print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
with tempfile.TemporaryDirectory() as tmp:
    for scan in scans:
        for method in ("global", "local"):
            report = os.path.join(tmp, "r.json")
            cmd = [a.bin, "reconstruct", os.path.join(a.data, scan), "-o", os.path.join(tmp, "c.ply"),
                   "--report", report, "--method", method, "-q"] + a.flags
            done = subprocess.run(cmd, capture_output=True, text=True)
            if done.returncode != 0:
                print(f"| {scan} | {method} | failed: {done.stderr.strip()} |")
                continue
            r = json.load(open(report))
            s, m = r["selection"], r["metrics"]
            classes = ", ".join(f"{n} of {c}" for c, n in s["dropped_classes"].items()) or "-"
            print(f"| {scan} | {method} | {s['points_in']} | {s['points_used']} | {classes} | {s['outliers']} | "
                  f"{s['stem_points']} | {m['crown_base_height']:.3f} | {m['tree_height']:.3f} | {m['crown_length']:.3f} | "
                  f"{r['alpha']:.4f} | {m['crown_volume']:.3f} | {m['crown_area']:.3f} | {m['projected_area']:.3f} | "
                  f"{m['diameter_max']:.3f} | {m['diameter_mean']:.3f} | {m['hull_volume']:.3f} | {m['hull_projected_area']:.3f} |")
            sys.stdout.flush()
