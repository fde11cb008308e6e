#!/usr/bin/env python3
"""Two engines on the same charging case and seeds: are their results the same physics?

  bench/dem/compare_engines.py --a 'A/s{seed}.h5' --b 'B/s{seed}.h5' [--seeds 1-24] [--csv FILE]

--a and --b name each engine's `stockline simulate` charging results of one config, one file per seed
({seed} in the path). A change that only reorders floating-point sums (a new particle order, another thread split) makes
the two runs of one seed differ as two seeds do; a change of the physics moves the means. For the last
circle it prints, per quantity, the mean and standard deviation over the seeds of each engine and Welch's
t-test between them; and the mean |dz| of the stock lines (all circles) between the two engines' runs of
one seed beside that between consecutive seeds of one engine (the seed-to-seed floor).

Needs numpy, h5py, scipy (Debian: python3-numpy, python3-h5py, python3-scipy).
"""
import argparse
import csv
import os
import sys

import h5py
import numpy as np
from scipy import stats

QUANTITIES = [  # (dataset of the last circle, label, factor to the unit)
    ("packing_height", "packing height (mm)", 1e3),
    ("phi_in", "phi_in (deg)", 1.0),
    ("phi_out", "phi_out (deg)", 1.0),
    ("r_apex", "apex radius (mm)", 1e3),
    ("landing_r_centroid", "landing radius, centroid (mm)", 1e3),
    ("apparent_volume", "apparent volume (cm3)", 1e6),
]


def seeds_of(text):
    out = []
    for part in text.split(","):
        lo, _, hi = part.partition("-")
        out += list(range(int(lo), int(hi or lo) + 1))
    return out


def load(path):
    with h5py.File(path, "r") as f:
        circles = sorted(f["circles"].keys())
        last = f["circles/" + circles[-1]]
        row = {q: float(last[q][()]) * k for q, _, k in QUANTITIES}
        row["stock_line_mean_z_mm"] = float(np.mean(last["stock_line_z"][:])) * 1e3
        row["z"] = np.array([f["circles/" + c + "/stock_line_z"][:] for c in circles])
        row["mass_charged_kg"] = float(sum(f["circles/" + c + "/mass_charged"][()] for c in circles))
    return row


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--a", required=True, help="engine A's result per seed, a path with {seed}")
    ap.add_argument("--b", required=True, help="engine B's result per seed, a path with {seed}")
    ap.add_argument("--seeds", default="1-10", help="seeds, e.g. 1-24 or 1,3,5 (default 1-10)")
    ap.add_argument("--csv", help="write one row per engine and seed")
    args = ap.parse_args()
    seeds = [s for s in seeds_of(args.seeds) if all(os.path.exists(p.format(seed=s)) for p in (args.a, args.b))]
    if len(seeds) < 3:
        sys.exit("compare_engines: fewer than 3 seeds with a result in both folders")
    runs = {e: [load(p.format(seed=s)) for s in seeds] for e, p in (("A", args.a), ("B", args.b))}
    print(f"seeds {seeds[0]}..{seeds[-1]} ({len(seeds)}), last circle; A = {args.a}, B = {args.b}")
    print("| quantity | A mean (sd) | B mean (sd) | Welch p |")
    print("|---|---|---|---|")
    keys = [(q, label) for q, label, _ in QUANTITIES] + [("stock_line_mean_z_mm", "mean stock line z (mm)"),
                                                         ("mass_charged_kg", "mass charged (kg)")]
    for q, label in keys:
        a = np.array([r[q] for r in runs["A"]])
        b = np.array([r[q] for r in runs["B"]])
        p = stats.ttest_ind(a, b, equal_var=False).pvalue
        print(f"| {label} | {a.mean():.4g} ({a.std(ddof=1):.2g}) | {b.mean():.4g} ({b.std(ddof=1):.2g}) | {p:.3f} |")
    same_seed = [np.mean(np.abs(x["z"] - y["z"])) * 1e3 for x, y in zip(runs["A"], runs["B"])]
    floor = [np.mean(np.abs(r[i]["z"] - r[i + 1]["z"])) * 1e3 for r in runs.values() for i in range(len(seeds) - 1)]
    print(f"mean |dz| of the stock lines, A against B for one seed: {np.mean(same_seed):.3f} mm "
          f"(range {min(same_seed):.3f}-{max(same_seed):.3f}); consecutive seeds of one engine: "
          f"{np.mean(floor):.3f} mm (range {min(floor):.3f}-{max(floor):.3f})")
    if args.csv:
        with open(args.csv, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(["engine", "seed"] + [q for q, _ in keys])
            for e, rs in runs.items():
                for s, r in zip(seeds, rs):
                    w.writerow([e, s] + [f"{r[q]:.6g}" for q, _ in keys])


if __name__ == "__main__":
    main()
