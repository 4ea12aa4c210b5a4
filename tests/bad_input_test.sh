#!/bin/bash
# Bad input: each case must exit non-zero, print a message naming the option or value, and
# leave no output directory behind. Usage: bad_input_test.sh FLAGELLA WORKDIR (run from the
# project root).
set -u
flagella=$1
work=$2
rm -rf "$work" && mkdir -p "$work"
base="-options_file options/quick_single_ccw.opts -ts_max_steps 1"
failures=0
cases=0

# Makes a checkpoint to restart from with mismatched options.
"$flagella" $base -ts_max_steps 4 -checkpoint_interval 4e-6 -output_dir "$work/good" >/dev/null 2>&1
checkpoint=$(ls "$work"/good/checkpoint_*.h5 2>/dev/null | head -1)
printf 'not an HDF5 file\n' > "$work/garbage.h5"
[ -n "$checkpoint" ] && head -c 6000 "$checkpoint" > "$work/truncated.h5"
mkdir -p "$work/directory.h5"

check() { # expected-fragment arguments...
  local fragment=$1
  shift
  cases=$((cases + 1))
  local out="$work/out_$cases"
  "$flagella" $base "$@" -output_dir "$out" >"$work/log_$cases" 2>&1
  local rc=$?
  if [ $rc -eq 0 ]; then
    echo "FAIL: exit 0 for: $*"
    failures=$((failures + 1))
  elif ! grep -qF -- "$fragment" "$work/log_$cases"; then
    echo "FAIL: no '$fragment' in the message for: $*"
    grep 'PETSC ERROR' "$work/log_$cases" | sed -n 2,3p
    failures=$((failures + 1))
  elif [ -e "$out" ]; then
    echo "FAIL: output left behind in $out for: $*"
    failures=$((failures + 1))
  else
    echo "ok: $* -> $fragment"
  fi
}

check "-ts_dt must be positive" -ts_dt -1
check "-ts_dt must be positive" -ts_dt 0
check "-grid_n: need at least 4 cells" -grid_n 2
check "the grid spacing must be the same" -grid_n 32,32,16
check "-domain_length: must be positive, got -5" -domain_length -5
check "-rod_a1 must be positive, got -1" -rod_a1 -1
check "-rod_b3 must be positive" -rod_b3 0
check "-fluid_mu: viscosity must be positive" -fluid_mu 0
check "-ib_local_mobility_scale must be positive, got 0" -ib_local_mobility_scale 0
check "-ib_repulsion_jacobian_reach must be at least 1 (a multiple of D), got 0.5" -ib_repulsion_jacobian_reach 0.5
check "-ib_repulsion_jacobian_steps must be non-negative, got -1" -ib_repulsion_jacobian_steps -1
check "-ib_kernel_width must be an integer in [1, 8], got 0" -ib_kernel_width 0
check "Input string 1.5 has no integer value" -ib_kernel_width 1.5
check "-ib_kernel_width must be an integer in [1, 8], got 9" -ib_kernel_width 9
check "-grid_n 8 is too small for -ib_kernel_width 3" -grid_n 8 -ib_kernel_width 3
check "rod 0 does not fit in the box" -rod0_motor_position 5,5,6
check "a rod needs at least 3 nodes" -rod_ds 10
check "Unknown option bogus for -fluid_model" -fluid_model bogus
check "Unable to open options file" -options_file options/no_such_scene.opts
check "-restart /no/such/file.h5: cannot read the file" -restart /no/such/file.h5
check "-restart $work/garbage.h5: checkpoint is truncated or not a flagella checkpoint" -restart "$work/garbage.h5"
check "-restart $work/truncated.h5: checkpoint is truncated or not a flagella checkpoint" -restart "$work/truncated.h5"
check "-restart $work/directory.h5: $work/directory.h5 is a directory" -restart "$work/directory.h5"
check "-checkpoint_keep must be non-negative (0 keeps all), got -1" -checkpoint_keep -1
check "cells in direction 0, -grid_n gives 64" -grid_n 64 -rod_ds 0.15625 -restart "$checkpoint"
check "rods with" -rods 2 -rod1_motor_position 6,5,2 -restart "$checkpoint"
check "options given but never used" -rod_lenght 2
check "-output_interval must be positive" -output_interval 0
check "-rods must be at least 1, got 0" -rods 0
check "-fft_threads: need at least 1 thread, got 0" -fft_threads 0
check "-fft_wisdom: $work/garbage.h5 is not an FFTW wisdom file" -fft_wisdom "$work/garbage.h5"

echo "$((cases - failures)) passed, $failures failed"
[ -n "$checkpoint" ] || { echo "FAIL: no checkpoint to restart from"; exit 1; }
[ $failures -eq 0 ]
