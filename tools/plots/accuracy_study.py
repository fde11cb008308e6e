"""Accuracy versus time: error against wall time per setting, the Pareto front joined, the noise floor shaded."""
import os

import h5py
import numpy as np

from style import attr, figure, save


def _strs(ds):
    return [v.decode() if isinstance(v, bytes) else str(v) for v in ds[()]]


def plot(path, out_dir):
    with h5py.File(path, "r") as h:
        name = attr(h, "study_name", "study")
        knob = _strs(h["knob"])
        label = _strs(h["label"])
        wall = h["wall_time"][()]
        err = h["error"][()]
        noise = h["noise"][()]
        pareto = h["pareto"][()].astype(bool)
        failed = h["failed"][()]
        ref = int(h.attrs["reference_index"])
        units = attr(h["error"], "units", "1")
    fig, ax = figure(7.5, 4.8)
    knobs = sorted(set(knob), key=knob.index)
    markers = "osD^vP*X"
    for i, k in enumerate(knobs):
        idx = [j for j in range(len(knob)) if knob[j] == k and not failed[j]]
        ax.scatter(wall[idx], np.maximum(err[idx], 1e-6), marker=markers[i % len(markers)], s=46, label=k, zorder=3)
        for j in idx:
            ax.annotate(label[j], (wall[j], max(err[j], 1e-6)), textcoords="offset points", xytext=(4, 4), fontsize=7)
    front = sorted([j for j in range(len(wall)) if pareto[j]], key=lambda j: wall[j])
    if front:
        ax.step(wall[front], np.maximum(err[front], 1e-6), where="post", color="k", lw=1.2, alpha=0.7,
                label="Pareto front", zorder=2)
    if np.nanmax(noise) > 0:
        ax.axhspan(1e-6, float(np.nanmax(noise)), color="grey", alpha=0.15, label="seed-to-seed noise")
    ax.scatter([wall[ref]], [max(err[ref], 1e-6)], s=160, facecolors="none", edgecolors="r", label="reference")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("wall time per run [s]")
    ax.set_ylabel(f"error against reference [{units}]")
    ax.set_title(f"Accuracy versus time: {name}")
    ax.legend(fontsize=7, loc="best")
    return [save(fig, os.path.join(out_dir, f"{name}_accuracy_vs_time.png"))]
