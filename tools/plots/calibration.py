"""Figures for a calibration history (kind "calibration", written by `stockline calibrate`).

convergence: mean angle of every evaluation with its standard error, by phase, against the evaluation
number, with the target and the noise floor band; below it the objective (mean - target)^2 and its
best-so-far on a log scale.
response: the mean angle against each calibrated parameter (scan and optimiser points), with the
calibrated value and its uncertainty.
"""
import os

import h5py
import numpy as np

import style

PHASE_STYLE = {
    "scan": dict(color="tab:blue", marker="s", label="sensitivity scan"),
    "candidate-scan": dict(color="tab:gray", marker="^", label="candidate scan"),
    "optimise": dict(color="tab:orange", marker="o", label="optimiser"),
    "recheck": dict(color="tab:green", marker="D", label="re-check, fresh seeds"),
}


def _strings(ds):
    return [v.decode() if isinstance(v, bytes) else str(v) for v in ds[()]]


def plot(h5file, out_dir):
    import matplotlib.pyplot as plt

    base = os.path.splitext(os.path.basename(h5file))[0]
    out = []
    with h5py.File(h5file, "r") as h:
        target = float(h.attrs.get("target_angle_deg", np.nan))
        algorithm = style.attr(h, "algorithm", "")
        if "evaluations/phase" not in h:
            raise KeyError("no dataset /evaluations/phase: not a calibration history, or no evaluation "
                           "recorded yet")
        phase = _strings(h["evaluations/phase"])
        mean = h["evaluations/mean_angle_deg"][()]
        se = h["evaluations/stderr_deg"][()]
        values = h["evaluations/values"][()]
        names = _strings(h["parameters/names"])
        free = _strings(h["settings/free_names"]) if "settings/free_names" in h else names[:1]
        floor = float(h["summary/noise_floor_deg"][()]) if "summary/noise_floor_deg" in h else None
        value = h["summary/value"][()] if "summary/value" in h else None
        unc = h["summary/uncertainty"][()] if "summary/uncertainty" in h else None
        status = style.attr(h["summary"], "status", "") if "summary" in h else "running"

    n = len(phase)
    idx = np.arange(1, n + 1)
    fig, (ax, ax2) = plt.subplots(2, 1, figsize=(7.0, 6.5), dpi=130, sharex=True,
                                  gridspec_kw=dict(height_ratios=[3, 2]))
    for a in (ax, ax2):
        a.grid(True, alpha=0.3)
    if np.isfinite(target):
        ax.axhline(target, color="k", lw=1, label=f"target {target:g} deg")
        if floor:
            ax.axhspan(target - floor, target + floor, color="k", alpha=0.08, label=f"noise floor +-{floor:.2f} deg")
    for p, st in PHASE_STYLE.items():
        m = np.array([q == p for q in phase])
        if not m.any():
            continue
        ok = m & np.isfinite(mean)
        ax.errorbar(idx[ok], mean[ok], yerr=se[ok], ls="none", capsize=3, **st)
        bad = m & ~np.isfinite(mean)
        if bad.any():
            ax.plot(idx[bad], np.full(bad.sum(), target if np.isfinite(target) else 0), "x", color="tab:red",
                    ms=9, label="failed (penalised)")
    ax.set_ylabel("mean angle of repose (deg)")
    ax.set_title(f"calibration {status} ({algorithm}, {n} evaluations)")
    ax.legend(fontsize=8, loc="best")
    f = np.where(np.isfinite(mean), (mean - target) ** 2, np.nan)
    crn = np.array([p in ("scan", "optimise") for p in phase])
    ax2.semilogy(idx[crn], np.maximum(f[crn], 1e-6), "o", color="tab:orange", label="(mean - target)^2")
    best = np.fmin.accumulate(np.where(crn & np.isfinite(f), f, np.inf))
    ax2.semilogy(idx, np.maximum(np.where(np.isfinite(best), best, np.nan), 1e-6), "-", color="k", label="best so far")
    if floor:
        ax2.axhline(floor ** 2, color="k", ls=":", label="noise floor^2")
    ax2.set_xlabel("evaluation")
    ax2.set_ylabel("objective (deg^2)")
    ax2.legend(fontsize=8)
    out.append(style.save(fig, os.path.join(out_dir, f"{base}_convergence.png")))

    fig, axes = plt.subplots(1, len(free), figsize=(5.0 * len(free), 4.2), dpi=130, squeeze=False)
    for k, name in enumerate(free):
        a = axes[0][k]
        a.grid(True, alpha=0.3)
        j = names.index(name)
        # The re-check repeats the calibrated value with fresh seeds: drawn hollow and larger, under the
        # optimiser's points, so that both stay visible where they coincide.
        draw = {"scan": 3, "recheck": 2, "optimise": 4}
        for p, st in PHASE_STYLE.items():
            if p not in draw:
                continue
            m = np.array([q == p for q in phase]) & np.isfinite(mean)
            if not m.any():
                continue
            kw = dict(st)
            if p == "recheck":
                kw.update(mfc="none", ms=11, mew=1.5)
            a.errorbar(values[m, j], mean[m], yerr=se[m], ls="none", capsize=3, zorder=draw[p], **kw)
        if np.isfinite(target):
            a.axhline(target, color="k", lw=1, label=f"target {target:g} deg", zorder=1)
        if value is not None and k < len(value):
            a.axvline(value[k], color="tab:green", lw=1)
            if unc is not None and np.isfinite(unc[k]):
                a.axvspan(value[k] - unc[k], value[k] + unc[k], color="tab:green", alpha=0.15,
                          label=f"{name} = {value[k]:.4g} +- {unc[k]:.2g}")
        a.set_xlabel(name)
        a.set_ylabel("mean angle of repose (deg)")
        a.legend(fontsize=8)
    out.append(style.save(fig, os.path.join(out_dir, f"{base}_response.png")))
    return out
