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
    y0, y1 = min(np.min(z0), 0.0) - 0.05 * zmax, max(tip_z + 25.0, 1.2 * zmax)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal", adjustable="box")
    x1 = R * 1.02 if R > 0 else float(np.max(r0))
    ax.set_xlim(0.0, x1)
    # The figure takes the data's proportions (equal axes), so the axes fill it; the colour bar is an axes
    # of the same height beside it.
    width = 9.0
    fig.set_size_inches(width, min(9.0, max(3.2, (width - 1.6) * (y1 - y0) / max(x1, 1e-9) + 1.3)))
    ax.set_xlabel("radius r from the furnace axis [mm]")
    ax.set_ylabel("height z above the base level [mm]")
    ax.set_title("%s: stock line after each of %d circles (%s)" % (MODEL_LABEL.get(model, model), n,
                                                                   style.attr(h, "name", "")), fontsize=10)
    from mpl_toolkits.axes_grid1 import make_axes_locatable

    cax = make_axes_locatable(ax).append_axes("right", size="2.5%", pad=0.08)
    sm = cm.ScalarMappable(norm=norm, cmap=cmap)
    cb = fig.colorbar(sm, cax=cax)
    cb.set_label("circle")
    ax.legend(loc="upper left", fontsize=7, framealpha=0.9)
    return style.save(fig, os.path.join(out, "%s_%s_stock_lines.png" % (stem, model)))


def _law_dem_files(h, h5file):
    """The DEM charging results the growth run's angle law was fitted from (a refit's `source` line names
    them), resolved beside the law file; [] when the law is not from DEM data or the files are gone."""
    import re

    src = style.attr(h, "law_source", "")
    if not src:
        return []
    law = src.split(" (")[0].strip()
    for base in ("", os.path.dirname(os.path.abspath(h5file))):
        cand = os.path.join(base, law) if base else law
        if os.path.isfile(cand):
            law = cand
            break
    else:
        return []
    try:
        import tomllib

        with open(law, "rb") as f:
            text = tomllib.load(f).get("source", "")
    except Exception:
        return []
    m = re.search(r"\bfrom (.+)$", text)
    if not m:
        return []
    out = []
    for name in m.group(1).split():
        p = os.path.join(os.path.dirname(os.path.abspath(law)), name)
        if name.endswith(".h5") and os.path.isfile(p):
            out.append(p)
    return out


def _dem_points(files):
    """(packing height in m at model scale, phi_in, phi_out, label) of each charging file's circles."""
    pts = []
    for f in files:
        try:
            with h5py.File(f, "r") as d:
                if style.attr(d, "kind", "") != "charging" or "circles" not in d:
                    continue
                cs = sorted(d["circles"].keys())
                hh = np.array([d["circles"][c]["packing_height"][()] for c in cs])
                pin = np.array([d["circles"][c]["phi_in"][()] for c in cs])
                pout = np.array([d["circles"][c]["phi_out"][()] for c in cs])
                pts.append((hh, pin, pout, style.attr(d, "case_name", os.path.basename(f))))
        except OSError:
            continue
    return pts


def _angles(h, out, stem, dem_files=(), fitted_from=()):
    if "self-adaption" not in h["models"]:
        return None
    m = h["models/self-adaption"]
    hl = m["packing_height_law"][()]
    ls = float(style.attr(h, "length_scale", 1.0))
    fig, ax = style.figure(6.8, 4.4)
    ax.plot(hl, m["phi_in"][()], "o", mfc="none", color="tab:blue", label="model: inner angle per circle")
    ax.plot(hl, m["phi_out"][()], "s", mfc="none", color="tab:orange", label="model: outer angle per circle")
    dem = _dem_points(dem_files)
    fitted = {os.path.realpath(f) for f in fitted_from}
    hmax = hl.max()
    for (hh, pin, pout, name), f in zip(dem, dem_files):
        x = hh * ls  # the law's heights: length_scale x the DEM's model-scale heights
        what = "points the law was fitted to" if os.path.realpath(f) in fitted else "DEM result given with it"
        ax.plot(x, pin, "o", color="tab:blue", ms=5, label=f"DEM {name}: inner ({what})")
        ax.plot(x, pout, "s", color="tab:orange", ms=5, label=f"DEM {name}: outer ({what})")
        if np.isfinite(x).any():
            hmax = max(hmax, np.nanmax(x))
    a_in, b_in = h["program/law_a_in"][0], h["program/law_b_in"][0]
    a_out, b_out = h["program/law_a_out"][0], h["program/law_b_out"][0]
    x = np.linspace(0.0, max(hmax * 1.15, 0.1), 200)
    ceil = style.attr(h, "angle_ceiling_deg", 90.0)

    def law(a, b):
        hv = -b / (2 * a) if (a < 0 < b) else np.inf
        xx = np.minimum(x, hv)
        return np.minimum(a * xx * xx + b * xx, ceil)

    ax.plot(x, law(a_in, b_in), color="tab:blue", lw=1, label="inner law %.1f h^2 + %.1f h" % (a_in, b_in))
    ax.plot(x, law(a_out, b_out), color="tab:orange", lw=1, label="outer law %.1f h^2 + %.1f h" % (a_out, b_out))
    if ls != 1.0:
        ax.set_xlabel("packing height h at the law's scale [m] = %g x the model's height" % ls)
    else:
        ax.set_xlabel("packing height h [m]")
    ax.set_ylabel("repose angle [deg]")
    if dem and fitted:
        what = "filled: the DEM points the law was fitted to (law coefficients: %s)" % style.attr(h, "coefficients", "")
    elif dem:
        what = "filled: DEM angles (the law is not fitted to them: %s)" % os.path.basename(
            style.attr(h, "law_source", "").split(" (")[0])
    else:
        what = "no DEM points (the law names no DEM file; give the DEM result to plot too)"
    ax.set_title("Self-adaption model: repose angles vs packing height (Eq. 9);\n%s" % what, fontsize=9)
    ax.legend(fontsize=7)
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


def plot(h5file, out_dir, context=None):
    """context: the other files of the same `stockline plot` call by kind; DEM `charging` results among them
    are overlaid on the angle figure (as are those the angle law names as its source)."""
    stem = os.path.splitext(os.path.basename(h5file))[0]
    pngs = []
    with h5py.File(h5file, "r") as h:
        models = [m.decode() if isinstance(m, bytes) else m for m in h["models_run"][()]]
        for m in models:
            pngs.append(_stock_lines(h, m, out_dir, stem))
        dem = list((context or {}).get("charging", []))
        law_dem = _law_dem_files(h, h5file)
        for f in law_dem:
            if not any(os.path.samefile(f, g) for g in dem):
                dem.append(f)
        a = _angles(h, out_dir, stem, dem, law_dem)
        if a:
            pngs.append(a)
        pngs.append(_compare(h, out_dir, stem))
    return pngs
