"""Figures for `charging` results (DEM charging of the scaled furnace, docs/hdf5-layout.md):
stock lines by circle, repose angles against packing height, radial mass fraction by circle."""
import os

import h5py
import numpy as np

import style


def plot(h5file, out_dir):
    base = os.path.splitext(os.path.basename(h5file))[0]
    pngs = []
    with h5py.File(h5file, "r") as h:
        name = style.attr(h, "case_name", base)
        circles = sorted(h["circles"].keys()) if "circles" in h else []
        cmap = __import__("matplotlib").colormaps["viridis"]
        # Stock lines by circle.
        fig, ax = style.figure()
        ax.plot(h["/initial/stock_line_r"][:] * 1e3, h["/initial/stock_line_z"][:] * 1e3, "k--", lw=1, label="initial")
        for k, c in enumerate(circles):
            g = h["circles"][c]
            ax.plot(g["stock_line_r"][:] * 1e3, g["stock_line_z"][:] * 1e3, color=cmap(k / max(1, len(circles) - 1)),
                    lw=1.2, label=f"circle {int(c)}" if (k % max(1, len(circles) // 6) == 0 or k == len(circles) - 1) else None)
        ax.set_xlabel("radius r (mm)")
        ax.set_ylabel("stock line height z (mm)")
        ax.set_title(f"{name}: stock line after each circle")
        ax.legend(fontsize=7)
        pngs.append(style.save(fig, os.path.join(out_dir, f"{base}_stock_lines.png")))
        # Angles against packing height.
        h_m = np.array([h["circles"][c]["packing_height"][()] for c in circles])
        pin = np.array([h["circles"][c]["phi_in"][()] for c in circles])
        pout = np.array([h["circles"][c]["phi_out"][()] for c in circles])
        fig, ax = style.figure()
        ax.plot(h_m * 1e3, pin, "o-", label=r"$\varphi_{in}$")
        ax.plot(h_m * 1e3, pout, "s-", label=r"$\varphi_{out}$")
        for x, y, c in zip(h_m * 1e3, pin, circles):
            if np.isfinite(y):
                ax.annotate(str(int(c)), (x, y), fontsize=6, xytext=(2, 2), textcoords="offset points")
        ax.set_xlabel("packing height h (mm, model scale)")
        ax.set_ylabel("repose angle (deg)")
        ax.set_title(f"{name}: repose angles against packing height (labels: circle)")
        ax.legend()
        pngs.append(style.save(fig, os.path.join(out_dir, f"{base}_angles.png")))
        # Mass fraction by circle.
        r = h["/radial_bins_r"][:] * 1e3
        fig, ax = style.figure()
        for k, c in enumerate(circles):
            ax.plot(r, h["circles"][c]["mass_fraction"][:] * 100, color=cmap(k / max(1, len(circles) - 1)), lw=1)
        ax.axhline(3.0, color="grey", ls=":", lw=1)
        ax.set_xlabel("radius r (mm)")
        ax.set_ylabel("mass fraction (%)")
        ax.set_title(f"{name}: radial mass fraction of each circle (3 % line dotted)")
        pngs.append(style.save(fig, os.path.join(out_dir, f"{base}_mass_fraction.png")))
    return pngs
