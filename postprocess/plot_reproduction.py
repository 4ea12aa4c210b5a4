#!/usr/bin/python3
"""Plots the bundling criterion of every pair case of reproduce.py, and the lifetime law.

    /usr/bin/python3 postprocess/plot_reproduction.py OUT GRID [GRID ...] [-o FILE.png]
        [--bundle-separation 1.0] [--bundle-linking 0.5]

Reads OUT/<grid>/<case>/pairs.csv and summary.json (if the run has finished) for every case
and grid. Left: the
distal separation of each pair against time, one line per case (solid for the cases the
paper says bundle, dashed for the others), with the threshold of the criterion. Middle: the
linking number, with +- its threshold. Right: the lifetime of the transient bundles against
1/df (Hz^-1) with a least-squares line through the origin. Default output OUT/bundling.png.
"""
import argparse
import csv
import glob
import json
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from reproduce import PAIRS  # noqa: E402  (the paper's outcome of each pair case)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("out")
    parser.add_argument("grids", nargs="+", type=int)
    parser.add_argument("-o", "--output")
    parser.add_argument("--bundle-separation", type=float, default=1.0)
    parser.add_argument("--bundle-linking", type=float, default=0.5)
    args = parser.parse_args()
    fig, (ax_sep, ax_lk, ax_life) = plt.subplots(1, 3, figsize=(16, 4.8))
    styles = {}
    for g_index, grid in enumerate(args.grids):
        for path in sorted(glob.glob(os.path.join(args.out, str(grid), "pair_*", "pairs.csv"))):
            case = os.path.basename(os.path.dirname(path))
            summary_path = os.path.join(os.path.dirname(path), "summary.json")
            if os.path.exists(summary_path):
                with open(summary_path) as f:
                    summary = json.load(f)
            else:  # a run in progress
                summary = {"case": case, "outcome": "unfinished",
                           "paper": PAIRS.get(case, (None, "transient bundle"))[1]}
            with open(path) as f:
                rows = list(csv.DictReader(f))
            if not rows:
                continue
            t = np.array([float(r["time"]) for r in rows])
            sep = np.array([float(r["distal_separation"]) for r in rows])
            lk = np.array([float(r["linking_number"]) for r in rows])
            case = summary["case"]
            if case not in styles:
                styles[case] = f"C{len(styles) % 10}"
            dashes = "-" if summary["paper"] != "no bundle" else "--"
            width = 1.6 if g_index == len(args.grids) - 1 else 0.8
            label = f"{case.removeprefix('pair_')} {grid}^3 ({summary['outcome']})"
            ax_sep.plot(t, sep, dashes, color=styles[case], lw=width, label=label)
            ax_lk.plot(t, lk, dashes, color=styles[case], lw=width)
        lifetimes = []
        for path in glob.glob(os.path.join(args.out, str(grid), "pair_ll_ccw_100_*", "summary.json")):
            with open(path) as f:
                s = json.load(f)
            lifetimes.append((1 / s["df"], s["longest_bundled"], s["outcome"]))
        if lifetimes:
            x = np.array([l[0] for l in lifetimes])
            y = np.array([l[1] for l in lifetimes])
            ax_life.plot(x, y, "o", label=f"{grid}^3")
            slope = float(x @ y / (x @ x))
            xs = np.linspace(0, x.max() * 1.1, 10)
            ax_life.plot(xs, slope * xs, ":", label=f"{grid}^3 fit: {slope:.3f} s Hz")
    ax_sep.axhline(args.bundle_separation, color="k", lw=0.8)
    ax_sep.set(xlabel="t (s)", ylabel="distal separation (um)", title="bundled: below the line")
    for sign in (1, -1):
        ax_lk.axhline(sign * args.bundle_linking, color="k", lw=0.8)
    ax_lk.set(xlabel="t (s)", ylabel="linking number", title="bundled: outside the lines")
    ax_life.set(xlabel="1/df (1/Hz)", ylabel="longest bundled stretch (s)",
                title="lifetime of the 100 vs 100+df Hz bundle")
    ax_sep.legend(fontsize=6, loc="upper left")
    if ax_life.lines:
        ax_life.legend(fontsize=7)
    fig.tight_layout()
    output = args.output or os.path.join(args.out, "bundling.png")
    fig.savefig(output, dpi=110)
    print(output)


if __name__ == "__main__":
    main()
