"""Round trips with the CLI's JSON: a front written by `srmpc fit` loads in Python and evaluates
like the C++ engine (its recorded losses), and a front written by Python reads in the CLI."""

import csv
import json
import subprocess

import numpy as np
import pytest

import srmpc
from conftest import law_data


@pytest.fixture(scope="module")
def cli_front(tmp_path_factory, srmpc_binary):
    d = tmp_path_factory.mktemp("cli")
    X, y = law_data(120, 11)
    with open(d / "train.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["a", "b", "c", "y"])
        for row, t in zip(X, y):
            w.writerow([repr(float(v)) for v in row] + [repr(float(t))])
    (d / "opts.json").write_text(json.dumps(
        {"populations": 4, "population_size": 20, "ncycles_per_iteration": 30, "niterations": 4,
         "maxsize": 15, "unary_operators": ["sin"]}))
    subprocess.run([srmpc_binary, "fit", "--train", str(d / "train.csv"), "--target", "y",
                    "--options", str(d / "opts.json"), "--seed", "5", "--threads", "1",
                    "--out", str(d / "front.json"), "--no-checkpoint", "--quiet"],
                   check=True, capture_output=True, text=True)
    return d, X, y


def test_cli_front_predicts_like_the_engine(cli_front):
    d, X, y = cli_front
    m = srmpc.SymbolicRegressor.from_json(d / "front.json")
    assert m.variable_names_ == ["a", "b", "c"]
    doc = json.loads((d / "front.json").read_text())
    assert len(m.equations_) == len(doc["front"])
    for i, member in enumerate(doc["front"]):
        mse = float(np.mean((m.predict(X, index=i) - y) ** 2))
        # The loss the C++ engine recorded for this member on the same rows.
        assert mse == pytest.approx(member["loss"], rel=1e-9, abs=1e-28), (i, m.equations_[i])


def test_cli_front_show_and_export_agree(cli_front, srmpc_binary):
    d, _, _ = cli_front
    front = srmpc.load_front(d / "front.json")
    shown = subprocess.run([srmpc_binary, "front", "show", str(d / "front.json")],
                           check=True, capture_output=True, text=True).stdout
    for member in front.members:
        assert member["equation"] in shown
    exported = subprocess.run([srmpc_binary, "front", "export", str(d / "front.json"), "--format", "sympy"],
                              check=True, capture_output=True, text=True).stdout.strip()
    assert exported == front.sympy_string()


def test_python_front_reads_in_the_cli(tmp_path, fitted_law, srmpc_binary):
    path = tmp_path / "py_front.json"
    fitted_law.to_json(path)
    shown = subprocess.run([srmpc_binary, "front", "show", str(path)],
                           check=True, capture_output=True, text=True).stdout
    assert fitted_law.best_["equation"] in shown
    selected = json.loads(subprocess.run([srmpc_binary, "front", "select", str(path), "--json"],
                                         check=True, capture_output=True, text=True).stdout)
    assert selected["complexity"] == fitted_law.best_["complexity"]
