#!/usr/bin/python3
"""Plots the shape of the rods of a flagella run: per rod, the helix radius and pitch and the
signed speed of the helical wave (positive: away from the motor) over the distal half, from
rods.csv (measured by the run, lib/rod/diagnostics.hpp), and from rods.pvd the free end against
time and the centre lines at the last output. Times are in ms, as in plot_diagnostics.py.

    /usr/bin/python3 postprocess/plot_rods.py OUTPUT_DIR [-o FILE.png] [--title TITLE]
"""
import argparse
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from vtk.util.numpy_support import vtk_to_numpy  # noqa: E402

import flagella_run  # noqa: E402


def read_series(directory):
    index = os.path.join(directory, "rods.pvd")
    if not os.path.exists(index):
        sys.exit(f"plot_rods: no {index}: is {directory} the -output_dir of a run?")
    frames = []
    for t, path in flagella_run.read_pvd(index):
        poly = flagella_run.read_poly(path)
        X = vtk_to_numpy(poly.GetPoints().GetData())
        rod = vtk_to_numpy(poly.GetPointData().GetArray("rod"))
        frames.append((t, X, rod))
    return frames


def read_helix(directory):
    """Per rod: time, helix radius, pitch and wave speed from rods.csv (NaN while straight)."""
    path = os.path.join(directory, "rods.csv")
    if not os.path.exists(path):
        sys.exit(f"plot_rods: no {path}: is {directory} the -output_dir of a run?")
    rows = np.genfromtxt(path, delimiter=",", names=True)
    rows = np.atleast_1d(rows)
    series = {}
    for r in sorted(set(rows["rod"].astype(int).tolist())):
        mine = rows[rows["rod"] == r]
        straight = mine["helix_radius"] == 0
        values = [np.where(straight, np.nan, mine[c]) for c in ("helix_radius", "helix_pitch", "wave_speed")]
        series[r] = (mine["time"], *values)
    return series


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("directory")
    parser.add_argument("-o", "--output", help="PNG file (default DIRECTORY/rods.png)")
    parser.add_argument("--title", help="the figure's title (default: CASE, N^3 grid, from the "
                                        "directory's name and its options.txt)")
    args = parser.parse_args()
    frames = read_series(args.directory)
    helix = read_helix(args.directory)
    rods = sorted(set(frames[0][2].tolist()))
    times = np.array([f[0] for f in frames]) * 1e3  # ms
    fig, axes = plt.subplots(2, 3, figsize=(14, 7.5))
    (ax_r, ax_p, ax_c), (ax_z, ax_xy, ax_3d) = axes
    ax_3d.remove()
    ax_3d = fig.add_subplot(2, 3, 6, projection="3d")
    for r in rods:
        t, radius, pitch, wave = helix[r]
        tip = np.array([X[rod == r][-1] for _, X, rod in frames])
        label = f"rod {r}"
        ax_r.plot(t * 1e3, radius, label=label)
        ax_p.plot(t * 1e3, pitch, label=label)
        ax_c.plot(t * 1e3, wave, label=label)
        ax_z.plot(times, tip[:, 2], label=label)
        ax_xy.plot(tip[:, 0], tip[:, 1], label=label)
        X = frames[-1][1][frames[-1][2] == r]
        ax_3d.plot(X[:, 0], X[:, 1], X[:, 2], lw=2, label=label)
    ax_r.axhline(0.2067, color="gray", ls=":", label="rest helix (eq. 10)")
    ax_p.axhline(2.136, color="gray", ls=":", label="rest helix (eq. 10)")
    ax_c.axhline(0, color="gray", lw=0.5, label="zero")
    for ax, title, unit in [(ax_r, "helix radius", "um"), (ax_p, "helix pitch", "um"),
                            (ax_c, "wave speed, + away from motor", "um/s"),
                            (ax_z, "height of free end", "um")]:
        ax.set_xlabel("t (ms)")
        ax.set_ylabel(f"{title.split(',')[0]} ({unit})")
        ax.set_title(f"{title} ({unit})")
        ax.legend(fontsize=8)
    ax_xy.set_title("free end seen from above (um)")
    ax_xy.set_xlabel("x (um)")
    ax_xy.set_ylabel("y (um)")
    ax_xy.set_aspect("equal", "datalim")
    ax_xy.legend(fontsize=8)
    ax_3d.set_title(f"centre lines at t = {times[-1]:.4g} ms")
    for axis in "xyz":
        getattr(ax_3d, f"set_{axis}label")(f"{axis} (um)")
    fig.suptitle(args.title or flagella_run.title(args.directory), fontsize=10)
    fig.tight_layout()
    out = args.output or os.path.join(args.directory, "rods.png")
    fig.savefig(out, dpi=90)
    print(f"plot_rods: wrote {out}")


if __name__ == "__main__":
    main()
