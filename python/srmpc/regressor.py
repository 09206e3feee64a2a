"""``srmpc.SymbolicRegressor``: srmpc's symbolic-regression engine (sr_engine, docs/sr_engine.md)
as a scikit-learn estimator with PySR's option names.

The constructor only stores its arguments (scikit-learn's rule); ``fit`` translates them into
the engine's options (sr::SearchOptions, whose keys already follow PySR) and runs the search in
C++ with the GIL released. Ctrl-C stops the search and keeps the front found so far.
"""

import json
import os
import sys
import warnings

import numpy as np
from sklearn.base import BaseEstimator, RegressorMixin
from sklearn.utils import check_random_state
from sklearn.utils.validation import check_is_fitted

from . import _core
from .models import Front

__all__ = ["SymbolicRegressor"]

# Constructor arguments that map one to one onto sr::SearchOptions keys (PySR's names). None
# means "the engine's default".
_DIRECT_OPTIONS = (
    "niterations", "populations", "population_size", "ncycles_per_iteration", "maxsize",
    "maxdepth", "warmup_maxsize_by", "parsimony", "timeout_in_seconds", "max_evals",
    "early_stop_condition", "model_selection", "complexity_of_operators",
    "complexity_of_constants", "complexity_of_variables", "constraints", "nested_constraints",
    "tournament_selection_n", "tournament_selection_p", "use_frequency",
    "use_frequency_in_tournament", "adaptive_parsimony_scaling", "annealing", "alpha",
    "crossover_probability", "perturbation_factor", "should_simplify",
    "should_optimize_constants", "optimize_probability", "optimizer_iterations",
    "optimizer_nrestarts", "migration", "hof_migration", "fraction_replaced",
    "fraction_replaced_hof", "topn", "batching", "batch_size",
)
# Options the engine may not know yet (being added to sr::SearchOptions); passed through when
# given, with a clear error if this engine rejects them.
_PASS_THROUGH_OPTIONS = ("template", "guesses")


def _json_default(value):
    """numpy scalars and arrays in parameters (e.g. from a grid search) as JSON values."""
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise TypeError(f"option value {value!r} of type {type(value).__name__} is not JSON serializable")


def _validate(estimator, X, y=None, reset=True):
    """scikit-learn's input validation (sets n_features_in_ / feature_names_in_ on reset)."""
    kwargs = dict(dtype=np.float64, y_numeric=True) if y is not None else dict(dtype=np.float64)
    try:  # scikit-learn >= 1.6
        from sklearn.utils.validation import validate_data
        if y is None:
            return validate_data(estimator, X, reset=reset, dtype=np.float64)
        return validate_data(estimator, X, y, reset=reset, **kwargs)
    except ImportError:  # Debian bookworm's 1.2
        if y is None:
            return estimator._validate_data(X, reset=reset, dtype=np.float64)
        return estimator._validate_data(X, y, reset=reset, **kwargs)


class SymbolicRegressor(RegressorMixin, BaseEstimator):
    """Symbolic regression with srmpc's engine.

    Parameters carry PySR's names and defaults (see sr_engine/include/srmpc/sr_engine/options.h
    for their meaning); None leaves the engine's default. Besides those:

    random_state : int, RandomState or None -- the seed (int: reproducible; None: drawn from
        numpy's global generator).
    procs : int -- worker threads, 0 = all cores. The result does not depend on it (unless
        timeout_in_seconds ends the run).
    verbosity : int -- 0 = silent; otherwise progress on stderr.
    template, guesses : passed to the engine as options of the same name (rejected with a
        clear error by an engine that does not have them).
    options : dict -- any further sr::SearchOptions keys (e.g. {"mutation_weights": {...}}).

    Fitted attributes: ``equations_`` (list of dicts: complexity, loss, score, equation, one per
    Pareto-front member, simplest first), ``best_`` (the member selected by model_selection,
    with its "index"), ``front_`` (:class:`srmpc.Front`), ``search_`` (status, iterations,
    evaluations, seconds), ``n_features_in_`` and, for X with ``.columns``, ``feature_names_in_``.
    """

    def __init__(self, *, niterations=100, populations=31, population_size=27,
                 ncycles_per_iteration=None, maxsize=30, maxdepth=None,
                 binary_operators=("+", "-", "*", "/"), unary_operators=(),
                 parsimony=None, warmup_maxsize_by=None, timeout_in_seconds=None, max_evals=None,
                 early_stop_condition=None, model_selection="best",
                 complexity_of_operators=None, complexity_of_constants=None,
                 complexity_of_variables=None, constraints=None, nested_constraints=None,
                 tournament_selection_n=None, tournament_selection_p=None, use_frequency=None,
                 use_frequency_in_tournament=None, adaptive_parsimony_scaling=None,
                 annealing=None, alpha=None, crossover_probability=None,
                 perturbation_factor=None, should_simplify=None, should_optimize_constants=None,
                 optimize_probability=None, optimizer_iterations=None, optimizer_nrestarts=None,
                 migration=None, hof_migration=None, fraction_replaced=None,
                 fraction_replaced_hof=None, topn=None, batching=None, batch_size=None,
                 template=None, guesses=None, options=None,
                 random_state=None, procs=0, verbosity=1):
        self.niterations = niterations
        self.populations = populations
        self.population_size = population_size
        self.ncycles_per_iteration = ncycles_per_iteration
        self.maxsize = maxsize
        self.maxdepth = maxdepth
        self.binary_operators = binary_operators
        self.unary_operators = unary_operators
        self.parsimony = parsimony
        self.warmup_maxsize_by = warmup_maxsize_by
        self.timeout_in_seconds = timeout_in_seconds
        self.max_evals = max_evals
        self.early_stop_condition = early_stop_condition
        self.model_selection = model_selection
        self.complexity_of_operators = complexity_of_operators
        self.complexity_of_constants = complexity_of_constants
        self.complexity_of_variables = complexity_of_variables
        self.constraints = constraints
        self.nested_constraints = nested_constraints
        self.tournament_selection_n = tournament_selection_n
        self.tournament_selection_p = tournament_selection_p
        self.use_frequency = use_frequency
        self.use_frequency_in_tournament = use_frequency_in_tournament
        self.adaptive_parsimony_scaling = adaptive_parsimony_scaling
        self.annealing = annealing
        self.alpha = alpha
        self.crossover_probability = crossover_probability
        self.perturbation_factor = perturbation_factor
        self.should_simplify = should_simplify
        self.should_optimize_constants = should_optimize_constants
        self.optimize_probability = optimize_probability
        self.optimizer_iterations = optimizer_iterations
        self.optimizer_nrestarts = optimizer_nrestarts
        self.migration = migration
        self.hof_migration = hof_migration
        self.fraction_replaced = fraction_replaced
        self.fraction_replaced_hof = fraction_replaced_hof
        self.topn = topn
        self.batching = batching
        self.batch_size = batch_size
        self.template = template
        self.guesses = guesses
        self.options = options
        self.random_state = random_state
        self.procs = procs
        self.verbosity = verbosity

    # --- options ---------------------------------------------------------------------------

    def _engine_options(self):
        """The sr::SearchOptions JSON object for the current parameters."""
        o = {}
        for key in _DIRECT_OPTIONS:
            value = getattr(self, key)
            if value is not None:
                o[key] = value
        # The engine requires tournament_selection_n <= population_size; its default (15) is
        # lowered for small populations unless given explicitly.
        if self.tournament_selection_n is None and self.population_size is not None:
            o["tournament_selection_n"] = min(15, int(self.population_size))
        o["binary_operators"] = list(self.binary_operators or ())
        o["unary_operators"] = list(self.unary_operators or ())
        for key in ("constraints",):
            if key in o:
                o[key] = {k: list(v) if isinstance(v, (tuple, list)) else [v] for k, v in o[key].items()}
        for key in _PASS_THROUGH_OPTIONS:
            value = getattr(self, key)
            if value is not None:
                o[key] = value
        if self.options:
            o.update(self.options)
        seed = self.random_state
        if seed is None or isinstance(seed, np.random.RandomState):
            seed = int(check_random_state(seed).randint(0, 2**31 - 1))
        o["seed"] = int(seed)
        return o

    # --- fitting ---------------------------------------------------------------------------

    def fit(self, X, y, variable_names=None):
        """Runs the search on X (n x features; a DataFrame's column names become the variable
        names) and y (n). ``variable_names`` overrides the names. Returns self."""
        if y is None:
            raise ValueError("SymbolicRegressor requires y to be passed, but the target y is None")
        X, y = _validate(self, X, y, reset=True)
        if variable_names is not None:
            names = [str(v) for v in variable_names]
            if len(names) != X.shape[1]:
                raise ValueError(f"variable_names has {len(names)} names for {X.shape[1]} features")
        elif hasattr(self, "feature_names_in_"):
            names = [str(v) for v in self.feature_names_in_]
        else:
            names = [f"x{i}" for i in range(X.shape[1])]
        options = self._engine_options()
        try:
            core_front, summary = _core.fit(
                np.ascontiguousarray(X), np.ascontiguousarray(y, dtype=np.float64), names, "y",
                json.dumps(options, default=_json_default), verbosity=int(self.verbosity or 0), threads=int(self.procs or 0))
        except _core.SrmpcError as e:
            for key in _PASS_THROUGH_OPTIONS:
                if key in options and f"unknown option '{key}'" in str(e):
                    raise ValueError(
                        f"this srmpc engine does not support the option '{key}' (sr::SearchOptions "
                        f"rejected it: {e}); leave {key}=None or update srmpc") from e
            raise
        self._set_front(core_front)
        self.search_ = summary
        if summary["status"] == "interrupted":
            warnings.warn("search interrupted; the front found so far is kept", RuntimeWarning)
        return self

    def _set_front(self, core_front):
        self.front_ = Front(core_front)
        members = core_front.members()
        self.equations_ = [{"complexity": m["complexity"], "loss": m["loss"], "score": m["score"],
                            "equation": m["equation"]} for m in members]
        if not members:
            raise RuntimeError("the search returned an empty front")
        best = core_front.select(core_front.model_selection)
        self.best_ = dict(self.equations_[best], index=best)
        self.variable_names_ = list(core_front.features)

    # --- using the front -------------------------------------------------------------------

    def _index(self, index):
        check_is_fitted(self, "front_")
        return self.best_["index"] if index is None else int(index)

    def predict(self, X, index=None):
        """Values of the selected member (or member ``index`` of equations_) on X."""
        check_is_fitted(self, "front_")
        X = _validate(self, X, reset=False)
        return self.front_._front.predict(np.ascontiguousarray(X), self._index(index))

    def get_best(self):
        """The selected member (dict: complexity, loss, score, equation, index)."""
        check_is_fitted(self, "front_")
        return dict(self.best_)

    def sympy(self, index=None):
        """The member as a sympy expression over symbols named like the variables."""
        import sympy
        text = self.front_._front.sympy(self._index(index))
        local = {}
        for name in self.variable_names_:
            safe = "".join(c if (c.isalnum() or c == "_") else "_" for c in name)
            if safe and safe[0].isdigit():
                safe = "_" + safe
            local[safe] = sympy.Symbol(safe)
        return sympy.parse_expr(text, local_dict=local)

    def latex(self, index=None):
        """The member in LaTeX (sr::ToLatex)."""
        return self.front_._front.latex(self._index(index))

    def equation(self, index=None):
        return self.front_._front.infix(self._index(index))

    def c_code(self, index=None, function_name="srmpc_model"):
        """Standalone C99 source of value and gradient (sr::ToCFunction)."""
        return self.front_._front.c_code(self._index(index), function_name)

    def to_json(self, path):
        """Writes the front in the project's format ("srmpc.pareto_front" JSON, sr::WriteFront):
        readable by `srmpc front show/select/export` and :meth:`from_json`."""
        check_is_fitted(self, "front_")
        self.front_._front.write(os.fspath(path))

    @classmethod
    def from_json(cls, path, **params):
        """A fitted estimator from a front file (written by :meth:`to_json` or `srmpc fit`).
        The front's options fill the matching parameters; ``params`` override them."""
        core_front = _core.Front.read(os.fspath(path))
        opts = json.loads(core_front.options_json)
        init = {}
        for key in _DIRECT_OPTIONS + _PASS_THROUGH_OPTIONS + ("binary_operators", "unary_operators"):
            if key in opts:
                v = opts[key]
                init[key] = tuple(v) if key.endswith("_operators") and isinstance(v, list) else v
        if "seed" in opts:
            init["random_state"] = opts["seed"]
        init.update(params)
        est = cls(**{k: v for k, v in init.items() if k in cls._get_param_names()})
        est._set_front(core_front)
        est.n_features_in_ = len(core_front.features)
        est.search_ = json.loads(core_front.search_json)
        est.front_.path = os.fspath(path)
        return est
