"""Figures for `growth` results (stockline growth): stock lines by circle for each model, the flow lines,
and the repose angles against the packing height with the angle laws used."""
import math
import os

import h5py
import matplotlib.pyplot as plt
import numpy as np
from matplotlib import cm
from matplotlib.colors import Normalize

import style

MODEL_LABEL = {"self-adaption": "self-adaption model", "one-line": "one-line baseline", "two-line": "two-line baseline"}


def _circles(h, model):
    g = h["models"][model]["circles"]
    return [g[k] for k in sorted(g.keys())]


def _stock_lines(h, model, out, stem):
    circles = _circles(h, model)
    n = len(circles)
    r0 = h["initial/stock_line_r"][()] * 1e3
    z0 = h["initial/stock_line_z"][()] * 1e3
    R = style.attr(h, "throat_radius_m", 0.0) * 1e3
    fig, ax = style.figure(9.0, 6.0)
    cmap = plt.get_cmap("viridis")
    norm = Normalize(vmin=1, vmax=max(n, 2))
    prev = z0
    ax.plot(r0, z0, color="0.35", lw=1.2, ls="--", label="initial stock line")
    for k, c in enumerate(circles):
        r = c["stock_line_r"][()] * 1e3
        z = c["stock_line_z"][()] * 1e3
        col = cmap(norm(k + 1))
        ax.fill_between(r, prev, z, color=col, alpha=0.18, lw=0)
        ax.plot(r, z, color=col, lw=1.3)
        prev = z
    # The flow lines of circle 1 from the chute tip, the chute itself, and every circle's centroid landing point.
    c0 = circles[0]
    for name in ("lower", "centroid", "upper"):
        fr = c0["flow_%s_r" % name][()] * 1e3
        fz = c0["flow_%s_z" % name][()] * 1e3
        ax.plot(fr, fz, color="tab:red" if name == "centroid" else "salmon", lw=1.0 if name == "centroid" else 0.8,
                label="flow lines (centroid, edges), circle 1" if name == "centroid" else None)
    tip_r, tip_z = c0["flow_centroid_r"][0] * 1e3, c0["flow_centroid_z"][0] * 1e3
    a = math.radians(c0["chute_angle"][()])
    L = 60.0
    ax.plot([tip_r - L * math.sin(a), tip_r], [tip_z + L * math.cos(a), tip_z], color="0.25", lw=4,
            solid_capstyle="butt", label="chute (%.0f deg)" % c0["chute_angle"][()])
    lr = [c["landing_r_centroid"][()] * 1e3 for c in circles]
    lz = [c["landing_z_centroid"][()] * 1e3 for c in circles]
    ax.scatter(lr, lz, c=[norm(k + 1) for k in range(n)], cmap=cmap, norm=Normalize(0, 1), s=14,
               edgecolors="tab:red", linewidths=0.8, zorder=5, label="centroid landing point per circle")
    if R > 0:
        ax.axvline(R, color="k", lw=2.0, label="throat wall")
        pass
    zmax = max(np.max(prev), 1.0)
    ax.set_ylim(min(np.min(z0), 0.0) - 0.05 * zmax, max(tip_z + 25.0, 1.2 * zmax))
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlim(0.0, R * 1.02 if R > 0 else None)
    ax.set_xlabel("radius r from the furnace axis [mm]")
    ax.set_ylabel("height z above the base level [mm]")
    ax.set_title("%s: stock line after each of %d circles (%s)" % (MODEL_LABEL.get(model, model), n,
                                                                   style.attr(h, "name", "")), fontsize=10)
    sm = cm.ScalarMappable(norm=norm, cmap=cmap)
    cb = fig.colorbar(sm, ax=ax, pad=0.01, shrink=0.8)
    cb.set_label("circle")
    ax.legend(loc="upper left", fontsize=8, framealpha=0.9)
    return style.save(fig, os.path.join(out, "%s_%s_stock_lines.png" % (stem, model)))


def _angles(h, out, stem):
    if "self-adaption" not in h["models"]:
        return None
    m = h["models/self-adaption"]
    hl = m["packing_height_law"][()]
    fig, ax = style.figure(6.5, 4.2)
    ax.plot(hl, m["phi_in"][()], "o", color="tab:blue", label="inner angle, per circle")
    ax.plot(hl, m["phi_out"][()], "s", color="tab:orange", label="outer angle, per circle")
    a_in, b_in = h["program/law_a_in"][0], h["program/law_b_in"][0]
    a_out, b_out = h["program/law_a_out"][0], h["program/law_b_out"][0]
    x = np.linspace(0.0, max(hl.max() * 1.15, 0.1), 200)
    ceil = style.attr(h, "angle_ceiling_deg", 90.0)

    def law(a, b):
        hv = -b / (2 * a) if (a < 0 < b) else np.inf
        xx = np.minimum(x, hv)
        return np.minimum(a * xx * xx + b * xx, ceil)

    ax.plot(x, law(a_in, b_in), color="tab:blue", lw=1, label="inner law %.1f h^2 + %.1f h" % (a_in, b_in))
    ax.plot(x, law(a_out, b_out), color="tab:orange", lw=1, label="outer law %.1f h^2 + %.1f h" % (a_out, b_out))
    ax.set_xlabel("packing height h at the law's scale [m] (x %g)" % style.attr(h, "length_scale", 1.0))
    ax.set_ylabel("repose angle [deg]")
    ax.set_title("Self-adaption model: repose angles vs packing height (Eq. 9)", fontsize=10)
    ax.legend(fontsize=8)
    return style.save(fig, os.path.join(out, "%s_angles.png" % stem))


def _compare(h, out, stem):
    models = [m.decode() if isinstance(m, bytes) else m for m in h["models_run"][()]]
    fig, ax = style.figure(7.0, 4.2)
    r0 = h["initial/stock_line_r"][()] * 1e3
    ax.plot(r0, h["initial/stock_line_z"][()] * 1e3, color="0.4", ls="--", lw=1, label="initial")
    colors = {"self-adaption": "tab:blue", "one-line": "tab:green", "two-line": "tab:purple"}
    for m in models:
        c = _circles(h, m)
        for k in range(len(c)):
            last = k == len(c) - 1
            if (k + 1) % 5 and not last:
                continue
            ax.plot(c[k]["stock_line_r"][()] * 1e3, c[k]["stock_line_z"][()] * 1e3, color=colors.get(m, "k"),
                    lw=1.6 if last else 0.8, label=MODEL_LABEL.get(m, m) if last else None)
    ax.set_xlabel("radius r [mm]")
    ax.set_ylabel("height z [mm]")
    ax.set_title("Models compared: circles 5, 10, ... and the last (bold)", fontsize=10)
    ax.legend(fontsize=8)
    return style.save(fig, os.path.join(out, "%s_models.png" % stem))


def plot(h5file, out_dir):
    stem = os.path.splitext(os.path.basename(h5file))[0]
    pngs = []
    with h5py.File(h5file, "r") as h:
        models = [m.decode() if isinstance(m, bytes) else m for m in h["models_run"][()]]
        for m in models:
            pngs.append(_stock_lines(h, m, out_dir, stem))
        a = _angles(h, out_dir, stem)
        if a:
            pngs.append(a)
        pngs.append(_compare(h, out_dir, stem))
    return pngs
