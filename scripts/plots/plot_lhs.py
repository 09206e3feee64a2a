#!/usr/bin/python3
"""Figures of Latin-hypercube excitation campaigns (the folders `srmpc datagen` writes).

    scripts/plots/plot_lhs.py CAMPAIGN_DIR [CAMPAIGN_DIR...] --out PNG_DIR [--srmpc PATH]

A CAMPAIGN_DIR is one campaign folder (holding campaign.csv) or a folder of them
(`srmpc datagen --campaign all --out DIR`). Writes
  lhs_envelope.png      the recorded (q_c, H) of every campaign on the standard envelope
                        (the LHS coverage of the envelope, the paper's envelope figures)
  lhs_input_space.png   the applied (f, Zc) levels with each campaign's box
  lhs_signals_<c>.png   f, Zc, H, q_c against time for campaign <c>
  lhs_boxplots.png      boxplots of f, Zc, H, q_c per campaign over the chronological split
                        of `srmpc narx --split chrono` (--fractions, default 0.5,0.25,0.25)
and PNG_DIR/plots.json (schema srmpc.plots v1). Exit codes as plot_run.py.
"""

import argparse
import json
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import srmpc_plots as sp  # noqa: E402

COLUMNS = ("t_s", "f_Hz", "zc", "H_m", "qc_m3h")
# At most this many points per campaign in the scatter plots (an even stride, so the figure is
# deterministic); the boxplots use every sample.
MAX_SCATTER = 6000


def find_campaigns(paths):
    found = []
    for p in paths:
        if os.path.isfile(os.path.join(p, "campaign.csv")):
            found.append(p)
            continue
        if not os.path.isdir(p):
            raise sp.InputError("%s: not a folder" % p)
        subs = sorted(os.path.join(p, d) for d in os.listdir(p)
                      if os.path.isfile(os.path.join(p, d, "campaign.csv")))
        if not subs:
            raise sp.InputError("%s: no campaign.csv in it or in its sub-folders" % p)
        found.extend(subs)
    return found


class Campaign:
    def __init__(self, folder):
        self.folder = folder
        meta_path = os.path.join(folder, "campaign.json")
        self.meta = sp.read_json(meta_path) if os.path.exists(meta_path) else {}
        self.name = str(self.meta.get("campaign", os.path.basename(os.path.normpath(folder))))
        self.data = sp.read_csv_columns(os.path.join(folder, "campaign.csv"), COLUMNS)
        if not self.data["t_s"]:
            raise sp.InputError("%s: no data rows" % os.path.join(folder, "campaign.csv"))

    def thinned(self, col):
        v = self.data[col]
        stride = max(1, math.ceil(len(v) / MAX_SCATTER))
        return v[::stride]


def parse_fractions(text):
    try:
        parts = [float(x) for x in text.split(",")]
    except ValueError:
        parts = []
    if len(parts) != 3 or any(x < 0 for x in parts) or abs(sum(parts) - 1) > 1e-9:
        sp.fail("--fractions must be three non-negative numbers summing to 1 (got '%s')" % text)
    return parts


def plot_envelope(plt, campaigns, env, path):
    fig, ax = plt.subplots(figsize=(7.0, 5.0))
    sp.draw_envelope(ax, env)
    for i, c in enumerate(campaigns):
        ax.plot(c.thinned("qc_m3h"), c.thinned("H_m"), ls="none", marker=".", ms=2.0,
                alpha=0.5, color="C%d" % i, label=c.name, rasterized=True)
    ax.set_title("LHS coverage of the envelope (recorded outputs)")
    leg = ax.legend(loc="upper right", markerscale=5)
    for h in leg.legend_handles if hasattr(leg, "legend_handles") else leg.legendHandles:
        h.set_alpha(1.0)
    sp.save(fig, path)
    plt.close(fig)


def plot_input_space(plt, campaigns, path):
    fig, ax = plt.subplots(figsize=(6.0, 4.5))
    for i, c in enumerate(campaigns):
        ax.plot(c.thinned("f_Hz"), c.thinned("zc"), ls="none", marker=".", ms=2.0, alpha=0.5,
                color="C%d" % i, label=c.name, rasterized=True)
        box = c.meta.get("box")
        if box:
            ax.add_patch(plt.Rectangle((box["f_min_Hz"], box["zc_min"]),
                                       box["f_max_Hz"] - box["f_min_Hz"],
                                       box["zc_max"] - box["zc_min"], fill=False,
                                       ec="C%d" % i, lw=1.2))
    ax.set_xlabel("f [Hz]")
    ax.set_ylabel("Zc [-]")
    ax.set_title("Applied input levels and campaign boxes")
    ax.legend(loc="best", markerscale=5)
    sp.save(fig, path)
    plt.close(fig)


def plot_signals(plt, c, path):
    fig, axes = plt.subplots(4, 1, figsize=(8.0, 8.0), sharex=True)
    hours = [t / 3600.0 for t in c.data["t_s"]]
    for ax, col, label in zip(axes, ("f_Hz", "zc", "H_m", "qc_m3h"),
                              ("f [Hz]", "Zc [-]", "H [m]", "q_c [m³/h]")):
        ax.plot(hours, c.data[col], lw=0.6, color="C0")
        ax.set_ylabel(label)
    axes[-1].set_xlabel("time [h]")
    axes[0].set_title("Campaign %s: LHS input signal and the plant's response" % c.name)
    sp.save(fig, path)
    plt.close(fig)


def plot_boxplots(plt, campaigns, fractions, path):
    names = ("train", "validation", "test")
    fig, axes = plt.subplots(4, 1, figsize=(max(8.0, 1.2 * len(campaigns) * 3), 10.0))
    for ax, col, label in zip(axes, ("f_Hz", "zc", "H_m", "qc_m3h"),
                              ("f [Hz]", "Zc [-]", "H [m]", "q_c [m³/h]")):
        data, ticks, colors = [], [], []
        for i, c in enumerate(campaigns):
            v = [x for x in c.data[col] if math.isfinite(x)]
            n = len(v)
            cut1 = int(round(fractions[0] * n))
            cut2 = int(round((fractions[0] + fractions[1]) * n))
            for part, (a, b) in zip(names, ((0, cut1), (cut1, cut2), (cut2, n))):
                if b > a:
                    data.append(v[a:b])
                    ticks.append("%s\n%s" % (c.name, part))
                    colors.append("C%d" % i)
        bp = ax.boxplot(data, patch_artist=True, widths=0.6, flierprops={"ms": 2})
        for patch, color in zip(bp["boxes"], colors):
            patch.set_facecolor(color)
            patch.set_alpha(0.45)
        ax.set_xticks(range(1, len(ticks) + 1))
        ax.set_xticklabels(ticks, fontsize=7)
        ax.set_ylabel(label)
    axes[0].set_title("Data distributions per campaign and split (chronological %g/%g/%g)" %
                      tuple(fractions))
    fig.tight_layout()
    sp.save(fig, path)
    plt.close(fig)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("campaigns", nargs="+", metavar="CAMPAIGN_DIR")
    parser.add_argument("--out", required=True, help="folder for the PNG files and plots.json")
    parser.add_argument("--srmpc", help="the srmpc program (for the envelope curves)")
    parser.add_argument("--fractions", default="0.5,0.25,0.25",
                        help="train,validation,test fractions of the chronological split")
    args = parser.parse_args()
    fractions = parse_fractions(args.fractions)
    try:
        campaigns = [Campaign(d) for d in find_campaigns(args.campaigns)]
    except sp.InputError as e:
        sp.fail(str(e))
    plt = sp.import_pyplot()
    srmpc = sp.find_srmpc(args.srmpc)
    os.makedirs(args.out, exist_ok=True)
    try:
        if srmpc:
            env = sp.envelope_from_program(srmpc, "standard")
        else:
            sp.warn("srmpc program not found (--srmpc or $SRMPC_BIN): no envelope figure")
            env = None
    except sp.InputError as e:
        sp.fail(str(e))

    figures = []

    def add(name, kind, title):
        figures.append({"file": name, "group": "lhs", "kind": kind, "title": title,
                        "runs": [c.name for c in campaigns]})

    if env:
        plot_envelope(plt, campaigns, env, os.path.join(args.out, "lhs_envelope.png"))
        add("lhs_envelope.png", "lhs_envelope", "LHS coverage of the envelope")
    plot_input_space(plt, campaigns, os.path.join(args.out, "lhs_input_space.png"))
    add("lhs_input_space.png", "lhs_input_space", "Applied input levels")
    for c in campaigns:
        name = "lhs_signals_%s.png" % "".join(ch if ch.isalnum() or ch in "_-" else "_"
                                             for ch in c.name)
        plot_signals(plt, c, os.path.join(args.out, name))
        add(name, "lhs_signals", "Campaign %s: signals" % c.name)
    plot_boxplots(plt, campaigns, fractions, os.path.join(args.out, "lhs_boxplots.png"))
    add("lhs_boxplots.png", "lhs_boxplots", "Data boxplots")

    tmp = os.path.join(args.out, "plots.json.tmp")
    with open(tmp, "w", encoding="utf-8") as f:
        json.dump({"schema": "srmpc.plots", "schema_version": 1, "figures": figures}, f,
                  indent=2)
    os.replace(tmp, os.path.join(args.out, "plots.json"))
    print("%d figure(s) in %s" % (len(figures), args.out))
    return sp.EXIT_OK


if __name__ == "__main__":
    sys.exit(main())
