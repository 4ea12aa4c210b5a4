#!/bin/bash
# The files of a run, one case per call:
#   checkpoint_keep  -checkpoint_keep 2 keeps the two latest checkpoints, a restart also the one
#                    it started from; a stopped run keeps the checkpoint its status.json names
#   final_output     a -ts_max_time that is not a multiple of -output_interval: the final state
#                    is written (rods_<step>.vtp in rods.pvd, the last rods.csv row)
#   summary          the summary on stdout and its fields in status.json
#   reuse            a new run into an old output directory leaves none of the old run's files
#                    (and every file not of flagella's names); a restart removes later steps
#   fresh_restart    a restart into a new directory: CSV headers, the plots run, no empty
#                    fluid.pvd or markers.pvd, no "Error parsing XML"
#   zero_velocity    the fluid and rod velocities written at t = 0 are exactly zero
# Usage: run_files_test.sh FLAGELLA WORKDIR CASE (run from the project root).
set -u
flagella=$1
work=$2/$3
rm -rf "$work" && mkdir -p "$work"
single=(-options_file options/quick_single_ccw.opts -ts_dt 2e-6)
pair=(-options_file options/quick_pair_ll_ccw_ccw.opts -ts_dt 1e-6)
fail() { echo "FAIL: $*"; exit 1; }
run() { # log options...
  local log=$1
  shift
  "$flagella" "$@" >"$log" 2>&1
}
py() { /usr/bin/python3 - "$@"; }

case $3 in
checkpoint_keep)
  run "$work/keep.log" "${single[@]}" -ts_max_steps 10 -checkpoint_interval 4e-6 \
    -checkpoint_keep 2 -output_dir "$work/keep" || fail "run"
  kept=$(cd "$work/keep" && echo checkpoint_*.h5)
  [ "$kept" = "checkpoint_10.h5 checkpoint_8.h5" ] || fail "kept $kept"
  # A restart in the same directory keeps the checkpoint it started from.
  run "$work/keep2.log" "${single[@]}" -ts_max_steps 16 -checkpoint_interval 4e-6 \
    -checkpoint_keep 1 -output_dir "$work/keep" -restart "$work/keep/checkpoint_8.h5" ||
    fail "restart"
  kept2=$(cd "$work/keep" && echo checkpoint_*.h5)
  [ "$kept2" = "checkpoint_16.h5 checkpoint_8.h5" ] || fail "kept after the restart $kept2"
  run "$work/stop.log" "${single[@]}" -ts_dt 2e-5 -ts_max_time 1e-2 -output_interval 2e-5 \
    -checkpoint_interval 2e-5 -checkpoint_keep 1 -output_dir "$work/stop"
  [ $? -eq 2 ] || fail "the unstable run did not stop with exit code 2"
  py "$work/stop" <<'PY' || fail "stopped run"
import glob, json, os, sys
d = sys.argv[1]
s = json.load(open(os.path.join(d, "status.json")))
assert s["status"] == "stopped" and os.path.exists(os.path.join(d, s["checkpoint"])), s
assert len(glob.glob(os.path.join(d, "checkpoint_*.h5"))) == 1, os.listdir(d)
PY
  echo "ok: kept $kept, after a restart $kept2; the stopped run's checkpoint is there"
  ;;
final_output)
  run "$work/log" "${single[@]}" -ts_max_time 1.1e-5 -output_interval 4e-6 -output_dir "$work/out" ||
    fail "run"
  [ -s "$work/out/rods_6.vtp" ] || fail "no rods_6.vtp at t = 1.1e-5"
  grep -q 'file="rods_6.vtp"' "$work/out/rods.pvd" || fail "rods_6.vtp not in rods.pvd"
  [ "$(cut -d, -f1,2 <"$work/out/rods.csv" | tr '\n' ' ')" = \
    "step,time 0,0.000000000e+00 2,4.000000000e-06 4,8.000000000e-06 6,1.100000000e-05 " ] ||
    fail "rods.csv rows: $(cut -d, -f1,2 <"$work/out/rods.csv" | tr '\n' ' ')"
  echo "ok: the final state at step 6, t = 1.1e-5 s, is written"
  ;;
summary)
  run "$work/log" "${single[@]}" -ts_max_steps 5 -output_dir "$work/out" || fail "run"
  grep -A3 '^flagella: finished at step 5, t = 1e-05 s' "$work/log" || fail "no summary on stdout"
  grep -q "5 steps from t = 0 s, mean dt 2e-06 s, wall time" "$work/log" || fail "summary fields"
  py "$work/out" <<'PY' || fail "status.json"
import json, os, sys
d = sys.argv[1]
s = json.load(open(os.path.join(d, "status.json")))
print(s)
assert s["status"] == "finished" and s["reason"] == "" and s["checkpoint"] is None, s
assert s["step"] == 5 and s["steps_taken"] == 5 and abs(s["time"] - 1e-5) < 1e-15, s
assert abs(s["mean_dt"] - 2e-6) < 1e-15 and 0 < s["wall_time"] < 600, s
assert s["output_dir"] == os.path.realpath(d), s
PY
  echo "ok: summary"
  ;;
reuse)
  run "$work/first.log" "${pair[@]}" -ts_max_steps 8 -output_interval 2e-6 -checkpoint_interval 4e-6 \
    -markers -markers_planes 3 -output_fluid -output_dir "$work/out" || fail "first run"
  touch "$work/out/notes.txt" "$work/out/rods.png" "$work/out/rods_final.vtp"
  run "$work/second.log" "${single[@]}" -ts_max_steps 2 -output_interval 2e-6 -markers_planes 3 \
    -output_dir "$work/out" || fail "second run"
  left=$(cd "$work/out" && ls | tr '\n' ' ')
  [ "$left" = "markers.pvd markers_0.vtp markers_1.vtp markers_2.vtp notes.txt options.txt rods.csv rods.png rods.pvd rods_0.vtp rods_1.vtp rods_2.vtp rods_final.vtp status.json " ] ||
    fail "after the second run: $left"
  grep -q "removed .* files of an earlier run" "$work/second.log" || fail "no message"
  # A restart from step 4 of a run to step 8 removes what the first run wrote after step 4.
  run "$work/third.log" "${single[@]}" -ts_max_steps 8 -output_interval 2e-6 -checkpoint_interval 4e-6 \
    -output_dir "$work/again" || fail "third run"
  touch "$work/again/rods_7.vtp.tmp"
  run "$work/restart.log" "${single[@]}" -ts_max_steps 6 -output_interval 2e-6 -checkpoint_interval 4e-6 \
    -restart "$work/again/checkpoint_4.h5" -output_dir "$work/again" || fail "restart"
  left=$(cd "$work/again" && ls | grep -v '^markers' | tr '\n' ' ')
  [ "$left" = "checkpoint_2.h5 checkpoint_4.h5 checkpoint_6.h5 options.txt rods.csv rods.pvd rods_0.vtp rods_1.vtp rods_2.vtp rods_3.vtp rods_4.vtp rods_5.vtp rods_6.vtp status.json " ] ||
    fail "after the restart: $left"
  echo "ok: no stale files"
  ;;
fresh_restart)
  run "$work/first.log" "${pair[@]}" -ts_max_steps 8 -output_interval 2e-6 -checkpoint_interval 4e-6 \
    -output_dir "$work/old" || fail "first run"
  run "$work/restart.log" "${pair[@]}" -ts_max_steps 12 -output_interval 2e-6 \
    -restart "$work/old/checkpoint_4.h5" -output_dir "$work/new" || fail "restart"
  grep -i "error" "$work/restart.log" && fail "errors in the restart's output"
  for f in rods pairs; do
    [ "$(head -1 "$work/new/$f.csv")" = "$(head -1 "$work/old/$f.csv")" ] || fail "no header in $f.csv"
    [ "$(sed -n 2p "$work/new/$f.csv" | cut -d, -f1)" = 6 ] || fail "$f.csv does not start at step 6"
  done
  [ -e "$work/new/fluid.pvd" ] || [ -e "$work/new/markers.pvd" ] && fail "fluid.pvd or markers.pvd written"
  # A restart into the old directory, whose run had no fluid or markers output either.
  run "$work/again.log" "${pair[@]}" -ts_max_steps 12 -output_interval 2e-6 \
    -restart "$work/old/checkpoint_4.h5" -output_dir "$work/old" || fail "restart into old"
  grep -i "error" "$work/again.log" && fail "errors in the second restart's output"
  [ -e "$work/old/fluid.pvd" ] || [ -e "$work/old/markers.pvd" ] && fail "fluid.pvd or markers.pvd written"
  for script in plot_rods plot_diagnostics; do
    /usr/bin/python3 postprocess/$script.py "$work/new" || fail "$script.py"
  done
  [ -s "$work/new/rods.png" ] && [ -s "$work/new/diagnostics.png" ] || fail "no plots"
  echo "ok: restart into a new directory"
  ;;
zero_velocity)
  for i in 1 2; do
    run "$work/log$i" "${single[@]}" -ts_max_steps 1 -output_fluid -output_dir "$work/out$i" || fail "run"
  done
  py "$work" <<'PY' || fail "t = 0 velocities"
import sys
import numpy as np, vtk
from vtk.util.numpy_support import vtk_to_numpy
for i in (1, 2):
    for name, reader in (("rods_0.vtp", vtk.vtkXMLPolyDataReader()),
                         ("fluid_0.vti", vtk.vtkXMLImageDataReader())):
        reader.SetFileName(f"{sys.argv[1]}/out{i}/{name}")
        reader.Update()
        v = vtk_to_numpy(reader.GetOutput().GetPointData().GetArray("velocity"))
        assert v.size and np.all(v == 0), f"{name}: velocity not zero, max |v| = {np.abs(v).max()}"
print("velocities at t = 0 are zero")
PY
  echo "ok: zero velocity at t = 0"
  ;;
*)
  fail "unknown case $3"
  ;;
esac
