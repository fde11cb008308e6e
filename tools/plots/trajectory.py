"""Figure for `trajectory` results: radial mass fraction on the capture plane with the three landing radii."""
import os

import h5py

import style


def plot(h5file, out_dir):
    base = os.path.splitext(os.path.basename(h5file))[0]
    with h5py.File(h5file, "r") as h:
        r = h["/bin_r"][:] * 1e3
        f = h["/mass_fraction"][:] * 100
        fig, ax = style.figure()
        ax.step(r, f, where="mid", label="DEM mass fraction")
        for key, ls in (("landing_r_lower", ":"), ("landing_r_centroid", "-"), ("landing_r_upper", ":")):
            ax.axvline(h[key][()] * 1e3, color="C1", ls=ls, lw=1)
        ax.axvline(h["/model/landing_r_centroid"][()] * 1e3, color="k", ls="--", lw=1, label="chute model centroid")
        ax.axhline(100 * float(h.attrs.get("edge_fraction", 0.03)), color="grey", ls=":", lw=1)
        ax.set_xlabel("radius on the capture plane (mm)")
        ax.set_ylabel("mass fraction (%)")
        ax.set_title(f"{style.attr(h, 'name', base)}: theta_ch {h.attrs['theta_ch_deg']:.0f} deg")
        ax.legend()
        return [style.save(fig, os.path.join(out_dir, f"{base}_landing.png"))]
