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


def case(name, args, root, expect_codes=(1, 2), must_name=None):
    """Runs one bad invocation and checks the rules; `must_name` must appear in stderr."""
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
    if must_name and must_name not in err:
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
        for flag, value in [("--rtol", "nan"), ("--rtol", "-1"), ("--pr", "-1e8"), ("--pm", "inf")]:
            case("simulate %s %s" % (flag, value), ["simulate", "--inputs", good_in, "--out", j("o.csv"), flag, value], root)
        for target in [good_in, j("adir"), j("link.csv"), j("fifo"), "/dev/null", j("nodir", "o.csv")]:
            case("simulate --out " + target, ["simulate", "--inputs", good_in, "--out", target], root, (1,))

        # --- steady / inverse / envelope / step-response ---
        for args in [["--f", "1e9", "--zc", "0.3"], ["--f", "40", "--zc", "0"], ["--f", "40", "--zc", "0.3", "--pr", "-1e8"],
                     ["--f", "nan", "--zc", "0.3"], ["--f", "x", "--zc", "0.3"], ["--zc", "0.3"]]:
            case("steady " + " ".join(args), ["steady"] + args, root)
        for args in [["--H", "-1", "--qc", "1"], ["--H", "1e300", "--qc", "1"], ["--H", "40", "--qc", "nan"]]:
            case("inverse " + " ".join(args), ["inverse"] + args, root)
        case("envelope --points -5", ["envelope", "--points", "-5", "--json"], root)
        case("envelope --f 1e9", ["envelope", "--f", "1e9", "--json"], root)
        for args in [["--f", "1e9"], ["--samples", "-3"], ["--dzc", "5"]]:
            case("step-response " + " ".join(args), ["step-response"] + args + ["--out", j("sr.csv")], root)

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
            case("validate: " + label, ["validate", "--front", path, "--dataset", j("adir")], root, (1,))
        case("front select out=in", ["front", "select", "--front", j("front.json"), "--out", j("front.json")], root, (1,))
        case("front export unknown format", ["front", "export", "--front", j("front.json"), "--format", "cobol"], root)
        case("front import bad equation", ["front", "import", "--equation", "x0 +* 1", "--train", train,
                                           "--target", "y", "--out", j("f2.json")], root, (1,))
        case("front import unknown variable", ["front", "import", "--equation", "x9 + 1", "--train", train,
                                               "--target", "y", "--out", j("f2.json")], root, (1,))

        # --- fit ---
        case("fit --out = --train", ["fit", "--train", train, "--target", "y", "--out", train], root, (1,))
        case("fit unknown target", ["fit", "--train", train, "--target", "nope", "--out", j("f3.json"),
                                    "--timeout", "1"], root, (1,))
        case("fit --timeout nan", ["fit", "--train", train, "--target", "y", "--out", j("f3.json"), "--timeout", "nan"], root, (2,))
        case("fit options not an object", ["fit", "--train", train, "--target", "y", "--out", j("f3.json"),
                                           "--options", write(j("opt.json"), "[1]")], root, (1,))
        case("fit options huge maxsize", ["fit", "--train", train, "--target", "y", "--out", j("f3.json"),
                                          "--options", write(j("opt.json"), '{"maxsize": 1e30}')], root, (1,))

        # --- datagen / narx / validate / baseline ---
        case("datagen unknown campaign", ["datagen", "--campaign", "zone9", "--out", j("dg")], root)
        case("datagen --samples -1", ["datagen", "--campaign", "zone1", "--samples", "-1", "--out", j("dg")], root)
        case("datagen --noise-sigma-H 1e308", ["datagen", "--campaign", "zone1", "--noise", "--noise-sigma-H", "1e308",
                                              "--out", j("dg")], root, (2,))
        case("datagen --box f huge", ["datagen", "--campaign", "zone1", "--samples", "50", "--box", "30,1e9,0.1,0.5",
                                     "--out", j("dg")], root, (1,))
        case("datagen --box text", ["datagen", "--campaign", "zone1", "--box", "a,b,c,d", "--out", j("dg")], root, (2,),
             "--box")
        case("datagen --perturb bad", ["datagen", "--campaign", "zone1", "--samples", "50", "--perturb",
                                      write(j("p.json"), '{"wear": 7}'), "--out", j("dg")], root, (1,), "p.json")
        case("datagen --perturb pr", ["datagen", "--campaign", "zone1", "--samples", "50", "--perturb",
                                     write(j("p.json"), '{"dpr_Pa": -1e7}'), "--out", j("dg")], root, (1,), "p.json")
        case("datagen --out file", ["datagen", "--campaign", "zone1", "--samples", "50", "--out", good_in], root, (1,))
        case("datagen --out symlink", ["datagen", "--campaign", "zone1", "--samples", "50", "--out", j("link.csv")], root, (1,))
        case("narx no campaign", ["narx", "--campaign-dir", j("adir"), "--out", j("nx")], root, (1,))
        case("narx --ny huge", ["narx", "--campaign-dir", j("adir"), "--ny", "1e9", "--out", j("nx")], root, (2,))
        case("narx csv nan", ["narx", "--from-csv", write(j("s.csv"), "f_Hz,zc,H_m,qc_m3h\n40,0.3,nan,1\n"),
                              "--out", j("nx")], root, (1,))
        case("narx csv duplicate", ["narx", "--from-csv", write(j("s.csv"), "f_Hz,zc,H_m,H_m\n40,0.3,1,1\n"),
                                    "--out", j("nx")], root, (1,), "s.csv")
        case("validate no dataset", ["validate", "--front", j("front.json"), "--dataset", j("adir")], root, (1,))
        case("baseline no dataset", ["baseline", "--dataset", j("adir")], root, (1,))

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
                                           write(j("adir", "scenario.json"), "{}"), "--out", j("adir")], root, (1,))
        os.remove(j("adir", "scenario.json"))
        case("scenario unknown id", ["scenario", "--id", "9", "--controller", "NMPC_MM", "--out", j("run")], root)
        case("scenario --envelope-backoff nan", ["scenario", "--id", "1", "--controller", "NMPC_MM",
                                                 "--envelope-backoff", "nan", "--out", j("run")], root, (2,))
        for label, cfg in [("sp_f", '{"sp_f_min_Hz": 10}'), ("pr offset", '{"pr_offset_bar": 3}'),
                           ("hold huge", '{"hold_min": 99999999999}'), ("unknown", '{"wair_min": 1}'),
                           ("type", '{"wear_min": "low"}')]:
            case("robustness " + label, ["robustness", "--episodes", "1", "--seed", "1", "--controllers", "NMPC_MM",
                                         "--config", write(j("rc.json"), cfg), "--out", j("rb")], root, (1,), "rc.json")
        case("robustness --episodes 0", ["robustness", "--episodes", "0", "--seed", "1", "--out", j("rb")], root)
        case("ensemble no campaign", ["ensemble", "select", "--campaign", j("adir")], root, (1,))
        case("report no runs", ["report", "--runs", j("nothing"), "--out", j("r.html")], root, (1,))
        case("select-nominal --scenario 9", ["select-nominal", "--scenario", "9"], root)
        case("bench bad solver", ["bench", "--solvers", "cplex", "--out", j("bn")], root)
        case("bench bad size", ["bench", "--ensemble-sizes", "x", "--out", j("bn")], root)

        # --- flags in general ---
        for cmd in ["simulate", "steady", "datagen", "narx", "fit", "scenario", "robustness", "qp", "report", "validate"]:
            case(cmd + " unknown flag", [cmd, "--no-such-flag", "1"], root, (2,))
        case("unknown subcommand", ["frobnicate"], root, (2,))

    print("bad-input campaign: %d cases, %d failed" % (CASES, len(FAILURES)))
    for name, args, why, err in FAILURES:
        print("FAIL %s: %s\n  srmpc %s\n  stderr: %s" % (name, why, " ".join(args), err))
    if verbose and not FAILURES:
        print("all cases passed")
    return 1 if FAILURES else 0


if __name__ == "__main__":
    sys.exit(main())
