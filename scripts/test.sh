#!/usr/bin/env bash
# The README's test command: installs what is missing, builds Release and runs the test suite.
# Usage: scripts/test.sh [preset] [extra ctest args...]   (preset: release | debug | asan-ubsan)
#
# Fails when ctest fails (its exit code is kept), and also when ctest reports a test as
# "Skipped" (a GTEST_SKIP) whose name matches no entry of tests/optional_tests.txt: on a machine
# set up by scripts/install_deps.sh only the tests listed there may skip.
set -euo pipefail
cd "$(dirname "$0")/.."
preset="${1:-release}"
shift || true
scripts/install_deps.sh
scripts/build.sh "$preset"

junit="$(mktemp "${TMPDIR:-/tmp}/srmpc_ctest.XXXXXX")"
trap 'rm -f "$junit"' EXIT
rc=0
ctest --preset "$preset" --output-junit "$junit" "$@" || rc=$?

# The allow-list for this preset: "#" comments and blank lines dropped, "@<preset> " entries kept
# only for this preset (without the prefix).
allowed=()
while IFS= read -r line || [ -n "$line" ]; do
  line="${line%%#*}"
  line="$(printf '%s' "$line" | sed -e 's/^[[:space:]]*//' -e 's/[[:space:]]*$//')"
  [ -z "$line" ] && continue
  if [[ "$line" == @* ]]; then
    [[ "$line" == "@$preset "* ]] || continue
    line="$(printf '%s' "${line#"@$preset "}" | sed -e 's/^[[:space:]]*//')"
  fi
  allowed+=("$line")
done < tests/optional_tests.txt

# Skipped tests are the <testcase ... status="notrun"> elements of the JUnit file (a DISABLED
# test has status "disabled" and is not a skip).
unexpected=()
while IFS= read -r name; do
  [ -z "$name" ] && continue
  ok=0
  for re in "${allowed[@]+"${allowed[@]}"}"; do
    if printf '%s\n' "$name" | grep -Eq -- "$re"; then ok=1; break; fi
  done
  if [ "$ok" -eq 1 ]; then
    echo "[test] skipped, allowed by tests/optional_tests.txt: $name"
  else
    unexpected+=("$name")
  fi
done < <(sed -n 's/^[[:space:]]*<testcase name="\([^"]*\)".* status="notrun">.*$/\1/p' "$junit" |
         sed -e 's/&lt;/</g' -e 's/&gt;/>/g' -e 's/&quot;/"/g' -e "s/&apos;/'/g" -e 's/&amp;/\&/g')

if [ ${#unexpected[@]} -gt 0 ]; then
  echo "[test] FAILED: ${#unexpected[@]} test(s) skipped that tests/optional_tests.txt does not allow:" >&2
  printf '  %s\n' "${unexpected[@]}" >&2
  echo "[test] (run scripts/install_deps.sh, or see tests/optional_tests.txt)" >&2
  if [ "$rc" -eq 0 ]; then rc=1; fi
fi
exit "$rc"
