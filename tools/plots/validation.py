"""Figures for `validation` results (stockline validate): the stock lines of the DEM and of every model by
circle, and the volume-ratio error Er (Eq. 18) by circle."""
import math
import os

import h5py
import numpy as np

import style

COLORS = {"self-adaption": "tab:blue", "one-line": "tab:green", "two-line": "tab:purple"}


def _names(h):
    return [m.decode() if isinstance(m, bytes) else m for m in h["models"][()]]


def _er(h, out, stem):
    models = _names(h)
    fig, ax = style.figure(6.5, 4.0)
    for m in models:
        er = h["er"][m][()] * 100.0
        ax.plot(np.arange(1, len(er) + 1), er, "o-", color=COLORS.get(m, None), ms=4, label=m)
    ax.axhline(15.0, color="0.4", ls="--", lw=1, label="15 % (the seed's bound for its model)")
    ax.set_xlabel("circle")
    ax.set_ylabel("volume-ratio error Er [%]")
    ax.set_title("Er = V_n / V per circle (Eq. 14-18), V from the %s" % style.attr(h, "volume_source", "?"),
                 fontsize=10)
    ax.set_ylim(bottom=0)
    ax.legend(fontsize=8)
    return style.save(fig, os.path.join(out, "%s_er.png" % stem))


def _lines(h, out, stem):
    models = _names(h)
    circles = sorted(h["circles"].keys())
    n = len(circles)
    # Up to 6 panels: evenly spread circles, always the first and the last.
    pick = sorted(set([0, n - 1] + [int(round(i * (n - 1) / 5.0)) for i in range(6)]))[:6]
    cols = 3 if len(pick) > 2 else len(pick)
    rows = int(math.ceil(len(pick) / float(cols)))
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(rows, cols, figsize=(4.0 * cols, 3.0 * rows), dpi=120, squeeze=False, sharey=True)
    for ax in axes.flat[len(pick):]:
        ax.axis("off")
    for ax, k in zip(axes.flat, pick):
        g = h["circles"][circles[k]]
        x = g["nodes"][()] * 1e3
        ax.plot(x, g["dem_z"][()] * 1e3, color="k", lw=2.0, label="DEM")
        for m in models:
            ax.plot(x, g["model_z"][m][()] * 1e3, color=COLORS.get(m, None), lw=1.2, label=m)
        er = ", ".join("%s %.0f%%" % (m.split("-")[0], 100 * h["er"][m][k]) for m in models)
        ax.set_title("circle %d  (Er: %s)" % (k + 1, er), fontsize=8)
        ax.grid(True, alpha=0.3)
        ax.set_xlabel("r [mm]", fontsize=8)
    axes[0][0].set_ylabel("z [mm]")
    axes[0][0].legend(fontsize=7)
    fig.suptitle("Stock lines: DEM and models", fontsize=10)
    return style.save(fig, os.path.join(out, "%s_stock_lines.png" % stem))


def plot(h5file, out_dir):
    stem = os.path.splitext(os.path.basename(h5file))[0]
    with h5py.File(h5file, "r") as h:
        return [_er(h, out_dir, stem), _lines(h, out_dir, stem)]
