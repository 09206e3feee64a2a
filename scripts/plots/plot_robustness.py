#!/usr/bin/python3
"""Figures of a robustness campaign (the folder `srmpc robustness --out DIR` writes).

    scripts/plots/plot_robustness.py CAMPAIGN_DIR --out PNG_DIR [--srmpc PATH]

Reads CAMPAIGN_DIR/robustness.json, episodes.csv and (if present) trajectories.csv and writes
  robustness_violation_rate.png   share of episodes with a violation per controller, with the
                                  95 % Wilson interval
  robustness_ensemble_size.png    the same for RNMPC_MZ against ensemble size (when the campaign
                                  ran more than one ensemble)
  robustness_margins.png          distribution of the per-episode minimum margin per controller
  robustness_envelope_<env>.png   every episode's plant trajectory on the envelope plane, one
                                  panel per controller, violating episodes in red and their
                                  samples outside the band as black dots (one figure per
                                  envelope, standard and tight)
and PNG_DIR/plots.json listing them (schema srmpc.plots v1: file, group, kind, title, runs).
The envelope curves come from the C++ program (`srmpc envelope --json`); without it the band
parabolas are drawn from robustness.json's `envelopes` and the iso-frequency curves are left out.
Exit codes: 0 ok, 1 bad input (the message names the file), 2 usage, 3 no matplotlib.
"""

import argparse
import csv
import json
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import srmpc_plots as sp  # noqa: E402


def read_rows(path):
    try:
        f = open(path, newline="", encoding="utf-8")
    except OSError as e:
        raise sp.InputError("%s: cannot read: %s" % (path, e.strerror))
    with f:
        reader = csv.DictReader(f)
        for need in ("episode", "controller", "violation_samples", "min_margin_m", "envelope"):
            if need not in (reader.fieldnames or []):
                raise sp.InputError("%s: missing column %s" % (path, need))
        return list(reader)


def read_trajectories(path):
    """{(episode, controller): ([q], [H], min margin, [(q, H) of violating samples])}; {} when
    the file is absent."""
    if not os.path.exists(path):
        return {}
    data = sp.read_csv_columns(path, ("episode", "H_m", "qc_m3h", "margin_m"))
    # the controller column is text: read it separately
    with open(path, newline="", encoding="utf-8") as f:
        reader = csv.reader(f)
        header = next(reader)
        ci = header.index("controller")
        controllers = [row[ci] for row in reader if row]
    out = {}
    for e, c, q, h, m in zip(data["episode"], controllers, data["qc_m3h"], data["H_m"],
                             data["margin_m"]):
        key = (int(e), c)
        qs, hs, mins, bad = out.get(key, ([], [], math.inf, []))
        qs.append(q)
        hs.append(h)
        if m < 0:
            bad.append((q, h))
        out[key] = (qs, hs, min(mins, m), bad)
    return out


def envelope(name, report, srmpc):
    if srmpc:
        try:
            return sp.envelope_from_program(srmpc, name)
        except sp.InputError as e:
            sp.warn(str(e))
    e = report.get("envelopes", {}).get(name, {})
    return {"k_dt": e.get("k_dt", math.nan), "k_ut": e.get("k_ut", math.nan),
            "H_max": e.get("H_max_m"), "name": name, "curves": []}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("campaign")
    ap.add_argument("--out", required=True)
    ap.add_argument("--srmpc", help="the srmpc program (default: $SRMPC_BIN, build*/bin/srmpc)")
    args = ap.parse_args()
    plt = sp.import_pyplot()
    try:
        report = sp.read_json(os.path.join(args.campaign, "robustness.json"))
        rows = read_rows(os.path.join(args.campaign, "episodes.csv"))
        traj = read_trajectories(os.path.join(args.campaign, "trajectories.csv"))
    except sp.InputError as e:
        sp.fail(str(e))
    os.makedirs(args.out, exist_ok=True)
    keys = report["controllers"]
    per = report["per_controller"]
    plots = []

    def add(fig, name, kind, title):
        sp.save(fig, os.path.join(args.out, name))
        plt.close(fig)
        plots.append({"file": name, "group": "robustness", "kind": kind, "title": title,
                      "runs": keys})

    # 1. violation rate with Wilson intervals
    fig, ax = plt.subplots(figsize=(1.2 + 1.1 * len(keys), 3.6))
    rates = [per[k]["violation_episode_rate"] for k in keys]
    lo = [per[k]["violation_episode_rate"] - per[k]["violation_episode_rate_ci95"][0] for k in keys]
    hi = [per[k]["violation_episode_rate_ci95"][1] - per[k]["violation_episode_rate"] for k in keys]
    x = range(len(keys))
    ax.bar(x, rates, color="tab:blue", alpha=0.7)
    ax.errorbar(x, rates, yerr=[lo, hi], fmt="none", ecolor="k", capsize=4)
    ax.set_xticks(list(x))
    ax.set_xticklabels(keys, rotation=30, ha="right")
    ax.set_ylim(0, 1)
    ax.set_ylabel("episodes with a violation")
    ax.set_title("%d episodes, seed %s (95 %% Wilson intervals)" % (report["episodes"], report["seed"]))
    add(fig, "robustness_violation_rate.png", "violation_rate", "Violation rate per controller")

    # 2. against ensemble size
    mz = [k for k in keys if "ensemble" in per[k]]
    if len(mz) > 1:
        fig, ax = plt.subplots(figsize=(4.5, 3.4))
        size = [len(per[k]["ensemble"]) for k in mz]
        r = [per[k]["violation_episode_rate"] for k in mz]
        el = [per[k]["violation_episode_rate"] - per[k]["violation_episode_rate_ci95"][0] for k in mz]
        eh = [per[k]["violation_episode_rate_ci95"][1] - per[k]["violation_episode_rate"] for k in mz]
        ax.errorbar(size, r, yerr=[el, eh], fmt="o-", capsize=4)
        for s, v, k in zip(size, r, mz):
            ax.annotate(k.replace("RNMPC_MZ_", "{") + "}", (s, v), xytext=(4, 4),
                        textcoords="offset points", fontsize=7)
        ax.set_xlabel("RNMPC_MZ constraint ensemble size (zones)")
        ax.set_ylabel("episodes with a violation")
        ax.set_ylim(0, max(0.05, max(per[k]["violation_episode_rate_ci95"][1] for k in mz) * 1.1))
        ax.set_xticks(sorted(set(size)))
        add(fig, "robustness_ensemble_size.png", "ensemble_size", "Violation rate against ensemble size")

    # 3. minimum margins
    margins = {k: [float(r["min_margin_m"]) for r in rows if r["controller"] == k and r.get("finished", "1") == "1"]
               for k in keys}
    fig, ax = plt.subplots(figsize=(1.2 + 1.1 * len(keys), 3.6))
    ax.boxplot([margins[k] or [math.nan] for k in keys], whis=(5, 95), showfliers=True)
    ax.axhline(0.0, color="tab:red", lw=1)
    ax.set_xticks(range(1, len(keys) + 1))
    ax.set_xticklabels(keys, rotation=30, ha="right")
    ax.set_ylabel("per-episode minimum margin [m] (< 0: violation)")
    ax.set_title("whiskers p5-p95")
    add(fig, "robustness_margins.png", "margins", "Minimum margin per episode")

    # 4. trajectories on the envelope plane
    env_of = {}
    for r in rows:
        env_of[int(r["episode"])] = r["envelope"]
    if traj:
        srmpc = sp.find_srmpc(args.srmpc)
        for name in ("standard", "tight"):
            eps = sorted(e for e, v in env_of.items() if v == name)
            if not eps:
                continue
            env = envelope(name, report, srmpc)
            n = len(keys)
            cols = min(n, 3)
            rws = (n + cols - 1) // cols
            fig, axes = plt.subplots(rws, cols, figsize=(4.6 * cols, 3.8 * rws), squeeze=False)
            for i, k in enumerate(keys):
                ax = axes[i // cols][i % cols]
                sp.draw_envelope(ax, env, q_max=5.0, h_top=200.0 if name == "standard" else 140.0)
                nv = 0
                for e in eps:
                    t = traj.get((e, k))
                    if not t:
                        continue
                    bad = t[2] < 0
                    nv += bad
                    ax.plot(t[0], t[1], color="tab:red" if bad else "0.3",
                            lw=0.6 if bad else 0.4, alpha=0.5 if bad else 0.35)
                    if t[3]:
                        ax.plot([p[0] for p in t[3]], [p[1] for p in t[3]], "o", ms=1.8,
                                color="k", alpha=0.8, lw=0)
                ax.set_title("%s, %s envelope: %d of %d episodes violate" % (k, name, nv, len(eps)),
                             fontsize=8)
            for j in range(n, rws * cols):
                axes[j // cols][j % cols].axis("off")
            add(fig, "robustness_envelope_%s.png" % name, "envelope",
                "Trajectories on the %s envelope" % name)
    with open(os.path.join(args.out, "plots.json"), "w", encoding="utf-8") as f:
        json.dump({"schema": "srmpc.plots", "schema_version": 1, "figures": plots}, f, indent=2)
    print("%d figures -> %s" % (len(plots), args.out))
    return sp.EXIT_OK


if __name__ == "__main__":
    sys.exit(main())
