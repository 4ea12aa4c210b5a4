#!/bin/bash
# Runs a short two-rod simulation and the three post-processing scripts on its output, then
# dt_study.py and plot_speed_accuracy.py on two tiny runs, and archive_shapes.py, and checks that
# each wrote its output.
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
# The speed/accuracy pipeline: dt_study.py on two tiny cases, then its plot.
/usr/bin/python3 postprocess/dt_study.py --flagella "$flagella" --time 2e-3 --window 1e-3 \
  --csv "$out/study.csv" --case 'euler@5e-6' --case 'rosw -ts_rosw_type 2m@2e-5' -- \
  -options_file options/quick_single_ccw.opts -grid_n 16 > "$out/study.md"
grep -q '2m@2e-5 | 100 |' "$out/study.md" || { echo "postprocess_test: dt_study.py table wrong" >&2; exit 1; }
/usr/bin/python3 postprocess/plot_speed_accuracy.py "$out/study.csv" -o "$out/speed_accuracy.png"
[ -s "$out/speed_accuracy.png" ] || { echo "postprocess_test: speed_accuracy.png missing" >&2; exit 1; }
# The compact archive of shapes: every 1 ms of the pair run, equal to its .vtp files.
/usr/bin/python3 postprocess/archive_shapes.py "$out" "$out/shapes.h5" --every 1e-3 > /dev/null
/usr/bin/python3 - "$out" <<'PY'
import sys, h5py, numpy as np, vtk
from vtk.util.numpy_support import vtk_to_numpy
out = sys.argv[1]
with h5py.File(f"{out}/shapes.h5") as f:
    assert np.allclose(f["time"][:], [0, 1e-3, 2e-3], rtol=0, atol=1e-9), f["time"][:]
    reader = vtk.vtkXMLPolyDataReader()
    reader.SetFileName(f"{out}/rods_0.vtp")
    reader.Update()
    X = vtk_to_numpy(reader.GetOutput().GetPoints().GetData())
    assert np.max(np.abs(f["X"][0] - X)) < 1e-5, "archive_shapes: X differs from rods_0.vtp"
PY
