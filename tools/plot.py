#!/usr/bin/env python3
"""Figures for stockline HDF5 results. Called by `stockline plot FILE.h5...`.

Each result file has a root attribute `kind` (e.g. "growth", "refit", "calibration", "repose", "charging",
"trajectory", "accuracy-study", "validation"); the module tools/plots/<kind with - as _>.py draws it with
`plot(h5file, out_dir) -> list of PNG paths`.
"""
import argparse
import importlib
import os
import sys

import h5py
import matplotlib

matplotlib.use("Agg")

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "plots"))


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("files", nargs="+")
    ap.add_argument("--out", default=None, help="folder for the PNGs (default: beside each file)")
    args = ap.parse_args()
    status = 0
    for f in args.files:
        with h5py.File(f, "r") as h:
            kind = h.attrs.get("kind", None)
            if isinstance(kind, bytes):
                kind = kind.decode()
        if kind is None:
            print(f"{f}: no 'kind' attribute; not a stockline result file", file=sys.stderr)
            status = 2
            continue
        name = str(kind).replace("-", "_")
        try:
            mod = importlib.import_module(name)
        except ModuleNotFoundError:
            print(f"{f}: no figure for kind '{kind}' (tools/plots/{name}.py)", file=sys.stderr)
            status = 2
            continue
        out = args.out or os.path.dirname(os.path.abspath(f))
        os.makedirs(out, exist_ok=True)
        for png in mod.plot(f, out):
            print(png)
    return status


if __name__ == "__main__":
    sys.exit(main())
