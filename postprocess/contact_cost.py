#!/usr/bin/python3
"""What a bundle costs against free flagella at the same grid, in wall time and in FFTW's transforms.

From the archived states of --grid (64: the two free flagella runs/64/pair_ll_ccw_cw at
t = 0.5 s, one free flagellum runs/64/single_ccw at 0.1 s and the LL CCW-CCW bundle
runs/64/pair_ll_ccw_ccw at 0.5 s; 96: the two free flagella runs/96/pair_ll_ccw_cw at 0.5 s
and the bundle runs/96/pair_ll_ccw_ccw at 0.3 s), each run continues with its own options
(the bundle also with --bundle-options, pair_stepping.opts by default, and the free pair once
more with them) to t0 + 0.001 s and to t0 + 0.011 s, --reps times, one run at a time. The
cost of 0.01 s is the difference of the two wall times (flagella's own, in status.json), so
that set-up and the first steps drop out (a first, untimed run plans FFTW). Right after,
bench_stokes times FFTW's bare 3 + 3 transforms of the grid (the reference outside our code),
and each run's cost is also given in transform sets per simulated second. "vs free" is
against the first row, the two free flagella with their own options. Prints a Markdown table.
Time on a quiet machine.

    /usr/bin/python3 postprocess/contact_cost.py [--grid 64|96] [--reps 3] [--ranks 1]
        [--out out/contact_cost] [--bundle-options options/pair_stepping.opts]
"""
import argparse
import glob
import h5py
import os
import re
import statistics
import subprocess

import flagella_run

# grid: ((name, archived run, what it is, whether --bundle-options follow), ...), free first
RUNS = {
    64: (("free", "postprocess/runs/64/pair_ll_ccw_cw", "two free flagella (LL CCW-CW)", False),
         ("free_pair_stepping", "postprocess/runs/64/pair_ll_ccw_cw",
          "two free flagella, with the bundle's options", True),
         ("single", "postprocess/runs/64/single_ccw", "one free flagellum", False),
         ("bundle", "postprocess/runs/64/pair_ll_ccw_ccw", "LL CCW-CCW bundle", True)),
    96: (("free", "postprocess/runs/96/pair_ll_ccw_cw", "two free flagella (LL CCW-CW)", False),
         ("free_pair_stepping", "postprocess/runs/96/pair_ll_ccw_cw",
          "two free flagella, with the bundle's options", True),
         ("bundle", "postprocess/runs/96/pair_ll_ccw_ccw", "LL CCW-CCW bundle", True)),
}


def launcher(ranks):
    return ["mpiexec", "-n", str(ranks)] if ranks > 1 else []


def segment(args, name, run, extra, window, rep):
    """(steps, wall s) of the run continued for window seconds from its checkpoint."""
    checkpoint = glob.glob(os.path.join(run, "checkpoint_*.h5"))[0]
    with h5py.File(checkpoint, "r") as f:
        t0 = float(f["rods"].attrs["time"])
    out = os.path.join(args.out, f"{name}_{window:g}_{rep}")
    command = launcher(args.ranks) + [
        args.flagella, "-options_file", os.path.join(run, "options.txt"), "-restart", checkpoint,
        "-output_dir", out, "-checkpoint_interval", "0", "-output_interval", "1e-3",
        "-ts_max_time", repr(t0 + window),
        "-fft_wisdom", os.path.join(args.out, f"fftw_wisdom_{args.grid}_{args.ranks}"), *extra]
    os.makedirs(out, exist_ok=True)
    with open(os.path.join(out, "log.txt"), "w") as log:
        flagella_run.run(command, out, log)
    status = flagella_run.read_status(out)
    return status["steps_taken"], status["wall_time"]


def fftw_seconds(args):
    """FFTW's bare 3 r2c + 3 c2r transforms of the grid, s (bench_stokes' own timing)."""
    bench = os.path.join(os.path.dirname(args.flagella), "bench_stokes")
    text = subprocess.run(launcher(args.ranks) + [bench, "-bench_n", str(args.grid),
                                                  "-bench_solvers", "fft"],
                          check=True, capture_output=True, text=True).stdout
    return float(re.search(r"fftw 3r2c\+3c2r\s+-\s+(\S+)", text).group(1))


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--flagella", default="build/app/flagella")
    parser.add_argument("--grid", type=int, default=64, choices=sorted(RUNS))
    parser.add_argument("--reps", type=int, default=3)
    parser.add_argument("--ranks", type=int, default=1)
    parser.add_argument("--out", default="out/contact_cost")
    parser.add_argument("--bundle-options", default="options/pair_stepping.opts",
                        help="an options file added after the bundle's own options")
    args = parser.parse_args()
    os.makedirs(args.out, exist_ok=True)
    # FFTW plans the grid in the first run (and stores its wisdom): that run is not timed.
    segment(args, "warm", RUNS[args.grid][0][1], [], 0.001, 0)
    rows = []
    for name, run, what, bundle_options in RUNS[args.grid]:
        extra = ["-options_file", args.bundle_options] if bundle_options else []
        steps, walls = None, []
        for rep in range(args.reps):
            s1, w1 = segment(args, name, run, extra, 0.001, rep)
            s2, w2 = segment(args, name, run, extra, 0.011, rep)
            steps = s2 - s1
            walls.append(w2 - w1)
        rows.append((what, steps, statistics.mean(walls), walls))
    fftw = fftw_seconds(args)
    free_wall = rows[0][2]
    print(f"{args.grid}^3, {args.ranks} rank(s), 0.01 s (the wall time to t0 + 0.011 s minus "
          f"that to t0 + 0.001 s, mean of {args.reps}); FFTW's bare 3 + 3 transforms "
          f"{1e3 * fftw:.1f} ms\n")
    print("| run | steps | mean dt (s) | ms per step | simulated s per wall hour | vs free "
          "| transform sets per simulated s |")
    print("|---|---|---|---|---|---|---|")
    for what, steps, wall, walls in rows:
        print(f"| {what} | {steps} | {0.01 / steps:.2e} | {1e3 * wall / steps:.2f} "
              f"| {0.01 / wall * 3600:.2f} | {wall / free_wall:.2f}x | {wall / 0.01 / fftw:.2e} |")


if __name__ == "__main__":
    main()
