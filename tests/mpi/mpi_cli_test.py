#!/usr/bin/env python3
"""srmpc fit --mpi and srmpc robustness --mpi under `mpirun -np 2 --oversubscribe` (docs/mpi.md).

Usage: mpi_cli_test.py SRMPC_BINARY SOURCE_DIR WITH_MPI(ON|OFF) CASE

Cases:
  sync_equals_one_rank   a 2-rank sync fit writes the same front as a 1-process fit
  recovers_known_law     a 2-rank fit of y = 2.5 x0^2 - x1 + 0.7 has an exact best member
  resume                 a 2-rank run resumed from its checkpoint equals an uninterrupted run
  killed_rank            killing rank 1 ends the run with mpirun's error naming the rank, and the
                         checkpoint stays a readable checkpoint that resumes
  robustness             a 2-rank campaign has the rows, trajectories and report of 1 process
  async_known_law        a 2-rank async fit finds the exact law too, and its checkpoint resumes
  async_never_waits      with rank 1 stopped (SIGSTOP), rank 0 of an async run goes on iterating;
                         SIGINT to the ranks then ends the run with the front written
  flags                  --mpi-mode with another value than sync or async is a flag error (exit 2)

Exit 77 (ctest SKIP_RETURN_CODE) when srmpc was built without MPI.
"""
import json
import math
import os
import signal
import subprocess
import sys
import tempfile
import time
import uuid

SKIP = 77


def env():
    e = dict(os.environ)
    # mpirun refuses root without these (containers and CI run as root).
    e["OMPI_ALLOW_RUN_AS_ROOT"] = "1"
    e["OMPI_ALLOW_RUN_AS_ROOT_CONFIRM"] = "1"
    # The shared-memory transport of 2 ranks on one machine; no network interfaces needed.
    e.setdefault("OMPI_MCA_btl", "self,vader")
    return e


def run(args, timeout=120, check=True):
    r = subprocess.run(args, capture_output=True, text=True, env=env(), timeout=timeout)
    if check and r.returncode != 0:
        raise AssertionError(f"{' '.join(args)}\nexit {r.returncode}\nstdout:\n{r.stdout}\nstderr:\n{r.stderr}")
    return r


def mpirun(n, args, **kw):
    return run(["mpirun", "-np", str(n), "--oversubscribe"] + args, **kw)


def write_law_csv(path, rows, shift=0.0):
    with open(path, "w") as f:
        f.write("x0,x1,x2,y\n")
        for i in range(rows):
            a = math.sin(0.37 * i + shift) * 2
            b = math.cos(0.11 * i) * 1.5
            c = math.sin(0.05 * i + 1)
            f.write(f"{a!r},{b!r},{c!r},{2.5 * a * a - b + 0.7!r}\n")


def write_options(path, **extra):
    opts = {"populations": 6, "population_size": 30, "ncycles_per_iteration": 60, "niterations": 8,
            "maxsize": 20}
    opts.update(extra)
    with open(path, "w") as f:
        json.dump(opts, f)


def fit_args(srmpc, d, out, extra=()):
    return [srmpc, "fit", "--train", os.path.join(d, "train.csv"), "--target", "y", "--options",
            os.path.join(d, "opts.json"), "--seed", "7", "--out", os.path.join(d, out), "--quiet"] + list(extra)


def load(path):
    with open(path) as f:
        return json.load(f)


def case_sync_equals_one_rank(srmpc, d):
    write_law_csv(os.path.join(d, "train.csv"), 300)
    write_options(os.path.join(d, "opts.json"))
    run(fit_args(srmpc, d, "one.json", ["--threads", "2", "--no-checkpoint"]))
    mpirun(2, fit_args(srmpc, d, "two.json", ["--threads", "1", "--no-checkpoint", "--mpi"]))
    one, two = load(os.path.join(d, "one.json")), load(os.path.join(d, "two.json"))
    assert one["front"], "empty front"
    for key in one:
        assert one[key] == two.get(key), f"'{key}' differs between 1 process and 2 ranks:\n{one[key]}\n{two.get(key)}"
    assert set(one) == set(two)
    with open(os.path.join(d, "one.csv")) as a, open(os.path.join(d, "two.csv")) as b:
        assert a.read() == b.read(), "the CSV tables differ"


def case_recovers_known_law(srmpc, d):
    write_law_csv(os.path.join(d, "train.csv"), 300)
    write_law_csv(os.path.join(d, "valid.csv"), 200, shift=0.5)
    write_options(os.path.join(d, "opts.json"), niterations=15)
    r = mpirun(2, fit_args(srmpc, d, "front.json",
                           ["--threads", "1", "--no-checkpoint", "--mpi", "--valid", os.path.join(d, "valid.csv")]))
    assert "2 ranks (sync)" in r.stderr, r.stderr
    front = load(os.path.join(d, "front.json"))["front"]
    best = min(front, key=lambda m: m["loss"])
    # The variance of y is about 13; an exact law leaves rounding error only, on the training
    # rows and on the validation rows it never saw.
    assert best["loss"] < 1e-20, best
    assert best["validation_loss"] < 1e-20, best
    assert set(best["infix"].replace(" ", "")) >= set("x01"), best["infix"]


def case_resume(srmpc, d):
    write_law_csv(os.path.join(d, "train.csv"), 300)
    write_options(os.path.join(d, "opts.json"))
    run(fit_args(srmpc, d, "full.json", ["--threads", "2", "--niterations", "6", "--no-checkpoint"]))
    part = fit_args(srmpc, d, "part.json", ["--threads", "1", "--mpi", "--checkpoint-interval", "0"])
    mpirun(2, part + ["--niterations", "3"])
    ck = load(os.path.join(d, "part.json.checkpoint.json"))
    assert ck["state"]["iteration"] == 3 and "run" in ck, ck["state"]["iteration"]
    mpirun(2, part + ["--niterations", "6", "--resume"])
    full, resumed = load(os.path.join(d, "full.json")), load(os.path.join(d, "part.json"))
    assert full["front"] == resumed["front"], "the resumed front differs from the uninterrupted one"
    assert resumed["search"]["iterations"] == 6
    assert resumed["search"]["resumed"] is True and full["search"]["resumed"] is False


def pid_of_rank(marker, rank):
    for p in os.listdir("/proc"):
        if not p.isdigit():
            continue
        try:
            with open(f"/proc/{p}/environ", "rb") as f:
                e = f.read().split(b"\0")
        except OSError:
            continue
        if f"SRMPC_MPI_TEST_MARK={marker}".encode() in e and f"OMPI_COMM_WORLD_RANK={rank}".encode() in e:
            return int(p)
    return None


def case_killed_rank(srmpc, d):
    write_law_csv(os.path.join(d, "train.csv"), 300)
    write_options(os.path.join(d, "opts.json"), niterations=1000000)
    marker = uuid.uuid4().hex
    ck = os.path.join(d, "front.json.checkpoint.json")
    args = ["mpirun", "-np", "2", "--oversubscribe", "-x", f"SRMPC_MPI_TEST_MARK={marker}"] + \
        fit_args(srmpc, d, "front.json", ["--threads", "1", "--mpi", "--checkpoint-interval", "0"])
    proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env())
    try:
        deadline = time.time() + 60
        while not os.path.exists(ck) and time.time() < deadline and proc.poll() is None:
            time.sleep(0.05)
        assert os.path.exists(ck), "no checkpoint was written"
        victim = pid_of_rank(marker, 1)
        assert victim, "rank 1 not found"
        os.kill(victim, signal.SIGKILL)
        out, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode != 0, "mpirun reported success after a rank was killed"
    assert "rank 1" in err and "signal 9" in err, err
    j = load(ck)  # complete JSON: checkpoints are written to a temporary name and renamed
    assert j["schema"] == "srmpc.sr_checkpoint" and j["state"]["iteration"] >= 1, j["schema"]
    assert not os.path.exists(os.path.join(d, "front.json")), "a front was written by the failed run"
    # The checkpoint continues, here in one process.
    r = run(fit_args(srmpc, d, "front.json", ["--threads", "2", "--resume",
                                              "--niterations", str(j["state"]["iteration"] + 1)]))
    assert load(os.path.join(d, "front.json"))["front"], r.stderr


def untimed(report):
    report.pop("wall_time_s")
    for c in report["per_controller"].values():
        c.pop("solve_time_ms")
    return report


def untimed_csv(path):
    with open(path) as f:
        rows = [line.rstrip("\n").split(",") for line in f]
    drop = [i for i, name in enumerate(rows[0]) if name.startswith("solve_")]
    return [[v for i, v in enumerate(r) if i not in drop] for r in rows]


def case_robustness(srmpc, d):
    base = [srmpc, "robustness", "--episodes", "3", "--seed", "11", "--controllers", "NMPC_SRM,RNMPC_MZ",
            "--ensembles", "1;1,2,3,4", "--models", os.path.join(SOURCE_DIR, "models", "manifest.json"),
            "--threads", "1"]
    run(base + ["--out", os.path.join(d, "one")])
    r = mpirun(2, base + ["--mpi", "--out", os.path.join(d, "two")])
    assert "over 2 MPI ranks" in r.stderr, r.stderr
    one, two = os.path.join(d, "one"), os.path.join(d, "two")
    assert untimed(load(os.path.join(one, "robustness.json"))) == untimed(load(os.path.join(two, "robustness.json")))
    assert untimed_csv(os.path.join(one, "episodes.csv")) == untimed_csv(os.path.join(two, "episodes.csv"))
    with open(os.path.join(one, "trajectories.csv")) as a, open(os.path.join(two, "trajectories.csv")) as b:
        assert a.read() == b.read(), "trajectories differ"


def case_async_known_law(srmpc, d):
    write_law_csv(os.path.join(d, "train.csv"), 300)
    write_law_csv(os.path.join(d, "valid.csv"), 200, shift=0.5)
    write_options(os.path.join(d, "opts.json"), niterations=20)
    args = fit_args(srmpc, d, "front.json", ["--threads", "1", "--mpi", "--mpi-mode", "async",
                                             "--valid", os.path.join(d, "valid.csv")])
    r = mpirun(2, args)
    assert "2 ranks (async)" in r.stderr, r.stderr
    best = min(load(os.path.join(d, "front.json"))["front"], key=lambda m: m["loss"])
    assert best["loss"] < 1e-20 and best["validation_loss"] < 1e-20, best
    ck = load(os.path.join(d, "front.json.checkpoint.json"))
    assert len(ck["state"]["islands"]) == 6 and all(i["members"] for i in ck["state"]["islands"])
    mpirun(2, args + ["--resume", "--niterations", "22"])
    assert load(os.path.join(d, "front.json"))["search"]["iterations"] == 22


def case_async_never_waits(srmpc, d):
    write_law_csv(os.path.join(d, "train.csv"), 300)
    write_options(os.path.join(d, "opts.json"), niterations=1000000)
    marker = uuid.uuid4().hex
    ck = os.path.join(d, "front.json.checkpoint.json")
    args = ["mpirun", "-np", "2", "--oversubscribe", "-x", f"SRMPC_MPI_TEST_MARK={marker}"] + \
        fit_args(srmpc, d, "front.json", ["--threads", "1", "--mpi", "--mpi-mode", "async",
                                          "--checkpoint-interval", "0"])
    proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env())
    victim = None
    try:
        deadline = time.time() + 60
        while not os.path.exists(ck) and time.time() < deadline and proc.poll() is None:
            time.sleep(0.05)
        victim = pid_of_rank(marker, 1)
        assert os.path.exists(ck) and victim, "the run did not start"
        os.kill(victim, signal.SIGSTOP)
        time.sleep(0.3)
        before = after = load(ck)["state"]["iteration"]
        # Rank 0 goes on while rank 1 is frozen: its checkpoint moves on (within 20 s even on a
        # loaded machine or under a sanitizer; an iteration takes milliseconds).
        deadline = time.time() + 20
        while after <= before and time.time() < deadline:
            time.sleep(0.1)
            after = load(ck)["state"]["iteration"]
        os.kill(victim, signal.SIGCONT)
        # Stop the run (SIGINT to both ranks, as a terminal would): both end and rank 0 writes.
        os.kill(pid_of_rank(marker, 0), signal.SIGINT)
        os.kill(victim, signal.SIGINT)
        out, err = proc.communicate(timeout=60)
    finally:
        if victim:
            try:
                os.kill(victim, signal.SIGCONT)
            except ProcessLookupError:
                pass
        if proc.poll() is None:
            proc.kill()
    assert after > before, f"rank 0 waited for the stopped rank 1 (iteration {before} -> {after})"
    assert proc.returncode == 128 + signal.SIGINT, (proc.returncode, err)  # docs/cli.md
    assert "interrupted" in err, err
    assert load(os.path.join(d, "front.json"))["front"]


def case_flags(srmpc, d):
    write_law_csv(os.path.join(d, "train.csv"), 50)
    write_options(os.path.join(d, "opts.json"))
    r = run(fit_args(srmpc, d, "front.json", ["--mpi", "--mpi-mode", "fast"]), check=False)
    assert r.returncode == 2 and "--mpi-mode" in r.stderr, (r.returncode, r.stderr)
    assert not os.path.exists(os.path.join(d, "front.json"))


CASES = {name[len("case_"):]: f for name, f in globals().items() if name.startswith("case_")}


def main():
    global SOURCE_DIR
    if len(sys.argv) != 5 or sys.argv[4] not in CASES:
        print(__doc__, file=sys.stderr)
        return 2
    srmpc, SOURCE_DIR, with_mpi, case = sys.argv[1:]
    if with_mpi != "ON":
        print("skipped: srmpc was built without MPI (SRMPC_WITH_MPI=OFF)")
        return SKIP
    with tempfile.TemporaryDirectory() as d:
        CASES[case](srmpc, d)
    print(f"{case}: passed")
    return 0


SOURCE_DIR = ""
if __name__ == "__main__":
    sys.exit(main())
