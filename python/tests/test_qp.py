"""srmpc.qp.solve against the Maros–Mészáros reference optima (tests/data/qp/, format in
tests/data/README.md) and on small problems with known answers."""

import glob
import os

import numpy as np
import pytest

import srmpc
from conftest import SOURCE_DIR

DATA = os.path.join(SOURCE_DIR, "tests", "data", "qp")


def reference_optima():
    """NAME -> OPT from maros_meszaros_reference_optima.txt (includes the constant r)."""
    table = {}
    with open(os.path.join(DATA, "maros_meszaros_reference_optima.txt")) as f:
        for line in f:
            if line.strip() and not line.startswith("#"):
                name, _m, _n, opt = line.split()
                table[name] = float(opt)
    return table


PROBLEMS = sorted(os.path.basename(p)[:-5] for p in glob.glob(os.path.join(DATA, "maros_meszaros", "*.json")))


def test_the_set_is_there():
    assert len(PROBLEMS) == 36
    assert set(PROBLEMS) <= set(reference_optima())


# Every problem of the set against its reference optimum.
@pytest.mark.parametrize("name", PROBLEMS)  # the whole set, as qp_maros_meszaros_test
def test_maros_meszaros(name):
    p = srmpc.qp.read_problem(os.path.join(DATA, "maros_meszaros", name + ".json"))
    ref = reference_optima()[name]
    res = srmpc.qp.solve(p["P"], p["q"], p["A"], p["l"], p["u"])
    assert res.status == "solved", res
    objective = res.objective + p["r"]
    # The pass criterion of tests/data/README.md.
    assert abs(objective - ref) <= 1e-6 * max(1.0, abs(ref)), (objective, ref)
    assert srmpc.qp.scaled_constraint_violation(p["A"], p["l"], p["u"], res.x) <= 1e-7
    # KKT stationarity with OSQP's sign convention: P x + q + A' y = 0.
    P = np.triu(p["P"]) + np.triu(p["P"], 1).T
    r = P @ res.x + p["q"] + p["A"].T @ res.y
    assert np.max(np.abs(r)) <= 1e-6 * max(1.0, np.max(np.abs(p["q"])))
    assert res.info.obj_val == res.objective and res.info.iter == res.iterations


def test_osqp_demo_problem():
    P = np.array([[4.0, 1.0], [1.0, 2.0]])
    A = np.array([[1.0, 1.0], [1.0, 0.0], [0.0, 1.0]])
    res = srmpc.qp.solve(P, [1.0, 1.0], A, [1.0, 0.0, 0.0], [1.0, 0.7, 0.7], eps_primal=1e-10)
    assert res.status == "solved"
    np.testing.assert_allclose(res.x, [0.3, 0.7], atol=1e-9)
    assert res.objective == pytest.approx(1.88, abs=1e-9)
    assert res.prim_inf_cert is None and res.dual_inf_cert is None


def test_unconstrained_and_infeasible():
    res = srmpc.qp.solve(np.eye(2), [1.0, -2.0])
    assert res.status == "solved"
    np.testing.assert_allclose(res.x, [-1.0, 2.0], atol=1e-12)
    # x0 >= 1 and x0 <= 0: infeasible, with a certificate y (A'y = 0, u'max(y,0) + l'min(y,0) < 0).
    A = np.array([[1.0], [1.0]])
    l, u = np.array([1.0, -np.inf]), np.array([np.inf, 0.0])
    res = srmpc.qp.solve(np.eye(1), [0.0], A, l, u)
    assert res.status == "primal_infeasible"
    y = res.prim_inf_cert
    assert abs(A.T @ y).max() < 1e-9
    fin = lambda b, v: np.where(np.isfinite(b), b, 0.0) * v
    assert np.sum(fin(u, np.maximum(y, 0))) + np.sum(fin(l, np.minimum(y, 0))) < 0
    # Unbounded LP-like problem: min -x0, x0 >= 0.
    res = srmpc.qp.solve(np.zeros((1, 1)), [-1.0], np.array([[1.0]]), [0.0], [np.inf])
    assert res.status == "dual_infeasible" and res.dual_inf_cert[0] > 0


def test_settings_are_checked():
    with pytest.raises(TypeError, match="unknown QP setting"):
        srmpc.qp.solve(np.eye(1), [0.0], rho=1.0)
    with pytest.raises(ValueError):
        srmpc.qp.solve(np.eye(1), [0.0], max_iter=0)
    with pytest.raises(ValueError):
        srmpc.qp.solve(np.eye(2), [0.0])
