#!/bin/bash
# The speed/accuracy study of postprocess/SPEED_ACCURACY.md, section 2: the single-flagellum
# scene (options/single_ccw.opts, 0.03 s from the straight start) at different grids, rod
# spacings, time steps, penalty moduli, kernel widths, fluid models and solver paths, each
# against the finest affordable run. Run from the project root after building:
#
#     bash postprocess/speed_accuracy.sh [OUT]        (OUT defaults to out/speed_accuracy)
#
# Writes OUT/<study>.md (a table per study) and OUT/<study>.csv; STUDIES="rod64 fluid32"
# runs a subset. The reference of the grid study is 128^3 on two ranks (6000 steps); the
# other studies vary one parameter at 64^3 or 32^3 around the split Rosenbrock scheme.
set -euo pipefail
out=${1:-out/speed_accuracy}
simulated=${SIMULATED_TIME:-0.03} # s; a smaller value only checks that the study runs
studies=${STUDIES:-grid rod64 fluid32} # a subset to run
mkdir -p "$out"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
study() { # name reference-case case... -- scene options
  local name=$1
  shift
  [[ " $studies " == *" $name "* ]] || return 0
  /usr/bin/python3 postprocess/dt_study.py --time "$simulated" --window "$(/usr/bin/python3 -c "print(min(0.01, $simulated / 3))")" --csv "$out/$name.csv" "$@" |
    tee "$out/$name.md"
}
scene=(-options_file options/single_ccw.opts)
imex="rosw -ts_rosw_type 2m"

# Grid N (reference 128^3 on two ranks, through an mpiexec wrapper).
cat >"$out/flagella_np2" <<EOF
#!/bin/bash
exec mpiexec -n 2 $(pwd)/build/app/flagella "\$@"
EOF
chmod +x "$out/flagella_np2"
study grid --flagella "$out/flagella_np2" --case "$imex -grid_n 128@5e-6" \
  --case "$imex -grid_n 96@5e-6" --case "$imex -grid_n 64@5e-6" \
  --case "$imex -grid_n 48@5e-6" --case "$imex -grid_n 32@5e-6" -- "${scene[@]}"

# Rod spacing ds, penalty moduli b, kernel width at 64^3 (reference: the defaults).
study rod64 --case "$imex@1e-5" --case "$imex -rod_ds 0.0390625@1e-5" \
  --case "$imex -rod_ds 0.15625@1e-5" --case "$imex -rod_b1 0.4 -rod_b2 0.4 -rod_b3 0.4@1e-5" \
  --case "$imex -rod_b1 1.6 -rod_b2 1.6 -rod_b3 1.6@1e-5" --case "$imex -ib_kernel_width 2@1e-5" \
  -- "${scene[@]}" -grid_n 64

# Fluid model and solver path at 32^3 (reference: Stokes, FFT, explicit Euler at 1e-6 s).
study fluid32 --case "euler@1e-6" --case "euler -fluid_model navier_stokes@1e-6" \
  --case "$imex -fluid_solver krylov@2e-5" \
  --case "$imex@2e-5" -- "${scene[@]}" -grid_n 32
