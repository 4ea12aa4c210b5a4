#!/usr/bin/python3
"""Runs the paper's experiments at one resolution and decides every outcome with one criterion.

Cases (scenes of options/): single left-handed flagellum CCW and CW; the seven pairs of
Sec. III B; LL CCW at 100 Hz against 100 + df Hz for df in --lifetime-df (Fig. 4 and the
lifetime law). Each run uses the split Rosenbrock scheme with adaptive steps unless --scheme
and --adapt say otherwise; the pairs then take the stepping of options/pair_stepping.opts
(--pair-stepping), and
the repulsion range max(D_paper, ds) (--repulsion-distance): at the paper's 128^3 that is the
paper's D = 0.04 um; on coarser grids a shorter range lets the rods pass between each other's
nodes (ds = h/2 > D).
The repulsion stiffness is a penalty (--repulsion-stiffness, default 20 g/s^2 against the
paper's 200, the value of the archived runs): the rods in contact stay at >= 0.97 D with it
(>= 0.998 D with 200; 32^3, LL CW-CW at 0.35 s). options/pair_stepping.opts, which comes
after it, makes the contact a constraint (pressed pairs at D) with its own c_r = 0.5. For the
paper's spring, give --pair-stepping a file that includes it and then sets
`-ib_contact_treatment spring -ib_repulsion_stiffness C` (postprocess/SPEED_ACCURACY.md
section 5).

Bundling criterion (pairs), evaluated at every output of pairs.csv:
    bundled(t)  <=>  distal separation < --bundle-separation (default 1.0 um, 0.64 of the
                     motors' spacing)  and  |linking number| > --bundle-linking (default 0.5)
A jump of the linking number by more than 0.5 between two outputs counts as the rods passing
through each other (a crossing), reported with the outcome. The outcome is "bundle" if
bundled(t) holds at >= 90 % of the outputs of the last --final-window seconds, "bundle
forming" if not but it has held for at least --min-lifetime seconds in a row up to the last
output (a bundle that formed late in the run, or in a run stopped early), "transient bundle"
if it held that long earlier but not at the end, and "no bundle" otherwise. The lifetime of a
transient bundle is the length of its longest bundled stretch.

    /usr/bin/python3 postprocess/reproduce.py --grid 32 --out out/reproduce [--jobs 2]
        [--archive DIR] [--cases pair_ll_ccw_ccw,single_ccw] [--dt 2e-5] [--time 0.5] [--dry-run]

Writes out/<grid>/<case>/ (the runs' output), out/summary_<grid>.csv and prints a Markdown
table (CPU time of each run: with --jobs > 1 the runs share the cores, so wall time says
little). A case whose run already finished (summary.json present) is not rerun; one that was
interrupted continues from its latest checkpoint (-checkpoint_interval 0.05).
"""
import argparse
import concurrent.futures
import csv
import glob
import json
import os
import shutil
import sys

import flagella_run

PAIRS = {  # case: (scene, paper's outcome)
    "pair_ll_ccw_ccw": ("pair_ll_ccw_ccw.opts", "bundle"),
    "pair_ll_ccw_cw": ("pair_ll_ccw_cw.opts", "no bundle"),
    "pair_ll_cw_cw": ("pair_ll_cw_cw.opts", "no bundle"),
    "pair_rr_cw_cw": ("pair_rr_cw_cw.opts", "bundle"),
    "pair_lr_ccw_ccw": ("pair_lr_ccw_ccw.opts", "no bundle"),
    "pair_lr_ccw_cw": ("pair_lr_ccw_cw.opts", "no bundle"),
    "pair_lr_cw_cw": ("pair_lr_cw_cw.opts", "no bundle"),
}
SINGLES = {
    "single_ccw": ("single_ccw.opts", "wave away from the motor"),
    "single_cw": ("single_cw.opts", "wave toward the motor"),
}


def cases(args):
    table = {}
    for name, (scene, paper) in SINGLES.items():
        table[name] = {"scene": scene, "paper": paper, "extra": [], "time": args.single_time}
    for name, (scene, paper) in PAIRS.items():
        table[name] = {"scene": scene, "paper": paper, "extra": [], "time": args.time}
    for df in args.lifetime_df:
        name = f"pair_ll_ccw_100_{100 + df:g}"
        table[name] = {"scene": "pair_ll_ccw_100_102.opts", "extra":
                       ["-rod1_motor_frequency", f"{100 + df:g}"],
                       "paper": "transient bundle", "time": args.lifetime_time, "df": df}
    return select_cases(table, args.cases, "reproduce")


def select_cases(table, cases, program):
    """The cases of table named in the comma-separated `cases` (all if empty), in that order;
    an unknown name ends the program with a message naming it and the known ones."""
    if not cases:
        return table
    wanted = cases.split(",")
    unknown = [c for c in wanted if c not in table]
    if unknown:
        sys.exit(f"{program}: unknown case(s) {', '.join(unknown)}; known: {', '.join(table)}")
    return {c: table[c] for c in wanted}


def read_csv(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def add_bundling_arguments(parser):
    """The thresholds of the bundling criterion (see bundling), as options of parser."""
    parser.add_argument("--bundle-separation", type=float, default=1.0,
                        help="bundled: distal separation below this (um)")
    parser.add_argument("--bundle-linking", type=float, default=0.5,
                        help="bundled: |linking number| above this")
    parser.add_argument("--final-window", type=float, default=0.1,
                        help="a bundle: bundled at >= 90 %% of the outputs of this time up to "
                             "the end (s)")
    parser.add_argument("--min-lifetime", type=float, default=0.02,
                        help="a bundle forming or transient: bundled this long in a row (s)")


def bundling(pairs, args):
    """The outcome of a pair by the criterion of the module's docstring, from its pairs.csv rows
    (dicts of strings, in time order), with what it measured; args: add_bundling_arguments'."""
    t = [float(r["time"]) for r in pairs]
    on = [float(r["distal_separation"]) < args.bundle_separation
          and abs(float(r["linking_number"])) > args.bundle_linking for r in pairs]
    longest, start, first = 0.0, None, None
    for ti, b in zip(t, on):
        if b and start is None:
            start = ti
            first = ti if first is None else first
        if not b and start is not None:
            longest = max(longest, ti - start)
            start = None
    if start is not None:  # bundled up to the last output, since `start`
        longest = max(longest, t[-1] - start)
    last = [b for ti, b in zip(t, on) if ti >= t[-1] - args.final_window]
    if last and sum(last) >= 0.9 * len(last):
        outcome = "bundle"
    elif start is not None and t[-1] - start >= args.min_lifetime:
        outcome = "bundle forming"
    elif longest >= args.min_lifetime:
        outcome = "transient bundle"
    else:
        outcome = "no bundle"
    final = [r for r in pairs if float(r["time"]) >= t[-1] - args.final_window]
    # A rod passing through the other changes the linking number by about 1 between outputs.
    link = [float(r["linking_number"]) for r in pairs]
    crossings = [ti for ti, a, b in zip(t[1:], link, link[1:]) if abs(b - a) > 0.5]
    return {"outcome": outcome, "first_bundled": first, "longest_bundled": longest,
            "crossings": len(crossings), "first_crossing": crossings[0] if crossings else None,
            "final_separation": sum(float(r["distal_separation"]) for r in final) / len(final),
            "final_linking": sum(float(r["linking_number"]) for r in final) / len(final),
            "final_fraction_bundled": sum(last) / max(len(last), 1)}


def single(rods, args):
    t_end = float(rods[-1]["time"])
    last = [r for r in rods if float(r["time"]) >= t_end - args.single_window]
    mean = lambda q: sum(float(r[q]) for r in last) / len(last)
    wave = mean("wave_speed")
    return {"outcome": "wave away from the motor" if wave > 0 else "wave toward the motor",
            "wave_speed": wave, "helix_radius": mean("helix_radius"),
            "helix_pitch": mean("helix_pitch"), "motor_torque": mean("motor_torque")}


def latest_checkpoint(out):
    """The checkpoint_<step>.h5 of `out` with the largest step, or None."""
    checkpoints = glob.glob(os.path.join(out, "checkpoint_*.h5"))
    return max(checkpoints, default=None,
               key=lambda c: int(os.path.basename(c)[len("checkpoint_"):-len(".h5")]))


def run(name, case, args):
    out = os.path.join(args.out, str(args.grid), name)
    summary = os.path.join(out, "summary.json")
    if os.path.exists(summary):
        with open(summary) as f:
            result = json.load(f)
        if name.startswith("pair"):  # the criterion as it is now, on the finished run
            result.update(bundling(read_csv(os.path.join(out, "pairs.csv")), args))
        return result
    h = 10.0 / args.grid
    command = [args.flagella, "-options_file", f"options/{case['scene']}", *case["extra"],
               "-grid_n", str(args.grid), "-ts_type", *args.scheme.split(),
               *(["-ts_adapt_type", "basic", "-ts_rtol", repr(args.adapt), "-ts_atol",
                  repr(args.adapt)] if args.adapt else ["-ts_adapt_type", "none"]),
               "-ts_dt", repr(args.dt),
               "-ts_max_time", repr(case["time"]), "-output_interval", repr(args.output_interval),
               "-max_strain", repr(args.max_strain), "-checkpoint_interval", "0.05",
               "-output_dir", out,
               # one plan per grid for every segment: a continuation repeats the run bit for bit
               "-fft_wisdom", os.path.join(args.out, f"fftw_wisdom_{args.grid}")]
    if name.startswith("pair"):
        command += ["-ib_repulsion_distance", repr(args.repulsion_distance or max(0.04, h / 2)),
                    "-ib_repulsion_stiffness", repr(args.repulsion_stiffness)]
        if args.pair_stepping:  # after --scheme, --adapt and --dt, which it overrides
            command += ["-options_file", args.pair_stepping]
    if args.dry_run:
        print(" ".join(command))
        return None
    # An interrupted run continues from its latest checkpoint; the times of earlier segments
    # (those that ended) are added, the work lost since an interruption's checkpoint is not.
    checkpoint = latest_checkpoint(out)
    segments_file = os.path.join(out, "segments.json")
    segments = []
    if checkpoint and os.path.exists(segments_file):
        with open(segments_file) as f:
            segments = json.load(f)
    if args.evaluate_only:  # whatever the run has written so far, and the segments that ended
        if not os.path.exists(os.path.join(out, "rods.csv")):
            return None
        return evaluate(name, case, args, out, command, *segment_times(segments), stopped=None)
    restart = ["-restart", checkpoint] if checkpoint else []
    with open(os.path.join(args.out, f"{args.grid}_{name}.log"), "a" if restart else "w") as log:
        child = flagella_run.run(command + restart, out, log, check=False)
    segments.append({"restart": restart[-1] if restart else None, "wall": child.wall,
                     "cpu": child.cpu})  # the run's own CPU time
    with open(segments_file, "w") as f:
        json.dump(segments, f, indent=1)
    if not child.ended:
        sys.exit(f"reproduce: {name}: {flagella_run.failure(child)}; "
                 f"see {args.out}/{args.grid}_{name}.log")
    result = evaluate(name, case, args, out, command, *segment_times(segments),
                      child.status == "stopped")
    with open(summary, "w") as f:
        json.dump(result, f, indent=1)
    return result


def segment_times(segments):
    """The summed wall and CPU time of the segments of a run that ended, or None, None."""
    if not segments:
        return None, None
    return sum(s["wall"] for s in segments), sum(s["cpu"] for s in segments)


def evaluate(name, case, args, out, command, wall, cpu, stopped):
    rods = read_csv(os.path.join(out, "rods.csv"))
    steps = int(rods[-1]["step"])
    result = {"case": name, "paper": case["paper"], "grid": args.grid, "dt": args.dt,
              "steps": steps, "mean_dt": float(rods[-1]["time"]) / max(steps, 1),
              "scheme": args.scheme, "pair_stepping": args.pair_stepping, "wall": wall, "cpu": cpu, "t_end": float(rods[-1]["time"]),
              "stopped": stopped, "command": " ".join(command), "df": case.get("df"),
              "finished": stopped is not None}
    result.update(bundling(read_csv(os.path.join(out, "pairs.csv")), args)
                  if name.startswith("pair") else single(rods, args))
    result["max_strain"] = max(max(float(r["max_stretch"]), float(r["max_shear"])) for r in rods)
    return result


def archive(out, to):
    """Copies what evaluates or continues a run: CSV, JSON, options and the latest checkpoint."""
    if not os.path.isdir(out):
        return
    os.makedirs(to, exist_ok=True)
    checkpoint = latest_checkpoint(out)
    for old in glob.glob(os.path.join(to, "checkpoint_*.h5")):
        os.remove(old)
    for name in ["rods.csv", "pairs.csv", "summary.json", "segments.json", "options.txt",
                 *([os.path.basename(checkpoint)] if checkpoint else [])]:
        if os.path.exists(os.path.join(out, name)):
            shutil.copy2(os.path.join(out, name), to)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--flagella", default="build/app/flagella")
    parser.add_argument("--grid", type=int, default=32)
    parser.add_argument("--scheme", default="rosw -ts_rosw_type 2m")
    parser.add_argument("--dt", type=float, default=2e-5, help="the (first) step (s)")
    parser.add_argument("--adapt", type=float, default=1e-4, metavar="TOL",
                        help="adaptive steps with -ts_rtol = -ts_atol = TOL; 0 for a fixed step "
                             "(contacts between rods are stiffer than the split captures: a fixed "
                             "step that suits one rod fails when a bundle forms)")
    parser.add_argument("--pair-stepping", default="options/pair_stepping.opts", metavar="FILE",
                        help="time stepping of the pairs, appended after the scheme options "
                             "(rods in contact); '' for --scheme, --adapt and --dt")
    parser.add_argument("--time", type=float, default=0.5, help="simulated time of a pair (s)")
    parser.add_argument("--single-time", type=float, default=0.1)
    parser.add_argument("--lifetime-time", type=float, default=1.0)
    parser.add_argument("--lifetime-df", type=float, nargs="*",
                        default=[2, 8, 16, 32, 64, 80, 96, 112, 128])
    parser.add_argument("--output-interval", type=float, default=1e-3)
    parser.add_argument("--max-strain", type=float, default=0.05)
    parser.add_argument("--repulsion-distance", type=float, default=None)
    parser.add_argument("--repulsion-stiffness", type=float, default=20.0,
                        help="c_r (g/s^2), a penalty (the paper's: 200)")
    add_bundling_arguments(parser)
    parser.add_argument("--single-window", type=float, default=0.02)
    parser.add_argument("--cases", help="comma-separated subset of the cases")
    parser.add_argument("--out", default="out/reproduce")
    parser.add_argument("--jobs", type=int, default=1, help="runs at a time (one rank each)")
    parser.add_argument("--archive", metavar="DIR",
                        help="copy each run's diagnostics, summaries and latest checkpoint to "
                             "DIR/<grid>/<case>/ (enough to evaluate it or to continue it)")
    parser.add_argument("--dry-run", action="store_true", help="print the commands only")
    parser.add_argument("--evaluate-only", action="store_true",
                        help="run nothing: evaluate what the runs in OUT have written so far "
                             "(finished or not)")
    args = parser.parse_args()
    os.makedirs(args.out, exist_ok=True)
    table = cases(args)
    with concurrent.futures.ThreadPoolExecutor(args.jobs) as pool:
        futures = {name: pool.submit(run, name, case, args) for name, case in table.items()}
        results = [futures[name].result() for name in table]
    if args.dry_run:
        return
    results = [r for r in results if r]
    print(f"| case | paper | ours | grid | steps (mean dt, s) | simulated (s) | CPU (s) | criterion values |")
    print("|---|---|---|---|---|---|---|---|")
    for r in results:
        if r["case"].startswith("pair"):
            values = (f"final separation {r['final_separation']:.2f} um, linking "
                      f"{r['final_linking']:.2f}, bundled {100 * r['final_fraction_bundled']:.0f} % "
                      f"of the last {args.final_window:g} s, longest bundled "
                      f"{r['longest_bundled']:.3f} s, crossings {r['crossings']}"
                      + (f" (first at {r['first_crossing']:.3f} s)" if r["crossings"] else ""))
        else:
            values = (f"wave {r['wave_speed']:.0f} um/s, radius {r['helix_radius']:.3f} um, "
                      f"pitch {r['helix_pitch']:.2f} um, torque {r['motor_torque']:.2e}")
        stopped = f" (stopped: strain above {args.max_strain:g})" if r["stopped"] else ""
        if not r.get("finished", True):
            stopped = f" (unfinished: to t = {r['t_end']:.3f} s of {table[r['case']]['time']:g})"
        print(f"| {r['case']} | {r['paper']} | {r['outcome']}{stopped} | {r['grid']}^3 | "
              f"{r['steps']} ({r['mean_dt']:.2g}) | {r['t_end']:.3f} | "
              f"{'-' if r.get('cpu') is None else format(r['cpu'], '.0f')} "
              f"| {values} |")
    if args.archive:
        for name in table:
            archive(os.path.join(args.out, str(args.grid), name),
                    os.path.join(args.archive, str(args.grid), name))
    keys = sorted({k for r in results for k in r})
    name = f"summary_{args.grid}{'_partial' if args.evaluate_only else ''}.csv"
    with open(os.path.join(args.out, name), "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=keys)
        writer.writeheader()
        writer.writerows(results)


if __name__ == "__main__":
    main()
