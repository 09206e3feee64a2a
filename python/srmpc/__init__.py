"""srmpc from Python (docs/python.md).

* :class:`SymbolicRegressor` -- the symbolic-regression engine (sr_engine) as a scikit-learn
  estimator with PySR's option names.
* :mod:`srmpc.qp` -- ``srmpc.qp.solve(P, q, A, l, u, **settings)``, the dense QP solver.
* :func:`load_front` / :func:`load_models` -- Pareto fronts and the shipped NARX models
  (models/manifest.json) evaluated on numpy arrays.
"""

from . import _core
from ._core import SrmpcError
from .regressor import SymbolicRegressor
from .models import Front, load_front, load_models
from . import qp

__all__ = ["SymbolicRegressor", "Front", "load_front", "load_models", "qp", "SrmpcError"]
