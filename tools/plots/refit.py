"""Figures of a `refit` report (stockline refit): repose angle vs packing height per case with the fitted
Eq. 9 curves (per case, and from the two-stage and joint surfaces when present), one figure per flank, plus
the residuals of the per-case fits."""
import os

import h5py
import numpy as np

import style


def _curves(h, g, name, ax, color, label):
    hh = np.linspace(0.0, max(float(np.max(h)), 1e-9) * 1.05, 100)
    a = float(g["a"][()])
    b = float(g["b"][()])
    ax.plot(h, g["phi"][()], "o", ms=3, color=color)
    ax.plot(hh, a * hh * hh + b * hh, "-", lw=1.2, color=color, label=label)


def plot(h5file, out_dir):
    pngs = []
    stem = os.path.splitext(os.path.basename(h5file))[0]
    with h5py.File(h5file, "r") as f:
        cases = sorted(f["cases"].keys())
        ls = f.attrs.get("length_scale", 1.0)
        cmap = __import__("matplotlib").colormaps["tab20"]
        for flank in ("inner", "outer"):
            fig, ax = style.figure(8.0, 5.0)
            for i, c in enumerate(cases):
                g = f["cases"][c][flank]
                name = style.attr(f["cases"][c], "name", c)
                _curves(g["h"][()], g, name, ax, cmap(i % 20), name)
                # surface predictions: phi - residual_two_stage is the two-stage model at the points
                if "residual_two_stage" in g:
                    h = g["h"][()]
                    order = np.argsort(h)
                    model = (g["phi"][()] - g["residual_two_stage"][()])[order]
                    ax.plot(h[order], model, ":", lw=1.0, color=cmap(i % 20))
            ax.set_xlabel(f"packing height h (m, law scale; length_scale {ls:g})")
            ax.set_ylabel(f"{flank} repose angle (deg)")
            ax.set_title(f"{flank} flank: points, Eq. 9 per case (solid), two-stage surfaces (dotted)")
            ax.legend(fontsize=6, ncol=2, loc="lower right")
            pngs.append(style.save(fig, os.path.join(out_dir, f"{stem}_{flank}.png")))
        fig, ax = style.figure(8.0, 4.0)
        for k, flank in enumerate(("inner", "outer")):
            for i, c in enumerate(cases):
                g = f["cases"][c][flank]
                ax.plot(g["h"][()], g["residual"][()], "o" if k == 0 else "s", ms=3, color="C0" if k == 0 else "C1",
                        label=f"{flank} flank" if i == 0 else None)
        ax.axhline(0.0, color="k", lw=0.8)
        ax.set_xlabel("packing height h (m, law scale)")
        ax.set_ylabel("residual of the per-case fit (deg)")
        ax.legend()
        pngs.append(style.save(fig, os.path.join(out_dir, f"{stem}_residuals.png")))
    return pngs
