#!/bin/bash
# A full disk (a 200 KiB tmpfs): the run stops with "no space left writing FILE", exit code
# non-zero, and leaves no truncated file under a final name: every .vtp/.vti reads back, every
# .pvd and status.json parses, every CSV row is whole, no .tmp is left. Two cases: the fluid
# output fills the disk, and a checkpoint does. Skipped (exit 77) where tmpfs cannot be mounted.
# Usage: full_disk_test.sh FLAGELLA WORKDIR (run from the project root).
set -u
flagella=$1
work=$2
disk=$work/disk
umount "$disk" 2>/dev/null
rm -rf "$work" && mkdir -p "$disk"
if ! mount -t tmpfs -o size=200k tmpfs "$disk" 2>/dev/null; then
  echo "SKIP: cannot mount a tmpfs on $disk (needs root)"
  exit 77
fi
trap 'umount "$disk"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
base=(-options_file options/quick_single_ccw.opts -ts_dt 2e-6)
check() { # output_dir expected-file
  /usr/bin/python3 - "$1" <<'PY' || fail "files in $1"
import glob, json, os, sys
import xml.etree.ElementTree as ET
import vtk
d = sys.argv[1]
assert not glob.glob(d + "/*.tmp"), f"temporary files left: {glob.glob(d + '/*.tmp')}"
json.load(open(d + "/status.json"))
for name in glob.glob(d + "/*.pvd"):
    ET.parse(name)
for name in glob.glob(d + "/*.vt[pi]"):
    reader = vtk.vtkXMLPolyDataReader() if name.endswith(".vtp") else vtk.vtkXMLImageDataReader()
    reader.SetFileName(name)
    reader.Update()
    assert reader.GetErrorCode() == 0 and reader.GetOutput().GetNumberOfPoints() > 0, name
for name in glob.glob(d + "/*.csv"):
    lines = open(name).read().split("\n")
    assert lines[-1] == "", f"{name}: last row not whole"
    assert len({line.count(",") for line in lines[:-1]}) == 1, f"{name}: a row is not whole"
print(f"{d}: {len(os.listdir(d))} files, all whole")
PY
}

# The fluid fields (about 0.5 MB each) fill the disk at the second output.
"$flagella" "${base[@]}" -ts_max_steps 4 -output_interval 2e-6 -output_fluid \
  -output_dir "$disk/fluid" >"$work/fluid.log" 2>&1 && fail "exit 0 on a full disk"
grep -q "no space left writing $disk/fluid/fluid_1.vti" "$work/fluid.log" ||
  fail "no 'no space left writing .../fluid_1.vti': $(grep -m3 'ERROR' "$work/fluid.log")"
grep -v PETSC "$work/fluid.log" | grep "Error\|ERR|" && fail "VTK errors printed"
check "$disk/fluid"
ls "$disk/fluid"
rm -rf "${disk:?}/fluid"

# The first outputs fit, the checkpoint (about 18 KB) does not.
dd if=/dev/zero of="$disk/filler" bs=4k count=39 status=none
"$flagella" "${base[@]}" -ts_max_steps 4 -output_interval 1 -checkpoint_interval 4e-6 \
  -output_dir "$disk/checkpoint" >"$work/checkpoint.log" 2>&1 && fail "exit 0 on a full disk"
grep -q "no space left writing $disk/checkpoint/checkpoint_2.h5" "$work/checkpoint.log" ||
  fail "no 'no space left writing .../checkpoint_2.h5': $(grep -m3 'ERROR' "$work/checkpoint.log")"
ls "$disk"/checkpoint/checkpoint_* 2>/dev/null && fail "a checkpoint file is left"
check "$disk/checkpoint"
ls "$disk/checkpoint"
echo "ok: full disk"
