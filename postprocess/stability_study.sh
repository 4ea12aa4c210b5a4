#!/bin/bash
# The stability study of postprocess/SPEED_ACCURACY.md, section 3: the largest stable time step
# of the single-flagellum scene (options/single_ccw.opts, from the straight start) by bisection,
# as a function of the grid N, the rod spacing ds, the penalty moduli b, the slip drags
# alpha and beta, the kernel width, the fluid model and the TS type; and how a run beyond it
# stops. Run from the project root after building:
#
#     bash postprocess/stability_study.sh [OUT]        (OUT defaults to out/stability)
#
# Writes OUT/stability.md (one table row per case, as the rows finish) and OUT/<case>.log
# (every trial). CASES="grid32 b0.4" runs a subset (the names of the first column) and appends
# its rows to an existing table. The Krylov path to its tolerance (CG, rtol 1e-8) solves the
# same discrete equations as the FFT path, so only its one-cycle variant is a separate case.
set -euo pipefail
out=${1:-out/stability}
mkdir -p "$out"
table="$out/stability.md"
if [[ -z "${CASES:-}" || ! -e "$table" ]]; then # a subset appends to an earlier table
  echo "| case | options (on single_ccw.opts) | trial (s) | largest stable dt (s) | beyond it |" >"$table"
  echo "|---|---|---|---|---|" >>"$table"
fi
limit() { # name trial-time lo hi options...
  local name=$1 time=$2 lo=$3 hi=$4
  shift 4
  [[ -z "${CASES:-}" || " $CASES " == *" $name "* ]] || return 0
  /usr/bin/python3 postprocess/stability_limit.py --time "$time" --lo "$lo" --hi "$hi" -- \
    -options_file options/single_ccw.opts "$@" >"$out/$name.log"
  local bracket beyond
  bracket=$(sed -n 's/^largest stable dt in \(\[.*)\) s over .*/\1/p' "$out/$name.log")
  beyond=$(sed -n 's/^beyond it: //p' "$out/$name.log" | sed 's/; reduce -ts_dt.*//')
  echo "| $name | \`$*\` | $time | $bracket | $beyond |" | tee -a "$table"
}
euler=(-ts_type euler)
# Grid N, explicit Euler (ds = h/2 follows the grid).
limit grid16 5e-3 5e-6 2e-5 "${euler[@]}" -grid_n 16
limit grid24 5e-3 2e-6 1e-5 "${euler[@]}" -grid_n 24
limit grid32 5e-3 1e-6 4e-6 "${euler[@]}" -grid_n 32
limit grid48 2e-3 5e-7 2e-6 "${euler[@]}" -grid_n 48
limit grid64 2e-3 3e-7 1e-6 "${euler[@]}" -grid_n 64
# One parameter at a time at 32^3, explicit Euler.
limit ds_h4 5e-3 5e-7 4e-6 "${euler[@]}" -grid_n 32 -rod_ds 0.078125
limit ds_h 5e-3 1e-6 1e-5 "${euler[@]}" -grid_n 32 -rod_ds 0.3125
limit b0.4 5e-3 1e-6 8e-6 "${euler[@]}" -grid_n 32 -rod_b1 0.4 -rod_b2 0.4 -rod_b3 0.4
limit b1.6 5e-3 5e-7 4e-6 "${euler[@]}" -grid_n 32 -rod_b1 1.6 -rod_b2 1.6 -rod_b3 1.6
limit alpha1e-4 5e-3 5e-7 4e-6 "${euler[@]}" -grid_n 32 -ib_alpha 1e-4 -ib_beta 1e-4
limit alpha4e-4 5e-3 1e-6 8e-6 "${euler[@]}" -grid_n 32 -ib_alpha 4e-4 -ib_beta 4e-4
limit kernel2 5e-3 1e-6 1e-5 "${euler[@]}" -grid_n 32 -ib_kernel_width 2
limit navier_stokes 5e-3 1e-6 4e-6 "${euler[@]}" -grid_n 32 -fluid_model navier_stokes
limit krylov_cycles 5e-3 1e-6 4e-6 "${euler[@]}" -grid_n 32 -options_file options/krylov_cycles.opts
# TS types at 32^3 (fixed steps).
limit rk4 5e-3 1e-6 8e-6 -grid_n 32 -ts_type rk -ts_rk_type 4
limit ssp 5e-3 1e-6 8e-6 -grid_n 32 -ts_type ssp
limit rosw2m 5e-3 2e-5 2e-4 -grid_n 32 -ts_type rosw -ts_rosw_type 2m -ts_adapt_type none
limit theta1 5e-3 2e-5 2e-4 -grid_n 32 -ts_type rosw -ts_rosw_type theta1 -ts_adapt_type none
limit rosw2m_strain0.5 5e-3 2e-5 4e-4 -grid_n 32 -ts_type rosw -ts_rosw_type 2m \
  -ts_adapt_type none -max_strain 0.5
# The strain check relaxed to 1e3: how far an unstable run gets before a check stops it.
limit euler_strain1e3 5e-3 1e-6 8e-6 "${euler[@]}" -grid_n 32 -max_strain 1e3
