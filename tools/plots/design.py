"""Figures for a design file (kind "design", written by `stockline design`).

profile: the target, the best program's predicted stock line (and the lines after each ring), the initial
line, and the other programs that give the profile within the tolerance.
program: chute angle and mass per circle against the circle number for the best program, with the spread of
the equivalent programs.
convergence: the objective of every evaluation (feasible ones) and the best so far, by stage.
"""
import os

import h5py
import numpy as np

from style import attr, figure, save


def _strs(ds):
    return [v.decode() if isinstance(v, bytes) else str(v) for v in ds[()]]


def plot(path, out_dir):
    import matplotlib.pyplot as plt

    out = []
    with h5py.File(path, "r") as h:
        name = attr(h, "name", "design")
        status = attr(h, "status", "")
        profile = attr(h, "profile", "stock-line")
        measure = attr(h, "measure", "volume")
        tr = h["target/r"][()] * 1e3
        tv = h["target/value"][()] * 1e3
        ti = h["target/initial_z"][()] * 1e3
        r0 = h["prediction/initial/stock_line_r"][()] * 1e3
        z0 = h["prediction/initial/stock_line_z"][()] * 1e3
        circles = sorted(h["prediction/circles"].keys())
        lines = [(h[f"prediction/circles/{c}/stock_line_r"][()] * 1e3, h[f"prediction/circles/{c}/stock_line_z"][()] * 1e3,
                  float(h[f"prediction/circles/{c}/chute_angle_deg"][()]), float(h[f"prediction/circles/{c}/mass_kg"][()]))
                 for c in circles]
        err = float(h["result/error"][()])
        summary = h["result/summary"][()]
        if isinstance(summary, np.ndarray):
            summary = summary.reshape(-1)[0]
        summary = summary.decode() if isinstance(summary, bytes) else str(summary)
        ident = attr(h["identifiability"], "summary", "")
        cand_err = h["candidates/error"][()]
        cand_cluster = h["candidates/cluster"][()]
        cand_text = _strs(h["candidates/program"])
        cang = h["candidates/chute_angle_deg"][()]
        ccirc = h["candidates/circles"][()]
        stage_names = _strs(h["history/stages"]) if "history/stages" in h else []
        hist_stage = h["history/stage"][()] if "history/stage" in h else np.array([])
        hist_err = h["history/error"][()] if "history/error" in h else np.array([])
        hist_status = h["history/status"][()] if "history/status" in h else np.array([])
        hist_meas = h["history/measure"][()] if "history/measure" in h else np.array([])
        hist_best = h["history/best_measure"][()] if "history/best_measure" in h else np.array([])

    err_txt = f"{100 * err:.2f} %" if measure == "volume" else f"{1e3 * err:.2f} mm"
    scale = 100.0 if measure == "volume" else 1e3
    unit = "%" if measure == "volume" else "mm"

    # profile
    fig, ax = figure(8.0, 4.8)
    if profile == "thickness":
        ax.plot(tr, tv + ti, "k-", lw=2.4, label="target (initial + thickness)")
    else:
        ax.plot(tr, tv, "k-", lw=2.4, label="target")
    ax.plot(r0, z0, color="0.6", lw=1, ls=":", label="initial line")
    ring_ends = [i for i in range(len(lines)) if i + 1 == len(lines) or lines[i + 1][2] != lines[i][2]]
    cmap = plt.get_cmap("viridis")
    for j, i in enumerate(ring_ends[:-1]):
        ax.plot(lines[i][0], lines[i][1], color=cmap(j / max(1, len(ring_ends))), lw=0.9, alpha=0.8,
                label=f"after ring {j + 1} ({lines[i][2]:.1f} deg)")
    ax.plot(lines[-1][0], lines[-1][1], "r--", lw=1.6, label=f"predicted, best program ({err_txt})")
    ax.set_xlabel("radius r [mm]")
    ax.set_ylabel("stock line z [mm]")
    ax.set_title(f"Design {name}: {status}\n{summary}", fontsize=9)
    import textwrap
    ax.text(0.01, 0.98, "\n".join(textwrap.wrap(ident, 90)[:4]), transform=ax.transAxes, fontsize=6.5, va="top",
            ha="left", bbox=dict(facecolor="white", alpha=0.8, lw=0))
    ax.legend(fontsize=7, loc="center left")
    out.append(save(fig, os.path.join(out_dir, f"{name}_profile.png")))

    # program
    fig, ax = figure(7.5, 4.2)
    k = np.arange(1, len(lines) + 1)
    ax.step(k, [l[2] for l in lines], where="mid", color="tab:blue", lw=2, label="best program: chute angle")
    equiv = [i for i in range(len(cand_err)) if cand_cluster[i] >= 0]
    for i in equiv[1:]:
        ang = []
        for ring in range(cang.shape[1]):
            if np.isnan(cang[i, ring]):
                continue
            ang += [cang[i, ring]] * int(round(ccirc[i, ring]))
        ax.step(np.arange(1, len(ang) + 1), ang, where="mid", color="tab:gray", lw=0.8, alpha=0.7)
    if len(equiv) > 1:
        ax.plot([], [], color="tab:gray", lw=0.8, label="other programs within the tolerance")
    ax.set_xlabel("circle")
    ax.set_ylabel("chute angle [deg]")
    ax2 = ax.twinx()
    ax2.bar(k, [l[3] for l in lines], width=0.5, alpha=0.25, color="tab:orange", label="mass per circle")
    ax2.set_ylabel("mass per circle [kg]")
    ax.set_title(f"Program of {name}")
    h1, l1 = ax.get_legend_handles_labels()
    h2, l2 = ax2.get_legend_handles_labels()
    ax.legend(h1 + h2, l1 + l2, fontsize=7, loc="best")
    out.append(save(fig, os.path.join(out_dir, f"{name}_program.png")))

    # convergence
    if len(hist_err):
        fig, ax = figure(8.0, 4.2)
        ok = hist_status == 0
        idx = np.arange(1, len(hist_err) + 1)
        stages = sorted(set(int(s) for s in hist_stage))
        kinds = {}
        for s in stages:
            label = stage_names[s] if s < len(stage_names) else str(s)
            kind = "local (relaxed)" if "relaxed" in label else "rounding" if "rounding" in label else \
                "polish" if "polish" in label or "circles" in label else "global" if "global" in label else "local"
            kinds.setdefault(kind, []).append(s)
        colors = {"global": "tab:gray", "local (relaxed)": "tab:blue", "local": "tab:blue", "rounding": "tab:green",
                  "polish": "tab:orange"}
        for kind, ss in kinds.items():
            m = ok & np.isin(hist_stage, ss)
            ax.scatter(idx[m], np.maximum(hist_meas[m] * scale, 1e-6), s=5, color=colors[kind], label=kind, alpha=0.6)
        ax.plot(idx, np.maximum(hist_best * scale, 1e-6), "k-", lw=1.4, label="best so far")
        ax.set_yscale("log")
        ax.set_xlabel("evaluation")
        ax.set_ylabel(f"{measure} measure [{unit}]")
        ax.set_title(f"Convergence of {name} ({len(hist_err)} evaluations, {int((~ok).sum())} infeasible)")
        ax.legend(fontsize=7, loc="upper right")
        out.append(save(fig, os.path.join(out_dir, f"{name}_convergence.png")))
    return out
