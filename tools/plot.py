#!/usr/bin/env python3
"""Figures for stockline HDF5 results. Called by `stockline plot FILE.h5...`.

Each result file has a root attribute `kind` (e.g. "growth", "refit", "calibration", "repose", "charging",
"trajectory", "accuracy-study", "validation"); the module tools/plots/<kind with - as _>.py draws it with
`plot(h5file, out_dir) -> list of PNG paths` (or `plot(h5file, out_dir, context)`, where context maps each
kind to the files of that kind in the same call, e.g. the DEM results a growth figure overlays).
Anything else (a CSV file, a folder, a particle snapshot) is refused with exit 2 and a message.
"""
import argparse
import importlib
import inspect
import os
import shutil
import sys
import tempfile
import traceback

try:
    import h5py
    import matplotlib

    matplotlib.use("Agg")
except ImportError as e:  # a missing Debian package: one line, exit 2, no traceback
    print(f"error: stockline plot needs python3-h5py and python3-matplotlib: {e}", file=sys.stderr)
    sys.exit(2)

PLOTS = os.path.join(os.path.dirname(os.path.abspath(__file__)), "plots")
sys.path.insert(0, PLOTS)

# A missing attribute is reported by h5py as "component not found"; say which attribute of which object.
_attr_getitem = h5py.AttributeManager.__getitem__


def _named_attr_getitem(self, name):
    try:
        return _attr_getitem(self, name)
    except KeyError:
        try:
            where = h5py.h5i.get_name(self._id).decode("utf-8", "replace")
        except Exception:
            where = "?"
        raise KeyError(f"missing attribute '{name}' of {where}") from None


h5py.AttributeManager.__getitem__ = _named_attr_getitem


def describe(e):
    """One line for a failure while drawing: the error and the line of the figure module that met it."""
    where = ""
    for fr in reversed(traceback.extract_tb(e.__traceback__)):
        if os.path.dirname(os.path.abspath(fr.filename)) in (PLOTS, os.path.dirname(PLOTS)):
            line = (fr.line or "").strip()
            if not line.startswith("raise"):
                where = f" (at {os.path.basename(fr.filename)}:{fr.lineno}: {line})"
            break
    msg = str(e.args[0] if isinstance(e, KeyError) and e.args else e).strip() or "no detail"
    return f"{type(e).__name__}: {msg}{where}"


ACCEPTS = ("stockline HDF5 result files (.h5 with a root attribute 'kind', e.g. from simulate, refit --report, "
           "growth, validate, calibrate, study); not CSV files, folders or particle snapshots (open the "
           "snapshots' .xdmf in ParaView)")


def _kind(f):
    """The file's kind, or (None, why) when it is not something `plot` draws."""
    if os.path.isdir(f):
        return None, "is a folder"
    if not os.path.isfile(f):
        return None, "no such file"
    try:
        with open(f, "rb") as fh:
            magic = fh.read(8)
    except OSError as e:
        return None, f"cannot be read ({e.strerror})"
    if magic != b"\x89HDF\r\n\x1a\n":
        ext = os.path.splitext(f)[1].lower()
        return None, ("is a CSV file" if ext == ".csv" else "is not an HDF5 file")
    try:
        with h5py.File(f, "r") as h:
            kind = h.attrs.get("kind", None)
    except OSError as e:
        return None, f"cannot be opened as HDF5 ({e})"
    except Exception as e:  # a damaged root attribute table or `kind` of an unreadable type
        return None, f"cannot read its 'kind' attribute ({describe(e)})"
    if isinstance(kind, bytes):
        kind = kind.decode("utf-8", "replace")
    if kind is None:
        return None, "has no 'kind' attribute; not a stockline result file"
    if not isinstance(kind, str):
        return None, f"its 'kind' attribute is not a string ({type(kind).__name__}); not a stockline result file"
    if kind == "snapshot":
        return None, "is a particle snapshot (open the .xdmf beside it in ParaView)"
    return str(kind), None


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("files", nargs="+")
    ap.add_argument("--out", default=None, help="folder for the PNGs (default: beside each file)")
    args = ap.parse_args()
    status = 0
    kinds = {}
    for f in args.files:
        kind, why = _kind(f)
        if kind is None:
            print(f"{f}: {why}; plot draws {ACCEPTS}", file=sys.stderr)
            status = 2
            continue
        kinds.setdefault(kind, []).append(f)
    for kind, files in kinds.items():
        name = kind.replace("-", "_")
        if not name.replace("_", "").isalnum():
            for f in files:
                print(f"{f}: no figure for kind '{kind}'", file=sys.stderr)
            status = 2
            continue
        try:
            mod = importlib.import_module(name)
        except ModuleNotFoundError:
            for f in files:
                print(f"{f}: no figure for kind '{kind}' (tools/plots/{name}.py)", file=sys.stderr)
            status = 2
            continue
        takes_context = "context" in inspect.signature(mod.plot).parameters
        for f in files:
            out = args.out or os.path.dirname(os.path.abspath(f))
            try:
                plot_file(mod, f, out, kinds if takes_context else None)
            except Exception as e:  # a bad or unexpected file: one line naming it, exit 2, no traceback
                print(f"error: {f}: cannot plot a '{kind}' result: {describe(e)}", file=sys.stderr)
                status = 2
    return status


def max_elements():
    try:
        return int(os.environ.get("STOCKLINE_MAX_READ_ELEMENTS", "")) or 1 << 28
    except ValueError:
        return 1 << 28


def check_sizes(h, f):
    """Refuse a dataset declaring more elements than stockline reads (a damaged or hostile file)."""
    limit = max_elements()

    def visit(name, obj):
        if isinstance(obj, h5py.Dataset) and obj.size is not None and obj.size > limit:
            raise ValueError(f"dataset /{name} declares {obj.size} elements, above the limit {limit} "
                             "(STOCKLINE_MAX_READ_ELEMENTS)")

    h.visititems(visit)


def plot_file(mod, f, out, context):
    with h5py.File(f, "r") as h:
        check_sizes(h, f)
    os.makedirs(out, exist_ok=True)
    # Figures are drawn into a staging folder and moved into place only when every figure of the file is
    # done: a file that fails half-way leaves no figure behind.
    stage = tempfile.mkdtemp(prefix=".plot-", dir=out)
    try:
        pngs = list(mod.plot(f, stage, context=context) if context is not None else mod.plot(f, stage))
        if not pngs:
            raise ValueError("the file holds nothing that this kind's figures draw (wrong or empty result)")
        for png in pngs:
            final = os.path.join(out, os.path.basename(png))
            os.replace(png, final)
            print(final)
    finally:
        shutil.rmtree(stage, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
