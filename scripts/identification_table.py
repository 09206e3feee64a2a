#!/usr/bin/python3
"""The identification table: for each of the ten shipped fronts, the manifest's member validated
on a data-set tree (normally fresh data of a seed no fit saw), beside the least-squares increment
polynomials fitted on that tree's training rows and the paper's test MSE.

    scripts/identification_table.py --srmpc build/bin/srmpc --manifest models/manifest.json \
        --datasets DS_ROOT [--json OUT.json]

DS_ROOT holds <campaign>/<output>/ folders as written by `srmpc narx`. Every number comes from
`srmpc validate --json` and `srmpc baseline --json`; this script only runs them and lays the
results out as a Markdown table. Exit codes: 0 ok, 1 a command failed, 2 usage.
"""

import argparse
import json
import os
import subprocess
import sys

# The paper's test MSE targets (z-scored outputs): single-zone H and q_c, and every zone model.
PAPER = {"single_H": 4.06e-5, "single_qc": 2.45e-4}
for z in range(1, 5):
    PAPER["zone%d_H" % z] = 1.1e-5
    PAPER["zone%d_qc" % z] = 9e-6
PAIRS = [("single", "single_nominal")] + [("zone%d" % z, "zone%d" % z) for z in range(1, 5)]


def run_json(cmd):
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit("identification_table: %s failed: %s" % (" ".join(cmd), r.stderr.strip()))
    return json.loads(r.stdout)


def constants_of(member):
    """Free constants of a member: its sub-expressions' and parameters' for a templated one."""
    t = member.get("template")
    if t:
        return sum(len(s["constants"]) for s in t["subexpressions"]) + len(t.get("parameters", []))
    return len(member["constants"])


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--srmpc", required=True)
    p.add_argument("--manifest", required=True)
    p.add_argument("--datasets", required=True)
    p.add_argument("--json")
    a = p.parse_args()
    manifest = json.load(open(a.manifest))
    base = os.path.dirname(os.path.abspath(a.manifest))
    rows = []
    for campaign, pair in PAIRS:
        for output in ("H", "qc"):
            spec = manifest["pairs"][pair][output]
            front_path = os.path.join(base, spec["front"])
            complexity = spec["select"]["complexity"]
            ds = os.path.join(a.datasets, campaign, output)
            v = run_json([a.srmpc, "validate", "--front", front_path, "--dataset", ds,
                          "--complexity", str(complexity), "--json"])
            b = run_json([a.srmpc, "baseline", "--dataset", ds, "--json"])
            poly = {x["degree"]: x["test_mse"] for x in b["baselines"]}
            member = [m for m in json.load(open(front_path))["front"]
                      if m["complexity"] == complexity][0]
            name = "%s_%s" % (campaign, output)
            rows.append({"fit": name, "complexity": complexity, "constants": constants_of(member),
                         "test_mse": v["test_mse"], "free_run_nrmse": v["free_run_nrmse"],
                         "quadratic_mse": poly.get(2), "cubic_mse": poly.get(3),
                         "paper_mse": PAPER[name], "templated": bool(member.get("template")),
                         "equation": member.get("template", {}).get("definitions") or member["infix"]})
    print("| fit | complexity | constants | test MSE | paper | ≤ paper | LS quadratic | LS cubic "
          "| ≤ quadratic | free-run NRMSE % |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        print("| %s | %d | %d | %.3g | %.3g | %s | %.3g | %.3g | %s | %.2f |" % (
            r["fit"], r["complexity"], r["constants"], r["test_mse"], r["paper_mse"],
            "yes" if r["test_mse"] <= r["paper_mse"] else "**no**", r["quadratic_mse"],
            r["cubic_mse"], "yes" if r["test_mse"] <= r["quadratic_mse"] else "**no**",
            r["free_run_nrmse"]))
    if a.json:
        with open(a.json, "w") as f:
            json.dump(rows, f, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
