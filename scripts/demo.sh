#!/usr/bin/env bash
# The README's main command: installs what is missing, builds the `srmpc` program (Release), and
# runs the main job on the shipped models (models/manifest.json):
#   * the paper's comparison: scenarios 1, 1n, 2, 3 and 3t for the four controllers NMPC_MM,
#     NMPC_SRM, RNMPC_SZ, RNMPC_MZ (RNMPC_MZ with the ensembles {1}, {1,2}, {1,2,3}, {1,2,3,4} in
#     scenarios 3 and 3t), each with the paper's constraint form (none) and the corrected one (own);
#   * the solve-time table of scenario 2 and RNMPC_MZ against ensemble size in scenario 3t;
# prints the tables (also in OUT/bench.md and bench.json) and writes the self-contained report
# OUT/report.html with the figures. Each run's files are in OUT/runs/<run>/ (samples.csv,
# summary.json, scenario.json).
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
  --comparison-scenarios 1,1n,2,3,3t --constraint-forms none,own \
  --ensemble-scenario 3t --ensemble-sizes 1,2,3,4
build/bin/srmpc report --runs "$out/runs" --out "$out/report.html" \
  --title "srmpc main job: scenarios 1, 1n, 2, 3 and 3t, four controllers, two constraint forms"
echo "demo: done in $(( $(date +%s) - start )) s; open $out/report.html"
