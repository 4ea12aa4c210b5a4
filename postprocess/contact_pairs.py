#!/usr/bin/python3
"""How the nodes of two rods in contact move: pairs in contact, how often they change, how fast.

Reads the rods.pvd outputs of a run (its -output_dir) and -ib_repulsion_distance D from its
options.txt, and prints, over the frames, for the pairs (k, l) of nodes of rods 0 and 1 (motor
nodes included):
- the pairs closer than D per frame, and how they sit: the share of the near pairs in bands
  of d/D;
- the pairs that enter or leave contact between two frames, per frame;
- the contact intervals that begin and end within the frames: their number and median length;
- |d'| of the pairs within 2 % of D, median and 90th percentile (um/s);
- how smooth the rods' motion is from frame to frame: the mean over nodes and frames of the
  second divided differences in time |X''| (um/s^2) and |D''| (the triad D1, D2, D3; 1/s^2),
  and the median over coordinates of the lag-1 correlation of X'' (near 1 for a smooth motion,
  near -1 for an oscillation from one frame to the next). With every step written
  (-output_interval below the step) this shows an oscillation of the time stepping itself.

    /usr/bin/python3 postprocess/contact_pairs.py OUTPUT_DIR

Write the frames densely enough for the question: e.g. -output_interval 5e-6 over 2 ms.
"""
import argparse
import os
import sys

import numpy as np
from vtk.util.numpy_support import vtk_to_numpy

import flagella_run


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("directory")
    args = parser.parse_args()
    index = os.path.join(args.directory, "rods.pvd")
    if not os.path.exists(index):
        sys.exit(f"contact_pairs: no {index}: is {args.directory} the -output_dir of a run?")
    D = float(flagella_run.run_option(args.directory, "-ib_repulsion_distance") or 0.04)
    times, X, triads = [], [], []
    for t, path in flagella_run.read_pvd(index):
        poly = flagella_run.read_poly(path)
        rod = vtk_to_numpy(poly.GetPointData().GetArray("rod"))
        x = vtk_to_numpy(poly.GetPoints().GetData())
        times.append(t)
        X.append((x[rod == 0], x[rod == 1]))
        triads.append(np.stack([vtk_to_numpy(poly.GetPointData().GetArray(name))
                                for name in ("D1", "D2", "D3")], axis=-1))
    if len(times) < 2:
        sys.exit("contact_pairs: fewer than two frames")
    d = np.array([np.linalg.norm(a[:, None, :] - b[None, :, :], axis=-1) for a, b in X])
    dt = np.diff(times)
    inside = d < D
    print(f"{args.directory}: {len(times)} frames {np.median(dt):.3g} s apart, D = {D:g} um")
    print(f"pairs closer than D per frame: {inside.sum(axis=(1, 2)).mean():.1f}")
    near = d[d < 1.1 * D] / D
    edges = [0, 0.98, 0.99, 1.0, 1.01, 1.02, 1.05, 1.1]
    counts, _ = np.histogram(near, bins=edges)
    print("pairs within 1.1 D per frame, by d/D: " + ", ".join(
        f"[{lo:g}, {hi:g}) {n / len(times):.1f}" for lo, hi, n in zip(edges, edges[1:], counts)))
    flips = np.diff(inside.astype(int), axis=0)
    changes = np.abs(flips).sum(axis=(1, 2)).mean()
    print(f"pairs entering or leaving contact per frame: {changes:.2f}")
    lengths = []
    for k, l in zip(*np.nonzero(np.abs(flips).sum(axis=0))):
        start = None
        for i, f in enumerate(flips[:, k, l]):
            if f == 1:
                start = times[i + 1]
            elif f == -1 and start is not None:
                lengths.append(times[i + 1] - start)
                start = None
    print(f"contact intervals begun and ended within the frames: {len(lengths)}"
          + (f", median {np.median(lengths):.3g} s" if lengths else ""))
    rate = np.abs(np.diff(d, axis=0)) / dt[:, None, None]
    edge = np.abs(d[:-1] / D - 1) < 0.02
    if edge.any():
        print(f"|d'| of the pairs within 2 % of D: median {np.median(rate[edge]):.3g} um/s, "
              f"90th percentile {np.percentile(rate[edge], 90):.3g} um/s")
    if len(times) < 4:
        return
    h0, h1 = dt[:-1, None, None], dt[1:, None, None]

    def second(y):  # the second divided difference in time, for unequal frame spacings
        return 2 * ((y[2:] - y[1:-1]) / h1 - (y[1:-1] - y[:-2]) / h0) / (h0 + h1)

    ax = second(np.array([np.concatenate(pair) for pair in X]))
    at = second(np.array(triads).reshape(len(times), -1, 9))
    flat = ax.reshape(len(ax), -1)
    corr = [np.corrcoef(flat[:-1, j], flat[1:, j])[0, 1] for j in range(flat.shape[1])
            if flat[:-1, j].std() > 0 and flat[1:, j].std() > 0]
    print(f"from frame to frame: mean |X''| {np.linalg.norm(ax, axis=2).mean():.3g} um/s^2, "
          f"|D''| {np.linalg.norm(at, axis=2).mean():.3g} 1/s^2, lag-1 correlation of X'' "
          + (f"{np.median(corr):.2f}" if corr else "-"))


if __name__ == "__main__":
    main()
