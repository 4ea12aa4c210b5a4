#!/usr/bin/python3
"""Finds the largest stable time step of a scene by bisection on -ts_dt.

A trial runs flagella for a fixed simulated time; it is unstable when the run stops itself
(exit status 2: a non-finite state or a strain above -max_strain). The search brackets the
limit between a stable and an unstable dt and halves the bracket in log space.

    /usr/bin/python3 postprocess/stability_limit.py [--flagella build/app/flagella]
        [--time 1e-2] [--lo 1e-7] [--hi 1e-4] [--rtol 0.05] -- FLAGELLA OPTIONS...

e.g. `... -- -options_file options/quick_single_ccw.opts -ts_type rk -ts_rk_type 4`.
Prints every trial and the bracket [stable, unstable] it ends with, and how the run at the
smallest unstable dt stopped. A bracket that misses the limit is moved by factors of 4.
"""
import argparse
import math
import sys
import tempfile

import flagella_run


def trial(flagella, options, dt, t_end):
    """(stable, wall time, the run's own reason for stopping or None)."""
    with tempfile.TemporaryDirectory() as out:
        run = flagella_run.run([flagella, *options, "-ts_dt", repr(dt), "-ts_max_time", repr(t_end),
                                "-output_interval", repr(t_end), "-output_dir", out], out)
    return run.status == "finished", run.wall, run.reason or None


def report(dt, stable, wall, reason):
    print(f"dt {dt:.4e}  {'stable' if stable else 'unstable'}  ({wall:.1f} s wall)"
          + ("" if stable else f"  {reason}"), flush=True)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--flagella", default="build/app/flagella")
    parser.add_argument("--time", type=float, default=1e-2, help="simulated time of a trial (s)")
    parser.add_argument("--lo", type=float, default=1e-7, help="a dt believed stable (s)")
    parser.add_argument("--hi", type=float, default=1e-4, help="a dt believed unstable (s)")
    parser.add_argument("--rtol", type=float, default=0.05, help="relative width of the final bracket")
    parser.add_argument("options", nargs=argparse.REMAINDER)
    args = parser.parse_args()
    options = [o for o in args.options if o != "--"]
    lo, hi = args.lo, args.hi
    stable, wall, reason = trial(args.flagella, options, lo, args.time)
    report(lo, stable, wall, reason)
    for _ in range(6):  # move the bracket down until --lo is stable
        if stable:
            break
        hi, lo = lo, lo / 4
        stable, wall, reason = trial(args.flagella, options, lo, args.time)
        report(lo, stable, wall, reason)
    if not stable:
        sys.exit(f"stability_limit: no stable dt down to {lo:g} s")
    beyond = None
    while beyond is None:
        stable, wall, reason = trial(args.flagella, options, hi, args.time)
        report(hi, stable, wall, reason)
        if not stable:
            beyond = reason
        elif hi / args.lo > 4 ** 6:
            sys.exit(f"stability_limit: still stable at {hi:g} s")
        else:
            lo, hi = hi, hi * 4
    while hi / lo > 1 + args.rtol:
        dt = math.sqrt(lo * hi)
        stable, wall, reason = trial(args.flagella, options, dt, args.time)
        report(dt, stable, wall, reason)
        lo, hi = (dt, hi) if stable else (lo, dt)
        beyond = beyond if stable else reason
    print(f"largest stable dt in [{lo:.4e}, {hi:.4e}) s over {args.time:g} s of simulated time")
    print(f"beyond it: {beyond}")


if __name__ == "__main__":
    main()
