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
import sys

import h5py
import matplotlib

matplotlib.use("Agg")

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "plots"))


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
    if isinstance(kind, bytes):
        kind = kind.decode()
    if kind is None:
        return None, "has no 'kind' attribute; not a stockline result file"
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
            os.makedirs(out, exist_ok=True)
            pngs = mod.plot(f, out, context=kinds) if takes_context else mod.plot(f, out)
            for png in pngs:
                print(png)
    return status


if __name__ == "__main__":
    sys.exit(main())
