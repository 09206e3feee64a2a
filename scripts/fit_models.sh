#!/usr/bin/env bash
# Regenerates the shipped ESP models (models/): the five campaigns and their NARX data sets with
# fixed seeds, the ten seeded symbolic-regression fits (H and q_c of single, zone1..zone4), the
# Pareto fronts models/fronts/<campaign>_<output>.json and models/manifest.json.
#
#   scripts/fit_models.sh [--out DIR] [--timeout S] [--build DIR] [--work DIR] [--seed S]
#                         [--only LIST]
#
#   --out DIR      where fronts/ and manifest.json go (default: models)
#   --timeout S    wall-clock limit of each fit in seconds (default: 300)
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
timeout=300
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

# 3. The manifest. Every member is picked on the validation split (the test split is left for
# validation proper), with the paper's protocol in mind: one-step accuracy and a free run.
# The nominal of each front: among its members whose validation loss is within 1.5x the lowest,
# the one whose free run over the validation rows (own predictions fed back as <y>_t1, inputs
# from the data) has the lowest NRMSE (% of the measured range); ties go to the lower
# complexity. `srmpc select-nominal` may rewrite the single-zone nominal later. RNMPC_SZ's two
# extra constraint models are other members of the single-zone fronts: the two lowest
# validation losses among members of complexity >= 7 whose validation loss is at most 5x the
# nominal's, whose validation free-run NRMSE is at most 5 %, and whose structure (the infix with
# every number replaced by a placeholder) differs from the nominal's and from each other's;
# without two such members the 5x and 5 % limits are dropped (with a warning). Written
# atomically.
python3 - "$out" "$work/ds" <<'PY'
import csv, json, math, os, re, sys, tempfile
out, ds = sys.argv[1], sys.argv[2]
# The fronts' infix strings are valid Python expressions over these names.
NS = {k: getattr(math, k) for k in ("sin", "cos", "tan", "sinh", "cosh", "tanh", "exp", "log", "sqrt")}
NS.update(square=lambda x: x * x, cube=lambda x: x * x * x, quart=lambda x: x ** 4,
          inv=lambda x: 1.0 / x, sign=lambda x: float((x > 0) - (x < 0)), neg=lambda x: -x, abs=abs)
def front(name):
    with open(os.path.join(out, "fronts", name + ".json")) as f:
        return json.load(f)
def skeleton(infix):
    return re.sub(r"\(?-?[0-9][0-9.e+-]*\)?", "c", infix)
def vloss(m):
    v = m.get("validation_loss")
    return v if v is not None else m["loss"]
free_run_cache = {}
def free_run_nrmse(name, fr, m):
    """Free run of member m over the validation split, NRMSE in % of the measured range."""
    key = (name, m["complexity"])
    if key in free_run_cache: return free_run_cache[key]
    campaign, output = name.split("_")
    with open(os.path.join(ds, campaign, output, "validation.csv")) as f:
        rows = list(csv.reader(f))
    header, rows = rows[0], [[float(v) for v in r] for r in rows[1:]]
    cols = [header.index(c) for c in fr["features"]]
    y = [r[header.index(fr["target"])] for r in rows]
    lag = fr["features"].index(output + "_t1")
    code = compile(m["infix"], name, "eval")
    prev, sse = None, 0.0
    for r, yk in zip(rows, y):
        x = dict(zip(fr["features"], (r[c] for c in cols)))
        if prev is not None: x[fr["features"][lag]] = prev
        try: prev = float(eval(code, NS, x))
        except (ArithmeticError, ValueError): prev = math.inf
        if not math.isfinite(prev): sse = math.inf; break
        sse += (prev - yk) ** 2
    nrmse = 100 * math.sqrt(sse / len(y)) / (max(y) - min(y))
    free_run_cache[key] = nrmse
    return nrmse
def nominal_of(name):
    fr = front(name)
    lowest = min(vloss(m) for m in fr["front"])
    near = [m for m in fr["front"] if vloss(m) <= 1.5 * lowest]
    return min(near, key=lambda m: (free_run_nrmse(name, fr, m), m["complexity"]))
def alternates(name):
    fr = front(name)
    nominal = nominal_of(name)
    chosen = [nominal]
    ranked = sorted((m for m in fr["front"] if m["complexity"] >= 7), key=vloss)
    for loss_limit, nrmse_limit in ((5.0, 5.0), (math.inf, math.inf)):
        for m in ranked:
            if len(chosen) == 3 or vloss(m) > loss_limit * vloss(nominal): break
            if free_run_nrmse(name, fr, m) > nrmse_limit: continue
            if all(skeleton(m["infix"]) != skeleton(x["infix"]) and m["complexity"] != x["complexity"]
                   for x in chosen):
                chosen.append(m)
        if len(chosen) == 3: break
        print(f"[fit_models] warning: {name}: fewer than two alternates within 5x the nominal's "
              "validation loss and 5 % free-run NRMSE; taking the next best", file=sys.stderr)
    if len(chosen) < 3:
        sys.exit(f"fit_models.sh: {name}: fewer than two alternates of complexity >= 7")
    return [m["complexity"] for m in chosen[1:]]
def select(name):
    return {"complexity": nominal_of(name)["complexity"]}
def pair(campaign, zone, sel_h, sel_qc):
    return {"H": {"front": f"fronts/{campaign}_H.json", "select": sel_h},
            "qc": {"front": f"fronts/{campaign}_qc.json", "select": sel_qc}, "zone": zone}
alt_h, alt_qc = alternates("single_H"), alternates("single_qc")
pairs = {"single_nominal": pair("single", 0, select("single_H"), select("single_qc"))}
for i in range(2):
    pairs[f"single_alt{i + 1}"] = pair("single", 0, {"complexity": alt_h[i]}, {"complexity": alt_qc[i]})
for z in range(1, 5):
    pairs[f"zone{z}"] = pair(f"zone{z}", z, select(f"zone{z}_H"), select(f"zone{z}_qc"))
manifest = {
    "schema": "srmpc.models_manifest", "schema_version": 1,
    "inputs": ["f", "zc"], "outputs": ["H", "qc"],
    "pairs": pairs,
    "controllers": {
        "NMPC_SRM": {"nominal": "single_nominal", "constraints": ["single_nominal"]},
        "RNMPC_SZ": {"nominal": "single_nominal",
                     "constraints": ["single_nominal", "single_alt1", "single_alt2"]},
        "RNMPC_MZ": {"zones": {str(z): f"zone{z}" for z in range(1, 5)}},
    },
}
path = os.path.join(out, "manifest.json")
fd, tmp = tempfile.mkstemp(dir=out, prefix=".manifest.json.tmp.")
with os.fdopen(fd, "w") as f:
    json.dump(manifest, f, indent=2)
    f.write("\n")
os.replace(tmp, path)
for p, v in pairs.items():
    print(f"[fit_models] {p}: H complexity {v['H']['select']['complexity']}, "
          f"qc complexity {v['qc']['select']['complexity']}")
print(f"[fit_models] wrote {path}")
PY
echo "[fit_models] done; fit times in $times_file, logs in $work/logs"
