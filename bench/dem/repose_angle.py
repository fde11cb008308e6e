#!/usr/bin/python3
"""Angle of repose of a heap from a particle dump ("id radius x y z" per line; our dump and the LIGGGHTS
write_dump custom output, header lines skipped). The free surface is the highest particle top (z + r) in
radial bins of each of 8 angular sectors; the flank is fitted by least squares between 25 % and 75 % of
the heap foot radius (where the surface falls below 10 % of the apex height). Prints
"angle_deg=<mean> spread_deg=<std over sectors> foot_m=<R> apex_m=<h> n=<particles on the floor>"."""
import math
import sys

import numpy as np


def load(path):
    rows = []
    with open(path) as f:
        for line in f:
            parts = line.split()
            if len(parts) != 5:
                continue
            try:
                rows.append([float(v) for v in parts])
            except ValueError:
                continue
    return np.array(rows)


def sector_angle(r, top, bin_w, foot):
    edges = np.arange(0.0, foot + bin_w, bin_w)
    rc, zc = [], []
    for a, b in zip(edges[:-1], edges[1:]):
        m = (r >= a) & (r < b)
        if m.any():
            rc.append(0.5 * (a + b))
            zc.append(top[m].max())
    rc, zc = np.array(rc), np.array(zc)
    w = (rc >= 0.25 * foot) & (rc <= 0.75 * foot)
    if w.sum() < 3:
        return float("nan")
    slope = np.polyfit(rc[w], zc[w], 1)[0]
    return math.degrees(math.atan(-slope))


def main(path):
    d = load(path)
    rad, x, y, z = d[:, 1], d[:, 2], d[:, 3], d[:, 4]
    keep = z > -0.001
    rad, x, y, z = rad[keep], x[keep], y[keep], z[keep]
    r = np.hypot(x, y)
    top = z + rad
    bin_w = 2.0 * rad.mean()
    # Foot: first radial bin where the surface drops below 10 % of the apex.
    apex = top[r < 3 * bin_w].max() if (r < 3 * bin_w).any() else top.max()
    foot = r.max()
    for a in np.arange(0.0, r.max(), bin_w):
        m = (r >= a) & (r < a + bin_w)
        if not m.any() or top[m].max() < 0.1 * apex:
            foot = a
            break
    phi = np.arctan2(y, x)
    angles = []
    for s in range(8):
        m = (phi >= -math.pi + s * math.pi / 4) & (phi < -math.pi + (s + 1) * math.pi / 4)
        angles.append(sector_angle(r[m], top[m], bin_w, foot))
    a = np.array([v for v in angles if not math.isnan(v)])
    print(f"angle_deg={a.mean():.2f} spread_deg={a.std(ddof=1):.2f} foot_m={foot:.4f} apex_m={apex:.4f} n={len(r)}")


if __name__ == "__main__":
    main(sys.argv[1])
