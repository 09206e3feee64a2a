#!/usr/bin/env bash
# The README's main command: installs what is missing, builds Release, and runs the main job on
# shipped defaults. Until the SR-model controllers land, the main job is a plant step-response
# study (a table on the terminal and build/demo/step_response.csv) and scenario 2 under the
# mechanistic NMPC (build/demo/scenario2_NMPC_MM/).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install_deps.sh
scripts/build.sh release
mkdir -p build/demo
build/bin/srmpc step-response --out build/demo/step_response.csv
build/bin/srmpc scenario --id 2 --controller NMPC_MM --out build/demo/scenario2_NMPC_MM
