"""ParaView (pvpython) opens a charging run's snapshot collection as one item: one time step per snapshot,
the particles as vertex cells with their attributes and the positions of the HDF5 files, and the wall
meshes. Run by CTest only where pvpython is installed (Debian python3-paraview).
Usage: pvpython paraview_reads_snapshots.py STOCKLINE TINY_CHARGING_TOML WORKDIR"""
import glob
import os
import shutil
import subprocess
import sys

stockline, toml, work = sys.argv[1:4]
shutil.rmtree(work, ignore_errors=True)
os.makedirs(work)
subprocess.run([stockline, "simulate", toml, "--set", "furnace.side=\"periodic\"", "--set", "run.snapshots=1",
                "--set", "run.snapshot_every_s=0.1", "--threads", "1", "-q", "--out", os.path.join(work, "c.h5")],
               check=True)
files = sorted(glob.glob(os.path.join(work, "c_particles_*.h5")))
from paraview import servermanager
from paraview.simple import Xdmf3ReaderS
from vtkmodules.numpy_interface import dataset_adapter as dsa
import h5py
import numpy as np

r = Xdmf3ReaderS(FileName=[os.path.abspath(os.path.join(work, "c_particles.xdmf"))])
r.UpdatePipelineInformation()
ts = list(r.TimestepValues)
assert len(ts) == len(files), (len(ts), len(files))
for t, f in zip(ts, files):
    with h5py.File(f, "r") as h:
        assert abs(h.attrs["time_s"] - t) < 1e-12, (t, f)
        pos = h["position"][()]
        names = sorted(h["walls"].keys())
    r.UpdatePipeline(t)
    d = servermanager.Fetch(r)
    it = d.NewIterator()
    it.InitTraversal()
    blocks = []
    while not it.IsDoneWithTraversal():
        blocks.append(it.GetCurrentDataObject())
        it.GoToNextItem()
    assert len(blocks) == 1 + len(names), (len(blocks), names)
    p = dsa.WrapDataObject(blocks[0])
    assert blocks[0].GetNumberOfCells() == pos.shape[0], "particles must be vertex cells"
    np.testing.assert_array_equal(np.asarray(p.Points), pos)
    for a in ("radius", "velocity", "speed", "mass", "id", "circle"):
        assert a in p.PointData.keys(), a
    for b in blocks[1:]:
        assert b.GetNumberOfCells() > 0 and b.GetNumberOfPoints() >= 3
print(f"paraview: {len(ts)} time steps, {len(blocks)} blocks each, positions equal to the HDF5 files")
