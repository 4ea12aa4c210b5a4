#!/bin/bash
# SIGTERM during a run: the run writes the checkpoint of its last completed step, says
# "stopped" / "interrupted by SIGTERM" in status.json and exits with 143; a restart from that
# checkpoint ends with the rods.csv rows of an uninterrupted run, bit for bit. A second signal
# (SIGINT right after the SIGTERM) kills the run: status.json still says "running".
# Usage: signal_test.sh FLAGELLA WORKDIR (run from the project root).
set -u
flagella=$1
work=$2
rm -rf "$work" && mkdir -p "$work"
# An output at every step, so that the signal always stops the run at an output step (whose
# output uses the velocities of the step's last right-hand side).
base=(-options_file options/quick_single_ccw.opts -ts_dt 2e-6 -output_interval 2e-6
      -ts_max_time 1e-3 -fft_wisdom "$work/wisdom")
fail() { echo "FAIL: $*"; exit 1; }
# Waits until the run in $1 has written output after t = 0 (so it is stepping).
wait_stepping() {
  for _ in $(seq 600); do
    [ "$( { wc -l <"$1/rods.csv"; } 2>/dev/null || echo 0)" -ge 3 ] && return 0
    sleep 0.1
  done
  fail "the run into $1 never got going"
}
"$flagella" "${base[@]}" -output_dir "$work/whole" >"$work/whole.log" 2>&1 || fail "whole run"

"$flagella" "${base[@]}" -output_dir "$work/split" >"$work/first.log" 2>&1 &
pid=$!
wait_stepping "$work/split"
kill -TERM $pid
wait $pid
rc=$?
cat "$work/first.log" | grep -v '^ \|^rod'
[ $rc -eq 143 ] || fail "exit code $rc after SIGTERM, expected 143"
grep -q "interrupted by SIGTERM" "$work/first.log" || fail "no message"
checkpoint=$(/usr/bin/python3 - "$work/split" <<'PY'
import json, os, sys
s = json.load(open(os.path.join(sys.argv[1], "status.json")))
assert s["status"] == "stopped" and s["reason"] == "interrupted by SIGTERM", s
assert s["checkpoint"] == f"checkpoint_{s['step']}.h5" and 0 < s["step"] < 500, s
print(os.path.join(sys.argv[1], s["checkpoint"]))
PY
) || fail "status.json"
[ -s "$checkpoint" ] || fail "no $checkpoint"
"$flagella" "${base[@]}" -output_dir "$work/split" -restart "$checkpoint" >"$work/second.log" 2>&1 ||
  fail "restart from $checkpoint"
cmp "$work/whole/rods.csv" "$work/split/rods.csv" || fail "rods.csv differs from the uninterrupted run"
echo "ok: SIGTERM at $checkpoint, restart matches the uninterrupted rods.csv"

set -m # background jobs that do not ignore SIGINT
"$flagella" "${base[@]}" -output_dir "$work/twice" >"$work/twice.log" 2>&1 &
pid=$!
wait_stepping "$work/twice"
kill -TERM $pid && kill -INT $pid
wait $pid
rc=$?
grep -q '"running"' "$work/twice/status.json" || fail "two signals: status.json is not 'running'"
ls "$work"/twice/checkpoint_*.h5 >/dev/null 2>&1 && fail "two signals: a checkpoint was written"
[ $rc -eq 130 ] || [ $rc -eq 143 ] || fail "two signals: exit code $rc, expected killed"
echo "ok: a second signal kills the run"
