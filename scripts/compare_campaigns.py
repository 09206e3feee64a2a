#!/usr/bin/python3
"""Paired comparison of two robustness campaigns with the same seed (`srmpc robustness`).

    scripts/compare_campaigns.py A_DIR B_DIR [--json]

For every controller key present in both A_DIR/episodes.csv and B_DIR/episodes.csv, over the
episodes finished in both: episodes with a violation in A only, in B only, in both, in neither,
and the exact two-sided McNemar p-value (the same definition as robustness.json). Because the
set-points, envelope and events of an episode come from their own streams (docs/robustness.md),
two campaigns that differ only in the plant's ranges (e.g. `--config` without mismatch) meet the
same scenarios episode by episode; episodes whose set-points differ (a set-point redrawn in one
campaign only) are left out and counted. Exit codes: 0 ok, 1 bad input.
"""

import argparse
import csv
import json
import math
import os
import sys


def read(path):
    try:
        with open(os.path.join(path, "episodes.csv"), newline="", encoding="utf-8") as f:
            return {(int(r["episode"]), r["controller"]): r for r in csv.DictReader(f)}
    except (OSError, KeyError, ValueError) as e:
        print("error: %s/episodes.csv: %s" % (path, e), file=sys.stderr)
        sys.exit(1)


def mcnemar(b, c):
    n = b + c
    if n == 0:
        return 1.0
    return min(1.0, 2.0 * sum(math.comb(n, i) for i in range(min(b, c) + 1)) / 2.0 ** n)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("a")
    ap.add_argument("b")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    a, b = read(args.a), read(args.b)
    keys = sorted({k for _, k in a} & {k for _, k in b})
    out = []
    for key in keys:
        only_a = only_b = both = neither = skipped = 0
        for (e, k), ra in a.items():
            if k != key or (e, k) not in b:
                continue
            rb = b[(e, k)]
            if ra["finished"] != "1" or rb["finished"] != "1":
                continue
            if ra["setpoints"] != rb["setpoints"]:
                skipped += 1
                continue
            va, vb = int(ra["violation_samples"]) > 0, int(rb["violation_samples"]) > 0
            only_a += va and not vb
            only_b += vb and not va
            both += va and vb
            neither += not va and not vb
        n = only_a + only_b + both + neither
        out.append({"controller": key, "episodes": n, "skipped_different_setpoints": skipped,
                    "rate_a": (only_a + both) / n if n else 0.0,
                    "rate_b": (only_b + both) / n if n else 0.0,
                    "only_a_violates": only_a, "only_b_violates": only_b,
                    "both_violate": both, "neither_violates": neither,
                    "mcnemar_p": mcnemar(only_a, only_b)})
    if args.json:
        print(json.dumps(out, indent=2))
        return 0
    print("| controller | episodes | rate A | rate B | only A | only B | both | neither | McNemar p | skipped |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for r in out:
        print("| %s | %d | %.3f | %.3f | %d | %d | %d | %d | %.4g | %d |" % (
            r["controller"], r["episodes"], r["rate_a"], r["rate_b"], r["only_a_violates"],
            r["only_b_violates"], r["both_violate"], r["neither_violates"], r["mcnemar_p"],
            r["skipped_different_setpoints"]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
