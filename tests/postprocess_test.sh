#!/bin/bash
# Runs a short two-rod simulation and the three post-processing scripts on its output, and
# checks that each wrote a non-empty PNG.
#   bash tests/postprocess_test.sh FLAGELLA_BINARY OUTPUT_DIR
set -euo pipefail
flagella=$1
out=$2
cd "$(dirname "$0")/.."
rm -rf "$out"
"$flagella" -options_file options/quick_pair_ll_ccw_ccw.opts -ts_max_time 2e-3 -output_interval 5e-4 \
  -markers -markers_planes 3,6 -markers_per_side 8 -output_fluid -output_dir "$out" > /dev/null
[ -s "$out/fluid.pvd" ] && [ -s "$out/markers.pvd" ] || { echo "postprocess_test: no fluid.pvd or markers.pvd" >&2; exit 1; }
/usr/bin/python3 postprocess/plot_rods.py "$out"
/usr/bin/python3 postprocess/plot_diagnostics.py "$out"
/usr/bin/python3 postprocess/render_snapshots.py "$out"
for png in rods.png diagnostics.png snapshots.png; do
  [ -s "$out/$png" ] || { echo "postprocess_test: $out/$png missing or empty" >&2; exit 1; }
done
