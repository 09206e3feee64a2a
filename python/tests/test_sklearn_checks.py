"""scikit-learn's estimator checks on srmpc.SymbolicRegressor with a tiny search budget.

Checks it cannot pass are listed in EXPECTED_FAILURES with the reason (also in docs/python.md);
they are skipped by name here, since Debian's scikit-learn 1.2 has no expected_failed_checks
argument (added in 1.6)."""

import pytest
from sklearn.utils.estimator_checks import parametrize_with_checks

import srmpc

# check name -> why it cannot pass.
EXPECTED_FAILURES = {
}

TINY = srmpc.SymbolicRegressor(niterations=2, populations=2, population_size=12,
                               ncycles_per_iteration=10, maxsize=10, procs=1, verbosity=0,
                               random_state=0)


def _check_name(check):
    func = getattr(check, "func", check)
    return func.__name__


@parametrize_with_checks([TINY])
def test_sklearn_compatible(estimator, check):
    name = _check_name(check)
    if name in EXPECTED_FAILURES:
        pytest.skip(f"{name}: {EXPECTED_FAILURES[name]}")
    check(estimator)
