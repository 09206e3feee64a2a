#!/usr/bin/env python3
"""A bad-input campaign over every srmpc subcommand (docs/reliability.md).

Runs each subcommand with wrong types, huge / negative / NaN numbers, missing fields and outputs
pointing at inputs, folders, devices and symlinks, and checks the rules every command follows:

* the exit code is 1 (bad input) or 2 (bad flags) -- never 0, never a crash or a signal;
* stderr says `error` and names what failed (the flag, the field or the file given);
* no input changed, nothing written through a symlink, no temporary (`*.tmp.*`) or staging
  folder left behind, no output file created.

Usage: bad_input_campaign.py SRMPC_BINARY [--verbose]. Exit 0 when every case passes; each
failing case is printed with its command line and stderr. Everything runs in a fresh temporary
folder; nothing outside it is touched.
"""
import json
import os
import subprocess
import sys
import tempfile

SRMPC = None
FAILURES = []
CASES = 0
# The number of cases main() runs: checked at the end, so that no case is lost unnoticed.
EXPECTED_CASES = 246


def run(args, timeout=120):
    p = subprocess.run([SRMPC] + args, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                       stdin=subprocess.DEVNULL, timeout=timeout)
    return p.returncode, p.stdout.decode(errors="replace"), p.stderr.decode(errors="replace")


def snapshot(root):
    """Every path under root with its content (files) or kind (others)."""
    state = {}
    for dirpath, dirnames, filenames in os.walk(root):
        for name in dirnames + filenames:
            path = os.path.join(dirpath, name)
            if os.path.islink(path):
                state[path] = ("link", os.readlink(path))
            elif os.path.isfile(path):
                with open(path, "rb") as f:
                    state[path] = ("file", f.read())
            else:
                state[path] = ("other", None)
    return state


def case(name, args, root, expect_codes, must_name):
    """Runs one bad invocation and checks the rules: the exit code is one of `expect_codes` and
    `must_name` (the flag, field or file at fault) appears in stderr."""
    global CASES
    CASES += 1
    before = snapshot(root)
    try:
        code, out, err = run(args)
    except subprocess.TimeoutExpired:
        FAILURES.append((name, args, "timed out", ""))
        return
    after = snapshot(root)
    problems = []
    if code not in expect_codes:
        problems.append("exit code %d (expected %s)" % (code, "/".join(map(str, expect_codes))))
    # exit 1: "srmpc <cmd>: error: ..."; exit 2 (flags): the flag and "--help" or a usage line
    if code == 1 and "error" not in err:
        problems.append("stderr does not say error")
    if code == 2 and "usage" not in err and "--help" not in err:
        problems.append("a flag error without usage or --help")
    if not must_name:
        problems.append("the case names no message to check")
    elif must_name not in err:
        problems.append("stderr does not name %r" % must_name)
    if "Success" in err:
        problems.append("message ends in 'Success'")
    changed = [p for p in before if p in after and before[p] != after[p]]
    removed = [p for p in before if p not in after]
    created = [p for p in after if p not in before]
    if changed:
        problems.append("changed: %s" % changed)
    if removed:
        problems.append("removed: %s" % removed)
    if created:
        problems.append("created: %s" % created)
    if problems:
        FAILURES.append((name, args, "; ".join(problems), err.strip()[-400:]))


def write(path, text):
    with open(path, "w") as f:
        f.write(text)
    return path



def mutated(path, out_path, mutate):
    """Writes the JSON file `path` changed by `mutate` to `out_path`."""
    with open(path) as f:
        doc = json.load(f)
    mutate(doc)
    return write(out_path, json.dumps(doc))


def copy_folder(src, dst):
    os.mkdir(dst)
    for name in os.listdir(src):
        with open(os.path.join(src, name), "rb") as f:
            data = f.read()
        with open(os.path.join(dst, name), "wb") as f:
            f.write(data)
    return dst


def strict_format_cases(root, j, front, train):
    """Every format read strictly: data sets, fronts, campaigns, checkpoints; export names."""
    # A real campaign and data set to mutate (made before any case, so they are part of the
    # scratch state every case must leave unchanged).
    for args in (["datagen", "--campaign", "single", "--samples", "80", "--out", j("dg0"), "--quiet"],
                 ["narx", "--campaign-dir", j("dg0", "single"), "--out", j("ds0")],
                 ["front", "import", "--equation", "H_t1", "--dataset", j("ds0", "H"), "--target", "H_t0",
                  "--out", j("fH.json")],
                 ["fit", "--train", train, "--target", "y", "--niterations", "1", "--seed", "1",
                  "--options", write(j("small.json"), '{"populations": 2, "population_size": 20}'),
                  "--out", j("fit.json"), "--quiet", "--threads", "1"]):
        code, _, err = run(args)
        if code != 0:
            raise SystemExit("setup failed: srmpc %s: %s" % (" ".join(args), err))

    # --- data sets: fit --dataset and validate read dataset.json strictly ---
    meta = j("ds0", "H", "dataset.json")
    for label, mutate, field in [
        ("scale 0", lambda d: d["scaler"]["variables"]["H"].__setitem__("scale", 0), "scale"),
        ("scale negative", lambda d: d["scaler"]["variables"]["f"].__setitem__("scale", -1), "scale"),
        ("version unknown", lambda d: d.__setitem__("schema_version", 99), "schema_version"),
        ("version string", lambda d: d.__setitem__("schema_version", "2"), "schema_version"),
        ("version missing", lambda d: d.pop("schema_version"), "schema_version"),
        ("schema missing", lambda d: d.pop("schema"), "schema"),
        ("values unknown", lambda d: d.__setitem__("values", "cooked"), "values"),
        ("features duplicate", lambda d: d["features"].append(d["features"][0]), "features"),
        ("split file outside", lambda d: d["splits"].__setitem__("train", "../train.csv"), "splits.train"),
        ("fractions", lambda d: d["split"]["fractions"].__setitem__("train", 7), "fractions"),
        ("lags ny 0", lambda d: d["lags"].__setitem__("ny", 0), "lags.ny"),
    ]:
        folder = copy_folder(j("ds0", "H"), j("ds_" + label.replace(" ", "_")))
        mutated(meta, os.path.join(folder, "dataset.json"), mutate)
        case("fit --dataset: " + label, ["fit", "--dataset", folder, "--target", "H_t0", "--niterations", "1",
                                          "--out", j("f4.json")], root, (1,), field)
        case("validate --dataset: " + label, ["validate", "--front", j("fH.json"), "--dataset", folder], root, (1,),
             field)

    case("validate no dataset", ["validate", "--front", j("fH.json"), "--dataset", j("adir")], root, (1,),
         "dataset.json")

    # --- fronts: a front is a Pareto front with well-formed members and features ---
    fit = json.load(open(j("fit.json")))
    members = fit["front"]
    if len(members) < 2:
        raise SystemExit("setup failed: the small fit gave %d member(s), need 2" % len(members))
    with_constant = next((k for k, m in enumerate(members) if m["constants"]), None)
    for label, mutate, field in [
        ("out of order", lambda f: f.__setitem__("front", [f["front"][1], f["front"][0]] + f["front"][2:]),
         "complexity"),
        ("dominated", lambda f: f["front"][1].__setitem__("loss", f["front"][0]["loss"] * 2 + 1), "loss"),
        ("duplicate feature", lambda f: f["features"].__setitem__(1, f["features"][0]), "features[1]"),
        ("empty feature", lambda f: f["features"].__setitem__(0, ""), "features[0]"),
    ] + ([("extra constant", lambda f: f["front"][with_constant]["constants"].append(3.0), "constants")]
         if with_constant is not None else []):
        path = mutated(j("fit.json"), j("bad_front.json"), mutate)
        case("front show: " + label, ["front", "show", path], root, (1,), field)
        case("front export: " + label, ["front", "export", path, "--format", "infix"], root, (1,), field)
    extra = json.loads(json.dumps(front))
    extra["front"][0]["constants"].append(3.0)
    case("front show: extra constant (import)", ["front", "show", write(j("bad_front.json"), json.dumps(extra))],
         root, (1,), "constants")

    # --- campaigns: campaign.json agrees with its CSV ---
    camp = j("dg0", "single", "campaign.json")
    for label, mutate, field in [
        ("num_samples", lambda d: d.__setitem__("num_samples", d["num_samples"] - 1), "num_samples"),
        ("samples", lambda d: d.__setitem__("samples", d["samples"] + 5), "samples"),
        ("sample time 0", lambda d: d.__setitem__("sample_time_s", 0), "sample_time_s"),
        ("input timing", lambda d: d.__setitem__("input_timing", "sometimes"), "input_timing"),
        ("version string", lambda d: d.__setitem__("schema_version", "2"), "schema_version"),
        ("file outside", lambda d: d.__setitem__("file", "/etc/passwd"), "file"),
    ]:
        folder = copy_folder(j("dg0", "single"), j("cg_" + label.replace(" ", "_")))
        mutated(camp, os.path.join(folder, "campaign.json"), mutate)
        case("narx --campaign-dir: " + label, ["narx", "--campaign-dir", folder, "--out", j("nx")], root, (1,), field)

    # --- export names: C identifiers that are not keywords or <math.h> names ---
    for name in ["int", "class", "sin", "sinf", "NAN", "isnan", "main", "x", "s0", "2x", "a-b", "__x", "_Model"]:
        case("front export --name " + name, ["front", "export", j("front.json"), "--format", "c", "--name", name],
             root, (2,), "--name")

    # --- numbers without a meaning ---
    for args, flag in [(["fit", "--train", train, "--target", "y", "--out", j("f4.json"), "--seed", "-1"], "--seed"),
                       (["fit", "--train", train, "--target", "y", "--out", j("f4.json"), "--checkpoint-interval",
                         "-1"], "--checkpoint-interval"),
                       (["fit", "--train", train, "--target", "y", "--out", j("f4.json"), "--progress-interval",
                         "-5"], "--progress-interval"),
                       (["fit", "--train", train, "--target", "y", "--out", j("f4.json"), "--niterations", "0"],
                        "--niterations"),
                       (["datagen", "--campaign", "zone1", "--seed", "-1", "--out", j("dg")], "--seed"),
                       (["narx", "--campaign-dir", j("dg0"), "--split-seed", "-3", "--out", j("nx")], "--split-seed"),
                       (["robustness", "--episodes", "1", "--seed", "-1", "--out", j("rb")], "--seed")]:
        case(" ".join(args[:1] + args[-2:]), args, root, (2,), flag)
    checkpoint = j("fit.json.checkpoint.json")
    for label, value in [("absurd", 1e30), ("negative", -5)]:
        bad = copy_folder_file(checkpoint, j("ck_" + label + ".json"))
        mutated(bad, bad, lambda d: d["state"].__setitem__("elapsed_seconds", value))
        case("fit --resume: elapsed " + label,
             ["fit", "--train", train, "--target", "y", "--out", j("f5.json"), "--checkpoint", bad, "--resume",
              "--quiet"], root, (1,), "elapsed_seconds")


def copy_folder_file(src, dst):
    with open(src, "rb") as f:
        data = f.read()
    with open(dst, "wb") as f:
        f.write(data)
    return dst


# Every subcommand (the action word included) with a minimal valid-looking argument list.
SUBCOMMANDS = [["steady"], ["inverse"], ["simulate"], ["envelope"], ["step-response"], ["datagen"], ["narx"],
               ["validate"], ["extrapolation"], ["baseline"], ["fit"], ["front", "show"], ["front", "select"],
               ["front", "export"], ["front", "import"], ["front", "upgrade"], ["qp"], ["scenario"], ["robustness"],
               ["ensemble", "select"], ["manifest", "build"], ["select-nominal"], ["bench"], ["report"],
               ["calibrate"], ["risk-curve"], ["codegen"]]


def exit_code_cases(root, j, train):
    """One exit-code convention: usage errors (unknown, missing, exclusive, out-of-range flags)
    exit 2 on every subcommand."""
    for cmd in SUBCOMMANDS:
        case(" ".join(cmd) + " unknown flag", cmd + ["--no-such-flag", "1"], root, (2,), "no-such-flag")
    # A required flag left out (those with one; the others run on their defaults).
    for cmd, args, flag in [
        (["steady"], ["--f", "40"], "--zc"), (["inverse"], ["--H", "40"], "--qc"),
        (["simulate"], ["--out", j("o.csv")], "--inputs"), (["step-response"], [], "--out"),
        (["datagen"], ["--out", j("dg")], "--campaign"), (["narx"], ["--campaign-dir", j("dg0")], "--out"),
        (["validate"], ["--front", j("fH.json")], "--dataset"),
        (["extrapolation"], ["--front", j("fH.json"), "--dataset", j("ds0", "H")], "--envelope-dataset"),
        (["baseline"], [], "--dataset"), (["fit"], ["--train", train, "--out", j("f4.json")], "--target"),
        (["front", "export"], ["--front", j("front.json")], "--format"),
        (["front", "import"], ["--train", train, "--target", "y", "--out", j("f4.json")], "--equation"),
        (["qp"], [], "--problem"), (["scenario"], ["--id", "1", "--out", j("run")], "--controller"),
        (["robustness"], ["--episodes", "1", "--out", j("rb")], "--seed"),
        (["manifest", "build"], ["--fronts", j("adir"), "--out", j("m.json")], "--datasets"),
        (["report"], [], "--runs"),
        (["calibrate"], ["--seed", "1", "--out", j("cal.json")], "--risk"),
        (["calibrate"], ["--risk", "0.1", "--out", j("cal.json")], "--seed"),
        (["risk-curve"], ["--seed", "1", "--out", j("rc")], "--models"),
        (["codegen"], ["--controller", "NMPC_SRM"], "--out")]:
        case(" ".join(cmd) + " without " + flag, cmd + args, root, (2,), flag[2:])
    # Flags that exclude or need each other.
    for args, what in [
        (["fit", "--target", "y", "--out", j("f4.json")], "exactly one of --dataset or --train"),
        (["fit", "--train", train, "--dataset", j("ds0", "H"), "--target", "y", "--out", j("f4.json")],
         "exactly one of --dataset or --train"),
        (["fit", "--dataset", j("ds0", "H"), "--features", "a", "--target", "H_t0", "--out", j("f4.json")],
         "--train form only"),
        (["fit", "--train", train, "--target", "y", "--out", j("f4.json"), "--resume", "--no-checkpoint"],
         "--resume needs"),
        (["front", "import", "--equation", "x0", "--target", "y", "--out", j("f4.json")],
         "exactly one of --dataset or --train"),
        (["narx", "--out", j("nx")], "exactly one of --campaign-dir and --from-csv"),
        (["narx", "--campaign-dir", j("dg0"), "--from-csv", train, "--out", j("nx")],
         "exactly one of --campaign-dir and --from-csv"),
        (["narx", "--from-csv", train, "--input-timing", "later", "--out", j("nx")], "--input-timing"),
        (["validate", "--front", j("fH.json"), "--dataset", j("ds0", "H"), "--index", "0", "--complexity", "1"],
         "at most one"),
        (["validate", "--front", j("fH.json"), "--dataset", j("ds0", "H"), "--split", "train"], "--split"),
        (["front", "select", j("front.json"), "--index", "0", "--complexity", "1", "--out", j("f4.json")],
         "at most one"),
        (["front", "export", j("front.json"), "--format", "infix", "--name", "m"], "--name applies"),
        (["datagen", "--campaign", "zone1", "--disturbances", "gusty", "--out", j("dg")], "--disturbances"),
        (["ensemble", "select", "--campaign", j("adir"), "--fronts", j("adir")], "--campaign"),
        (["step-response", "--samples", "2", "--out", j("sr.csv")], "--samples"),
        (["envelope", "--points", "1"], "--points"),
        (["scenario", "--id", "1", "--controller", "NMPC_XX", "--out", j("run")], "--controller"),
        (["scenario", "--id", "1", "--controller", "NMPC_MM", "--solver", "cplex", "--out", j("run")], "--solver"),
        (["scenario", "--id", "1", "--controller", "NMPC_MM", "--constraint-correction", "some", "--out",
          j("run")], "--constraint-correction"),
        (["robustness", "--episodes", "1", "--seed", "1", "--controllers", "NMPC_XX", "--out", j("rb")],
         "NMPC_XX")]:
        case(" ".join(args[:2]) + ": " + what, args, root, (2,), what)

def main():
    global SRMPC
    if len(sys.argv) < 2:
        print(__doc__)
        return 2
    SRMPC = os.path.abspath(sys.argv[1])
    verbose = "--verbose" in sys.argv
    with tempfile.TemporaryDirectory(prefix="srmpc_bad_input_") as root:
        j = lambda *p: os.path.join(root, *p)
        good_in = write(j("in.csv"), "t_s,f_Hz,zc\n0,40,0.3\n30,40,0.3\n")
        train = write(j("train.csv"), "x0,x1,y\n" + "".join(
            "%g,%g,%g\n" % (i * 0.1, 1 - i * 0.05, i * 0.1 * (1 - i * 0.05) + 1) for i in range(30)))
        code, _, err = run(["front", "import", "--equation", "x0 * x1 + 1", "--train", train,
                            "--target", "y", "--out", j("front.json")])
        if code != 0:
            print("setup failed: front import: " + err)
            return 1
        front = json.load(open(j("front.json")))
        os.mkdir(j("adir"))
        os.symlink(j("in.csv"), j("link.csv"))
        os.mkfifo(j("fifo"))

        # --- simulate: physics, numbers, types, outputs ---
        sim = lambda csv, *extra: ["simulate", "--inputs", write(j("bad.csv"), csv), "--out", j("o.csv")] + list(extra)
        for label, csv in [
            ("f huge", "t_s,f_Hz,zc\n0,1e9,0.3\n30,40,0.3\n"),
            ("f negative", "t_s,f_Hz,zc\n0,-40,0.3\n30,40,0.3\n"),
            ("f nan", "t_s,f_Hz,zc\n0,nan,0.3\n30,40,0.3\n"),
            ("zc > 1", "t_s,f_Hz,zc\n0,40,3\n30,40,0.3\n"),
            ("pr negative", "t_s,f_Hz,zc,pm_Pa,pr_Pa\n0,40,0.3,1e4,-1e8\n30,40,0.3,1e4,2e5\n"),
            ("pm huge", "t_s,f_Hz,zc,pm_Pa,pr_Pa\n0,40,0.3,1e300,2e5\n30,40,0.3,1e4,2e5\n"),
            ("text", "t_s,f_Hz,zc\n0,forty,0.3\n"),
            ("missing column", "t_s,f_Hz\n0,40\n"),
            ("duplicate column", "t_s,f_Hz,zc,zc\n0,40,0.3,0.3\n"),
            ("time backwards", "t_s,f_Hz,zc\n30,40,0.3\n0,40,0.3\n"),
            ("short row", "t_s,f_Hz,zc\n0,40\n"),
            ("empty", ""),
        ]:
            case("simulate " + label, sim(csv), root, (1,), "bad.csv")
        # A state outside the physical domain is bad input (1); a malformed list a flag error (2).
        for x0, code in [("-1,2.5e5,3e-4", 1), ("1e9,2.5e5,3e-4", 1), ("15,nan,3e-4", 2),
                         ("15,2.5e5", 2), ("a,b,c", 2), ("15,,3e-4", 2)]:
            case("simulate --x0 " + x0, sim("t_s,f_Hz,zc\n0,40,0.3\n30,40,0.3\n", "--x0", x0), root, (code,),
                 "--x0")
        for flag, value, code in [("--rtol", "nan", 2), ("--rtol", "-1", 2), ("--pr", "-1e8", 1), ("--pm", "inf", 2)]:
            case("simulate %s %s" % (flag, value), ["simulate", "--inputs", good_in, "--out", j("o.csv"), flag, value],
                 root, (code,), flag[2:])
        for target in [good_in, j("adir"), j("link.csv"), j("fifo"), "/dev/null", j("nodir", "o.csv")]:
            case("simulate --out " + target, ["simulate", "--inputs", good_in, "--out", target], root, (1,), "--out")

        # --- steady / inverse / envelope / step-response ---
        for args, code, what in [(["--f", "1e9", "--zc", "0.3"], 1, "f"), (["--f", "40", "--zc", "0"], 1, "Zc"),
                                 (["--f", "40", "--zc", "0.3", "--pr", "-1e8"], 1, "p_r"),
                                 (["--f", "nan", "--zc", "0.3"], 2, "--f"), (["--f", "x", "--zc", "0.3"], 2, "--f"),
                                 (["--zc", "0.3"], 2, "--f")]:
            case("steady " + " ".join(args), ["steady"] + args, root, (code,), what)
        for args, code, what in [(["--H", "-1", "--qc", "1"], 1, "H"), (["--H", "1e300", "--qc", "1"], 1, "H"),
                                 (["--H", "40", "--qc", "nan"], 2, "--qc")]:
            case("inverse " + " ".join(args), ["inverse"] + args, root, (code,), what)
        case("envelope --points -5", ["envelope", "--points", "-5", "--json"], root, (2,), "--points")
        case("envelope --f 1e9", ["envelope", "--f", "1e9", "--json"], root, (2,), "--f")
        for args, code, what in [(["--f", "1e9"], 1, "f"), (["--samples", "-3"], 2, "--samples"), (["--dzc", "5"], 1, "Zc")]:
            case("step-response " + " ".join(args), ["step-response"] + args + ["--out", j("sr.csv")], root, (code,),
                 what)

        # --- qp ---
        qp_ok = {"n": 2, "m": 1, "P": {"i": [0, 1], "j": [0, 1], "x": [1, 1]}, "q": [1, 1],
                 "A": {"i": [0, 0], "j": [0, 1], "x": [1, 1]}, "l": [1], "u": [2]}
        for label, edit in [("n huge", {"n": 10 ** 12}), ("n negative", {"n": -2}), ("l > u", {"l": [3]}),
                            ("q text", {"q": ["a", 1]}), ("index out of range", {"A": {"i": [0, 5], "j": [0, 1], "x": [1, 1]}}),
                            ("missing P", {"P": None})]:
            d = dict(qp_ok)
            d.update(edit)
            if edit.get("P", 0) is None:
                del d["P"]
            case("qp " + label, ["qp", "--problem", write(j("qp.json"), json.dumps(d))], root, (1,), "qp.json")
        case("qp not json", ["qp", "--problem", write(j("qp.json"), "{")], root, (1,), "qp.json")

        # --- fronts ---
        for label, mutate in [
            ("complexity label", lambda f: f["front"][0].__setitem__("complexity", 9)),
            ("complexity text", lambda f: f["front"][0].__setitem__("complexity", "five")),
            ("feature index", lambda f: [n.__setitem__(3, 7) for n in f["front"][0]["nodes"] if n[0] == "var"]),
            ("schema", lambda f: f.__setitem__("schema", "other")),
            ("version", lambda f: f.__setitem__("schema_version", 99)),
            ("loss negative", lambda f: f["front"][0].__setitem__("loss", -2)),
            ("no front", lambda f: f.pop("front")),
            ("nodes object", lambda f: f["front"][0].__setitem__("nodes", {})),
            ("weights text", lambda f: f.setdefault("options", {}).__setitem__("complexity_of_constants", "x")),
        ]:
            f = json.loads(json.dumps(front))
            mutate(f)
            path = write(j("bad_front.json"), json.dumps(f))
            case("front show: " + label, ["front", "show", path], root, (1,), "bad_front.json")
            case("validate: " + label, ["validate", "--front", path, "--dataset", j("adir")], root, (1,),
                 "bad_front.json")
        case("front select out=in", ["front", "select", "--front", j("front.json"), "--out", j("front.json")], root,
             (1,), "--out")
        case("front export unknown format", ["front", "export", "--front", j("front.json"), "--format", "cobol"], root,
             (2,), "cobol")
        case("front import bad equation", ["front", "import", "--equation", "x0 +* 1", "--train", train,
                                           "--target", "y", "--out", j("f2.json")], root, (1,), "x0 +* 1")
        case("front import unknown variable", ["front", "import", "--equation", "x9 + 1", "--train", train,
                                               "--target", "y", "--out", j("f2.json")], root, (1,), "x9")

        # --- fit ---
        case("fit --out = --train", ["fit", "--train", train, "--target", "y", "--out", train], root, (1,), "--out")
        case("fit unknown target", ["fit", "--train", train, "--target", "nope", "--out", j("f3.json"),
                                    "--timeout", "1"], root, (1,), "nope")
        case("fit --timeout nan", ["fit", "--train", train, "--target", "y", "--out", j("f3.json"), "--timeout", "nan"],
             root, (2,), "--timeout")
        case("fit options not an object", ["fit", "--train", train, "--target", "y", "--out", j("f3.json"),
                                           "--options", write(j("opt.json"), "[1]")], root, (1,), "opt.json")
        case("fit options huge maxsize", ["fit", "--train", train, "--target", "y", "--out", j("f3.json"),
                                          "--options", write(j("opt.json"), '{"maxsize": 1e30}')], root, (1,), "maxsize")

        # --- datagen / narx / validate / baseline ---
        case("datagen unknown campaign", ["datagen", "--campaign", "zone9", "--out", j("dg")], root, (2,), "zone9")
        case("datagen --samples -1", ["datagen", "--campaign", "zone1", "--samples", "-1", "--out", j("dg")], root,
             (2,), "--samples")
        case("datagen --noise-sigma-H 1e308", ["datagen", "--campaign", "zone1", "--noise", "--noise-sigma-H", "1e308",
                                              "--out", j("dg")], root, (2,), "--noise-sigma-H")
        case("datagen --box f huge", ["datagen", "--campaign", "zone1", "--samples", "50", "--box", "30,1e9,0.1,0.5",
                                     "--out", j("dg")], root, (1,), "f_max")
        case("datagen --box text", ["datagen", "--campaign", "zone1", "--box", "a,b,c,d", "--out", j("dg")], root, (2,),
             "--box")
        case("datagen --perturb bad", ["datagen", "--campaign", "zone1", "--samples", "50", "--perturb",
                                      write(j("p.json"), '{"wear": 7}'), "--out", j("dg")], root, (1,), "p.json")
        case("datagen --perturb pr", ["datagen", "--campaign", "zone1", "--samples", "50", "--perturb",
                                     write(j("p.json"), '{"dpr_Pa": -1e7}'), "--out", j("dg")], root, (1,), "p.json")
        case("datagen --out file", ["datagen", "--campaign", "zone1", "--samples", "50", "--out", good_in], root, (1,),
             "--out")
        case("datagen --out symlink", ["datagen", "--campaign", "zone1", "--samples", "50", "--out", j("link.csv")],
             root, (1,), "--out")
        case("narx no campaign", ["narx", "--campaign-dir", j("adir"), "--out", j("nx")], root, (1,), "adir")
        case("narx --ny huge", ["narx", "--campaign-dir", j("adir"), "--ny", "1e9", "--out", j("nx")], root, (2,),
             "--ny")
        case("narx csv nan", ["narx", "--from-csv", write(j("s.csv"), "f_Hz,zc,H_m,qc_m3h\n40,0.3,nan,1\n"),
                              "--out", j("nx")], root, (1,), "s.csv")
        case("narx csv duplicate", ["narx", "--from-csv", write(j("s.csv"), "f_Hz,zc,H_m,H_m\n40,0.3,1,1\n"),
                                    "--out", j("nx")], root, (1,), "s.csv")
        case("baseline no dataset", ["baseline", "--dataset", j("adir")], root, (1,), "dataset.json")

        # --- scenario / robustness / ensemble / report / select-nominal / bench ---
        for label, cfg in [
            ("f 70", '{"initial_inputs": {"f_Hz": 70, "zc": 0.3}}'),
            ("unreachable", '{"setpoints": [{"k": 0, "H_m": 38, "qc_m3h": 1.2}, {"k": 3, "H_m": 500, "qc_m3h": 1}]}'),
            ("outside tight", '{"envelope": "tight", "setpoints": [{"k": 0, "H_m": 38, "qc_m3h": 1.2}, {"k": 3, "H_m": 121.7, "qc_m3h": 1.4}]}'),
            ("samples huge", '{"samples": 99999999999}'),
            ("samples text", '{"samples": "many"}'),
            ("unknown key", '{"sampels": 10}'),
            ("pr step", '{"disturbance_steps": [{"k": 3, "dpr_Pa": -1e7}]}'),
            ("bias", '{"bias_steps": [{"k": 3, "df_Hz": -100}]}'),
            ("tuning box", '{"tuning": {"u_max": [1e9, 0.58]}}'),
            ("noise nan", '{"noise": {"sigma_H_m": -1}}'),
            ("not json", '{"samples": 1'),
        ]:
            path = write(j("sc.json"), cfg)
            case("scenario " + label, ["scenario", "--id", "1", "--controller", "NMPC_MM", "--config", path,
                                       "--out", j("run")], root, (1,), "sc.json")
        case("scenario --out = --config", ["scenario", "--id", "1", "--controller", "NMPC_MM", "--config",
                                           write(j("adir", "scenario.json"), "{}"), "--out", j("adir")], root, (1,),
             "--out")
        os.remove(j("adir", "scenario.json"))
        case("scenario unknown id", ["scenario", "--id", "9", "--controller", "NMPC_MM", "--out", j("run")], root,
             (2,), "--id")
        case("scenario --envelope-backoff nan", ["scenario", "--id", "1", "--controller", "NMPC_MM",
                                                 "--envelope-backoff", "nan", "--out", j("run")], root, (2,),
             "--envelope-backoff")
        for label, cfg in [("sp_f", '{"sp_f_min_Hz": 10}'), ("pr offset", '{"pr_offset_bar": 3}'),
                           ("hold huge", '{"hold_min": 99999999999}'), ("unknown", '{"wair_min": 1}'),
                           ("type", '{"wear_min": "low"}')]:
            case("robustness " + label, ["robustness", "--episodes", "1", "--seed", "1", "--controllers", "NMPC_MM",
                                         "--config", write(j("rc.json"), cfg), "--out", j("rb")], root, (1,), "rc.json")
        case("robustness --episodes 0", ["robustness", "--episodes", "0", "--seed", "1", "--out", j("rb")], root, (2,),
             "--episodes")
        case("ensemble no campaign", ["ensemble", "select", "--campaign", j("adir")], root, (1,), "adir")
        case("report no runs", ["report", "--runs", j("nothing"), "--out", j("r.html")], root, (1,), "nothing")
        case("select-nominal --scenario 9", ["select-nominal", "--scenario", "9"], root, (2,), "--scenario")
        case("bench bad solver", ["bench", "--solvers", "cplex", "--out", j("bn")], root, (2,), "cplex")
        case("bench bad size", ["bench", "--ensemble-sizes", "x", "--out", j("bn")], root, (2,), "--ensemble-sizes")

        strict_format_cases(root, j, front, train)
        exit_code_cases(root, j, train)
        case("unknown subcommand", ["frobnicate"], root, (2,), "frobnicate")

    print("bad-input campaign: %d cases, %d failed" % (CASES, len(FAILURES)))
    for name, args, why, err in FAILURES:
        print("FAIL %s: %s\n  srmpc %s\n  stderr: %s" % (name, why, " ".join(args), err))
    if verbose and not FAILURES:
        print("all cases passed")
    if CASES != EXPECTED_CASES:
        # A case that silently stopped running (a loop over an empty list, an early return) is a
        # test that no longer tests: the count is part of the campaign.
        print("FAIL: %d cases ran, expected %d (update EXPECTED_CASES when adding cases)"
              % (CASES, EXPECTED_CASES))
        return 1
    return 1 if FAILURES else 0


if __name__ == "__main__":
    sys.exit(main())
