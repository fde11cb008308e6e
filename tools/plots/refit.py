"""Figures of a `refit` report (stockline refit): repose angle vs packing height per case with the fitted
Eq. 9 curves per case with a confidence band from the fit's standard errors, and the two-stage surfaces'
curves (dotted) when the report has them (several cases); one figure per flank, plus the residuals of the
per-case fits."""
import os

import h5py
import numpy as np

import style


def _band(g, hh, level):
    """Confidence band of the per-case fit phi = a h^2 + b h from se(a), se(b) and cov(a, b)."""
    from statistics import NormalDist

    if "se_a" not in g or "se_b" not in g:
        return None
    sa, sb = float(g["se_a"][()]), float(g["se_b"][()])
    cab = float(g["cov_ab"][()]) if "cov_ab" in g else 0.0
    var = hh ** 4 * sa * sa + hh ** 2 * sb * sb + 2.0 * hh ** 3 * cab
    if not np.all(np.isfinite(var)):
        return None
    z = NormalDist().inv_cdf(0.5 + 0.5 * level)
    return z * np.sqrt(np.maximum(var, 0.0))


def _curves(h, g, ax, color, label, level, hmax):
    hh = np.linspace(0.0, hmax, 100)
    a = float(g["a"][()])
    b = float(g["b"][()])
    ax.plot(h, g["phi"][()], "o", ms=3, color=color)
    fit = a * hh * hh + b * hh
    ax.plot(hh, fit, "-", lw=1.2, color=color, label=label)
    band = _band(g, hh, level)
    if band is not None:
        ax.fill_between(hh, fit - band, fit + band, color=color, alpha=0.15, lw=0)


def plot(h5file, out_dir):
    pngs = []
    stem = os.path.splitext(os.path.basename(h5file))[0]
    with h5py.File(h5file, "r") as f:
        cases = sorted(f["cases"].keys())
        ls = f.attrs.get("length_scale", 1.0)
        cmap = __import__("matplotlib").colormaps["tab20"]
        level = float(f.attrs.get("confidence_level", 0.95))
        for flank in ("inner", "outer"):
            suffix = "in" if flank == "inner" else "out"
            sa, sb = f"surfaces/a_{suffix}/fitted", f"surfaces/b_{suffix}/fitted"
            two_stage = sa in f and sb in f
            fig, ax = style.figure(8.0, 5.0)
            hmax = max(float(np.max(f["cases"][c][flank]["h"][()])) for c in cases) * 1.05
            for i, c in enumerate(cases):
                g = f["cases"][c][flank]
                name = style.attr(f["cases"][c], "name", c)
                color = cmap(i % 20)
                _curves(g["h"][()], g, ax, color, name, level, max(hmax, 1e-9))
                if two_stage and i < len(f[sa]):
                    # The two-stage surfaces' a and b for this case: the law the surfaces predict.
                    hh = np.linspace(0.0, hmax, 100)
                    a2, b2 = float(f[sa][i]), float(f[sb][i])
                    ax.plot(hh, a2 * hh * hh + b2 * hh, ":", lw=1.3, color=color)
            ax.set_xlabel(f"packing height h (m, law scale; length_scale {ls:g})")
            ax.set_ylabel(f"{flank} repose angle (deg)")
            what = "two-stage surfaces (dotted), " if two_stage else "no surfaces (too few cases), "
            ax.set_title(f"{flank} flank: points, Eq. 9 per case (solid, {level:.0%} band from se(a), se(b)), "
                         f"{what}{len(cases)} case(s)", fontsize=9)
            ax.plot([], [], "k-", lw=1.2, label="Eq. 9 per case")
            if two_stage:
                ax.plot([], [], "k:", lw=1.3, label="two-stage surfaces")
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
