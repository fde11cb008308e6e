#!/usr/bin/env python3
"""The active set's speed-up on a charging run (docs/benchmarks-dem.md, "Active set").

The same case, seed and thread count with and without `[run.active_set] enabled`, one after the other in
this run: each run's wall time and CPU time (user + system of the child, from getrusage), their ratios,
the particles at the end. Runs under `nice -n 10` with `--threads 1` (a shared machine: other jobs beside
stretch the wall time, the CPU time much less).

Usage: bench/dem/bench_active_set.py STOCKLINE OUTDIR [--circles N] [--config FILE] [--sector]
                                       [--set KEY=VALUE ...] [--active-set KEY=VALUE ...]
                                       [--variant NAME:KEY=VALUE,... ...]
  --sector   run the case in a 10 deg periodic sector (furnace.sector_deg = 10, side = "periodic",
             inner radius and monitors from 60 mm), e.g. the paper's NA-3 with the full size distribution
  --set      passed to both runs (e.g. run.active_set.rest_time_s=0.05)
  --active-set  passed to the active-set run only (e.g. run.active_set.wake_depth_mm=3)
  --variant  NAME:KEY=VALUE,...: one more active-set run with those keys, against the same full run
Writes OUTDIR/full.h5, OUTDIR/active.h5 (and OUTDIR/NAME.h5 per variant, each with its --json summary
beside it), OUTDIR/timings.csv and OUTDIR/eta.csv (the progress line's ETA after each circle against the wall
time that was actually left then).
"""
import argparse
import csv
import json
import os
import re
import resource
import subprocess
import sys
import time


PROGRESS = re.compile(r"\((\d+)/(\d+) circles\) .*?([0-9.]+) s elapsed, ~([0-9.]+) s left")


def run(binary, config, out, sets):
    """Runs one case; returns wall, CPU, the JSON summary and the progress ETA at each circle (circles done,
    predicted seconds left, the seconds that were actually left when the line was printed)."""
    cmd = ["nice", "-n", "10", binary, "simulate", config, "--threads", "1", "--json", "--out", out]
    for s in sets:
        cmd += ["--set", s]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.monotonic()
    js_file = out + ".json"
    with open(js_file, "w") as js_out:
        proc = subprocess.Popen(cmd, stdout=js_out, stderr=subprocess.PIPE, text=True)
        seen = []  # (circles done, predicted left s, time of the line)
        for line in proc.stderr:
            m = PROGRESS.search(line)
            if m:
                seen.append((int(m.group(1)), float(m.group(4)), time.monotonic()))
        proc.wait()
    t1 = time.monotonic()
    wall = t1 - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    if proc.returncode != 0:
        sys.exit(f"{' '.join(cmd)} failed with exit {proc.returncode}")
    eta = [(k, left, t1 - t) for k, left, t in seen]
    with open(js_file) as js_in:
        return wall, cpu, json.load(js_in), eta


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("stockline")
    ap.add_argument("outdir")
    ap.add_argument("--circles", type=int, default=2)
    ap.add_argument("--config", default="configs/cases/paper/NA-3.toml")
    ap.add_argument("--sector", action="store_true")
    ap.add_argument("--set", action="append", default=[])
    ap.add_argument("--active-set", action="append", default=[],
                    help="passed to the active-set run only (e.g. run.active_set.wake_depth_mm=3)")
    ap.add_argument("--variant", action="append", default=[],
                    help="NAME:KEY=VALUE,KEY=VALUE: a further active-set run against the same full run")
    a = ap.parse_args()
    os.makedirs(a.outdir, exist_ok=True)
    sets = [f"charge.circles={a.circles}"] + a.set
    if a.sector:
        sets += ["furnace.sector_deg=10", 'furnace.side="periodic"', "furnace.inner_radius_mm=60",
                 "monitors.r_min_mm=60"]
    rows, etas = [], []
    runs = [("full", ["run.active_set.enabled=false"]), ("active", ["run.active_set.enabled=true"] + a.active_set)]
    for v in a.variant:
        name, _, keys = v.partition(":")
        runs.append((name, ["run.active_set.enabled=true"] + [k for k in keys.split(",") if k]))
    for name, extra in runs:
        wall, cpu, js, eta = run(a.stockline, a.config, os.path.join(a.outdir, name + ".h5"), sets + extra)
        etas += [{"run": name, "circles_done": k, "eta_predicted_s": f"{left:.1f}", "remaining_s": f"{rem:.1f}"}
                 for k, left, rem in eta]
        per_circle = [c.get("wall_time_s") for c in js.get("circles", [])]
        rows.append({"run": name, "circles": js.get("circles_done"), "wall_s": f"{wall:.2f}",
                     "cpu_s": f"{cpu:.2f}", "status": js.get("status"),
                     "circle_wall_s": " ".join(f"{x:.2f}" for x in per_circle if x is not None)})
        print(f"{name}: wall {wall:.1f} s, cpu {cpu:.1f} s, circles {rows[-1]['circle_wall_s']}", flush=True)
    with open(os.path.join(a.outdir, "timings.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
        w.writeheader()
        w.writerows(rows)
    if etas:
        with open(os.path.join(a.outdir, "eta.csv"), "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(etas[0].keys()))
            w.writeheader()
            w.writerows(etas)
    f = rows[0]
    for s in rows[1:]:
        print(f"speed-up (full / {s['run']}): wall {float(f['wall_s']) / float(s['wall_s']):.2f}x, "
              f"cpu {float(f['cpu_s']) / float(s['cpu_s']):.2f}x")


if __name__ == "__main__":
    main()
