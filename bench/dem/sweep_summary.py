#!/usr/bin/env python3
"""Small summaries of a paper sweep's charging results, to keep in the repository.

Usage: bench/dem/sweep_summary.py OUT.csv OUT.h5 RESULT.h5 [RESULT.h5 ...]

OUT.csv: one row per case and circle with the circle's scalars (angles, packing height, apex radius, landing
edges, mass, particles, simulated and wall time), each column named with its unit.
OUT.h5: per case a group with the stock lines (stock_line_r_m, stock_line_z_m: circles x monitor radii) and
the radial mass fraction per circle, and as attributes the case's seed, git revision, status, circles
charged and the command that made it. Both are written to a temporary name and renamed at the end, so a
failed run leaves no half-written file.
"""
import csv
import os
import sys

import h5py
import numpy as np

# dataset in each circle group -> (column, factor to the column's unit)
SCALARS = [
    ("phi_in", "phi_in_deg", 1.0),
    ("phi_out", "phi_out_deg", 1.0),
    ("packing_height", "packing_height_mm", 1e3),
    ("r_apex", "r_apex_mm", 1e3),
    ("landing_r_lower", "landing_r_lower_mm", 1e3),
    ("landing_r_centroid", "landing_r_centroid_mm", 1e3),
    ("landing_r_upper", "landing_r_upper_mm", 1e3),
    ("mass_charged", "mass_charged_g", 1e3),
    ("apparent_volume", "apparent_volume_cm3", 1e6),
    ("particles", "particles", 1.0),
    ("simulated_time", "simulated_time_s", 1.0),
    ("wall_time", "wall_time_s", 1.0),
]


def text(v):
    return v.decode() if isinstance(v, bytes) else str(v)


def main(argv):
    if len(argv) < 4:
        sys.exit(__doc__)
    out_csv, out_h5, results = argv[1], argv[2], argv[3:]
    tmp_csv, tmp_h5 = out_csv + ".part", out_h5 + ".part"
    with open(tmp_csv, "w", newline="") as fc, h5py.File(tmp_h5, "w") as fh:
        w = csv.writer(fc)
        w.writerow(["case", "git", "seed", "circle"] + [c for _, c, _ in SCALARS])
        fh.attrs["description"] = "stock lines of a paper sweep, one group per case (bench/dem/sweep_summary.py)"
        for path in results:
            with h5py.File(path, "r") as f:
                a = f.attrs
                name = text(a["case_name"])
                circles = sorted(f["circles"].keys())
                g = fh.create_group(name)
                for k in ("seed", "git_revision", "status", "circles_done", "command", "created_utc"):
                    if k in a:
                        g.attrs[k] = a[k]
                for src, dst, unit in (("stock_line_r", "stock_line_r_m", "m"),
                                       ("stock_line_z", "stock_line_z_m", "m"),
                                       ("mass_fraction", "mass_fraction", "1")):
                    d = g.create_dataset(dst, data=np.array([f["circles"][c][src][()] for c in circles]),
                                         compression="gzip", compression_opts=6, shuffle=True)
                    d.attrs["units"] = unit
                    d.attrs["description"] = text(f["circles"][circles[0]][src].attrs.get("description", ""))
                for c in circles:
                    grp = f["circles"][c]
                    w.writerow([name, text(a.get("git_revision", "")), int(a["seed"]), int(c)] +
                               [f"{float(grp[s][()]) * k:.6g}" for s, _, k in SCALARS])
    os.replace(tmp_csv, out_csv)
    os.replace(tmp_h5, out_h5)


if __name__ == "__main__":
    main(sys.argv)
