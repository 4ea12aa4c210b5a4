#!/usr/bin/python3
"""Keeps the shapes of a run in one small HDF5 file, so that others can measure them without the
run's hundreds of .vtp files: the outputs of rods.pvd every --every seconds (pairs: 10 ms), or
those of the last --last seconds (a single flagellum: one motor turn, 10 ms at 100 Hz).

    /usr/bin/python3 postprocess/archive_shapes.py OUTPUT_DIR OUT.h5 [--every 0.01 | --last 0.01]

OUT.h5 holds /time (F), /rod (N, the rod of each node, nodes in rods.vtp order), and per frame
/X, /D1, /D2, /D3 (F, N, 3): the centre line (um) and the material triad, as in rods_<step>.vtp,
in single precision (1e-6 um in a 10 um box).
"""
import argparse
import os
import sys

import h5py
import numpy as np
from vtk.util.numpy_support import vtk_to_numpy

import flagella_run


def select(entries, every, last):
    """The entries at multiples of `every` (the first output at or after each), or those of the
    last `last` seconds."""
    if last is not None:
        end = entries[-1][0]
        return [e for e in entries if e[0] >= end - last - 1e-12]
    chosen, next_time = [], 0.0
    for t, path in entries:
        if t >= next_time - 1e-9 * every:
            chosen.append((t, path))
            while next_time <= t + 1e-9 * every:
                next_time += every
    return chosen


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("directory")
    parser.add_argument("out")
    group = parser.add_mutually_exclusive_group()
    group.add_argument("--every", type=float, default=0.01)
    group.add_argument("--last", type=float)
    args = parser.parse_args()
    index = os.path.join(args.directory, "rods.pvd")
    if not os.path.exists(index):
        sys.exit(f"archive_shapes: no {index}: is {args.directory} the -output_dir of a run?")
    frames = select(flagella_run.read_pvd(index), args.every, args.last)
    data = {name: [] for name in ("X", "D1", "D2", "D3")}
    rod = None
    for _, path in frames:
        poly = flagella_run.read_poly(path)
        data["X"].append(vtk_to_numpy(poly.GetPoints().GetData()))
        for name in ("D1", "D2", "D3"):
            data[name].append(vtk_to_numpy(poly.GetPointData().GetArray(name)))
        rod = vtk_to_numpy(poly.GetPointData().GetArray("rod"))
    tmp = args.out + ".tmp"
    with h5py.File(tmp, "w") as f:
        f["time"] = np.array([t for t, _ in frames])
        f["rod"] = rod
        for name, values in data.items():
            f.create_dataset(name, data=np.array(values, dtype=np.float32), compression="gzip",
                             shuffle=True)
    os.replace(tmp, args.out)
    print(f"archive_shapes: {len(frames)} outputs from {frames[0][0]:.4f} to {frames[-1][0]:.4f} s"
          f" in {args.out}")


if __name__ == "__main__":
    main()
