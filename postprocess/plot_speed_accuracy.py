#!/usr/bin/python3
"""Error against cost of the speed/accuracy study (postprocess/speed_accuracy.sh).

    /usr/bin/python3 postprocess/plot_speed_accuracy.py OUT/grid.csv OUT/rod64.csv ...
        [-o speed_accuracy.png]

Reads the CSV files of dt_study.py (first row: the study's reference) and plots, per
quantity (motor torque, helix radius and pitch, wave speed), the relative error of every
stable case against its CPU time, one colour per file, each point labelled with what the case
changes. The reference rows are drawn at their CPU time on the bottom edge.
"""
import argparse
import csv
import os
import re

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

QUANTITIES = [("motor_torque", "motor torque"), ("helix_radius", "helix radius"),
              ("helix_pitch", "helix pitch"), ("wave_speed", "wave speed")]


def label(case):
    """What a case changes: its options without the time-stepping scheme, and its dt."""
    words, dt = case.rsplit("@", 1)
    words = re.sub(r"^rosw -ts_rosw_type 2m ?", "", words)
    words = re.sub(r"-options_file options/(\S+)\.opts", r"\1", words)
    return f"{words} dt {dt}".strip()


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("csv", nargs="+")
    parser.add_argument("-o", "--output", default="speed_accuracy.png")
    args = parser.parse_args()
    fig, axes = plt.subplots(2, 2, figsize=(13, 9), sharex=True)
    floor = 1e-5  # errors below this are drawn on it (the reference is 0)
    for n, path in enumerate(args.csv):
        with open(path) as f:
            rows = [r for r in csv.DictReader(f) if r["stable"] == "True" and r.get("cpu")]
        study = os.path.splitext(os.path.basename(path))[0]
        for ax, (q, _) in zip(axes.flat, QUANTITIES):
            x = [float(r["cpu"]) for r in rows]
            y = [max(float(r.get(q + "_error") or 0), floor) for r in rows]
            ax.loglog(x, y, "o", color=f"C{n}", label=study)
            for xi, yi, r in zip(x, y, rows):
                ax.annotate(label(r["case"]), (xi, yi), fontsize=6, xytext=(3, 2),
                            textcoords="offset points")
    for ax, (_, title) in zip(axes.flat, QUANTITIES):
        ax.set_title(title)
        ax.set_ylabel("relative error")
        ax.axhline(0.01, color="0.7", lw=0.8, ls="--")
        ax.grid(True, which="both", lw=0.3)
        ax.set_ylim(bottom=floor / 2)
    for ax in axes[1]:
        ax.set_xlabel("CPU time of the run (s)")
    axes[0, 0].legend(fontsize=8)
    fig.suptitle("single left-handed flagellum, 100 Hz CCW, 0.03 s: error against cost "
                 f"(errors below {floor:g} drawn at {floor:g}; dashed: 1 %)")
    fig.tight_layout()
    fig.savefig(args.output, dpi=130)
    print(f"wrote {args.output}")


if __name__ == "__main__":
    main()
