#!/usr/bin/env bash
# Fails when a tracked C or C++ file (the C runtime templates of codegen/ included) differs from
# what clang-format makes of it with .clang-format.
# Usage: scripts/check_format.sh          (check; exit 1 and the first differences on failure)
#        scripts/check_format.sh --fix    (rewrite the files in place)
# The project is formatted with Debian's clang-format (version 14); another major version may
# format some constructs differently.
set -euo pipefail
cd "$(dirname "$0")/.."
command -v clang-format >/dev/null || scripts/install_deps.sh
mapfile -t files < <(git ls-files '*.cpp' '*.h' '*.cc' '*.hpp' '*.c')
if [ "${1:-}" = "--fix" ]; then
  clang-format -i "${files[@]}"
  echo "[format] formatted ${#files[@]} files"
  exit 0
fi
if ! out="$(clang-format --dry-run -Werror "${files[@]}" 2>&1)"; then
  printf '%s\n' "$out" | head -40 >&2
  echo "[format] FAILED: $(printf '%s\n' "$out" | grep -c 'error:') places differ from .clang-format;" \
       "run scripts/check_format.sh --fix" >&2
  exit 1
fi
echo "[format] ${#files[@]} files match .clang-format"
