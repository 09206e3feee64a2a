#!/usr/bin/env bash
# The README's main command: installs what is missing, builds the `srmpc` program (Release), and
# runs the main job on the shipped models (models/manifest.json):
#   * scenario 2 (tight envelope) for the four controllers NMPC_MM, NMPC_SRM, RNMPC_SZ, RNMPC_MZ;
#   * scenario 3 (all zones) for RNMPC_MZ with the ensembles {1}, {1,2}, {1,2,3}, {1,2,3,4};
# prints the comparison tables (also in build/demo/bench.md and bench.json) and writes the
# self-contained report build/demo/report.html with the figures. Each run's files are in
# build/demo/runs/<run>/ (samples.csv, summary.json, scenario.json).
# Usage: scripts/demo.sh [OUT_DIR]   (default build/demo)
set -euo pipefail
cd "$(dirname "$0")/.."
out="${1:-build/demo}"
start=$(date +%s)
scripts/install_deps.sh
scripts/build.sh release srmpc
rm -rf "$out/runs"
build/bin/srmpc bench --models models/manifest.json --out "$out" \
  --scenarios 2 --controllers NMPC_MM,NMPC_SRM,RNMPC_SZ,RNMPC_MZ --solvers sqp \
  --ensemble-scenario 3 --ensemble-sizes 1,2,3,4
build/bin/srmpc report --runs "$out/runs" --out "$out/report.html" \
  --title "srmpc main job: scenario 2, four controllers; scenario 3, RNMPC_MZ ensembles"
echo "demo: done in $(( $(date +%s) - start )) s; open $out/report.html"
