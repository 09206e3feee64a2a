"""srmpc.load_models / srmpc.load_front on the shipped models (models/manifest.json)."""

import json
import os

import numpy as np
import pytest

import srmpc
from conftest import SOURCE_DIR

MANIFEST = os.path.join(SOURCE_DIR, "models", "manifest.json")


@pytest.fixture(scope="module")
def models():
    return srmpc.load_models(MANIFEST)


def test_manifest_loads_every_pair(models):
    doc = json.load(open(MANIFEST))
    assert models["inputs"] == doc["inputs"] and models["outputs"] == doc["outputs"]
    assert set(models["pairs"]) == set(doc["pairs"])
    for name, pair in models["pairs"].items():
        assert set(pair["models"]) == set(doc["outputs"]), name
    assert set(models["controllers"]) == set(doc["controllers"])


def test_model_matches_front_member_in_physical_units(models):
    """NarxModel = the front member's expression with the data set's scaler around it."""
    model = models["pairs"]["single_nominal"]["models"]["H"]
    path = os.path.join(SOURCE_DIR, "models", "fronts", "single_H.json")
    doc = json.load(open(path))
    front = srmpc.load_front(path)
    index = next(i for i, m in enumerate(front.members) if m["complexity"] == model.complexity)
    names = model.regressors
    assert names == front.features
    rng = np.random.default_rng(0)
    variables = doc["dataset"]["dataset_json"]["scaler"]["variables"]  # front schema v3
    var = [n.rsplit("_t", 1)[0] for n in names]
    offs = np.array([variables[v]["offset"] for v in var])
    scales = np.array([variables[v]["scale"] for v in var])
    Xs = rng.uniform(-0.5, 0.5, size=(20, len(names)))
    Xp = offs + scales * Xs
    y_off = variables[model.output]["offset"]
    y_scale = variables[model.output]["scale"]
    expected = y_off + y_scale * front.predict(Xs, member=index)
    np.testing.assert_allclose(model.evaluate(Xp), expected, rtol=1e-12, atol=1e-12 * abs(y_scale))


def test_gradient_matches_finite_differences(models):
    model = models["pairs"]["zone2"]["models"]["qc"]
    x = np.array([[1.0] * len(model.regressors)])
    x = x * 0 + np.linspace(0.5, 1.5, len(model.regressors))
    v, g = model.value_and_gradient(x)
    assert v[0] == model.evaluate(x)[0]
    h = 1e-6
    for i in range(len(model.regressors)):
        xp, xm = x.copy(), x.copy()
        xp[0, i] += h
        xm[0, i] -= h
        fd = (model.evaluate(xp)[0] - model.evaluate(xm)[0]) / (2 * h)
        assert g[0, i] == pytest.approx(fd, rel=1e-5, abs=1e-7)


def test_front_member_selection():
    front = srmpc.load_front(os.path.join(SOURCE_DIR, "models", "fronts", "zone1_H.json"))
    assert len(front) == len(front.members) > 1
    X = np.zeros((3, len(front.features)))
    assert front.predict(X, member="accuracy").shape == (3,)
    m = front.model(complexity=front.members[-1]["complexity"])
    assert m.complexity == front.members[-1]["complexity"]
    with pytest.raises(ValueError):
        front.model(rule="best", index=0)
    with pytest.raises(ValueError, match="front"):
        srmpc.load_front(os.path.join(SOURCE_DIR, "models", "manifest.json"))


def test_front_from_malformed_json_text_is_an_srmpc_error():
    # Text that is not JSON reaches Python as srmpc.SrmpcError (a ValueError) naming the source
    # and the line:column, like a file read, not as a parser exception of the C++ library.
    with pytest.raises(srmpc.SrmpcError, match=r"^<text>:2:1: invalid JSON"):
        srmpc._core.Front.from_json_string('{"schema": "srmpc.pareto_front",\n', "<text>")
    good = open(os.path.join(SOURCE_DIR, "models", "fronts", "zone1_H.json")).read()
    assert len(srmpc._core.Front.from_json_string(good, "zone1_H.json")) > 1
