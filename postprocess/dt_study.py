#!/usr/bin/python3
"""Accuracy against cost of time-stepping schemes: one scene, several (scheme, dt) cases.

Every case runs flagella to --time; its rods.csv gives the motor torque, helix radius, pitch
and wave speed of rod 0 averaged over the last --window seconds (one motor turn by default).
Errors are relative to the first case (the reference: give it a small explicit dt). A case
that stops itself as unstable is reported as such.

    /usr/bin/python3 postprocess/dt_study.py [--flagella build/app/flagella] [--time 0.03]
        [--window 0.01] [--csv out.csv] [--reference earlier.csv] --case 'euler@1e-6'
        --case 'rosw -ts_rosw_type theta1@1e-4' ... -- FLAGELLA OPTIONS...

A case is "TS OPTIONS@DT": the words before @ are passed as options, with -ts_type prepended
to the first word ('euler@2e-6' is -ts_type euler -ts_dt 2e-6), and the step is fixed
(-ts_adapt_type none) unless the case gives -ts_adapt_type. Prints a Markdown table.
"""
import argparse
import csv
import tempfile

import flagella_run

QUANTITIES = ("motor_torque", "helix_radius", "helix_pitch", "wave_speed")


def run_case(flagella, options, case, t_end, window):
    words, dt = case.rsplit("@", 1)
    words = words.split()
    ts = ["-ts_type", words[0], *words[1:], "-ts_dt", dt]
    if "-ts_adapt_type" not in words:
        ts += ["-ts_adapt_type", "none"]  # implicit types default to adaptive steps
    with tempfile.TemporaryDirectory() as out:
        run = flagella_run.run([flagella, *options, *ts, "-ts_max_time", repr(t_end),
                                "-output_interval", repr(window / 10), "-output_dir", out], out)
        with open(f"{out}/rods.csv") as f:
            rows = [r for r in csv.DictReader(f) if r["rod"] == "0"]
    steps = int(rows[-1]["step"])  # the TS step number of the last output
    if run.status == "stopped":
        return {"case": case, "stable": False, "wall": run.wall, "cpu": run.cpu, "steps": steps,
                "t_stop": run.time}
    last = [r for r in rows if float(r["time"]) >= t_end - window - 1e-12]
    means = {q: sum(float(r[q]) for r in last) / len(last) for q in QUANTITIES}
    max_strain = max(max(float(r["max_stretch"]), float(r["max_shear"])) for r in last)
    return {"case": case, "stable": True, "wall": run.wall, "cpu": run.cpu, "steps": steps, **means,
            "max_strain": max_strain}


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--flagella", default="build/app/flagella")
    parser.add_argument("--time", type=float, default=0.03, help="simulated time (s)")
    parser.add_argument("--window", type=float, default=0.01,
                        help="averaging window at the end of the run (s)")
    parser.add_argument("--case", action="append", required=True,
                        help="'TS OPTIONS@DT'; the first case is the reference")
    parser.add_argument("--csv", help="also write the results to this CSV file")
    parser.add_argument("--reference", metavar="CSV",
                        help="take the reference from the first row of an earlier --csv file "
                             "instead of running the first case")
    parser.add_argument("options", nargs=argparse.REMAINDER)
    args = parser.parse_args()
    options = [o for o in args.options if o != "--"]
    results = []
    print("| scheme @ dt (s) | steps | wall (s) | CPU (s) | torque (g um^2/s^2) | err "
          "| radius (um) | err | pitch (um) | err | wave (um/s) | err | max strain |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    if args.reference:
        with open(args.reference) as f:
            ref = next(csv.DictReader(f))
        ref = {k: (v == "True" if k == "stable" else v if k == "case" else float(v))
               for k, v in ref.items() if v != ""}
        results.append(ref)
        print(f"| {ref['case']} (from {args.reference}) | {int(ref['steps'])} | {ref['wall']:.1f} | "
              f"{ref.get('cpu', float('nan')):.1f} | "
              + " | ".join(f"{ref[q]:.5g} | 0.00 %" for q in QUANTITIES)
              + f" | {ref['max_strain']:.2g} |", flush=True)
    for case in args.case:
        r = run_case(args.flagella, options, case, args.time, args.window)
        results.append(r)
        if not r["stable"]:
            print(f"| {case} | {r['steps']} | {r['wall']:.1f} | {r['cpu']:.1f} | "
                  f"stopped at t = {r['t_stop']:.3g} s "
                  f"| | | | | | | | |", flush=True)
            continue
        ref = results[0]
        cells = []
        for q in QUANTITIES:
            err = abs(r[q] - ref[q]) / abs(ref[q]) if ref["stable"] else float("nan")
            r[q + "_error"] = err
            cells.append(f"{r[q]:.5g} | {100 * err:.2f} %")
        print(f"| {case} | {r['steps']} | {r['wall']:.1f} | {r['cpu']:.1f} | {' | '.join(cells)} "
              f"| {r['max_strain']:.2g} |", flush=True)
    if args.csv:
        keys = sorted({k for r in results for k in r})
        with open(args.csv, "w", newline="") as f:
            writer = csv.DictWriter(f, fieldnames=keys)
            writer.writeheader()
            writer.writerows(results)


if __name__ == "__main__":
    main()
