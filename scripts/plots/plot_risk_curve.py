#!/usr/bin/python3
"""The risk–performance curve of a calibrated manifest (the folder `srmpc risk-curve --out DIR`).

    scripts/plots/plot_risk_curve.py CURVE_DIR --out PNG

Reads CURVE_DIR/risk_curve.json and draws two panels against the risk EPS asked (log scale):
the measured violation-episode rate with its 95 % Wilson interval, the line rate = EPS (the
calibration holds on and below it) and the paper form's and the estimator's rates as horizontal
references; and the paired IAE ratio of H against the paper form.
Exit codes: 0 ok, 1 bad input (the message names the file), 2 usage, 3 no matplotlib.
"""

import argparse
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import srmpc_plots as sp  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("curve")
    ap.add_argument("--out", required=True)
    args = ap.parse_args()
    plt = sp.import_pyplot()
    try:
        report = sp.read_json(os.path.join(args.curve, "risk_curve.json"))
        if report.get("schema") != "srmpc.risk_curve":
            raise sp.InputError("%s: not a srmpc.risk_curve file" % args.curve)
        rows = [r for r in report["curve"] if r["risk"] > 0]
        ref = {r["key"]: r for r in report["curve"] if r["risk"] == 0}
        paper = report["aggregate"]["per_controller"]["paper"]
    except (sp.InputError, KeyError, TypeError) as e:
        sp.fail(str(e))
    if not rows:
        sp.fail("%s: the curve has no risk" % args.curve)
    eps = [r["risk"] for r in rows]
    rate = [r["violation_episode_rate"] for r in rows]
    lo = [r["violation_episode_rate"] - r["violation_episode_rate_ci95"][0] for r in rows]
    hi = [r["violation_episode_rate_ci95"][1] - r["violation_episode_rate"] for r in rows]
    fig, (a, b) = plt.subplots(1, 2, figsize=(9, 3.6))
    a.errorbar(eps, rate, yerr=[lo, hi], fmt="o-", capsize=4, label="calibrated")
    grid = [min(eps) * 0.8, max(eps) * 1.25]
    a.plot(grid, grid, "k--", lw=1, label="rate = EPS")
    a.axhline(paper["violation_episode_rate"], color="tab:red", lw=1, label="paper form")
    if "estimator" in ref:
        a.axhline(ref["estimator"]["violation_episode_rate"], color="tab:orange", lw=1, ls=":",
                  label="estimator alone")
    a.set_xscale("log")
    a.set_xlabel("risk EPS asked")
    a.set_ylabel("episodes with a violation")
    a.set_ylim(0, max(0.05, paper["violation_episode_rate_ci95"][1] * 1.1))
    a.legend(fontsize=7, loc="upper left")
    a.set_title("%d fresh episodes (seed %s)" % (report["episodes"], report["evaluation_seed"]),
                fontsize=9)
    b.plot(eps, [r["iae_H_ratio_vs_paper"] for r in rows], "o-")
    b.axhline(1.0, color="k", lw=1)
    b.set_xscale("log")
    b.set_xlabel("risk EPS asked")
    b.set_ylabel("mean IAE of H / paper form's")
    b.set_title("tracking, paired on the same episodes", fontsize=9)
    fig.tight_layout()
    sp.save(fig, args.out)
    plt.close(fig)


if __name__ == "__main__":
    main()
