#!/usr/bin/env python3
"""The DEM floor of Eq. 14-18: Er per circle between two DEM charging runs that differ only in the seed.

Both runs' stock lines are on the same monitor columns; V is each circle's mass charged (scaled from the
sector to the full ring) over the first run's bulk density, as `stockline validate` forms it.
Usage: dem_floor.py RUN_A.h5 RUN_B.h5 [r_min_mm]
"""
import sys

import h5py
import numpy as np


def main():
    a, b = h5py.File(sys.argv[1], "r"), h5py.File(sys.argv[2], "r")
    r_min = float(sys.argv[3]) / 1e3 if len(sys.argv) > 3 else 0.0
    rho = float(a.attrs["bulk_density_kg_per_m3"])
    ring = 360.0 / float(a.attrs["sector_deg"])
    ers = []
    for c in sorted(a["circles"].keys()):
        r = a[f"circles/{c}/stock_line_r"][()]
        za, zb = a[f"circles/{c}/stock_line_z"][()], b[f"circles/{c}/stock_line_z"][()]
        m = r >= r_min
        x, ya, yb = r[m], za[m], zb[m]
        h = 0.5 * (np.abs(ya[1:] - yb[1:]) + np.abs(ya[:-1] - yb[:-1]))   # Eq. 14
        vn = np.sum(2 * np.pi * 0.5 * (x[1:] + x[:-1]) * h * np.diff(x))   # Eq. 15-17
        v = ring * float(a[f"circles/{c}/mass_charged"][()]) / rho          # Eq. 18
        ers.append(vn / v)
        print(f"circle {c}: Er = {100 * vn / v:.1f} %")
    print(f"mean Er = {100 * np.mean(ers):.1f} %")


if __name__ == "__main__":
    main()
