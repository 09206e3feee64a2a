#!/usr/bin/env bash
# Configures and builds one CMake preset (default: release), optionally only some targets.
# Usage: scripts/build.sh [preset] [target ...]      e.g. scripts/build.sh release srmpc
set -euo pipefail
cd "$(dirname "$0")/.."
preset="${1:-release}"
shift || true
jobs="${SRMPC_JOBS:-$(nproc)}"
# ccache (when installed) hashes paths relative to the project root, so clones in other folders
# (CI) reuse the objects of an earlier build.
export CCACHE_BASEDIR="${CCACHE_BASEDIR:-$PWD}"
# ... and do not hash the build folder into debug-info builds (asan-ubsan, tsan, fuzz), so those
# hit the cache from another clone too.
export CCACHE_NOHASHDIR="${CCACHE_NOHASHDIR:-1}"
cmake --preset "$preset" >/dev/null
if [ $# -gt 0 ]; then
  cmake --build --preset "$preset" -j "$jobs" --target "$@"
else
  cmake --build --preset "$preset" -j "$jobs"
fi
