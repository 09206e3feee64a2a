#!/usr/bin/python3
"""Validation figures from the folders `srmpc validate --out DIR` writes.

    scripts/plot_validation.py DIR [DIR ...] --out PNGDIR [--samples N] [--sample-time S]

For each DIR (validation.json + validation.csv) it writes, like the paper's figures:
  PNGDIR/<name>_parity.png    measured vs one-step prediction (and free run), with y = x
  PNGDIR/<name>_free_run.png  measured, one-step and free-run time series over the test split
<name> is the folder's name. Values are in physical units (as validation.csv holds them).
Needs only matplotlib (Debian python3-matplotlib); runs headless (Agg backend).
"""
import argparse
import csv
import json
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

UNITS = {"H": "H [m]", "qc": "q_c [m³/h]"}


def read_dir(path):
    meta_path = os.path.join(path, "validation.json")
    csv_path = os.path.join(path, "validation.csv")
    for p in (meta_path, csv_path):
        if not os.path.isfile(p):
            raise SystemExit(f"plot_validation: {p}: no such file (run srmpc validate --out {path})")
    with open(meta_path) as f:
        meta = json.load(f)
    cols = {"t": [], "measured": [], "one_step": [], "free_run": []}
    with open(csv_path, newline="") as f:
        reader = csv.DictReader(f)
        missing = [c for c in cols if c not in (reader.fieldnames or [])]
        if missing:
            raise SystemExit(f"plot_validation: {csv_path}: missing columns {', '.join(missing)}")
        for line, row in enumerate(reader, start=2):
            try:
                for c in cols:
                    cols[c].append(float(row[c]))
            except ValueError as e:
                raise SystemExit(f"plot_validation: {csv_path}:{line}: {e}")
    if not cols["t"]:
        raise SystemExit(f"plot_validation: {csv_path}: no rows")
    return meta, cols


def fmt(v, spec):
    return "n/a" if v is None else format(v, spec)


def parity(name, meta, d, out_dir):
    label = UNITS.get(meta.get("output", ""), meta.get("output", "y"))
    fig, ax = plt.subplots(figsize=(4.8, 4.6))
    ax.scatter(d["measured"], d["one_step"], s=6, alpha=0.6, label="one-step")
    free = [(m, p) for m, p in zip(d["measured"], d["free_run"]) if math.isfinite(p)]
    if free:
        ax.scatter([m for m, _ in free], [p for _, p in free], s=6, alpha=0.4, marker="x", label="free run")
    lo = min(d["measured"] + d["one_step"])
    hi = max(d["measured"] + d["one_step"])
    ax.plot([lo, hi], [lo, hi], "k--", lw=1, label="y = x")
    ax.set_xlabel(f"measured {label}")
    ax.set_ylabel(f"predicted {label}")
    ax.set_title(f"{name}: test MSE {fmt(meta.get('test_mse'), '.3g')} (z-scored)", fontsize=9)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    path = os.path.join(out_dir, f"{name}_parity.png")
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return path


def free_run(name, meta, d, out_dir, samples, sample_time):
    label = UNITS.get(meta.get("output", ""), meta.get("output", "y"))
    n = len(d["t"]) if samples <= 0 else min(samples, len(d["t"]))
    scale, unit = (sample_time / 3600.0, "h") if sample_time > 0 else (1.0, "sample")
    t = [v * scale for v in d["t"][:n]]
    fig, ax = plt.subplots(figsize=(8.0, 3.6))
    ax.plot(t, d["measured"][:n], "k-", lw=1.2, label="measured")
    ax.plot(t, d["one_step"][:n], "-", lw=0.9, label="one-step")
    ax.plot(t, d["free_run"][:n], "--", lw=0.9, label="free run")
    ax.set_xlabel(f"time [{unit}]")
    ax.set_ylabel(label)
    ax.set_title(f"{name}: free-run NRMSE {fmt(meta.get('free_run_nrmse'), '.3g')} %, "
                 f"complexity {meta.get('complexity')}", fontsize=9)
    ax.legend(fontsize=8, loc="best")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    path = os.path.join(out_dir, f"{name}_free_run.png")
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return path


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("dirs", nargs="+", help="folders written by srmpc validate --out")
    ap.add_argument("--out", required=True, help="folder for the PNG files")
    ap.add_argument("--samples", type=int, default=0, help="time series: first N test samples (0 = all)")
    ap.add_argument("--sample-time", type=float, default=30.0,
                    help="seconds per sample for the time axis (0 = sample index)")
    args = ap.parse_args(argv)
    os.makedirs(args.out, exist_ok=True)
    for d in args.dirs:
        name = os.path.basename(os.path.normpath(d))
        meta, data = read_dir(d)
        print(parity(name, meta, data, args.out))
        print(free_run(name, meta, data, args.out, args.samples, args.sample_time))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
