#!/usr/bin/env bash
# Validation data from perturbed plants for `srmpc ensemble select --fronts`: the perturbed
# plants of the first N episodes of a robustness campaign (the campaign's draws of wear,
# viscosity, density, productivity, choke constant and pressures), each recorded as a
# single-zone identification campaign (`srmpc datagen --perturb`) and turned into NARX data sets
# (`srmpc narx`), one folder per plant.
#
#   scripts/perturbed_validation.sh [--plants N] [--seed S] [--samples N] [--config FILE]
#                                   [--build DIR] --out DIR
#
#   --plants N     perturbed plants (default: 8)
#   --seed S       seed of the robustness campaign whose episodes give the plants (default: 7;
#                  use another seed than the campaign that evaluates the selection, so that the
#                  selection never sees the evaluation's plants)
#   --samples N    samples of 30 s recorded per plant (default: 3000)
#   --config FILE  robustness campaign config (default: the built-in ranges)
#   --build DIR    folder holding the srmpc binary (default: build/bin)
#   --out DIR      output: DIR/draws (the draws' campaign), DIR/perturb/plant<i>.json,
#                  DIR/dg/plant<i>/ (datagen), DIR/ds/plant<i>/{H,qc}/ (data sets)
#
# Everything is seeded: datagen of plant i uses seed S * 1000 + i. The recordings are noise-free
# (the envelope is judged on the plant's noise-free outputs).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"

plants=8
seed=7
samples=3000
config=""
build="$root/build/bin"
out=""
usage() { sed -n '2,22p' "$0" | sed 's/^# \{0,1\}//'; }
while [[ $# -gt 0 ]]; do
  case "$1" in
    --plants) plants="$2"; shift 2 ;;
    --seed) seed="$2"; shift 2 ;;
    --samples) samples="$2"; shift 2 ;;
    --config) config="$2"; shift 2 ;;
    --build) build="$2"; shift 2 ;;
    --out) out="$2"; shift 2 ;;
    -h|--help) usage; exit 0 ;;
    *) echo "perturbed_validation.sh: unknown argument '$1'" >&2; usage >&2; exit 2 ;;
  esac
done
if [[ -z "$out" ]]; then
  echo "perturbed_validation.sh: --out is required" >&2; usage >&2; exit 2
fi
for v in "$plants" "$seed" "$samples"; do
  if ! [[ "$v" =~ ^[0-9]+$ ]] || [[ "$v" -lt 1 ]]; then
    echo "perturbed_validation.sh: --plants, --seed and --samples must be positive integers, got '$v'" >&2
    exit 2
  fi
done
srmpc="$build/srmpc"
if [[ ! -x "$srmpc" ]]; then
  echo "perturbed_validation.sh: no srmpc binary at $srmpc (build first: scripts/build.sh release)" >&2
  exit 1
fi
if [[ -e "$out" ]]; then
  echo "perturbed_validation.sh: $out exists; choose a new --out" >&2
  exit 1
fi
mkdir -p "$out/perturb" "$out/dg" "$out/ds"

# 1. The draws: a campaign of N episodes with the cheapest SR controller (its results are not
# used, only the drawn plants in episodes.csv).
cfg=()
[[ -n "$config" ]] && cfg=(--config "$config")
"$srmpc" robustness --episodes "$plants" --seed "$seed" --controllers NMPC_SRM "${cfg[@]}" \
  --threads 2 --no-trajectories --out "$out/draws" >"$out/draws.log"

# 2. One perturbation file per plant. episodes.csv holds the perturbed values; the factors are
# relative to the nominal constants of docs/plant.md (mu 0.012 Pa s, rho 836.8898 kg/m3,
# IP 2.7e-8 m3/(s Pa), k_c 3.10049373466703e-6, p_r 2.1788e5 Pa, p_m 1.3394e4 Pa).
awk -F, -v dir="$out/perturb" '
  NR == 1 { for (i = 1; i <= NF; ++i) col[$i] = i; next }
  {
    f = sprintf("%s/plant%d.json", dir, $col["episode"])
    printf "{\"wear\": %.17g, \"mu_scale\": %.17g, \"rho_scale\": %.17g, \"IP_scale\": %.17g, ", \
      $col["wear"], $col["mu_Pa_s"] / 0.012, $col["rho_kg_m3"] / 836.8898, $col["IP"] / 2.7e-8 > f
    printf "\"kc_scale\": %.17g, \"dpr_Pa\": %.17g, \"dpm_Pa\": %.17g}\n", \
      $col["k_c"] / 3.10049373466703e-6, $col["pr_Pa"] - 2.1788e5, $col["pm_Pa"] - 1.3394e4 > f
    close(f)
  }' "$out/draws/episodes.csv"

# 3. Record and build the data sets.
for ((i = 0; i < plants; ++i)); do
  "$srmpc" datagen --campaign single --perturb "$out/perturb/plant$i.json" --samples "$samples" \
    --seed $((seed * 1000 + i)) --threads 2 --quiet --out "$out/dg/plant$i" >"$out/dg/plant$i.json"
  "$srmpc" narx --campaign-dir "$out/dg/plant$i/single" --out "$out/ds/plant$i" --threads 2 \
    >"$out/ds/plant$i.txt"
done
echo "perturbed_validation.sh: $plants plants in $out/ds (srmpc ensemble select --validation $out/ds ...)"
