#!/usr/bin/python3
"""Plots the diagnostics a flagella run writes, against time, into one PNG.

    /usr/bin/python3 postprocess/plot_diagnostics.py OUTPUT_DIR [-o FILE.png] [--title TITLE]

Top row, per rod (from OUTPUT_DIR/rods.csv): the largest stretch and shear strain along the
rod (log scale, with the bound 0.003 that Lim & Peskin (2012) keep the strains below), the
elastic energy, the motor torque and the signed speed of the helical wave (positive: away
from the motor). Bottom row, per pair of rods (from OUTPUT_DIR/pairs.csv, written only for
runs with two or more rods): the mean distance of the distal halves, the linking number of
the two centre lines and the (unwrapped) difference of the azimuths of the free ends.
The default output is OUTPUT_DIR/diagnostics.png; the default title names the case (the
directory's name) and the grid (-grid_n of OUTPUT_DIR/options.txt).
"""
import argparse
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import flagella_run  # noqa: E402

STRAIN_BOUND = 0.003  # Lim & Peskin (2012): stretch and shear strains stay below this
NUMERICAL_ZERO = 1e-12  # strains below this are round-off (e.g. the straight initial rod)


def read_csv(path):
    """The columns of a CSV file with a header row, as a structured array (one row at least)."""
    return np.atleast_1d(np.genfromtxt(path, delimiter=",", names=True))


def positive(values):
    """values with round-off zeros masked, for a log-scale axis."""
    return np.where(values > NUMERICAL_ZERO, values, np.nan)


def plot_rods(axes, rods):
    ax_strain, ax_energy, ax_torque, ax_wave = axes
    for i, r in enumerate(np.unique(rods["rod"]).astype(int)):
        row = rods[rods["rod"] == r]
        t = row["time"] * 1e3
        color = f"C{i % 10}"
        ax_strain.plot(t, positive(row["max_stretch"]), color=color, label=f"rod {r} stretch")
        ax_strain.plot(t, positive(row["max_shear"]), color=color, ls="--", label=f"rod {r} shear")
        ax_energy.plot(t, row["energy"], color=color, label=f"rod {r}")
        ax_torque.plot(t, row["motor_torque"], color=color, label=f"rod {r}")
        ax_wave.plot(t, row["wave_speed"], color=color, label=f"rod {r}")
    ax_strain.axhline(STRAIN_BOUND, color="gray", ls=":", label="bound 0.003 (Lim & Peskin)")
    ax_strain.set_yscale("log")
    ax_torque.axhline(0, color="gray", lw=0.5, label="zero")
    ax_wave.axhline(0, color="gray", lw=0.5, label="zero")
    ax_strain.set_xlim(ax_energy.get_xlim())  # the masked initial strains would shorten it
    ax_strain.set_title("max strain")
    ax_strain.set_ylabel("strain")
    ax_energy.set_title("elastic energy (g um$^2$/s$^2$)")
    ax_energy.set_ylabel("energy (g um$^2$/s$^2$)")
    ax_torque.set_title("motor torque (g um$^2$/s$^2$)")
    ax_torque.set_ylabel("torque (g um$^2$/s$^2$)")
    ax_wave.set_title("wave speed (um/s), + away from motor")
    ax_wave.set_ylabel("wave speed (um/s)")


def plot_pairs(axes, pairs):
    ax_sep, ax_link, ax_phase = axes
    keys = sorted(set(zip(pairs["rod_a"].astype(int), pairs["rod_b"].astype(int))))
    for i, (a, b) in enumerate(keys):
        row = pairs[(pairs["rod_a"] == a) & (pairs["rod_b"] == b)]
        t = row["time"] * 1e3
        label = f"rods {a}, {b}"
        color = f"C{i % 10}"
        ax_sep.plot(t, row["distal_separation"], color=color, label=label)
        ax_link.plot(t, row["linking_number"], color=color, label=label)
        ax_phase.plot(t, row["tip_phase"], color=color, label=label)
    ax_link.axhline(0, color="gray", lw=0.5, label="zero")
    ax_phase.axhline(0, color="gray", lw=0.5, label="zero")
    ax_sep.set_title("distal separation (um)")
    ax_sep.set_ylabel("separation (um)")
    ax_link.set_title("linking number")
    ax_link.set_ylabel("linking number")
    ax_phase.set_title("tip phase difference (rad)")
    ax_phase.set_ylabel("phase difference (rad)")


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("directory", help="the -output_dir of a flagella run")
    parser.add_argument("-o", "--output", help="PNG file (default DIRECTORY/diagnostics.png)")
    parser.add_argument("--title", help="the figure's title (default: CASE, N^3 grid, from the "
                                        "directory's name and its options.txt)")
    args = parser.parse_args()
    rods_csv = os.path.join(args.directory, "rods.csv")
    pairs_csv = os.path.join(args.directory, "pairs.csv")
    if not os.path.exists(rods_csv):
        sys.exit(f"plot_diagnostics: no {rods_csv}: is {args.directory} the -output_dir of a run?")
    rods = read_csv(rods_csv)
    pairs = read_csv(pairs_csv) if os.path.exists(pairs_csv) else None

    nrows = 1 if pairs is None else 2
    fig, axes = plt.subplots(nrows, 4, figsize=(18, 4.2 * nrows), squeeze=False)
    plot_rods(axes[0], rods)
    if pairs is not None:
        plot_pairs(axes[1][:3], pairs)
        axes[1][3].remove()
    for ax in fig.axes:
        ax.set_xlabel("t (ms)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle(args.title or flagella_run.title(args.directory), fontsize=10)
    fig.tight_layout()
    out = args.output or os.path.join(args.directory, "diagnostics.png")
    fig.savefig(out, dpi=90)
    print(f"plot_diagnostics: wrote {out}")


if __name__ == "__main__":
    main()
