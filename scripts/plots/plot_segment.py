#!/usr/bin/python3
"""A close look at part of one or more closed-loop runs: outputs against the nominal model's
one-step predictions, and the commanded inputs, over a sample range.

    scripts/plots/plot_segment.py RUN_DIR [RUN_DIR...] --from K0 [--to K1] --out FIGURE.png
                                  [--label NAME ...]

Panels: q_c and H of the plant (solid) with the nominal model's one-step prediction of the same
sample (dotted) and the set-point; the commanded f and Zc. This is the figure that shows a
limit cycle's mechanism: when the plant answers a move with a much larger step than the model
predicted, the offset-free correction flips sign every sample. Columns are read by header name
(samples.csv of `srmpc scenario`). Exit codes: 0 ok, 1 bad input, 2 usage, 3 no matplotlib.
"""

import argparse
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import srmpc_plots as sp  # noqa: E402

COLUMNS = ("k", "H_m", "qc_m3h", "H_nominal_m", "qc_nominal_m3h", "H_sp_m", "qc_sp_m3h",
           "f_cmd_Hz", "zc_cmd")


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("runs", nargs="+", metavar="RUN_DIR")
    parser.add_argument("--from", dest="k0", type=int, required=True, help="first sample")
    parser.add_argument("--to", dest="k1", type=int, help="last sample (default: the end)")
    parser.add_argument("--label", action="append", help="legend name per run (in order)")
    parser.add_argument("--out", required=True, help="PNG file to write")
    args = parser.parse_args()
    if args.label and len(args.label) != len(args.runs):
        parser.error("give one --label per run")

    data = []
    try:
        for d in args.runs:
            data.append(sp.read_csv_columns(os.path.join(d, "samples.csv"), COLUMNS))
    except sp.InputError as e:
        sp.fail(str(e))
    plt = sp.import_pyplot()
    fig, axes = plt.subplots(4, 1, figsize=(8.0, 8.0), sharex=True)
    panels = (("qc_m3h", "qc_nominal_m3h", "qc_sp_m3h", "q_c [m³/h]"),
              ("H_m", "H_nominal_m", "H_sp_m", "H [m]"),
              ("f_cmd_Hz", None, None, "f commanded [Hz]"),
              ("zc_cmd", None, None, "Zc commanded [-]"))
    for i, (run, cols) in enumerate(zip(args.runs, data)):
        label = args.label[i] if args.label else os.path.basename(run.rstrip("/"))
        keep = [j for j, k in enumerate(cols["k"])
                if k >= args.k0 and (args.k1 is None or k <= args.k1)]
        if not keep:
            sp.fail("%s: no sample in the range" % run)
        k = [cols["k"][j] for j in keep]
        for ax, (col, pred, sp_col, ylabel) in zip(axes, panels):
            ax.plot(k, [cols[col][j] for j in keep], color="C%d" % i, lw=1.2,
                    label=label + (" plant" if pred else ""))
            if pred:
                ax.plot(k, [cols[pred][j] for j in keep], color="C%d" % i, lw=0.9, ls=":",
                        label=label + " nominal one-step prediction")
            if sp_col and i == 0:
                ax.plot(k, [cols[sp_col][j] for j in keep], color="black", lw=0.8, ls="--",
                        label="set-point")
            ax.set_ylabel(ylabel)
    axes[0].legend(loc="best", fontsize=7)
    axes[-1].set_xlabel("sample k")
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    sp.save(fig, args.out)
    print("wrote %s" % args.out)
    return sp.EXIT_OK


if __name__ == "__main__":
    sys.exit(main())
