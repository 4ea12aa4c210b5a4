#!/bin/bash
# A time step far above the stable limit: the run must stop with a message naming the step,
# exit non-zero, leave a readable final checkpoint of the last stable state, and no NaN in
# any file it wrote. Usage: blowup_test.sh FLAGELLA WORKDIR (run from the project root).
set -u
flagella=$1
out=$2
rm -rf "$out"
"$flagella" -options_file options/quick_single_ccw.opts -ts_dt 2e-5 -ts_max_time 1e-2 \
  -output_interval 2e-5 -markers -markers_planes 4 -output_dir "$out" >"$out.log" 2>&1
rc=$?
cat "$out.log"
[ $rc -ne 0 ] || { echo "FAIL: exit status 0"; exit 1; }
grep -q "unstable at step" "$out.log" || { echo "FAIL: no 'unstable at step' message"; exit 1; }
/usr/bin/python3 - "$out" <<'PY'
import glob, math, sys
import h5py, numpy as np, vtk
from vtk.util.numpy_support import vtk_to_numpy
out = sys.argv[1]
checkpoints = glob.glob(out + "/checkpoint_*.h5")
assert checkpoints, "no final checkpoint"
assert not glob.glob(out + "/*.tmp"), "temporary files left behind"
with h5py.File(checkpoints[0], "r") as f:
    rods = f["rods"][()]
    assert np.all(np.isfinite(rods)), "non-finite state in the checkpoint"
    print("checkpoint", checkpoints[0], "step", f["rods"].attrs["step"], "nodes", f["rods"].attrs["nodes"])
for name in glob.glob(out + "/*.csv"):
    for line in open(name).read().splitlines()[1:]:
        assert all(math.isfinite(float(v)) for v in line.split(",")), f"non-finite value in {name}: {line}"
for name in glob.glob(out + "/*.vtp"):
    r = vtk.vtkXMLPolyDataReader()
    r.SetFileName(name)
    r.Update()
    poly = r.GetOutput()
    arrays = [poly.GetPoints().GetData()] + [poly.GetPointData().GetArray(i) for i in range(poly.GetPointData().GetNumberOfArrays())]
    for a in arrays:
        assert np.all(np.isfinite(vtk_to_numpy(a))), f"non-finite {a.GetName()} in {name}"
print("blow-up stop: readable checkpoint, no NaN in", len(glob.glob(out + "/*")), "files")
PY
