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

# Runs case number $cases + 1 of the scene with the arguments: its output directory in $out,
# its log in $log, its exit code in $rc.
run_case() {
  cases=$((cases + 1))
  out="$work/out_$cases"
  log="$work/log_$cases"
  "$flagella" $base "$@" -output_dir "$out" >"$log" 2>&1
  rc=$?
}

check() { # expected-fragment arguments...
  local fragment=$1
  shift
  run_case "$@"
  if [ $rc -eq 0 ]; then
    echo "FAIL: exit 0 for: $*"
    failures=$((failures + 1))
  elif ! grep -qF -- "$fragment" "$log"; then
    echo "FAIL: no '$fragment' in the message for: $*"
    grep 'PETSC ERROR' "$log" | sed -n 2,3p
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
check "-ts_mri_substeps must be at least 1, got 0" -ts_type mri -ts_mri_substeps 0
check "-ts_mri_jacobian_lag must be at least 1, got 0" -ts_type mri -ts_mri_jacobian_lag 0
check "-ts_type mri takes fixed steps: give -ts_adapt_type none" -ts_type mri -ts_adapt_type basic
check "-ib_repulsion_jacobian_reach must be at least 1 (a multiple of D), got 0.5" -ib_repulsion_jacobian_reach 0.5
check "-ib_repulsion_jacobian_steps must be non-negative, got -1" -ib_repulsion_jacobian_steps -1
check "-ib_kernel_width must be an integer in [1, 8], got 0" -ib_kernel_width 0
check "Input string 1.5 has no integer value" -ib_kernel_width 1.5
check "-ib_kernel_width must be an integer in [1, 8], got 9" -ib_kernel_width 9
check "-grid_n 8 is too small for -ib_kernel_width 3" -grid_n 8 -ib_kernel_width 3
check "rod 0 does not fit in the box" -rod0_motor_position 5,5,6
check "a rod needs at least 3 nodes" -rod_ds 10
check "Unknown option bogus for -fluid_model" -fluid_model bogus
check "-options_file options/no_such_scene.opts (given in the command line) cannot be opened; relative paths are relative to the directory flagella runs in" -options_file options/no_such_scene.opts
printf -- '-options_file options/no_such_part.opts\n' > "$work/includes.opts"
check "-options_file options/no_such_part.opts (given in $work/includes.opts) cannot be opened" -options_file "$work/includes.opts"
check "-restart /no/such/file.h5: cannot read the file" -restart /no/such/file.h5
check "-restart $work/garbage.h5: checkpoint is truncated or not a flagella checkpoint" -restart "$work/garbage.h5"
check "-restart $work/truncated.h5: checkpoint is truncated or not a flagella checkpoint" -restart "$work/truncated.h5"
check "-restart $work/directory.h5: $work/directory.h5 is a directory" -restart "$work/directory.h5"
check "-checkpoint_keep must be non-negative (0 keeps all), got -1" -checkpoint_keep -1
check "-ib_contact_rtol must be finite and non-negative (0: -ts_rtol), got -0.001" -ib_contact_rtol -1e-3
check "-ib_contact_atol must be finite and non-negative (0: -ts_atol), got inf" -ib_contact_atol inf
check "-ib_contact_near_field_torques needs -ib_contact_mobility near_field_all, got near_field" -rods 2 -rod1_motor_position 6,5,2 -ts_type rosw -ib_contact_near_field_torques
check "cells in direction 0, -grid_n gives 64" -grid_n 64 -rod_ds 0.15625 -restart "$checkpoint"
check "rods with" -rods 2 -rod1_motor_position 6,5,2 -restart "$checkpoint"
check "options given but never used" -rod_lenght 2
check "-output_interval must be positive" -output_interval 0
check "-rods must be at least 1, got 0" -rods 0
check "-fft_threads: need at least 1 thread, got 0" -fft_threads 0
check "-fft_wisdom: $work/garbage.h5 is not an FFTW wisdom file" -fft_wisdom "$work/garbage.h5"

# An option without a value: followed by another option (check adds -output_dir), the last word
# of an options file, the last word of the command line; ours and PETSc's, numeric, list, enum.
for option in -ts_dt -ts_max_time -ts_rtol -ksp_rtol -pressure_ksp_max_it -ts_type -pc_type \
  -grid_n -rod0_motor_frequency -rod_motor_position -fluid_model -max_strain -restart; do
  check "$option is given without a value" $option
done
check "-rod0_motor_frequency is given without a value" -rod0_motor_frequency -grid_n 32
printf -- '-ts_dt\n' > "$work/no_value.opts"
check "-ts_dt is given without a value" -options_file "$work/no_value.opts"
cases=$((cases + 1))
if "$flagella" $base -output_dir "$work/out_last" -grid_n >"$work/log_last" 2>&1 ||
  ! grep -qF -- "-grid_n is given without a value" "$work/log_last" || [ -e "$work/out_last" ]; then
  echo "FAIL: -grid_n as the last word of the command line"
  failures=$((failures + 1))
else
  echo "ok: ... -grid_n (last) -> -grid_n is given without a value"
fi

# A motor that turns more than 1/8 turn a step: fixed steps at set-up, adaptive ones as they grow.
check "turns 2000 turns in a step of 2e-06 s, more than the limit of 1/8 turn per step" \
  -rod0_motor_frequency 1e9
# Load-dependent motors without what their law needs, or with a curve that does not fall; hooks.
check "-rod0_motor_law torque needs a torque: give -rod0_motor_torque" -rod_motor_law torque
check "-rod0_motor_law curve needs -rod0_motor_stall_torque (g um^2/s^2) and" \
  -rod_motor_law curve -rod_motor_stall_torque 1e-3
check "-rod_motor_stall_torque must be positive (the direction is -rod0_motor_direction), got -0.001" \
  -rod_motor_law curve -rod_motor_stall_torque -1e-3 -rod_motor_zero_load_frequency 300
check "-rod_motor_zero_load_frequency must be above the knee (-rod_motor_knee_frequency 175. Hz), got 150." \
  -rod_motor_law curve -rod_motor_stall_torque 1e-3 -rod_motor_knee_frequency 175 \
  -rod_motor_zero_load_frequency 150
check "-rod_hook_length must be in [0, the rod's length 6.) um, got 7." -rod_hook_length 7
check "-rod_hook_a1 must be positive, got 0" -rod_hook_length 0.1 -rod_hook_a1 0
check "turns 0.6 turns in a step of 2e-06 s" -rod_motor_law curve -rod_motor_stall_torque 1e-3 \
  -rod_motor_zero_load_frequency 3e5
# Rods that start overlapping, or without their own positions.
check "rods 0 and 1 start at the same motor position (5., 5., 2.) um" -rods 2 -rod_motor_position 5,5,2
check "rods 0 and 1 overlap at the start: node 0 of rod 0 and node 0 of rod 1 are 0.02 um apart" \
  -rods 2 -rod1_motor_position 5.02,5,2
check "rod 1 of -rods 1000 has no -rod1_motor_position" -rods 1000
check "-max_strain must be in (0, 1]" -max_strain 1e300
# A restart that changes the box, the material or the fluid model, or that ends before it starts.
check "the checkpoint's box is 10. um long in direction 0, -domain_length gives 12. um" \
  -domain_length 12 -restart "$checkpoint"
check "rod 0's -rod0_a1 (or -rod_a1) is 0.0035 in the checkpoint, the options give 0.004" \
  -rod_a1 4e-3 -restart "$checkpoint"
check "rod 0's -rod0_tau (or -rod_tau, signed by -rod_handedness) is -2.1475 in the checkpoint" \
  -rod0_handedness right -restart "$checkpoint"
check "rod 0's -rod0_kappa1 (or -rod_kappa1) is 1.3057" -rod_kappa1 1.2 -restart "$checkpoint"
check "rod 0's hook segments (-rod_hook_length / ds) is 0. in the checkpoint, the options give 1." \
  -rod_hook_length 0.1 -restart "$checkpoint"
check "-rod0_motor_torque is given, but -rod0_motor_law is rate, which does not use it" \
  -rod0_motor_torque 1e-3
check "the checkpoint's -fluid_model is stokes, the options give navier_stokes" \
  -fluid_model navier_stokes -restart "$checkpoint"
check "the checkpoint is at t = 4e-06 s, and -ts_max_time 4e-06 s is not later" \
  -ts_max_time 4e-6 -restart "$checkpoint"

# A checkpoint of two rods pressed together whose carried contact forces name a pair that is
# not one: a node with itself, or a node beyond the rods.
pair="-rods 2 -rod0_motor_position 5,5,2 -rod1_motor_position 5.2,5,2 -allow_initial_contact
  -ib_repulsion_distance 0.25 -ib_repulsion_stiffness 1 -ib_contact_treatment constraint
  -ts_type rosw -ts_dt 1e-5 -max_strain 0.2"
"$flagella" $base $pair -ts_max_steps 2 -checkpoint_interval 2e-5 -output_dir "$work/pair" \
  >/dev/null 2>&1
pair_checkpoint=$(ls "$work"/pair/checkpoint_*.h5 2>/dev/null | tail -1)
for bad in "1,1" "1,999"; do
  cp "$pair_checkpoint" "$work/pair_$bad.h5"
  /usr/bin/python3 -c "
import sys, h5py
with h5py.File(sys.argv[1], 'r+') as f:
    f['contact_forces'][0:2] = [float(x) for x in sys.argv[2].split(',')]
" "$work/pair_$bad.h5" "$bad"
  check "/contact_forces row 0 (${bad%,*}., ${bad#*,}., " $pair -restart "$work/pair_$bad.h5"
done

# Runs that stop themselves (exit 2, a message, a checkpoint of the last good state).
stops() { # expected-fragment arguments...
  local fragment=$1
  shift
  run_case "$@"
  if [ $rc -ne 2 ] || ! grep -qF -- "$fragment" "$log" ||
    ! ls "$out"/checkpoint_*.h5 >/dev/null 2>&1; then
    echo "FAIL: exit $rc, no '$fragment' or no checkpoint for: $*"
    failures=$((failures + 1))
  else
    echo "ok (stopped): $* -> $fragment"
  fi
}
stops "rod 0's motor at 400 Hz (-rod0_motor_frequency) turns 0.4 turns in a step of 0.001 s" \
  -rod0_motor_frequency 400 -ts_type rosw -ts_adapt_type basic -ts_dt 1e-4 -ts_rtol 1e3 \
  -ts_atol 1e3 -ts_max_steps 20
stops "exceeds -max_strain 0.05" -rod_motor_law torque -rod_motor_torque 1 -ts_max_steps 200
stops "its inner steps (-mri_ts_type) stopped with DIVERGED_NONLINEAR_SOLVE" -ts_type mri \
  -ts_dt 1e-4 -mri_ts_type beuler -mri_snes_max_it 1 -mri_snes_rtol 1e-14 -mri_snes_atol 1e-30 \
  -ts_max_steps 20

# Valid input that must run (exit 0) without an error: flags without values, ours and PETSc's;
# and the coarse-grid warning.
accepts() { # expected-fragment-or-empty arguments...
  local fragment=$1
  shift
  run_case "$@"
  if [ $rc -ne 0 ] || grep -q "flagella: error" "$log" ||
    { [ -n "$fragment" ] && ! grep -qF -- "$fragment" "$log"; }; then
    echo "FAIL: exit $rc, an error or no '$fragment' for: $*"
    grep "flagella: error" "$log" | head -2
    failures=$((failures + 1))
  else
    echo "ok (runs): $* ${fragment:+-> $fragment}"
  fi
}
accepts "" -ts_type rosw -ts_monitor -ts_adapt_monitor -snes_converged_reason \
  -ksp_converged_reason -log_view -ts_view -output_fluid -allow_unused_options -markers
accepts "" -ts_type beuler -snes_mf_operator -snes_monitor -ksp_monitor -info -malloc_dump
accepts "Options for all PETSc programs" -help
accepts "flagella: warning: rod 0 is coarse: 6 nodes (ds = 1.2 um), fewer than 39; its rest-helix radius 0.207 um is below the grid spacing h = 2.5 um" -grid_n 4

echo "$((cases - failures)) passed, $failures failed"
[ -n "$checkpoint" ] || { echo "FAIL: no checkpoint to restart from"; exit 1; }
[ -n "$pair_checkpoint" ] || { echo "FAIL: no checkpoint of two rods to restart from"; exit 1; }
[ $failures -eq 0 ]
