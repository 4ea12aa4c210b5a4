#!/usr/bin/python3
"""postprocess/contact_pairs.py on synthetic frames with known contacts.

Two straight rods of 5 nodes, 1 um apart along x except node 2 of rod 1, which sits at
0.9 D, 1.1 D, 0.9 D, 0.9 D, 1.1 D, 1.1 D from node 2 of rod 0 in the six frames (1e-5 s
apart): 0.5 pairs in contact per frame, 3 changes over 5 intervals (0.6 per frame), one
contact begun and ended within the frames (2e-5 s long), and every pair within 2 % of D
absent (no rate line). Node 7's second differences in time are -2, 1, 1, -1 times 1e8 um/s^2
(so |X''| averages 1.25e7 over the 10 nodes and 4 frames, and their lag-1 correlation is
-0.5); the triads stand still.
"""
import os
import subprocess
import sys
import tempfile

import numpy as np
import vtk
from vtk.util.numpy_support import numpy_to_vtk

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
D = 0.05
SCALE = [0.9, 1.1, 0.9, 0.9, 1.1, 1.1]


def write_frame(path, offset):
    x = np.zeros((10, 3))
    x[:5, 2] = x[5:, 2] = np.arange(5) * 0.1
    x[5:, 0] = 1.0
    x[7, 0] = offset
    poly = vtk.vtkPolyData()
    points = vtk.vtkPoints()
    points.SetData(numpy_to_vtk(x, deep=True))
    poly.SetPoints(points)
    rod = numpy_to_vtk(np.repeat([0, 1], 5).astype(np.int32), deep=True)
    rod.SetName("rod")
    poly.GetPointData().AddArray(rod)
    for j, name in enumerate(("D1", "D2", "D3")):
        triad = numpy_to_vtk(np.tile(np.eye(3)[j], (10, 1)), deep=True)
        triad.SetName(name)
        poly.GetPointData().AddArray(triad)
    writer = vtk.vtkXMLPolyDataWriter()
    writer.SetFileName(path)
    writer.SetInputData(poly)
    writer.Write()


def main():
    with tempfile.TemporaryDirectory() as out:
        with open(os.path.join(out, "options.txt"), "w") as f:
            f.write(f"-grid_n 16\n-ib_repulsion_distance {D}\n")
        sets = []
        for i, s in enumerate(SCALE):
            write_frame(os.path.join(out, f"rods_{i}.vtp"), s * D)
            sets.append(f'<DataSet timestep="{i * 1e-5:.6g}" file="rods_{i}.vtp"/>')
        with open(os.path.join(out, "rods.pvd"), "w") as f:
            f.write('<VTKFile type="Collection"><Collection>' + "".join(sets)
                    + "</Collection></VTKFile>")
        text = subprocess.run([sys.executable, os.path.join(ROOT, "postprocess/contact_pairs.py"),
                               out], check=True, capture_output=True, text=True).stdout
    print(text)
    expected = ["6 frames 1e-05 s apart, D = 0.05 um", "pairs closer than D per frame: 0.5",
                "pairs entering or leaving contact per frame: 0.60",
                "contact intervals begun and ended within the frames: 1, median 2e-05 s",
                "from frame to frame: mean |X''| 1.25e+07 um/s^2, |D''| 0 1/s^2, "
                "lag-1 correlation of X'' -0.50"]
    missing = [e for e in expected if e not in text]
    assert not missing, f"contact_pairs.py: missing {missing}"
    assert "within 2 % of D" not in text, "contact_pairs.py: a rate line without such pairs"


if __name__ == "__main__":
    main()
