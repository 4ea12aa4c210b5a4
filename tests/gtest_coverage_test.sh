#!/bin/bash
# Every gtest runs under ctest: for each GoogleTest executable that ctest uses, the union of the
# tests its registrations' --gtest_filter select must be its whole --gtest_list_tests. Names any
# test that no ctest test runs. Usage: gtest_coverage_test.sh CTEST BUILD_DIR
set -eu
ctest=$1
build=$2
cd "$build"
"$ctest" --show-only=json-v1 > gtest_coverage_tests.json
/usr/bin/python3 - gtest_coverage_tests.json <<'PY'
import collections, json, os, subprocess, sys

def gtests(exe, gtest_filter=None):
    """The full names (Suite.Test) that `exe --gtest_list_tests [--gtest_filter=...]` lists."""
    args = [exe, "--gtest_list_tests"] + ([gtest_filter] if gtest_filter else [])
    out = subprocess.run(args, check=True, capture_output=True, text=True).stdout
    names, suite = set(), None
    for line in out.splitlines():
        if not line.strip():
            continue
        if not line.startswith(" "):
            suite = line.split("#")[0].strip()
        else:
            names.add(suite + line.split("#")[0].strip())
    return names

def is_gtest(path):
    if not (os.path.isfile(path) and os.access(path, os.X_OK)):
        return False
    with open(path, "rb") as f:
        data = f.read()
    return data.startswith(b"\x7fELF") and b"gtest_list_tests" in data

filters = collections.defaultdict(list)  # executable -> [(ctest name, --gtest_filter or None)]
for test in json.load(open(sys.argv[1]))["tests"]:
    command = test.get("command", [])
    for i, word in enumerate(command):
        if is_gtest(word):
            given = [a for a in command[i + 1:] if a.startswith("--gtest_filter=")]
            filters[word].append((test["name"], given[-1] if given else None))
            break
if not filters:
    sys.exit("gtest_coverage: ctest uses no GoogleTest executable")
missed, total, runs = [], 0, 0
for exe, registrations in sorted(filters.items()):
    everything = gtests(exe)
    covered = set()
    for name, f in registrations:
        selected = gtests(exe, f)
        runs += len(selected)
        covered |= selected
    total += len(everything)
    print(f"{os.path.basename(exe)}: {len(covered & everything)} of {len(everything)} run by "
          + ", ".join(name for name, _ in registrations))
    missed += [f"{os.path.basename(exe)} {t}" for t in sorted(everything - covered)]
for m in missed:
    print(f"FAIL: no ctest test runs {m}")
print(f"{total - len(missed)} of {total} gtests run ({runs} runs, counting each rank count)")
sys.exit(1 if missed else 0)
PY
