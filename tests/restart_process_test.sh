#!/bin/bash
# A restart in a new process continues bit for bit when both runs share -fft_wisdom: the state
# after 4 + 4 steps (two processes) equals that after 8 steps (one), and so do the rods.csv rows.
# Usage: restart_process_test.sh FLAGELLA WORKDIR (run from the project root).
set -eu
flagella=$1
work=$2
rm -rf "$work" && mkdir -p "$work"
base=(-options_file options/quick_single_ccw.opts -ts_dt 2e-6 -output_interval 4e-6
      -checkpoint_interval 8e-6 -fft_wisdom "$work/wisdom")
"$flagella" "${base[@]}" -ts_max_time 1.6e-5 -output_dir "$work/whole" >"$work/whole.log" 2>&1
"$flagella" "${base[@]}" -ts_max_time 8e-6 -output_dir "$work/split" >"$work/first.log" 2>&1
"$flagella" "${base[@]}" -ts_max_time 1.6e-5 -output_dir "$work/split" \
  -restart "$work/split/checkpoint_4.h5" >"$work/second.log" 2>&1
/usr/bin/python3 - "$work" <<'PY'
import sys, h5py, numpy as np
work = sys.argv[1]
a = h5py.File(f"{work}/whole/checkpoint_8.h5", "r")["rods"][()]
b = h5py.File(f"{work}/split/checkpoint_8.h5", "r")["rods"][()]
rows = [open(f"{work}/{d}/rods.csv").read() for d in ("whole", "split")]
print(f"max |state difference| = {np.max(np.abs(a - b)):.3e}; rods.csv equal: {rows[0] == rows[1]}")
sys.exit(0 if np.array_equal(a, b) and rows[0] == rows[1] else 1)
PY
