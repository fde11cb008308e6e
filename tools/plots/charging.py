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
        # Mass fraction by circle: one small panel per circle, the 3 % line and the landing edges marked.
        r = h["/radial_bins_r"][:] * 1e3
        n = max(1, len(circles))
        cols = min(4, n)
        rows = (n + cols - 1) // cols
        import matplotlib.pyplot as plt

        fig, axes = plt.subplots(rows, cols, figsize=(2.6 * cols + 0.6, 1.9 * rows + 0.9), dpi=130, sharex=True,
                                 sharey=True, squeeze=False)
        top = max([float(np.nanmax(h["circles"][c]["mass_fraction"][:])) * 100 for c in circles] + [3.5])
        for k in range(rows * cols):
            ax = axes[k // cols][k % cols]
            if k >= len(circles):
                ax.axis("off")
                continue
            g = h["circles"][circles[k]]
            ax.grid(True, alpha=0.3)
            ax.plot(r, g["mass_fraction"][:] * 100, color="tab:blue", lw=1.1)
            ax.axhline(3.0, color="tab:red", ls=":", lw=1)
            for key, ls_ in (("landing_r_lower", "--"), ("landing_r_centroid", "-"), ("landing_r_upper", "--")):
                if key in g and np.isfinite(g[key][()]):
                    ax.axvline(g[key][()] * 1e3, color="0.3", ls=ls_, lw=0.8)
            ax.text(0.03, 0.92, f"circle {int(circles[k])}", transform=ax.transAxes, fontsize=8, va="top")
            ax.set_ylim(0, top * 1.1)
            if k // cols == rows - 1:
                ax.set_xlabel("radius r (mm)", fontsize=8)
            if k % cols == 0:
                ax.set_ylabel("mass fraction (%)", fontsize=8)
            ax.tick_params(labelsize=7)
        fig.suptitle(f"{name}: radial mass fraction of each circle\nred dotted: 3 %; grey: landing edges at 3 % "
                     "(dashed) and maximum (solid)", fontsize=9)
        pngs.append(style.save(fig, os.path.join(out_dir, f"{base}_mass_fraction.png")))
    return pngs
