#!/usr/bin/python3
"""Figures of closed-loop runs (the folders `srmpc scenario --out DIR` writes).

    scripts/plots/plot_run.py RUN_DIR [RUN_DIR...] --out PNG_DIR [--srmpc PATH]

Runs of the same scenario share axes (the controllers side by side, as in the paper's
figures); each scenario gets
  scenario_<id>_envelope.png    trajectory in the (q_c, H) plane on the envelope
  scenario_<id>_timeseries.png  H, q_c, f, Zc against time with set-points and limits
  scenario_<id>_constraints.png the band margin of each constraint model's prediction, per run
                                (from the H_pred_<model>/qc_pred_<model> columns, if logged)
  scenario_<id>_solve_time.png  per-iteration solve time (log axis)
  scenario_<id>_cost.png        stage cost per iteration and its running sum (if logged)
and PNG_DIR/plots.json lists them (a folder without samples.csv is skipped with a warning) (schema srmpc.plots v1: file, group, kind, title, runs),
which `srmpc report` reads to embed them. Columns are read by header name; extra ones are
ignored. Exit codes: 0 ok, 1 bad input (the message names the file), 2 usage, 3 no matplotlib.
"""

import argparse
import math
import os
import re
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import srmpc_plots as sp  # noqa: E402

REQUIRED = ("t_s", "H_m", "qc_m3h")
OPTIONAL = ("k", "H_sp_m", "qc_sp_m3h", "f_cmd_Hz", "zc_cmd", "f_applied_Hz", "zc_applied",
            "H_lower_m", "H_upper_m", "margin_m", "solve_time_ms", "sqp_iterations",
            "stage_cost", "fallback")


class Run:
    def __init__(self, folder):
        self.folder = folder
        self.summary = sp.read_json(os.path.join(folder, "summary.json"))
        if not isinstance(self.summary, dict):
            raise sp.InputError("%s: not a JSON object" % os.path.join(folder, "summary.json"))
        scen = os.path.join(folder, "scenario.json")
        self.scenario = sp.read_json(scen) if os.path.exists(scen) else {}
        csv_path = os.path.join(folder, "samples.csv")
        # The constraint traces: H_pred_<model>, qc_pred_<model> for each constraint model.
        with open(csv_path, encoding="utf-8") as f:
            header = [c.strip() for c in f.readline().split(",")]
        self.trace_models = [c[len("H_pred_"):] for c in header
                             if c.startswith("H_pred_") and "qc_pred_" + c[len("H_pred_"):] in header]
        traces = [p + m for m in self.trace_models for p in ("H_pred_", "qc_pred_")]
        self.samples = sp.read_csv_columns(csv_path, REQUIRED, OPTIONAL + tuple(traces))
        self.group = str(self.summary.get("scenario", self.scenario.get("id", "?")))
        label = str(self.summary.get("controller", os.path.basename(folder.rstrip("/"))))
        ensemble = self.summary.get("ensemble") or []
        if ensemble:
            label += " [%s]" % ",".join(str(z) for z in ensemble)
        solver = self.summary.get("solver")
        if solver and solver != "sqp":
            label += " (%s)" % solver
        self.label = label

    def col(self, name):
        return self.samples.get(name)

    def minutes(self):
        return [t / 60.0 for t in self.samples["t_s"]]


def unique_labels(runs):
    seen = {}
    for r in runs:
        seen.setdefault(r.label, []).append(r)
    for label, same in seen.items():
        if len(same) > 1:
            for r in same:
                r.label = "%s — %s" % (label, os.path.basename(os.path.normpath(r.folder)))


def positive(values):
    # Log axes cannot show zero: a converged sample's exact-zero cost is left out, not faked.
    return [v if v > 0 else math.nan for v in values]


def plot_envelope(plt, runs, env, path):
    fig, ax = plt.subplots(figsize=(7.0, 5.0))
    q_all = [q for r in runs for q in r.col("qc_m3h") if math.isfinite(q)]
    h_all = [h for r in runs for h in r.col("H_m") if math.isfinite(h)]
    curve_q = [max(q) for _, q, _ in env["curves"] if q] + [max(q_all) if q_all else 0]
    curve_h = [max(h) for _, _, h in env["curves"] if h] + [max(h_all) if h_all else 0]
    sp.draw_envelope(ax, env, q_max=1.08 * max(curve_q), h_top=1.08 * max(curve_h))
    for i, r in enumerate(runs):
        ax.plot(r.col("qc_m3h"), r.col("H_m"), color="C%d" % i, lw=1.4, label=r.label)
    first = runs[0]
    if first.col("qc_sp_m3h") and first.col("H_sp_m"):
        pts = sorted(set(zip(first.col("qc_sp_m3h"), first.col("H_sp_m"))),
                     key=lambda p: first.col("qc_sp_m3h").index(p[0]))
        ax.plot([p[0] for p in pts], [p[1] for p in pts], ls="none", marker="*", ms=11,
                color="black", label="set-points")
    ax.set_title("Scenario %s: trajectory on the %s envelope" % (first.group, env["name"]))
    ax.legend(loc="upper right")
    sp.save(fig, path)
    plt.close(fig)


def plot_timeseries(plt, runs, path):
    fig, axes = plt.subplots(4, 1, figsize=(8.0, 9.0), sharex=True)
    first = runs[0]
    tuning = first.scenario.get("tuning", {})
    u_min, u_max = tuning.get("u_min"), tuning.get("u_max")
    panels = (("H_m", "H_sp_m", "H [m]"), ("qc_m3h", "qc_sp_m3h", "q_c [m³/h]"),
              ("f_applied_Hz", None, "f [Hz]"), ("zc_applied", None, "Zc [-]"))
    for p, (col, sp_col, ylabel) in enumerate(panels):
        ax = axes[p]
        for i, r in enumerate(runs):
            y = r.col(col)
            if y is None:
                continue
            ax.plot(r.minutes(), y, color="C%d" % i, lw=1.2, label=r.label)
            if p == 0 and r.col("H_lower_m") and r.col("H_upper_m"):
                # The band limits at each run's own q_c (the limit moves with the flow).
                ax.plot(r.minutes(), r.col("H_lower_m"), color="C%d" % i, lw=0.7, ls=":")
                ax.plot(r.minutes(), r.col("H_upper_m"), color="C%d" % i, lw=0.7, ls=":")
            cmd = r.col("f_cmd_Hz" if p == 2 else "zc_cmd") if p >= 2 else None
            if cmd and any(abs(a - b) > 1e-12 for a, b in zip(cmd, y)):
                ax.plot(r.minutes(), cmd, color="C%d" % i, lw=0.8, ls="--",
                        label=r.label + " commanded")
        if sp_col and first.col(sp_col):
            ax.step(first.minutes(), first.col(sp_col), where="post", color="black", lw=1.0,
                    ls="--", label="set-point")
        if p == 0:
            # Without H_max the downthrust limit k_dt q^2 sits thousands of metres up: keep the
            # axis on the trajectories, the set-points and the upthrust limit.
            seen = [v for r in runs for c in ("H_m", "H_sp_m", "H_lower_m") if r.col(c)
                    for v in r.col(c) if math.isfinite(v)]
            top = max(v for r in runs for c in ("H_m", "H_sp_m") if r.col(c)
                      for v in r.col(c) if math.isfinite(v))
            if seen:
                pad = 0.08 * (top - min(seen)) + 1e-9
                ax.set_ylim(min(seen) - pad, top + 2 * pad)
        if p >= 2 and u_min and u_max:
            for v in (u_min[p - 2], u_max[p - 2]):
                ax.axhline(v, color="tab:red", lw=0.8, ls="-.")
        ax.set_ylabel(ylabel)
    axes[0].plot([], [], color="0.3", lw=0.7, ls=":", label="band limits at the run's q_c")
    axes[0].legend(loc="best", ncol=2)
    axes[2].plot([], [], color="tab:red", lw=0.8, ls="-.", label="input bounds")
    axes[2].legend(loc="best")
    axes[-1].set_xlabel("time [min]")
    axes[0].set_title("Scenario %s: outputs and inputs" % first.group)
    sp.save(fig, path)
    plt.close(fig)


def band_margin(env, q, h):
    """Signed distance of H to the band k_ut q^2 <= H <= min(k_dt q^2, H_max) [m]."""
    if not (math.isfinite(q) and math.isfinite(h)):
        return float("nan")
    upper = env["k_dt"] * q * q
    if env.get("H_max") is not None:
        upper = min(upper, env["H_max"])
    return min(h - env["k_ut"] * q * q, upper - h)


def plot_constraints(plt, runs, env, path):
    """What each constraint model's envelope rows saw: the band margin of its prediction of
    every sample (made one sample earlier, with its constraint offset), against the plant's."""
    traced = [r for r in runs if r.trace_models]
    fig, axes = plt.subplots(len(traced), 1, figsize=(8.0, 2.4 * len(traced) + 0.8),
                             sharex=True, squeeze=False)
    for ax, r in zip(axes[:, 0], traced):
        t = r.minutes()
        for i, m in enumerate(r.trace_models):
            margin = [band_margin(env, q, h) for q, h in
                      zip(r.col("qc_pred_" + m), r.col("H_pred_" + m))]
            ax.plot(t, margin, color="C%d" % (i + 1), lw=0.9, label=m)
        if r.col("margin_m"):
            ax.plot(t, r.col("margin_m"), color="black", lw=1.4, label="plant")
        ax.axhline(0.0, color="tab:red", lw=0.8, ls="-.")
        low = [v for m in r.trace_models for q, h in zip(r.col("qc_pred_" + m), r.col("H_pred_" + m))
               for v in [band_margin(env, q, h)] if math.isfinite(v)] + \
              [v for v in (r.col("margin_m") or []) if math.isfinite(v)]
        if low:
            ax.set_ylim(min(min(low), 0.0) - 1.0, min(max(low), 40.0) + 1.0)
        ax.set_ylabel("margin [m]")
        ax.set_title(r.label, fontsize=9)
        ax.legend(loc="upper right", ncol=3, fontsize=7)
    axes[-1, 0].set_xlabel("time [min]")
    fig.suptitle("Scenario %s: envelope margin of each constraint model's prediction" %
                 runs[0].group)
    sp.save(fig, path)
    plt.close(fig)


def plot_solve_time(plt, runs, path):
    fig, ax = plt.subplots(figsize=(8.0, 3.6))
    for i, r in enumerate(runs):
        t = r.col("solve_time_ms")
        mean = sum(x for x in t if math.isfinite(x)) / max(1, len(t))
        ax.plot(r.minutes(), positive(t), color="C%d" % i, lw=1.0,
                label="%s (mean %.3g ms)" % (r.label, mean))
        ax.axhline(mean, color="C%d" % i, lw=0.8, ls="--")
    ax.set_yscale("log")
    ax.set_xlabel("time [min]")
    ax.set_ylabel("solve time per iteration [ms]")
    ax.set_title("Scenario %s: controller time per iteration" % runs[0].group)
    ax.legend(loc="best")
    sp.save(fig, path)
    plt.close(fig)


def plot_cost(plt, runs, path):
    fig, (ax, ax2) = plt.subplots(2, 1, figsize=(8.0, 5.5), sharex=True)
    for i, r in enumerate(runs):
        c = r.col("stage_cost")
        ax.plot(r.minutes(), positive(c), color="C%d" % i, lw=1.0, label=r.label)
        running, total = [], 0.0
        for v in c:
            total += v if math.isfinite(v) else 0.0
            running.append(total)
        ax2.plot(r.minutes(), running, color="C%d" % i, lw=1.2, label=r.label)
    ax.set_yscale("log")
    # A converged sample's cost can be 1e-28; a floor 15 decades below the peak keeps the
    # transients readable.
    peak = max((v for r in runs for v in r.col("stage_cost") if math.isfinite(v)), default=0)
    if peak > 0:
        ax.set_ylim(bottom=peak * 1e-15)
    ax.set_ylabel("stage cost")
    ax2.set_ylabel("cumulative cost")
    ax2.set_xlabel("time [min]")
    ax.set_title("Scenario %s: cost per iteration" % runs[0].group)
    ax.legend(loc="best")
    sp.save(fig, path)
    plt.close(fig)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("runs", nargs="+", metavar="RUN_DIR", help="run folders")
    parser.add_argument("--out", required=True, help="folder for the PNG files and plots.json")
    parser.add_argument("--srmpc", help="the srmpc program (for the envelope curves)")
    args = parser.parse_args()

    runs = []
    try:
        for d in args.runs:
            if not os.path.isfile(os.path.join(d, "samples.csv")):
                # A summary-only folder (e.g. copied from another machine) still gets its table
                # in the report; it just has nothing to draw.
                sp.warn("%s: no samples.csv, nothing to draw for this run" % d)
                continue
            runs.append(Run(d))
    except sp.InputError as e:
        sp.fail(str(e))
    plt = sp.import_pyplot()
    srmpc = sp.find_srmpc(args.srmpc)
    if srmpc is None:
        sp.warn("srmpc program not found: envelope from the logged band, no iso-frequency curves")
    os.makedirs(args.out, exist_ok=True)

    groups = {}
    for r in runs:
        groups.setdefault(r.group, []).append(r)
    figures = []
    try:
        for group, members in groups.items():
            unique_labels(members)
            names = [r.label for r in members]
            stem = "scenario_" + re.sub(r"[^A-Za-z0-9_-]", "_", group)
            env = sp.envelope_for_scenario(members[0].scenario, members[0].samples, srmpc)

            def emit(kind, title, fn, *extra):
                name = "%s_%s.png" % (stem, kind)
                fn(plt, members, *extra, os.path.join(args.out, name))
                figures.append({"file": name, "group": group, "kind": kind, "title": title,
                                "runs": names})

            emit("envelope", "Scenario %s: trajectory on the envelope" % group,
                 plot_envelope, env)
            emit("timeseries", "Scenario %s: H, q_c, f, Zc" % group, plot_timeseries)
            if any(r.trace_models for r in members) and env.get("k_ut") is not None:
                emit("constraints", "Scenario %s: constraint traces of every ensemble model"
                     % group, plot_constraints, env)
            if all(r.col("solve_time_ms") for r in members):
                emit("solve_time", "Scenario %s: solve time per iteration" % group,
                     plot_solve_time)
            if all(r.col("stage_cost") for r in members):
                emit("cost", "Scenario %s: cost per iteration" % group, plot_cost)
    except sp.InputError as e:
        sp.fail(str(e))

    manifest = {"schema": "srmpc.plots", "schema_version": 1, "figures": figures}
    tmp = os.path.join(args.out, "plots.json.tmp")
    with open(tmp, "w", encoding="utf-8") as f:
        import json

        json.dump(manifest, f, indent=2)
    os.replace(tmp, os.path.join(args.out, "plots.json"))
    print("%d figure(s) in %s" % (len(figures), args.out))
    return sp.EXIT_OK


if __name__ == "__main__":
    sys.exit(main())
