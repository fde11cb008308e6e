#!/usr/bin/env python3
"""Make wu2024_16cases.csv: a 16-case angle-height table for the end-to-end `stockline refit` run.

SYNTHETIC DATA, not DEM results. Wu et al. (Processes 2024) fitted Eq. 9 to 16 cases but print the
coefficients of only 8 (Table 9); the other 8 are in their Supplementary Table S1, which we do not have.
So:
  - the 8 printed cases (NA-1..4, CA-1..4) are sampled from their Table 9 curves;
  - the 8 others -- NA-5..7 (phi0 28.5/31.5/37.5, theta_ch 30), NA-11..13 (same phi0, theta_ch 45)
    (Table 8) and SL-1, SL-3 (D_st 1.6 and 2.0 m, phi0 34.5, theta_ch 35; Table 7; SL-2 is the NA-3
    condition) -- are sampled from the surfaces Eq. 10-13 evaluated at their parameters.
Each case has 15 points (15 charging circles, as in the paper's Fig. 9-10). The packing height after
circle k is h_k = h_max sqrt(k / 15) (full-scale-equivalent metres), with h_max between 0.6 and 0.8 m
(the range of Fig. 8-10) growing with phi0 and falling with theta_ch, as the paper describes (a steeper
material and a smaller chute angle give a higher heap for the same circle). Heights therefore differ
between cases, like DEM heights do. Gaussian noise of 0.3 deg on each angle (numpy default_rng, seed 2024). Table 9 and Eq. 10-13 are read from
configs/published/wu2024.toml.

Usage: /usr/bin/python3 tests/fit/data/make_wu2024_16.py  (rewrites tests/fit/data/wu2024_16cases.csv)
"""
import os
import tomllib

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.abspath(os.path.join(HERE, "..", "..", ".."))
SIGMA_DEG = 0.3
CIRCLES = np.arange(1, 16)


def heights(phi0, theta):
    h_max = 0.7 + 0.02 * (phi0 - 34.5) - 0.005 * (theta - 35.0)
    return h_max * np.sqrt(CIRCLES / 15.0)
SEED = 2024
# Table 8 and the SL cases of Table 7 (no printed coefficients): name, phi0_deg, theta_ch_deg, depth_m
SYNTHETIC = [("NA-5", 28.5, 30.0, 1.8), ("NA-6", 31.5, 30.0, 1.8), ("NA-7", 37.5, 30.0, 1.8),
             ("NA-11", 28.5, 45.0, 1.8), ("NA-12", 31.5, 45.0, 1.8), ("NA-13", 37.5, 45.0, 1.8),
             ("SL-1", 34.5, 35.0, 1.6), ("SL-3", 34.5, 35.0, 2.0)]


def term(t, phi0, theta, depth):
    return {"1": 1.0, "phi0": phi0, "phi0^2": phi0 ** 2, "theta_ch": theta, "theta_ch^2": theta ** 2,
            "phi0*theta_ch": phi0 * theta, "depth": depth, "depth^2": depth ** 2}[t]


def main():
    with open(os.path.join(ROOT, "configs", "published", "wu2024.toml"), "rb") as f:
        law = tomllib.load(f)
    rows = []
    for c in law["cases"]:
        rows.append((c["name"], c["phi0_deg"], c["theta_ch_deg"], c["stock_line_depth_m"],
                     c["a_in"], c["b_in"], c["a_out"], c["b_out"], "Table 9"))
    for name, phi0, theta, depth in SYNTHETIC:
        co = [sum(k * term(t, phi0, theta, depth) for k, t in zip(law["surfaces"][s]["coefficients"],
                                                                  law["surfaces"][s]["terms"]))
              for s in ("a_in", "b_in", "a_out", "b_out")]
        rows.append((name, phi0, theta, depth, *co, "Eq. 10-13"))
    rng = np.random.default_rng(SEED)
    out = os.path.join(HERE, "wu2024_16cases.csv")
    with open(out, "w") as f:
        f.write("# SYNTHETIC angle-height data for the 16 cases of Wu et al. 2024 (see make_wu2024_16.py):\n")
        f.write("# 8 cases sampled from Table 9, 8 from Eq. 10-13; 15 heights per case up to 0.6-0.8 m; noise 0.3 deg, seed 2024.\n")
        f.write("case,phi0_deg,theta_ch_deg,depth_m,h_m,phi_in_deg,phi_out_deg\n")
        for name, phi0, theta, depth, ai, bi, ao, bo, src in rows:
            for h in heights(phi0, theta):
                pin = ai * h * h + bi * h + SIGMA_DEG * rng.standard_normal()
                pout = ao * h * h + bo * h + SIGMA_DEG * rng.standard_normal()
                f.write(f"{name},{phi0},{theta},{depth},{h:.4f},{pin:.4f},{pout:.4f}\n")
    print(out)


if __name__ == "__main__":
    main()
