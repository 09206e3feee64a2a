#!/usr/bin/env bash
# The README's test command: installs what is missing, builds Release and runs the test suite.
# Usage: scripts/test.sh [preset] [extra ctest args...]   (preset: release | debug | asan-ubsan)
set -euo pipefail
cd "$(dirname "$0")/.."
preset="${1:-release}"
shift || true
scripts/install_deps.sh
scripts/build.sh "$preset"
ctest --preset "$preset" "$@"
