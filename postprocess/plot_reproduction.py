#!/usr/bin/python3
"""Plots the bundling criterion of every pair case of reproduce.py, and the lifetime law.

    /usr/bin/python3 postprocess/plot_reproduction.py OUT GRID [GRID ...] [-o FILE.png]
        [--bundle-separation 1.0] [--bundle-linking 0.5] [--final-window 0.1] [--min-lifetime 0.02]

Reads OUT/<grid>/<case>/pairs.csv of every pair case and grid, finished or not, and applies
the criterion of reproduce.py to it (a run without summary.json is labelled with the time it
reached). Left: the distal separation of each pair against time, one line per case and grid
(solid for the cases the paper says bundle, dashed for the others; the finer the grid, the
thicker the line), with the threshold of the criterion. Middle: the linking number, with +-
its threshold. Right: the longest bundled stretch of the 100 vs 100 + df Hz runs against
1/df (Hz^-1, log scale): circles for bundles the criterion saw come undone, triangles for
those still bundled at the end of the run (lower bounds), crosses for runs that never
bundled; through the circles the least-squares line lifetime = a + b / df (through the
origin if there are only two), also printed. Default output OUT/bundling.png.
"""
import argparse
import csv
import glob
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

# the paper's outcomes, the criterion and its options
from reproduce import PAIRS, add_bundling_arguments, bundling  # noqa: E402


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("out")
    parser.add_argument("grids", nargs="+", type=int)
    parser.add_argument("-o", "--output")
    add_bundling_arguments(parser)
    args = parser.parse_args()
    fig, (ax_sep, ax_lk, ax_life) = plt.subplots(1, 3, figsize=(16, 6.6))
    styles = {}
    for g_index, grid in enumerate(args.grids):
        lifetimes = []  # (1/df, longest bundled stretch, outcome) of the frequency differences
        width = 0.6 + 1.0 * g_index / max(len(args.grids) - 1, 1)  # the finer, the thicker
        for path in sorted(glob.glob(os.path.join(args.out, str(grid), "pair_*", "pairs.csv"))):
            case = os.path.basename(os.path.dirname(path))
            with open(path) as f:
                rows = list(csv.DictReader(f))
            if not rows:
                continue
            t = np.array([float(r["time"]) for r in rows])
            sep = np.array([float(r["distal_separation"]) for r in rows])
            lk = np.array([float(r["linking_number"]) for r in rows])
            result = bundling(rows, args)  # the criterion of reproduce.py, finished or not
            outcome = result["outcome"]
            if not os.path.exists(os.path.join(os.path.dirname(path), "summary.json")):
                outcome += f", to {t[-1]:.2f} s"  # a run in progress or stopped for time
            if case.startswith("pair_ll_ccw_100_"):
                df = float(case.rsplit("_", 1)[1]) - 100
                lifetimes.append((1 / df, result["longest_bundled"], result["outcome"]))
            if case not in styles:
                styles[case] = plt.cm.tab20(len(styles) % 20)  # one colour per case
            dashes = "-" if PAIRS.get(case, (None, "transient bundle"))[1] != "no bundle" else "--"
            label = f"{case.removeprefix('pair_')} {grid}^3 ({outcome})"
            ax_sep.plot(t, sep, dashes, color=styles[case], lw=width, label=label)
            ax_lk.plot(t, lk, dashes, color=styles[case], lw=width)
        marks = {"transient bundle": ("o", "bundled, then not by the criterion"),
                 "bundle": ("^", "still bundled at the end (a lower bound)"),
                 "no bundle": ("x", "never bundled")}
        for outcome, (mark, what) in marks.items():
            points = [(x, y) for x, y, o in lifetimes
                      if o.replace("bundle forming", "bundle") == outcome]
            if points:
                ax_life.plot(*zip(*points), mark, label=f"{grid}^3: {what}")
        fell = np.array([(x, y) for x, y, o in lifetimes if o == "transient bundle"])
        if len(fell) >= 2:  # the paper's "linear relationship": lifetime = a + b / df
            x, y = fell.T
            if len(x) >= 3:
                b, a = np.polyfit(x, y, 1)
                r2 = 1 - np.sum((y - a - b * x) ** 2) / np.sum((y - y.mean()) ** 2)
            else:  # two points would fix a + b / df exactly: fit b / df and leave R^2 open
                a, b, r2 = 0.0, float(x @ y / (x @ x)), float("nan")
            xs = np.geomspace(x.min() / 1.5, x.max() * 1.5, 50)
            fit = (f"{grid}^3: lifetime = {a:.3f} s + {b:.3f} s Hz / df (R^2 {r2:.3f})"
                   if len(x) >= 3 else
                   f"{grid}^3: lifetime = {b:.3f} s Hz / df (two points, least squares)")
            ax_life.plot(xs, a + b * xs, ":", label=fit)
            print(fit)
    ax_sep.axhline(args.bundle_separation, color="k", lw=0.8)
    ax_sep.set(xlabel="t (s)", ylabel="distal separation (um)", title="bundled: below the line")
    for sign in (1, -1):
        ax_lk.axhline(sign * args.bundle_linking, color="k", lw=0.8)
    ax_lk.set(xlabel="t (s)", ylabel="linking number", title="bundled: outside the lines")
    ax_life.set(xlabel="1/df (1/Hz)", xscale="log", ylabel="longest bundled stretch (s)",
                title="lifetime of the 100 vs 100+df Hz bundle")
    fig.legend(*ax_sep.get_legend_handles_labels(), loc="lower center", ncol=4, fontsize=7)
    if ax_life.lines:
        ax_life.legend(fontsize=7)
    fig.tight_layout(rect=(0, 0.19, 1, 1))  # the legend of the cases below
    output = args.output or os.path.join(args.out, "bundling.png")
    fig.savefig(output, dpi=110)
    print(output)


if __name__ == "__main__":
    main()
