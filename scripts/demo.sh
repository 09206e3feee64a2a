#!/usr/bin/env bash
# The README's main command: installs what is missing, builds Release, and runs the main job on
# shipped defaults. Until the controller lands, the main job is a plant step-response study
# (a table on the terminal and build/demo/step_response.csv).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install_deps.sh
scripts/build.sh release
mkdir -p build/demo
build/bin/srmpc step-response --out build/demo/step_response.csv
