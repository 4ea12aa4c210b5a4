#!/usr/bin/python3
"""Runs the load-dependent motor study of MOTORS.md and prints its tables.

Cases (the pairs are LL CCW-CCW, options/pair_ll_ccw_ccw.opts, with options/pair_stepping.opts):
  single_curve_ecoli  one flagellum (single_ccw.opts) driven by E. coli's torque-speed curve
                      (options/motor_ecoli.opts), against the prescribed 100 Hz run
  pair_torque_<p>     constant-torque motors, T0 and T0 (1 + p/100); T0 = 4.14e-3 g um^2/s^2 is
                      the torque the prescribed 100 Hz needs at 64^3 (runs/64/single_ccw)
  pair_curve_<p>      straight-line curves (knee 0) of stall torque 2 T0 and zero-load speeds
                      200 and 200 (1 + p/100) Hz: at 64^3 a free flagellum runs at 100 Hz, halfway
                      down the line
  pair_hook           the prescribed 100 Hz pair with a hook of 60 nm at 1/100 of the filament's
                      bending modulus (hook_ecoli.opts), against the archived pair without

    /usr/bin/python3 postprocess/motors.py --grid 64 --jobs 2 --archive postprocess/runs/motors
    /usr/bin/python3 postprocess/motors.py --grid 64 --report     # the tables from the runs

Each run goes through reproduce.run (checkpointed; an interrupted run continues), in
OUT/<grid>/<case>; --archive copies what evaluates or continues it.
"""
import argparse
import concurrent.futures
import json
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import reproduce  # noqa: E402

T0 = 4.14e-3  # g um^2/s^2: the prescribed 100 Hz at 64^3 (runs/64/single_ccw, last 0.02 s)
HOOK = ["-options_file", "options/hook_ecoli.opts"]


def torque_pair(p):
    return ["-rod_motor_law", "torque", "-rod0_motor_torque", repr(T0),
            "-rod1_motor_torque", repr(T0 * (1 + p / 100))]


def curve_pair(p):
    return ["-rod_motor_law", "curve", "-rod_motor_stall_torque", repr(2 * T0),
            "-rod_motor_knee_frequency", "0", "-rod0_motor_zero_load_frequency", "200",
            "-rod1_motor_zero_load_frequency", repr(200 * (1 + p / 100))]


def cases(args):
    table = {"single_curve_ecoli": {"scene": "single_ccw.opts", "paper": "-", "time": 0.1,
                                    "extra": ["-options_file", "options/motor_ecoli.opts"]}}
    for p in args.differences:
        table[f"pair_torque_{p:g}"] = {"scene": "pair_ll_ccw_ccw.opts", "paper": "-",
                                       "time": args.time, "extra": torque_pair(p), "df": p}
        table[f"pair_curve_{p:g}"] = {"scene": "pair_ll_ccw_ccw.opts", "paper": "-",
                                      "time": args.time, "extra": curve_pair(p), "df": p}
    table["pair_hook"] = {"scene": "pair_ll_ccw_ccw.opts", "paper": "bundle",
                          "time": args.time, "extra": HOOK}
    return reproduce.select_cases(table, args.cases, "motors")


def motor_rows(out):
    """rods.csv and pairs.csv of a run (lists of dicts), or None, None."""
    try:
        return (reproduce.read_csv(os.path.join(out, "rods.csv")),
                reproduce.read_csv(os.path.join(out, "pairs.csv"))
                if os.path.exists(os.path.join(out, "pairs.csv")) else [])
    except OSError:
        return None, None


def window_mean(rows, key, t0, t1, rod=None):
    v = [float(r[key]) for r in rows if t0 <= float(r["time"]) <= t1
         and (rod is None or r["rod"] == str(rod))]
    return sum(v) / len(v) if v else math.nan


def slope(t, v):
    """Least-squares slope of v against t."""
    tm, vm = sum(t) / len(t), sum(v) / len(v)
    return (sum((a - tm) * (b - vm) for a, b in zip(t, v))
            / max(sum((a - tm) ** 2 for a in t), 1e-300))


def angle_rate(rows, t0, t1, rod):
    """The mean motor rate (Hz) over [t0, t1]: the least-squares slope of the motor angle."""
    mine = [r for r in rows if r["rod"] == str(rod) and t0 - 1e-9 <= float(r["time"]) <= t1]
    return slope([float(r["time"]) for r in mine],
                 [float(r["motor_angle"]) for r in mine]) / (2 * math.pi)


def phase_summary(pairs, t_end, window):
    """Motor phase (turns) over the last window: its mean, its drift (turns/s, least squares)
    and its range."""
    last = [r for r in pairs if float(r["time"]) >= t_end - window]
    phase = [float(r["motor_phase"]) / (2 * math.pi) for r in last]
    t = [float(r["time"]) for r in last]
    return sum(phase) / len(phase), slope(t, phase), max(phase) - min(phase)


def report(args, table):
    print("| case | grid | outcome | first bundled (s) | t (s) | rates (Hz) | torques "
          "(g um^2/s^2) | mean motor phase (turns) | phase drift (turns/s) | CPU (s) |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for name in table:
        out = os.path.join(args.out, str(args.grid), name)
        rods, pairs = motor_rows(out)
        if not rods:
            continue
        t_end = float(rods[-1]["time"])
        t0 = t_end - (args.final_window if pairs else args.single_window)
        count = 1 + max(int(r["rod"]) for r in rods)
        rates = ", ".join(f"{angle_rate(rods, t0, t_end, k):.1f}" for k in range(count))
        torques = ", ".join(f"{window_mean(rods, 'motor_torque', t0, t_end, k):.3e}"
                            for k in range(count))
        outcome, first, phase, drift = "-", "-", "-", "-"
        if pairs:
            b = reproduce.bundling(pairs, args)
            outcome = b["outcome"]
            first = "-" if b["first_bundled"] is None else f"{b['first_bundled']:.3f}"
            end, d, span = phase_summary(pairs, t_end, args.final_window)
            phase, drift = f"{end:.2f} (range {span:.2f})", f"{d:.2f}"  # mean over the window
        cpu = "-"
        segments = os.path.join(out, "segments.json")
        if os.path.exists(segments):
            with open(segments) as f:
                cpu = f"{sum(s['cpu'] for s in json.load(f)):.0f}"
        print(f"| {name} | {args.grid}^3 | {outcome} | {first} | {t_end:.3f} | {rates} | "
              f"{torques} | {phase} | {drift} | {cpu} |")


def plot(args, table, path):
    """Motor phase, motor rates (means over 50 ms) and distal separation of the pairs."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(3, 1, figsize=(7, 9), sharex=True)
    for name in table:
        rods, pairs = motor_rows(os.path.join(args.out, str(args.grid), name))
        if not pairs:
            continue
        t = [1e3 * float(r["time"]) for r in pairs]
        ax[0].plot(t, [float(r["motor_phase"]) / (2 * math.pi) for r in pairs], label=name)
        ax[2].plot(t, [float(r["distal_separation"]) for r in pairs], label=name)
        for k, style in ((0, "-"), (1, "--")):
            mine = [r for r in rods if r["rod"] == str(k)]
            tk = [float(r["time"]) for r in mine]
            angle = [float(r["motor_angle"]) for r in mine]
            step = 50  # outputs: 50 ms at the default output interval (several turns)
            ax[1].plot([1e3 * tk[i] for i in range(step, len(mine), step)],
                       [(angle[i] - angle[i - step]) / (tk[i] - tk[i - step]) / (2 * math.pi)
                        for i in range(step, len(mine), step)], style,
                       color=ax[0].lines[-1].get_color(), label=name if k == 0 else None)
    ax[0].set_ylabel("motor phase (turns)")
    ax[1].set_ylabel("motor rate, 50 ms means (Hz)\n(rod 0 solid, rod 1 dashed)")
    ax[2].set_ylabel("distal separation (um)")
    ax[2].set_xlabel("time (ms)")
    ax[0].legend(fontsize=7, ncol=2)
    ax[0].set_title(f"LL CCW-CCW pairs with load-dependent motors, {args.grid}^3 grid")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    print(f"wrote {path}")


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--flagella", default="build/app/flagella")
    parser.add_argument("--grid", type=int, default=64)
    parser.add_argument("--time", type=float, default=0.5, help="simulated time of a pair (s)")
    parser.add_argument("--differences", type=float, nargs="*", default=[2, 5, 10, 20, 40],
                        help="motor differences (per cent)")
    parser.add_argument("--cases")
    parser.add_argument("--out", default="out/motors")
    parser.add_argument("--jobs", type=int, default=1)
    parser.add_argument("--archive", metavar="DIR")
    parser.add_argument("--report", action="store_true", help="run nothing: print the tables")
    parser.add_argument("--plot", metavar="PNG", help="with --report: also plot the pairs")
    parser.add_argument("--dry-run", action="store_true")
    reproduce.add_bundling_arguments(parser)
    args = parser.parse_args()
    # What reproduce.run reads, as reproduce's defaults have them.
    args.scheme, args.dt, args.adapt = "rosw -ts_rosw_type 2m", 2e-5, 1e-4
    args.pair_stepping = "options/pair_stepping.opts"
    args.output_interval, args.max_strain = 1e-3, 0.2
    args.repulsion_distance, args.repulsion_stiffness = None, 20.0
    args.single_window, args.evaluate_only = 0.02, False
    table = cases(args)
    if args.report:
        report(args, table)
        if args.plot:
            plot(args, table, args.plot)
        return
    os.makedirs(args.out, exist_ok=True)
    with concurrent.futures.ThreadPoolExecutor(args.jobs) as pool:
        futures = [pool.submit(reproduce.run, name, case, args) for name, case in table.items()]
        for f in futures:
            f.result()
    if args.archive:
        for name in table:
            reproduce.archive(os.path.join(args.out, str(args.grid), name),
                              os.path.join(args.archive, str(args.grid), name))
    if not args.dry_run:
        report(args, table)


if __name__ == "__main__":
    main()
