#!/usr/bin/env bash
# Regenerates the shipped ESP models (models/): the five campaigns and their NARX data sets with
# fixed seeds, the ten seeded symbolic-regression fits (H and q_c of single, zone1..zone4), the
# Pareto fronts models/fronts/<campaign>_<output>.json and models/manifest.json.
#
#   scripts/fit_models.sh [--out DIR] [--timeout S] [--build DIR] [--work DIR] [--seed S]
#                         [--only LIST]
#
#   --out DIR      where fronts/ and manifest.json go (default: models)
#   --timeout S    wall-clock limit of each fit in seconds (default: 210, the shipped fits)
#   --build DIR    folder holding the srmpc binary (default: build/bin)
#   --work DIR     data sets, logs, checkpoints and CSV tables (default: build-fit_models)
#   --seed S       seed of every fit (default: 1); the data always use datagen's seed 1
#   --only LIST    comma-separated fits to run, e.g. zone1_H,single_qc (default: all ten);
#                  the manifest is rewritten from whatever fronts exist in DIR/fronts
#
# Search options: models/fit_options.json, overridden per fit by models/fit_options_<output>.json
# or models/fit_options_<campaign>_<output>.json when present (the most specific file wins).
# Fits run one after another with --threads 2. The fronts are deterministic for a given seed
# only when a fit ends before --timeout (see docs/sr_engine.md, "Determinism"); with a
# wall-clock stop the result depends on the machine's speed and load.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
cd "$root"

out="models"
timeout=210
build="build/bin"
work="build-fit_models"
seed=1
only=""

usage() { sed -n '2,20p' "$0" | sed 's/^# \{0,1\}//'; }
while [[ $# -gt 0 ]]; do
  case "$1" in
    --out) out="$2"; shift 2 ;;
    --timeout) timeout="$2"; shift 2 ;;
    --build) build="$2"; shift 2 ;;
    --work) work="$2"; shift 2 ;;
    --seed) seed="$2"; shift 2 ;;
    --only) only="$2"; shift 2 ;;
    -h|--help) usage; exit 0 ;;
    *) echo "fit_models.sh: unknown argument '$1'" >&2; usage >&2; exit 2 ;;
  esac
done

srmpc="$build/srmpc"
if [[ ! -x "$srmpc" ]]; then
  echo "fit_models.sh: no srmpc binary at $srmpc (build first: scripts/build.sh release)" >&2
  exit 1
fi
if ! [[ "$timeout" =~ ^[0-9]+$ ]] || [[ "$timeout" -lt 1 ]]; then
  echo "fit_models.sh: --timeout must be a positive integer (seconds), got '$timeout'" >&2
  exit 2
fi
options_dir="$root/models"
if [[ ! -f "$options_dir/fit_options.json" ]]; then
  echo "fit_models.sh: missing $options_dir/fit_options.json" >&2
  exit 1
fi

mkdir -p "$work" "$out/fronts" "$work/logs" "$work/csv" "$work/checkpoints"

# 1. Data: datagen and narx with their default (fixed) seeds, exactly as docs/narx.md describes.
echo "[fit_models] regenerating the campaigns and data sets in $work"
"$srmpc" datagen --campaign all --out "$work/dg" --seed 1 --threads 2 --quiet >"$work/logs/datagen.json"
"$srmpc" narx --campaign-dir "$work/dg" --out "$work/ds" --threads 2 >"$work/logs/narx.txt"

# 2. The ten fits, one after another.
campaigns=(single zone1 zone2 zone3 zone4)
outputs=(H qc)
times_file="$work/fit_times.tsv"
[[ -f "$times_file" ]] || printf 'fit\tseconds\tstatus\n' >"$times_file"
for c in "${campaigns[@]}"; do
  for o in "${outputs[@]}"; do
    name="${c}_${o}"
    if [[ -n "$only" && ",$only," != *",$name,"* ]]; then continue; fi
    opts="$options_dir/fit_options.json"
    [[ -f "$options_dir/fit_options_${o}.json" ]] && opts="$options_dir/fit_options_${o}.json"
    [[ -f "$options_dir/fit_options_${name}.json" ]] && opts="$options_dir/fit_options_${name}.json"
    echo "[fit_models] $name: options $(basename "$opts"), seed $seed, timeout ${timeout}s ($(date -u +%H:%M:%S) UTC, load $(cut -d' ' -f1-3 /proc/loadavg))"
    start=$(date +%s.%N)
    status=ok
    if ! "$srmpc" fit --dataset "$work/ds/$c/$o" --target "${o}_t0" --options "$opts" \
        --seed "$seed" --threads 2 --timeout "$timeout" --out "$out/fronts/$name.json" \
        --csv "$work/csv/$name.csv" --checkpoint "$work/checkpoints/$name.checkpoint.json" \
        --progress-interval 30 >"$work/logs/$name.txt" 2>"$work/logs/$name.log"; then
      status=failed
    fi
    end=$(date +%s.%N)
    secs=$(awk -v a="$start" -v b="$end" 'BEGIN { printf "%.1f", b - a }')
    printf '%s\t%s\t%s\n' "$name" "$secs" "$status" >>"$times_file"
    echo "[fit_models] $name: $status in ${secs}s"
    if [[ "$status" != ok ]]; then
      echo "fit_models.sh: fit $name failed, see $work/logs/$name.log" >&2
      exit 1
    fi
  done
done

# 3. The manifest, by `srmpc manifest build` (docs/rnmpc.md, "Building the manifest"): every
# member is picked on the validation split (the test split is left for validation proper). The
# nominal of each front: among its members whose validation loss is within 1.5x the lowest, the
# one whose free run over the validation rows has the lowest NRMSE; ties go to the lower
# complexity. The zone pairs: the extrapolation rule (members within 3x the lowest in-zone loss
# and 5 % in-zone free run; the lowest 8-step prediction error over the single-zone validation
# rows, i.e. the whole envelope, where RNMPC_MZ uses every zone model). RNMPC_SZ's two extra
# constraint pairs: the lowest validation losses among
# single-zone members of complexity >= 7 within 5x the nominal's loss and 5 % free-run NRMSE,
# structurally different from the nominal and each other (limits dropped, with a warning, when
# too few qualify). `srmpc select-nominal` may rewrite the single-zone nominal later. Written
# atomically.
echo "[fit_models] writing $out/manifest.json"
"$srmpc" manifest build --fronts "$out/fronts" --datasets "$work/ds" --out "$out/manifest.json" \
  | sed 's/^/[fit_models] /'
echo "[fit_models] done; fit times in $times_file, logs in $work/logs"
