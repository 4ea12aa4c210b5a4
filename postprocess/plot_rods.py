#!/usr/bin/python3
"""Plots a flagella run from its ParaView output (rods.pvd): per rod, the helix radius and
pitch, the signed speed of the helical wave (positive: away from the motor) over the distal
half, and the height of the free end, against time; and the centre lines at the last output.

    /usr/bin/python3 postprocess/plot_rods.py OUTPUT_DIR [-o FILE.png]

The measures follow lib/diagnostics.hpp: second differences of the centre line point at
the helix axis, and the wave speed is -handedness * Omega_axis / |chi|.
"""
import argparse
import os
import sys
import xml.etree.ElementTree as ET

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import vtk  # noqa: E402
from vtk.util.numpy_support import vtk_to_numpy  # noqa: E402


def read_series(directory):
    index = os.path.join(directory, "rods.pvd")
    if not os.path.exists(index):
        sys.exit(f"plot_rods: no {index}: is {directory} the -output_dir of a run?")
    entries = [(float(d.get("timestep")), d.get("file")) for d in ET.parse(index).iter("DataSet")]
    frames = []
    for t, name in entries:
        reader = vtk.vtkXMLPolyDataReader()
        reader.SetFileName(os.path.join(directory, name))
        reader.Update()
        poly = reader.GetOutput()
        X = vtk_to_numpy(poly.GetPoints().GetData())
        data = poly.GetPointData()
        rod = vtk_to_numpy(data.GetArray("rod"))
        V = vtk_to_numpy(data.GetArray("velocity")) if data.HasArray("velocity") else np.zeros_like(X)
        frames.append((t, X, V, rod))
    return frames


def helix(X, V):
    with np.errstate(all="ignore"):
        return _helix(X, V)


def _helix(X, V):
    """Radius, pitch, wave speed of the distal half of one rod (node 0 = motor)."""
    X, V = X[len(X) // 2 :], V[len(X) // 2 :]
    if len(X) < 5:
        return np.nan, np.nan, np.nan
    d0 = X[2:-1] - 2 * X[1:-2] + X[:-3]
    d1 = X[3:] - 2 * X[2:-1] + X[1:-2]
    c = np.cross(d0, d1)
    dphi = np.arctan2(np.linalg.norm(c, axis=1), np.sum(d0 * d1, axis=1))
    radius = np.mean(0.5 * (np.linalg.norm(d0, axis=1) + np.linalg.norm(d1, axis=1)) / (4 * np.sin(dphi / 2) ** 2))
    axis = c.sum(axis=0)
    if axis @ (X[-1] - X[0]) < 0:
        axis = -axis
    axis /= np.linalg.norm(axis)
    pitch = np.mean(2 * np.pi * np.abs((X[2:-1] - X[1:-2]) @ axis) / dphi)
    seg = np.diff(X, axis=0)
    handedness = np.sign(np.sum(np.cross(seg[:-2], seg[1:-1]) * seg[2:]))
    rho = -radius * d0 / np.linalg.norm(d0, axis=1)[:, None]
    omega = np.mean(np.sum(np.cross(rho, V[1:-2]) * axis, axis=1) / np.sum(rho * rho, axis=1))
    chi = 2 * np.pi / np.hypot(2 * np.pi * radius, pitch)
    return radius, pitch, -handedness * omega / chi


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("directory")
    parser.add_argument("-o", "--output", help="PNG file (default DIRECTORY/rods.png)")
    args = parser.parse_args()
    frames = read_series(args.directory)
    rods = sorted(set(frames[0][3].tolist()))
    times = np.array([f[0] for f in frames])
    fig, axes = plt.subplots(2, 3, figsize=(14, 7.5))
    (ax_r, ax_p, ax_c), (ax_z, ax_xy, ax_3d) = axes
    ax_3d.remove()
    ax_3d = fig.add_subplot(2, 3, 6, projection="3d")
    for r in rods:
        series = np.array([helix(X[rod == r], V[rod == r]) for _, X, V, rod in frames])
        tip = np.array([X[rod == r][-1] for _, X, _, rod in frames])
        label = f"rod {r}"
        ax_r.plot(times, series[:, 0], label=label)
        ax_p.plot(times, series[:, 1], label=label)
        ax_c.plot(times, series[:, 2], label=label)
        ax_z.plot(times, tip[:, 2], label=label)
        ax_xy.plot(tip[:, 0], tip[:, 1], label=label)
        X = frames[-1][1][frames[-1][3] == r]
        ax_3d.plot(X[:, 0], X[:, 1], X[:, 2], lw=2, label=label)
    ax_r.axhline(0.2067, color="gray", ls=":", label="rest helix (eq. 10)")
    ax_p.axhline(2.136, color="gray", ls=":", label="rest helix (eq. 10)")
    ax_c.axhline(0, color="gray", lw=0.5)
    for ax, title in [(ax_r, "helix radius (um)"), (ax_p, "helix pitch (um)"),
                      (ax_c, "wave speed (um/s), + away from motor"), (ax_z, "height of free end (um)")]:
        ax.set_xlabel("t (s)")
        ax.set_title(title)
        ax.legend(fontsize=8)
    ax_xy.set_title("free end seen from above (um)")
    ax_xy.set_aspect("equal", "datalim")
    ax_3d.set_title(f"centre lines at t = {times[-1]:.4g} s")
    fig.tight_layout()
    out = args.output or os.path.join(args.directory, "rods.png")
    fig.savefig(out, dpi=90)
    print(f"plot_rods: wrote {out}")


if __name__ == "__main__":
    main()
