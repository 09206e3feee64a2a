"""srmpc.SymbolicRegressor: recovery of a known law, the estimator API, exports and JSON."""

import json
import os
import pickle

import numpy as np
import pytest

import srmpc
from conftest import FAST, law_data


def test_recovers_x0_x1_plus_x2_exactly(fitted_law):
    Xt, yt = law_data(200, 1)
    mse = float(np.mean((fitted_law.predict(Xt) - yt) ** 2))
    assert mse < 1e-20, (fitted_law.best_, mse)
    assert fitted_law.best_["loss"] < 1e-20
    assert fitted_law.search_["status"] in ("early_stop", "completed")


def test_best_equation_is_the_law_in_sympy(fitted_law):
    import sympy
    x0, x1, x2 = sympy.symbols("x0 x1 x2")
    expr = fitted_law.sympy()
    # Constants are fitted in floating point; the exact law has none or ones that round to it.
    assert sympy.simplify(sympy.nsimplify(expr, rational=True) - (x0 * x1 + x2)) == 0, expr


def test_equations_and_best(fitted_law):
    eqs = fitted_law.equations_
    assert isinstance(eqs, list) and eqs
    assert all(set(e) == {"complexity", "loss", "score", "equation"} for e in eqs)
    assert [e["complexity"] for e in eqs] == sorted(e["complexity"] for e in eqs)
    best = fitted_law.best_
    assert eqs[best["index"]]["equation"] == best["equation"] == fitted_law.equation()
    assert fitted_law.n_features_in_ == 3
    assert "x0" in fitted_law.latex() or "x_{0}" in fitted_law.latex()
    assert "double srmpc_model(const double* x)" in fitted_law.c_code()
    for i in range(len(eqs)):  # every member evaluates
        assert fitted_law.predict(law_data(5, 3)[0], index=i).shape == (5,)


def test_score_is_r2(fitted_law):
    X, y = law_data(100, 5)
    assert fitted_law.score(X, y) > 1 - 1e-12


def test_params_follow_sklearn_conventions():
    m = srmpc.SymbolicRegressor(niterations=3, binary_operators=("+", "*"))
    p = m.get_params()
    assert p["niterations"] == 3 and p["binary_operators"] == ("+", "*")
    assert p["populations"] == 31 and p["population_size"] == 27 and p["maxsize"] == 30
    m.set_params(maxsize=12, parsimony=0.01)
    assert m.maxsize == 12 and m.parsimony == 0.01
    assert m._engine_options()["maxsize"] == 12
    with pytest.raises(ValueError):
        m.set_params(no_such_option=1)


def test_numpy_scalar_parameters():
    """Parameters from a numpy grid (np.int64, np.float64) reach the engine."""
    X, y = law_data(30, 0)
    m = srmpc.SymbolicRegressor(niterations=np.int64(1), populations=np.int64(2),
                                population_size=np.int64(10), ncycles_per_iteration=5,
                                parsimony=np.float64(0.001), verbosity=0, random_state=np.int64(1))
    assert m.fit(X, y).equations_


def test_unknown_operator_is_a_clear_error():
    X, y = law_data(20, 0)
    with pytest.raises(ValueError, match="operator"):
        srmpc.SymbolicRegressor(binary_operators=("+", "frobnicate"), verbosity=0, niterations=1).fit(X, y)


@pytest.mark.parametrize("key", ["template", "guesses"])
def test_template_and_guesses_pass_through(key):
    """template= and guesses= go to the engine as options of the same name. An engine that
    does not have them rejects them with a clear error; one that has them runs."""
    X, y = law_data(50, 0)
    value = "f(x0, x1, x2)" if key == "template" else ["x0*x1 + x2"]
    m = srmpc.SymbolicRegressor(niterations=1, populations=2, population_size=10,
                                ncycles_per_iteration=5, verbosity=0, random_state=0, **{key: value})
    try:
        m.fit(X, y)
    except ValueError as e:
        assert f"'{key}'" in str(e) and "does not support" in str(e), str(e)
    else:
        assert m.equations_


class FrameLike:
    """The part of a pandas DataFrame the estimator uses: .columns and the array protocol."""

    def __init__(self, data, columns):
        self._data = np.asarray(data)
        self.columns = list(columns)
        self.shape = self._data.shape

    def __array__(self, dtype=None):
        return self._data if dtype is None else self._data.astype(dtype)

    def __len__(self):
        return len(self._data)


def test_column_names_from_a_frame_like_X():
    X, y = law_data(200, 0)
    frame = FrameLike(X, ["speed", "torque", "offset"])
    m = srmpc.SymbolicRegressor(random_state=7, **FAST).fit(frame, y)
    assert list(m.feature_names_in_) == ["speed", "torque", "offset"]
    assert "speed" in m.best_["equation"] and "offset" in m.best_["equation"]
    import sympy
    assert {str(s) for s in m.sympy().free_symbols} == {"speed", "torque", "offset"}


def test_json_round_trip(tmp_path, fitted_law):
    path = tmp_path / "front.json"
    fitted_law.to_json(path)
    doc = json.loads(path.read_text())
    assert doc["schema"] == "srmpc.pareto_front"
    back = srmpc.SymbolicRegressor.from_json(path)
    X, _ = law_data(50, 9)
    np.testing.assert_array_equal(back.predict(X), fitted_law.predict(X))
    assert back.equations_ == fitted_law.equations_
    assert back.best_ == fitted_law.best_
    assert back.random_state == 7 and back.maxsize == 15
    front = srmpc.load_front(path)
    np.testing.assert_array_equal(front.predict(X), fitted_law.predict(X))


def test_pickle(fitted_law):
    back = pickle.loads(pickle.dumps(fitted_law))
    X, _ = law_data(20, 4)
    np.testing.assert_array_equal(back.predict(X), fitted_law.predict(X))


def test_same_seed_same_front():
    X, y = law_data(60, 0)
    opts = dict(niterations=3, populations=3, population_size=15, ncycles_per_iteration=20,
                verbosity=0, random_state=3)
    a = srmpc.SymbolicRegressor(procs=1, **opts).fit(X, y)
    b = srmpc.SymbolicRegressor(procs=2, **opts).fit(X, y)
    assert a.equations_ == b.equations_


def test_progress_goes_to_stderr_unless_verbosity_0(capfd):
    X, y = law_data(40, 0)
    opts = dict(niterations=2, populations=2, population_size=10, ncycles_per_iteration=10, random_state=0)
    srmpc.SymbolicRegressor(verbosity=0, **opts).fit(X, y)
    quiet = capfd.readouterr()
    assert quiet.err == "" and quiet.out == ""
    srmpc.SymbolicRegressor(verbosity=1, **opts).fit(X, y)
    loud = capfd.readouterr()
    assert loud.err != "" and loud.out == ""


def test_keyboard_interrupt_stops_the_search_and_keeps_the_front():
    """SIGINT during fit: the search stops early and fit returns the front found so far."""
    import signal
    import threading
    import time
    X, y = law_data(200, 0)
    m = srmpc.SymbolicRegressor(niterations=100000, populations=4, verbosity=0, random_state=0,
                                binary_operators=("+", "-"), procs=1)
    timer = threading.Timer(1.0, lambda: os.kill(os.getpid(), signal.SIGINT))
    start = time.monotonic()
    timer.start()
    with pytest.warns(RuntimeWarning, match="interrupted"):
        m.fit(X, y)
    assert time.monotonic() - start < 30
    assert m.search_["status"] == "interrupted"
    assert m.equations_
