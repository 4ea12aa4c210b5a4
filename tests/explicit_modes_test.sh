#!/bin/bash
# explicit_modes against a measured limit: on the 32^3 quick scene with explicit Euler, 2/|lambda|
# of the stiffest mode must match the bisected largest stable step, [2.21e-6, 2.37e-6) s
# (README, stability_limit.py), within 10 %. Usage: explicit_modes_test.sh EXPLICIT_MODES WORKDIR
set -eu
tool=$1
work=$2
rm -rf "$work" && mkdir -p "$work"
"$tool" -options_file options/quick_single_ccw.opts -output_dir "$work/out" \
  -modes_iterations 300 >"$work/log" 2>&1
line=$(grep "largest |lambda|" "$work/log")
echo "$line"
scale=$(sed -n 's/.*2\/|lambda| = \([0-9.e+-]*\) s.*/\1/p' <<<"$line")
/usr/bin/python3 -c "import sys; s = float('$scale'); sys.exit(0 if 0.9 * 2.21e-6 <= s <= 1.1 * 2.37e-6 else 1)"
