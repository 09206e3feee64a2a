"""Shared fixtures of the Python tests (run by ctest as python_<file>, see python/CMakeLists.txt).

ctest sets PYTHONPATH to <build>/python, SRMPC_BIN_DIR to <build>/bin and SRMPC_SOURCE_DIR to
the source tree; run by hand:
    PYTHONPATH=build/python SRMPC_BIN_DIR=build/bin /usr/bin/python3 -m pytest python/tests
"""

import os

import numpy as np
import pytest

SOURCE_DIR = os.environ.get("SRMPC_SOURCE_DIR") or os.path.abspath(
    os.path.join(os.path.dirname(__file__), "..", ".."))
BIN_DIR = os.environ.get("SRMPC_BIN_DIR") or os.path.join(SOURCE_DIR, "build", "bin")


def law_data(rows, seed):
    """X uniform in [-2, 2]^3 and y = x0*x1 + x2."""
    rng = np.random.default_rng(seed)
    X = rng.uniform(-2.0, 2.0, size=(rows, 3))
    return X, X[:, 0] * X[:, 1] + X[:, 2]


# A search budget that recovers y = x0*x1 + x2 in a few seconds (as in the C++ search tests).
FAST = dict(niterations=30, populations=6, ncycles_per_iteration=60, maxsize=15,
            early_stop_condition=1e-24, verbosity=0)


@pytest.fixture(scope="session")
def srmpc_binary():
    path = os.path.join(BIN_DIR, "srmpc")
    if not os.path.exists(path):
        pytest.fail(f"the srmpc program is not built: {path} (build the srmpc target)")
    return path


@pytest.fixture(scope="session")
def fitted_law():
    import srmpc
    X, y = law_data(200, 0)
    return srmpc.SymbolicRegressor(random_state=7, **FAST).fit(X, y)
