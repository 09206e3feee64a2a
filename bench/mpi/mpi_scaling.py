#!/usr/bin/env python3
"""Evaluations per second of `srmpc fit` with 1 and 2 MPI ranks x 1 thread, the measured cost of
one island exchange, and the scaling model of docs/mpi.md built from them.

    bench/mpi/mpi_scaling.py [--srmpc build/bin/srmpc] [--repeats 3] [--json out.json]

Runs, each --repeats times on the same synthetic data and options (fixed seed, a fixed number
of iterations, so every run does the same work):
  plain      srmpc fit --threads 1 (no MPI)
  mpi1       mpirun -np 1 srmpc fit --mpi --threads 1
  sync2      mpirun -np 2 --oversubscribe srmpc fit --mpi --threads 1
  async2     mpirun -np 2 --oversubscribe srmpc fit --mpi --mpi-mode async --threads 1
and prints a Markdown table of the medians (the final refit and pruning are off: the search is
measured) plus the model's efficiency at 8, 64 and 512 ranks.
The model (docs/mpi.md, "Scaling model"): one sync iteration on N ranks with P islands takes
  T(N) = ceil(P/N) t_island + P t_codec + T_allgather(N, P b)
with t_island (evolving one island for one iteration, 1 thread) from `plain`, b (bytes per
island) and t_codec (encoding + decoding one island) from `sync2`, and a ring all-gather
T_allgather = (N-1) alpha + (N-1)/N P b beta for two networks whose alpha (latency) and beta
(1/bandwidth) are assumptions, stated in the output. Efficiency E(N) = P t_island / (N T(N)).
"""
import argparse
import json
import math
import os
import re
import statistics
import subprocess
import sys
import tempfile

OPTIONS = {"binary_operators": ["+", "-", "*", "/"], "unary_operators": ["square", "cube"], "maxsize": 30,
           "populations": 8, "population_size": 50, "ncycles_per_iteration": 100, "niterations": 10,
           "batching": True, "batch_size": 1000, "early_stop_condition": -1,
           # The search alone: the final refit and pruning (rank 0 only) would dominate 10 iterations.
           "final_refit_iterations": 0, "prune_front": False}
# Assumed networks for the model (not measured here): latency alpha [s], inverse bandwidth beta [s/B].
NETWORKS = {"InfiniBand HDR (alpha 2 us, 20 GB/s)": (2e-6, 1 / 20e9),
            "10 GbE (alpha 30 us, 1.1 GB/s)": (30e-6, 1 / 1.1e9)}


def env():
    e = dict(os.environ)
    e["OMPI_ALLOW_RUN_AS_ROOT"] = "1"
    e["OMPI_ALLOW_RUN_AS_ROOT_CONFIRM"] = "1"
    return e


def write_data(path, rows=3000):
    with open(path, "w") as f:
        f.write("x0,x1,x2,y\n")
        for i in range(rows):
            a, b, c = math.sin(0.37 * i) * 2, math.cos(0.11 * i) * 1.5, math.sin(0.05 * i + 1)
            f.write(f"{a!r},{b!r},{c!r},{math.exp(-0.3 * a) * b + c * c + 0.1 * math.sin(3 * b)!r}\n")


def run_once(cmd):
    r = subprocess.run(cmd, capture_output=True, text=True, env=env())
    if r.returncode != 0:
        sys.exit(f"failed: {' '.join(cmd)}\n{r.stderr}")
    m = re.search(r"(\d+) evaluations, ([0-9.e+-]+) s, ([0-9.e+-]+) evals/s", r.stderr)
    out = {"evaluations": int(m.group(1)), "seconds": float(m.group(2)), "evals_per_s": float(m.group(3))}
    m = re.search(r"(\d+) exchanges, communication ([0-9.e+-]+) s \(([0-9.e+-]+) ms per exchange, "
                  r"([0-9.e+-]+) KiB per exchange\), waiting for other ranks ([0-9.e+-]+) s, "
                  r"encoding/decoding ([0-9.e+-]+) s \((\d+) islands decoded\)", r.stderr)
    if m:
        out.update({"exchanges": int(m.group(1)), "comm_s": float(m.group(2)), "comm_ms_per_exchange": float(m.group(3)),
                    "kib_per_exchange": float(m.group(4)), "wait_s": float(m.group(5)), "codec_s": float(m.group(6)),
                    "islands_decoded": int(m.group(7))})
    return out


def median_of(runs, key):
    vals = [r[key] for r in runs if key in r]
    return statistics.median(vals) if vals else float("nan")


def model(t_island, b, t_codec, populations_of, n):
    p = populations_of(n)
    out = {}
    for name, (alpha, beta) in NETWORKS.items():
        t_comm = (n - 1) * alpha + (n - 1) / n * p * b * beta
        t = math.ceil(p / n) * t_island + p * t_codec + t_comm
        out[name] = p * t_island / (n * t)
    return p, out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--srmpc", default="build/bin/srmpc")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--json")
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as d:
        data, opts = os.path.join(d, "train.csv"), os.path.join(d, "opts.json")
        write_data(data)
        with open(opts, "w") as f:
            json.dump(OPTIONS, f)
        fit = [a.srmpc, "fit", "--train", data, "--target", "y", "--options", opts, "--seed", "1", "--threads", "1",
               "--out", os.path.join(d, "front.json"), "--no-checkpoint", "--quiet"]
        mpirun = ["mpirun", "--oversubscribe", "-np"]
        configs = {"plain": fit, "mpi1": mpirun + ["1"] + fit + ["--mpi"], "sync2": mpirun + ["2"] + fit + ["--mpi"],
                   "async2": mpirun + ["2"] + fit + ["--mpi", "--mpi-mode", "async"]}
        runs = {k: [] for k in configs}
        for _ in range(a.repeats):  # interleaved, so that a change of the machine's load hits all
            for k, cmd in configs.items():
                runs[k].append(run_once(cmd))
    res = {"options": OPTIONS, "load": os.getloadavg(), "runs": runs}
    print("| run | evaluations | wall s | evals/s | exchanges | comm ms/exchange | KiB/exchange | wait s | codec s |")
    print("|---|---|---|---|---|---|---|---|---|")
    for k, rs in runs.items():
        print(f"| {k} | {median_of(rs, 'evaluations'):.0f} | {median_of(rs, 'seconds'):.2f} | "
              f"{median_of(rs, 'evals_per_s'):.0f} | {median_of(rs, 'exchanges'):.0f} | "
              f"{median_of(rs, 'comm_ms_per_exchange'):.3f} | {median_of(rs, 'kib_per_exchange'):.1f} | "
              f"{median_of(rs, 'wait_s'):.3f} | {median_of(rs, 'codec_s'):.4f} |")
    populations, iters = OPTIONS["populations"], OPTIONS["niterations"]
    t_island = median_of(runs["plain"], "seconds") / (populations * iters)
    s2 = runs["sync2"]
    b = median_of(s2, "kib_per_exchange") * 1024 / populations
    # Per exchange each rank encodes its own islands and decodes the others': P islands in all.
    t_codec = median_of(s2, "codec_s") / (median_of(s2, "exchanges") * populations)
    comm2 = median_of(s2, "comm_ms_per_exchange") / 1e3
    iter_time_2 = median_of(s2, "seconds") / iters
    res["model_inputs"] = {"t_island_s": t_island, "bytes_per_island": b, "t_codec_s_per_island": t_codec,
                           "comm_s_per_exchange_2ranks_shm": comm2, "iteration_s_2ranks": iter_time_2}
    print(f"\nmodel inputs: t_island {t_island * 1e3:.2f} ms, b {b / 1024:.1f} KiB per island, "
          f"t_codec {t_codec * 1e6:.1f} us per island; measured at 2 ranks (shared memory): "
          f"{comm2 * 1e3:.3f} ms communication per exchange against {iter_time_2 * 1e3:.1f} ms per iteration")
    res["model"] = {}
    for label, pops in (("weak, 4 islands per rank", lambda n: 4 * n), ("strong, 512 islands", lambda n: 512)):
        print(f"\n{label}:\n\n| ranks | islands | " + " | ".join(f"E, {k}" for k in NETWORKS) + " |")
        print("|---|---|" + "---|" * len(NETWORKS))
        for n in (8, 64, 512):
            p, e = model(t_island, b, t_codec, pops, n)
            res["model"][f"{label}, {n}"] = e
            print(f"| {n} | {p} | " + " | ".join(f"{v:.2f}" for v in e.values()) + " |")
    print(f"\nload average at the end: {res['load'][0]:.2f} {res['load'][1]:.2f} {res['load'][2]:.2f}")
    if a.json:
        with open(a.json, "w") as f:
            json.dump(res, f, indent=1)


if __name__ == "__main__":
    main()
