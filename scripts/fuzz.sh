#!/usr/bin/env bash
# Builds the libFuzzer targets (fuzz/, clang with ASan + UBSan: the `fuzz` preset) and runs each
# for a fixed time on a scratch copy of its seed corpus (fuzz/corpus/<target>/). A crash, a leak,
# a sanitizer report, an input taking over 10 s or using over 2 GB fails the run; libFuzzer saves
# the input as build-fuzz/artifacts/<target>-crash-<hash> (reproduce: build-fuzz/fuzz/<target> FILE).
# Usage: scripts/fuzz.sh [SECONDS_PER_TARGET] [TARGET...]   (default 30 s, every target)
set -euo pipefail
cd "$(dirname "$0")/.."
seconds="${1:-30}"
shift || true
targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then
  targets=(fuzz_csv fuzz_infix fuzz_front_json fuzz_manifest_json fuzz_qp_json fuzz_scenario_json
           fuzz_dataset_json fuzz_campaign_json fuzz_checkpoint_json fuzz_study_json)
fi
scripts/install_deps.sh
scripts/build.sh fuzz "${targets[@]}"
mkdir -p build-fuzz/artifacts
scratch="$(mktemp -d "${TMPDIR:-/tmp}/srmpc_fuzz.XXXXXX")"
trap 'rm -rf "$scratch"' EXIT
failed=()
for t in "${targets[@]}"; do
  seeds="fuzz/corpus/${t#fuzz_}"
  mkdir -p "$scratch/$t"
  cp "$seeds"/* "$scratch/$t/" 2>/dev/null || true
  echo "[fuzz] $t: ${seconds} s on $(ls "$scratch/$t" | wc -l) seed(s)"
  if ! ASAN_OPTIONS="detect_leaks=1:abort_on_error=1" UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1" \
      "build-fuzz/fuzz/$t" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
      -max_len=65536 -print_final_stats=1 -artifact_prefix="build-fuzz/artifacts/$t-" \
      "$scratch/$t" > "$scratch/$t.log" 2>&1; then
    failed+=("$t")
    tail -40 "$scratch/$t.log" >&2
  else
    grep -E '^stat::number_of_executed_units|^stat::new_units_added' "$scratch/$t.log" | tr '\n' ' '
    echo
  fi
done
if [ ${#failed[@]} -gt 0 ]; then
  echo "[fuzz] FAILED: ${failed[*]} (inputs in build-fuzz/artifacts/)" >&2
  exit 1
fi
echo "[fuzz] ${#targets[@]} target(s), no crash"
