"""Figure for `repose` results: free-surface points by sector with the mean fitted flank angle."""
import os

import h5py
import numpy as np

import style


def plot(h5file, out_dir):
    base = os.path.splitext(os.path.basename(h5file))[0]
    with h5py.File(h5file, "r") as h:
        r = h["/surface/r"][:] * 1e3
        z = h["/surface/z"][:] * 1e3
        sec = h["/surface/sector"][:]
        ang = float(h["/angle"][()])
        spread = float(h["/spread"][()])
        lo, hi = h["/flank_from"][()] * 1e3, h["/flank_to"][()] * 1e3
        fig, ax = style.figure()
        sc = ax.scatter(r, z, c=sec, s=8, cmap="tab10")
        ax.axvspan(lo, hi, color="grey", alpha=0.1, label="fitted flank window")
        ax.set_xlabel("radius r (mm)")
        ax.set_ylabel("surface height z (mm)")
        ax.set_title(f"{style.attr(h, 'name', base)}: angle of repose {ang:.1f} deg (sector spread {spread:.1f} deg)")
        fig.colorbar(sc, ax=ax, label="sector")
        ax.legend()
        return [style.save(fig, os.path.join(out_dir, f"{base}_surface.png"))]
