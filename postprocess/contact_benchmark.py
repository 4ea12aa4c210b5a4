#!/usr/bin/python3
"""Time steps of rods in contact: each stepping variant from an archived bundle, against a reference.

Every variant (rosw 2m with the contacts implicit; "recommended" is options/pair_stepping.opts,
"spring" the same with eq. 28's spring and the near field of the repulsion only, as it was
before the constraint, and most variants change "spring") continues an archived bundle (--run: the 64^3 LL
CCW-CCW one at t = 0.5 s by default, or the 96^3 one at t = 0.3 s) for --window seconds
with its own time stepping, one run at a time, and is compared with the reference run over the
same window. For each variant it prints a Markdown row: mean dt, ms per step, simulated seconds
per wall hour, and the relative errors of the window means of the distal separation, the
linking number and the two motor torques, and of the window's maximum strain.

    /usr/bin/python3 postprocess/contact_benchmark.py [--window 0.05] [--out out/contact]
        [--run postprocess/runs/64/pair_ll_ccw_ccw] [--variants a,b] [--repulsion-stiffness 20]

Definitions: a window mean is the mean over the outputs (every 1 ms) from 10 ms after the start
to the end, and the error is |mean - mean of the reference| / |mean of the reference|; the
reference's own variation is its standard deviation over those outputs over its mean. The
strain is the largest shear or stretch strain of either rod at any output of the window. Wall
times include set-up (about 1 s with the shared FFTW wisdom file); time on a quiet machine.
"""
import argparse
import csv
import glob
import h5py
import json
import os
import statistics

import flagella_run

# options/pair_stepping.opts with the paper's spring at the run's c_r (--repulsion-stiffness,
# "{c_r}"), the near field of the repulsion alone and no contact tolerances: the recommendation
# before the constraint.
SPRING = ["-options_file", "options/pair_stepping.opts", "-ib_contact_treatment", "spring",
          "-ib_repulsion_stiffness", "{c_r}", "-ib_contact_mobility", "near_field",
          "-ib_contact_near_field_torques", "false", "-ib_contact_rtol", "0",
          "-ib_contact_atol", "0", "-ib_local_mobility_scale", "2"]
# The recommendation of SPEED_ACCURACY.md section 5, "A looser tolerance for steps in contact"
# (pair_stepping.opts then, with -ib_contact_rtol/atol given by CONTACT_TOL).
PREVIOUS = ["-options_file", "options/pair_stepping.opts", "-ib_contact_near_field_torques",
            "false", "-ib_repulsion_stiffness", "1", "-ib_local_mobility_scale", "2"]
# The recommendation of section 5, "The torques' near field with a softer penalty"
# (pair_stepping.opts then, with CONTACT_TOL("1.5e-4")).
LAST = ["-options_file", "options/pair_stepping.opts", "-ib_local_mobility_scale", "2"]


def CONTACT_TOL(tol):
    return ["-ib_contact_rtol", tol, "-ib_contact_atol", tol]


# name: (options after the archived run's own, a description for the table)
VARIANTS = {
    "reference": (["-ts_adapt_type", "none", "-ts_dt", "2.5e-6"], "reference: fixed 2.5e-6 s"),
    "before": (["-ib_contact_mobility", "slip", "-ib_repulsion_jacobian_steps", "0"],
               "before: adaptive 1e-4, slip of the pairs in contact only implicit"),
    "before_fixed_1e-5": (["-ib_contact_mobility", "slip", "-ib_repulsion_jacobian_steps", "0",
                           "-ts_adapt_type", "none", "-ts_dt", "1e-5"], "before: fixed 1e-5 s"),
    "fixed_5e-6": (["-ts_adapt_type", "none", "-ts_dt", "5e-6"], "fixed 5e-6 s"),
    "adapt_1e-4": ([], "adaptive 1e-4, the basic controller"),
    "fixed_2e-5": (["-ts_adapt_type", "none", "-ts_dt", "2e-5"], "fixed 2e-5 s"),
    "recommended": (["-options_file", "options/pair_stepping.opts"], "options/pair_stepping.opts"),
    "previous": (PREVIOUS + CONTACT_TOL("2e-4"),
                 "the previous pair_stepping.opts: c_r = 1, 2e-4 in contact"),
    "contact_1e-4": (PREVIOUS + CONTACT_TOL("1e-4"), "the previous, 1e-4 in contact too"),
    "contact_1.5e-4": (PREVIOUS + CONTACT_TOL("1.5e-4"), "the previous, 1.5e-4 in contact"),
    "torques": (PREVIOUS + CONTACT_TOL("2e-4") + ["-ib_contact_near_field_torques", "true"],
                "the previous with the torques' near field implicit"),
    "torques_1e-4": (PREVIOUS + CONTACT_TOL("1e-4") + ["-ib_contact_near_field_torques", "true"],
                     "the previous with the torques' near field implicit, 1e-4 in contact"),
    "last": (LAST + CONTACT_TOL("1.5e-4"), "the last pair_stepping.opts: 1.5e-4 in contact, "
             "local mobility x 2"),
    **{f"torques_cr0.5{'_' + tol if tol != '2e-4' else ''}": (
        LAST + CONTACT_TOL(tol),
        f"the torques' near field implicit, c_r = 0.5, {tol} in contact, local mobility x 2")
       for tol in ("2e-4", "1e-4", "1.75e-4")},
    **{f"torques_cr0.5_1.75e-4_scale{scale}": (
        ["-options_file", "options/pair_stepping.opts", "-ib_local_mobility_scale", scale] +
        CONTACT_TOL("1.75e-4"),
        f"the torques' near field implicit, c_r = 0.5, 1.75e-4 in contact, local mobility x {scale}")
       for scale in ("2.05", "2.1", "2.3", "2.5")},
    "spring": (SPRING, "spring: pair_stepping.opts with eq. 28's spring, near field of the "
               "repulsion only"),
    "dsp_2e-4": (SPRING + ["-ts_rtol", "2e-4", "-ts_atol", "2e-4"], "spring, tolerances 2e-4"),
    "dsp_4e-4": (SPRING + ["-ts_rtol", "4e-4", "-ts_atol", "4e-4"], "spring, tolerances 4e-4"),
    "fixed_3e-5": (["-ts_adapt_type", "none", "-ts_dt", "3e-5"], "fixed 3e-5 s"),
    "fixed_4e-5": (["-ts_adapt_type", "none", "-ts_dt", "4e-5"], "fixed 4e-5 s"),
}
# Other Rosenbrock-W types with the same adaptive steps (-ts_rosw_type).
for rosw in ("ra34pw2", "rodas3", "ra3pw"):
    VARIANTS[rosw] = (SPRING + ["-ts_rosw_type", rosw],
                      f"spring, -ts_rosw_type {rosw}")
for tol in ("2.5e-5", "5e-5", "2e-4"):
    VARIANTS[f"ra34pw2_{tol}"] = (
        VARIANTS["ra34pw2"][0] + ["-ts_rtol", tol, "-ts_atol", tol],
        f"spring, -ts_rosw_type ra34pw2, tolerances {tol}")
# Absolute tolerances only: positions to atol um wherever the rods are in the box.
for atol in ("2e-4", "4e-4"):
    VARIANTS[f"ra34pw2_atol_{atol}"] = (
        VARIANTS["ra34pw2"][0] + ["-ts_rtol", "0", "-ts_atol", atol],
        f"spring, -ts_rosw_type ra34pw2, -ts_rtol 0 -ts_atol {atol}")
# Linearly implicit Euler (one fluid solve a step, first order), fixed steps.
for dt in ("1e-5", "2e-5", "4e-5"):
    VARIANTS[f"theta1_{dt}"] = (["-ts_rosw_type", "theta1", "-ts_adapt_type", "none", "-ts_dt", dt],
                                f"-ts_rosw_type theta1, fixed {dt} s")
# The multirate step (-ts_type mri): a fixed step dt with the fluid solved twice, the rods and
# their contacts in `substeps` inner rosw 2m steps, the Jacobian once per fast solve
# (-ts_mri_jacobian_lag = substeps; SPEED_ACCURACY.md section 5).
for dt, substeps in (("5e-6", 1), ("1e-5", 2), ("4e-5", 8), ("4e-5", 4), ("5e-5", 10),
                     ("1e-4", 20), ("1e-4", 10), ("1e-4", 5), ("2e-4", 20), ("2e-4", 10)):
    VARIANTS[f"mri_{dt}_{substeps}"] = (
        ["-ts_type", "mri", "-ts_adapt_type", "none", "-ts_dt", dt, "-ts_mri_substeps",
         str(substeps), "-ts_mri_jacobian_lag", str(substeps), "-allow_unused_options"],
        f"mri {dt} s, {substeps} substeps, Jacobian once per fast solve")
# Eq. 28 as a constraint (-ib_contact_treatment constraint): its spring, at stiffness c_r, about
# the force each pair carried at the last step's end.
for cr in ("0.5", "1", "2", "5"):
    VARIANTS[f"constraint_{cr}"] = (
        SPRING + ["-ib_contact_treatment", "constraint",
                                      "-ib_repulsion_stiffness", cr],
        f"spring, -ib_contact_treatment constraint, c_r = {cr}")
for cr in ("0.5", "1", "2"):
    for tol in ("2e-4", "3e-4", "4e-4"):
        VARIANTS[f"constraint_{cr}_{tol}"] = (
            VARIANTS[f"constraint_{cr}"][0] + ["-ts_rtol", tol, "-ts_atol", tol],
            f"spring, -ib_contact_treatment constraint, c_r = {cr}, "
            f"tolerances {tol}")
    VARIANTS[f"constraint_{cr}_ra34pw2"] = (
        VARIANTS[f"constraint_{cr}"][0] + ["-ts_rosw_type", "ra34pw2"],
        f"spring, -ib_contact_treatment constraint, c_r = {cr}, ra34pw2")
# The constraint with a larger factor on the local mobility of the implicit part: in a bundle
# each node also moves with the other rod's loads on its partners, which the factor 2 leaves
# to the explicit part.
for cr in ("1", "2"):
    for tol in ("1e-4", "2e-4"):
        for scale in ("3", "4"):
            VARIANTS[f"constraint_{cr}_{tol}_scale{scale}"] = (
                VARIANTS[f"constraint_{cr}"][0] + ["-ts_rtol", tol, "-ts_atol", tol,
                                                   "-ib_local_mobility_scale", scale],
                f"spring, -ib_contact_treatment constraint, c_r = {cr}, "
                f"tolerances {tol}, -ib_local_mobility_scale {scale}")
# The near field of the rods' own loads at the other rod's nodes in the implicit part too.
NEAR_FIELD_ALL = ["-ib_contact_mobility", "near_field_all"]
VARIANTS["nfall"] = (SPRING + NEAR_FIELD_ALL,
                     "spring, -ib_contact_mobility near_field_all")
for tol in ("2e-4", "4e-4"):
    VARIANTS[f"nfall_{tol}"] = (VARIANTS["nfall"][0] + ["-ts_rtol", tol, "-ts_atol", tol],
                                f"spring, near_field_all, tolerances {tol}")
for name in ("constraint_1", "constraint_1_2e-4", "constraint_2", "constraint_2_2e-4"):
    VARIANTS[f"{name}_nfall"] = (VARIANTS[name][0] + NEAR_FIELD_ALL,
                                 VARIANTS[name][1] + ", near_field_all")
for scale in ("3", "4"):
    VARIANTS[f"recommended_scale{scale}"] = (
        SPRING + ["-ib_local_mobility_scale", scale],
        f"spring, -ib_local_mobility_scale {scale}")
for scale in ("1.5", "3"):
    VARIANTS[f"mri_1e-4_10_scale{scale}"] = (
        VARIANTS["mri_1e-4_10"][0] + ["-ib_local_mobility_scale", scale],
        f"mri 1e-4 s, 10 substeps, Jacobian once per fast solve, -ib_local_mobility_scale {scale}")


def read_csv(path, header):
    with open(path) as f:
        rows = list(csv.reader(f))
    if rows and rows[0][0] == "step":
        rows = rows[1:]
    return [dict(zip(header, map(float, row))) for row in rows]


def run(name, extra, args, t0, step0):
    out = os.path.join(args.out, name)
    summary = os.path.join(out, "summary.json")
    if os.path.exists(summary):
        with open(summary) as f:
            return json.load(f)
    checkpoint = glob.glob(os.path.join(args.run, "checkpoint_*.h5"))[0]
    command = [args.flagella, "-options_file", os.path.join(args.run, "options.txt"),
               "-restart", checkpoint, "-output_dir", out, "-checkpoint_interval", "0",
               "-ts_max_time", repr(t0 + args.window), "-output_interval", "1e-3",
               "-ib_repulsion_stiffness", repr(args.repulsion_stiffness),
               "-fft_wisdom", os.path.join(args.out, "fftw_wisdom"),
               *(x.replace("{c_r}", repr(args.repulsion_stiffness)) for x in extra)]
    os.makedirs(out, exist_ok=True)
    with open(os.path.join(out, "log.txt"), "w") as log:
        child = flagella_run.run(command, out, log)
    status, wall = child.exit_code, child.wall
    header_rods = open(os.path.join(args.run, "rods.csv")).readline().strip().split(",")
    header_pairs = open(os.path.join(args.run, "pairs.csv")).readline().strip().split(",")
    rods = read_csv(os.path.join(out, "rods.csv"), header_rods)
    pairs = read_csv(os.path.join(out, "pairs.csv"), header_pairs)
    # A variant that stops before its first output has no rows.
    steps = int(rods[-1]["step"]) - step0 if rods else 0
    reached = rods[-1]["time"] if rods else t0
    per_step = 1 / steps if steps else float("nan")
    result = {"variant": name, "status": status, "wall": wall, "steps": steps,
              "reached": reached, "mean_dt": (reached - t0) * per_step,
              "ms_per_step": 1e3 * wall * per_step, "sim_per_hour": (reached - t0) / wall * 3600}
    window = lambda row: row["time"] >= t0 + 0.01 - 1e-9
    result["separation"] = [p["distal_separation"] for p in pairs if window(p)]
    result["linking"] = [p["linking_number"] for p in pairs if window(p)]
    for r in (0, 1):
        result[f"torque{r}"] = [x["motor_torque"] for x in rods if window(x) and x["rod"] == r]
    result["strain"] = max((max(x["max_stretch"], x["max_shear"]) for x in rods if window(x)),
                           default=float("nan"))
    with open(summary, "w") as f:
        json.dump(result, f)
    return result


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--flagella", default="build/app/flagella")
    parser.add_argument("--run", default="postprocess/runs/64/pair_ll_ccw_ccw")
    parser.add_argument("--window", type=float, default=0.05, help="simulated time (s)")
    parser.add_argument("--repulsion-stiffness", type=float, default=20.0)
    parser.add_argument("--variants", help="comma-separated subset (the reference always runs)")
    parser.add_argument("--out", default="out/contact")
    args = parser.parse_args()
    os.makedirs(args.out, exist_ok=True)
    checkpoint = glob.glob(os.path.join(args.run, "checkpoint_*.h5"))[0]
    with h5py.File(checkpoint, "r") as f:
        step0, t0 = int(f["rods"].attrs["step"]), float(f["rods"].attrs["time"])
    names = ["reference"] + [n for n in (args.variants.split(",") if args.variants else VARIANTS)
                             if n != "reference"]
    results = {n: run(n, VARIANTS[n][0], args, t0, step0) for n in names}
    ref = results["reference"]
    quantities = ["separation", "linking", "torque0", "torque1"]
    mean = {q: statistics.mean(ref[q]) for q in quantities}
    print(f"c_r = {args.repulsion_stiffness:g} g/s^2, {args.window:g} s from t = {t0:g} s; "
          "reference's own variation (std/mean): "
          + ", ".join(f"{q} {statistics.pstdev(ref[q]) / abs(mean[q]):.1%}" for q in quantities))
    print("| variant | reached (s) | mean dt (s) | ms/step | simulated s per wall hour "
          "| separation | linking | torque 0 | torque 1 | max strain |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for n in names:
        r = results[n]
        errors = [abs(statistics.mean(r[q]) - mean[q]) / abs(mean[q]) if r[q] else float("nan")
                  for q in quantities]
        strain = (r["strain"] - ref["strain"]) / ref["strain"]
        stopped = "" if r["status"] == 0 else " (stopped)"
        print(f"| {VARIANTS[n][1]} | {r['reached']:.4f}{stopped} | {r['mean_dt']:.2e} "
              f"| {r['ms_per_step']:.1f} | {r['sim_per_hour']:.3f} | "
              + " | ".join(f"{e:.1%}" for e in errors) + f" | {r['strain']:.4f} ({strain:+.1%}) |")


if __name__ == "__main__":
    main()
