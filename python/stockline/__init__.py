"""stockline from Python: the growth model, the volume-ratio error Er, the angle-law fits, and every
stockline result file as plain dicts of numpy arrays (docs/python.md).

    >>> import stockline
    >>> g = stockline.run_growth("configs/growth/wu2024-scaled-furnace.toml")
    >>> g["models"]["self-adaption"]["phi_in_deg"]          # one value per circle
    >>> dem = stockline.read("na3.h5")                       # a DEM charging result
    >>> stockline.validate("model.h5", "na3.h5")["models"]["self-adaption"]["er"]

Errors are exceptions with the messages the CLI prints: InputError (a ValueError: bad config, bad file,
bad arrays; the CLI's exit 2) and PhysicsFailure (a RuntimeError; exit 3).
"""
import os
import sys

import numpy as np

from . import _core
from ._core import InputError, PhysicsFailure

__version__ = _core.__version__
git_revision = _core.git_revision

__all__ = ["run_growth", "volume_error", "validate", "fit_flank", "refit", "read", "to_toml", "InputError",
           "PhysicsFailure", "__version__"]


def _toml_value(v, where):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        f = float(v)
        if f != f:
            return "nan"
        if f in (float("inf"), float("-inf")):
            return "inf" if f > 0 else "-inf"
        return repr(f)
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n") + '"'
    if isinstance(v, np.ndarray):
        v = v.tolist()
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x, where) for x in v) + "]"
    raise InputError(f"{where}: cannot be written as TOML ({type(v).__name__})")


def to_toml(config, _prefix=""):
    """A config dict (nested dicts = tables, lists of dicts = arrays of tables) as TOML text."""
    lines, tables = [], []
    for k, v in config.items():
        key = f"{_prefix}{k}"
        if isinstance(v, dict):
            tables.append((key, v, False))
        elif isinstance(v, (list, tuple)) and v and all(isinstance(x, dict) for x in v):
            tables.append((key, v, True))
        else:
            lines.append(f"{k} = {_toml_value(v, key)}")
    out = "\n".join(lines) + ("\n" if lines else "")
    for key, v, many in tables:
        for t in (v if many else [v]):
            out += f"\n[[{key}]]\n" if many else f"\n[{key}]\n"
            out += to_toml(t, key + ".")
    return out


def _command(what):
    return f"python: stockline.{what} ({os.path.basename(sys.argv[0]) if sys.argv and sys.argv[0] else 'python'})"


def run_growth(config, set=(), out=None, base_dir=None):
    """Run the self-adaption growth model and its one-line and two-line baselines.

    config: a growth config as a path to a TOML file (kind = "growth") or as a dict of the same tables
        (relative paths in a dict are resolved against base_dir, default the current folder).
    set: overrides like the CLI's --set ("charge.circles=10", ...).
    out: also write the `growth` HDF5 file the CLI would write (for `stockline plot`, `validate`).

    Returns a dict: "models" maps each model ("self-adaption", "one-line", "two-line") to per-circle numpy
    arrays (phi_in_deg, phi_out_deg, packing_height_m, packing_height_law_m, volume_m3, set_volume_m3,
    rise_m, mass_kg, landing_r_centroid_m, ...) and "stock_lines" (one dict of r_m, z_m arrays per circle);
    "initial" is the stock line before the first circle; units are in the names.
    Raises InputError with the CLI's message for a bad config.
    """
    if isinstance(config, dict):
        base = os.path.abspath(base_dir or os.getcwd())
        text = to_toml(config)
        source = os.path.join(base, "<dict>.toml")
    else:
        path = os.fspath(config)
        if not os.path.isfile(path):
            raise InputError(f"{path}: no such file")
        with open(path, encoding="utf-8", errors="replace") as f:
            text = f.read()
        source = path
    return _core.run_growth(text, source, list(set), os.fspath(out) if out else "", _command("run_growth"))


def volume_error(r_dem, z_dem, r_model, z_model, charged_volume_m3, nodes=0):
    """Er = V_n / V (Wu et al. 2024, Eq. 14-18) between a DEM and a model stock line (arrays in m).

    Both lines are resampled onto common nodes (nodes = 0: as many as the finer line). charged_volume_m3:
    the volume charged in the circle. Returns a dict: er, enclosed_volume_m3, nodes_m, z_dem_m, z_model_m.
    """
    return _core.volume_error(r_dem, z_dem, r_model, z_model, float(charged_volume_m3), int(nodes))


def validate(model_file, dem_file, nodes=0):
    """Er per circle of every model in a `growth` file against a DEM `charging` file, as `stockline
    validate` computes it (free run; floor, replicas and one-step: the CLI). Returns a dict: "models" maps
    each model to arrays er (V of this circle), er_cumulative (V up to and including it) and
    enclosed_volume_m3 (one per circle); do_nothing (er, er_cumulative: the DEM's line k - 1 as its line k);
    charged_volume_m3, cumulative_volume_m3, volume_source ("dem" or "model"), warnings."""
    for f in (model_file, dem_file):
        if not os.path.isfile(os.fspath(f)):
            raise InputError(f"{os.fspath(f)}: no such file")
    return _core.validate_files(os.fspath(model_file), os.fspath(dem_file), int(nodes))


def fit_flank(h_m, phi_deg, loss="none", loss_scale=1.0, name="points"):
    """Eq. 9, phi = a h^2 + b h, fitted to one flank's points (h in m at the law's scale, phi in deg).

    Returns a dict: a (deg/m^2), b (deg/m), se_a, se_b, cov_ab, r2, rms_deg, n, dof, fitted_deg,
    residuals_deg. Raises InputError when the points cannot identify a and b."""
    return _core.fit_flank(h_m, phi_deg, loss, float(loss_scale), name)


def refit(cases=(), files=(), surfaces="auto", joint=True, level=0.95, skip_nonfinite=False):
    """The refit of `stockline refit`: Eq. 9 per case and flank with standard errors, and the coefficient
    surfaces (Eq. 10-13) when there are enough cases.

    cases: dicts with name, phi0_deg, theta_ch_deg, stock_line_depth_m and the arrays h_in_m, phi_in_deg,
        h_out_m, phi_out_deg (heights at the law's scale);
    files: refit inputs as on the command line (DEM `charging` .h5 files, CSV tables).
    Returns a dict: "cases" (name, inner, outer: fit_flank's dicts), "surfaces" (a_in, b_in, a_out, b_out:
    terms, coefficients, stderr, r2) when fitted, "surfaces_note" when skipped, length_scale."""
    return _core.refit([dict(c) for c in cases], [os.fspath(f) for f in files], surfaces, bool(joint),
                       float(level), bool(skip_nonfinite))


def _attrs(obj):
    out = {}
    for k, v in obj.attrs.items():
        if isinstance(v, bytes):
            v = v.decode()
        elif isinstance(v, np.ndarray) and v.dtype.kind in "SO":
            v = [x.decode() if isinstance(x, bytes) else x for x in v.tolist()]
        elif isinstance(v, np.generic):
            v = v.item()
        out[k] = v
    return out


def read(path):
    """Any stockline result file (HDF5: charging, growth, validation, refit, calibration, study, snapshot,
    ...) as plain Python: a dict with
      "kind": the file's kind attribute;
      "attrs": the root attributes (provenance: config_text, seed, stockline_version, ...);
      "data": nested dicts of the groups, numpy arrays for datasets (scalars as 0-d arrays, text as str);
      "units": the units of every dataset by its path ("/circles/001/phi_in": "deg").
    Raises InputError for a missing file or one that is not a stockline result."""
    import h5py

    path = os.fspath(path)
    if not os.path.isfile(path):
        raise InputError(f"{path}: no such file")
    try:
        h = h5py.File(path, "r")
    except OSError as e:
        raise InputError(f"{path}: not an HDF5 file ({e})") from None
    with h:
        attrs = _attrs(h)
        if "kind" not in attrs:
            raise InputError(f"{path}: no 'kind' attribute; not a stockline result file")
        units = {}

        def walk(g, prefix):
            d = {}
            for name, obj in g.items():
                p = f"{prefix}/{name}"
                if isinstance(obj, h5py.Group):
                    d[name] = walk(obj, p)
                    continue
                v = obj[()]
                if isinstance(v, bytes):
                    v = v.decode()
                elif isinstance(v, np.ndarray) and v.dtype.kind in "SO":
                    v = np.array([x.decode() if isinstance(x, bytes) else x for x in v.ravel()],
                                 dtype=object).reshape(v.shape)
                elif not isinstance(v, np.ndarray):
                    v = np.asarray(v)
                d[name] = v
                u = obj.attrs.get("units", None)
                if u is not None:
                    units[p] = u.decode() if isinstance(u, bytes) else str(u)
            return d

        data = walk(h, "")
    return {"kind": attrs["kind"], "attrs": attrs, "data": data, "units": units}
