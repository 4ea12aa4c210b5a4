#!/bin/bash
# Installs missing Debian packages, builds flagella, runs the quick single-flagellum scene
# and plots it: ParaView output in output/quick_single_ccw/rods.pvd, plot in rods.png there.
set -euo pipefail
cd "$(dirname "$0")"
./install-deps.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build -j"$(nproc)" --target flagella
build/app/flagella -options_file options/quick_single_ccw.opts "$@"
/usr/bin/python3 postprocess/plot_rods.py output/quick_single_ccw
/usr/bin/python3 postprocess/plot_diagnostics.py output/quick_single_ccw
/usr/bin/python3 postprocess/render_snapshots.py output/quick_single_ccw
