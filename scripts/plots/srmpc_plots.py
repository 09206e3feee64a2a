"""Shared helpers of the srmpc plot scripts (plot_run.py, plot_lhs.py).

The pump model is NOT re-implemented here: the envelope parabolas and the iso-frequency curves
come from the C++ program (`srmpc envelope --json`), so the figures show exactly the envelope
the controllers enforce. Everything reads files by column name and ignores extra columns, so
newer run folders (e.g. one prediction column per ensemble model) still plot.
"""

import csv
import json
import math
import os
import shutil
import subprocess
import sys

# Exit codes shared by the scripts: 0 ok, 1 bad input (the message names the file), 2 usage
# (argparse), 3 matplotlib is missing (the report then says "plots skipped" instead of failing).
EXIT_OK = 0
EXIT_ERROR = 1
EXIT_NO_MATPLOTLIB = 3

# The iso-frequency curves drawn on every envelope figure (the paper's 30-60 Hz fan).
ISO_FREQUENCIES_HZ = (30.0, 35.0, 40.0, 45.0, 50.0, 55.0, 60.0)


class InputError(Exception):
    """A problem with a user's file; the message names the file."""


def fail(message):
    print("error: " + message, file=sys.stderr)
    sys.exit(EXIT_ERROR)


def warn(message):
    print("warning: " + message, file=sys.stderr)


def import_pyplot():
    """Returns matplotlib.pyplot on the Agg backend, or exits with EXIT_NO_MATPLOTLIB."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError as e:  # pragma: no cover - depends on the machine
        print("matplotlib is missing (%s); install Debian python3-matplotlib" % e, file=sys.stderr)
        sys.exit(EXIT_NO_MATPLOTLIB)
    plt.rcParams.update({"figure.dpi": 100, "savefig.dpi": 100, "font.size": 9,
                         "axes.grid": True, "grid.alpha": 0.3, "legend.fontsize": 8})
    return plt


def save(fig, path):
    # No "Software" key: matplotlib's default metadata carries its web address, and the report
    # promises no external reference anywhere, embedded images included.
    fig.savefig(path, metadata={"Software": None}, bbox_inches="tight")


def read_json(path):
    try:
        with open(path, encoding="utf-8") as f:
            return json.load(f)
    except OSError as e:
        raise InputError("%s: cannot read: %s" % (path, e.strerror))
    except json.JSONDecodeError as e:
        raise InputError("%s:%d:%d: malformed JSON: %s" % (path, e.lineno, e.colno, e.msg))


def to_float(text):
    try:
        return float(text)
    except ValueError:
        return math.nan


def read_csv_columns(path, required, optional=()):
    """Reads the named numeric columns of a CSV by header name (extra columns are ignored).

    Returns {name: [floats]} with every required column and the optional ones that exist;
    non-numeric cells become NaN. Raises InputError naming the file for a missing required
    column or a ragged row.
    """
    try:
        f = open(path, newline="", encoding="utf-8")
    except OSError as e:
        raise InputError("%s: cannot read: %s" % (path, e.strerror))
    with f:
        reader = csv.reader(f)
        try:
            header = next(reader)
        except StopIteration:
            raise InputError("%s: empty file (no header)" % path)
        index = {name.strip(): i for i, name in enumerate(header)}
        missing = [c for c in required if c not in index]
        if missing:
            raise InputError("%s: missing column(s) %s" % (path, ", ".join(missing)))
        wanted = [c for c in list(required) + list(optional) if c in index]
        data = {c: [] for c in wanted}
        for line, row in enumerate(reader, start=2):
            if not row:
                continue
            if len(row) != len(header):
                raise InputError("%s:%d: %d fields, the header has %d" %
                                 (path, line, len(row), len(header)))
            for c in wanted:
                data[c].append(to_float(row[index[c]]))
    return data


def project_root():
    """The source tree holding this script (scripts/plots/ -> root)."""
    return os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def find_srmpc(explicit=None):
    """The srmpc program: --srmpc, then $SRMPC_BIN, then <root>/build*/bin/srmpc (the newest),
    then srmpc on PATH. None when there is none."""
    if explicit:
        return explicit if os.access(explicit, os.X_OK) else None
    env = os.environ.get("SRMPC_BIN")
    if env and os.access(env, os.X_OK):
        return env
    root = project_root()
    candidates = []
    try:
        for name in os.listdir(root):
            p = os.path.join(root, name, "bin", "srmpc")
            if name.startswith("build") and os.access(p, os.X_OK):
                candidates.append(p)
    except OSError:
        pass
    if candidates:
        return max(candidates, key=os.path.getmtime)
    return shutil.which("srmpc")


def envelope_from_program(srmpc, name, frequencies=ISO_FREQUENCIES_HZ, points=41):
    """Envelope data from `srmpc envelope --json` for a named envelope ("standard"/"tight"):
    {k_dt, k_ut, H_max, name, curves: [(f, [q], [H])]}. Raises InputError if the program fails."""
    base = [srmpc, "envelope", "--json", "--points", str(points)]
    if name == "tight":
        base.append("--tight")
    curves = {}
    info = None
    for f in frequencies:
        try:
            out = subprocess.run(base + ["--f", repr(f)], capture_output=True, text=True,
                                 timeout=60, check=False)
        except OSError as e:
            raise InputError("cannot run %s: %s" % (srmpc, e.strerror))
        if out.returncode != 0:
            raise InputError("%s envelope failed: %s" % (srmpc, out.stderr.strip()))
        j = json.loads(out.stdout)
        if info is None:
            info = j
        for c in j["iso_frequency"]:
            curves[c["f_Hz"]] = ([p["qc_m3h"] for p in c["points"]],
                                 [p["H_m"] for p in c["points"]])
    return {"k_dt": info["k_dt"], "k_ut": info["k_ut"], "H_max": info["H_max_m"],
            "name": name, "curves": [(f, q, h) for f, (q, h) in sorted(curves.items())]}


def median(values):
    v = sorted(x for x in values if math.isfinite(x))
    if not v:
        return math.nan
    n = len(v)
    return v[n // 2] if n % 2 else 0.5 * (v[n // 2 - 1] + v[n // 2])


def envelope_for_scenario(scenario, samples, srmpc):
    """The envelope of a run: from the program for the built-in envelopes; for a custom one
    (scenario.json with its own q0 range), the parabolas' k are recovered from the band the
    runner logged (H_lower = k_ut q^2, H_upper = k_dt q^2 below H_max) and the iso-frequency
    curves are the standard envelope's (the pump curves do not depend on the envelope, only
    where they are cut)."""
    env = (scenario or {}).get("envelope", {})
    name = env.get("name") if isinstance(env, dict) else env
    h_max = env.get("H_max_m") if isinstance(env, dict) else None
    if srmpc and name in ("standard", "tight"):
        return envelope_from_program(srmpc, name)
    q = samples.get("qc_m3h", [])
    lo = samples.get("H_lower_m", [])
    hi = samples.get("H_upper_m", [])
    k_ut = median([l / (x * x) for l, x in zip(lo, q) if x > 0])
    k_dt = median([u / (x * x) for u, x in zip(hi, q)
                   if x > 0 and (h_max is None or u < h_max - 1e-9)])
    curves = []
    if srmpc:
        curves = envelope_from_program(srmpc, "standard")["curves"]
    else:
        warn("srmpc program not found (--srmpc or $SRMPC_BIN): no iso-frequency curves")
    return {"k_dt": k_dt, "k_ut": k_ut, "H_max": h_max, "name": name or "custom",
            "curves": curves}


def draw_envelope(ax, env, q_max=None, h_top=None):
    """Draws the admissible band k_ut q^2 <= H <= min(k_dt q^2, H_max), shading the downthrust
    and upthrust regions outside it, and the iso-frequency curves."""
    import numpy as np

    curve_q = [max(q) for _, q, _ in env["curves"] if q]
    curve_h = [max(h) for _, _, h in env["curves"] if h]
    if q_max is None:
        q_max = 1.1 * max(curve_q) if curve_q else 5.0
    if h_top is None:
        h_top = 1.1 * max(curve_h) if curve_h else 150.0
    q = np.linspace(0.0, q_max, 400)
    k_dt, k_ut = env["k_dt"], env["k_ut"]
    if math.isfinite(k_dt):
        dt = np.minimum(k_dt * q * q, h_top)
        ax.fill_between(q, dt, h_top, color="tab:red", alpha=0.10, lw=0,
                        label="downthrust (H > k_dt q²)")
        ax.plot(q, k_dt * q * q, color="tab:red", lw=1.0)
    if math.isfinite(k_ut):
        ut = np.minimum(k_ut * q * q, h_top)
        ax.fill_between(q, 0.0, ut, color="tab:purple", alpha=0.10, lw=0,
                        label="upthrust (H < k_ut q²)")
        ax.plot(q, k_ut * q * q, color="tab:purple", lw=1.0)
    if env.get("H_max") is not None and env["H_max"] < h_top:
        ax.axhspan(env["H_max"], h_top, color="tab:gray", alpha=0.15, lw=0,
                   label="H > H_max = %g m" % env["H_max"])
    for f, cq, ch in env["curves"]:
        ax.plot(cq, ch, color="0.45", lw=0.8, ls="-" if f in (30.0, 60.0) else ":")
        if cq:
            ax.annotate("%g Hz" % f, (cq[0], ch[0]), fontsize=7, color="0.35",
                        xytext=(-2, 3), textcoords="offset points", ha="right")
    ax.set_xlim(0.0, q_max)
    ax.set_ylim(0.0, h_top)
    ax.set_xlabel("q_c [m³/h]")
    ax.set_ylabel("H [m]")
