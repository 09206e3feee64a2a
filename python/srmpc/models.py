"""Pareto fronts and the shipped NARX models on numpy arrays.

* ``load_front(path)`` -- a front file ("srmpc.pareto_front" JSON, written by ``srmpc fit`` or
  :meth:`SymbolicRegressor.to_json`) as a :class:`Front`: its members, and their values on an
  array of the front's features (the raw expression, as the engine fitted it).
* ``load_models(manifest)`` -- every model of a models manifest (models/manifest.json) as
  narx::NarxModel objects that take and return PHYSICAL units (the data set's scaler applied).
"""

import os

import numpy as np

from . import _core

__all__ = ["Front", "load_front", "load_models", "default_manifest"]


class Front:
    """A Pareto front: ``members`` (dicts: complexity, loss, validation_loss, score, equation),
    ``features``, ``target``; ``predict(X, member=None)`` evaluates a member (default: the
    file's model_selection rule) on the rows of X (n x len(features))."""

    def __init__(self, core_front, path=None):
        self._front = core_front
        self.path = path

    @property
    def features(self):
        return list(self._front.features)

    @property
    def target(self):
        return self._front.target

    @property
    def model_selection(self):
        return self._front.model_selection

    @property
    def members(self):
        return self._front.members()

    def __len__(self):
        return len(self._front)

    def index(self, member=None):
        """Member index from None (the file's rule), a rule name ("best", "accuracy",
        "score") or an int index."""
        if member is None:
            return self._front.select(self._front.model_selection)
        if isinstance(member, str):
            return self._front.select(member)
        return int(member)

    def predict(self, X, member=None):
        X = np.ascontiguousarray(np.asarray(X, dtype=np.float64))
        if X.ndim == 1:
            X = X.reshape(1, -1)
        return self._front.predict(X, self.index(member))

    def equation(self, member=None):
        return self._front.infix(self.index(member))

    def latex(self, member=None):
        return self._front.latex(self.index(member))

    def sympy_string(self, member=None):
        return self._front.sympy(self.index(member))

    def table(self, rule=None):
        return self._front.table(rule or self._front.model_selection)

    def model(self, rule=None, complexity=None, index=None):
        """The member as a NARX model in physical units (needs a front fitted on a narx data
        set, i.e. ``srmpc fit --dataset``, which records the scaler)."""
        if self.path is None:
            raise ValueError("model() needs a front read from a file (load_front)")
        return _core.NarxModel.from_file(str(self.path), rule, complexity, index)

    def __repr__(self):
        return f"Front(target={self.target!r}, features={self.features!r}, members={len(self)})"


def load_front(path):
    """Reads a front JSON file (sr::ReadFront)."""
    path = os.fspath(path)
    return Front(_core.Front.read(path), path)


def default_manifest():
    """The shipped manifest: <prefix>/share/srmpc/models/manifest.json beside an installed
    package (<prefix>/lib/python3/dist-packages/srmpc), else $SRMPC_SOURCE_DIR/models, else
    None."""
    here = os.path.dirname(os.path.abspath(__file__))
    candidates = [os.path.join(here, "..", "..", "..", "..", "share", "srmpc", "models", "manifest.json")]
    if os.environ.get("SRMPC_SOURCE_DIR"):
        candidates.append(os.path.join(os.environ["SRMPC_SOURCE_DIR"], "models", "manifest.json"))
    for c in candidates:
        if os.path.isfile(c):
            return os.path.normpath(c)
    return None


def load_models(manifest=None):
    """Loads every model of a models manifest (default: :func:`default_manifest`). Returns a dict
    with "inputs", "outputs", "controllers" and "pairs": {pair: {"zone": z, "models":
    {output: NarxModel}}}; ``NarxModel.evaluate(X)`` takes rows of physical regressors in the
    order of ``NarxModel.regressors`` (e.g. ["H_t1", "f_t0", ...])."""
    if manifest is None:
        manifest = default_manifest()
        if manifest is None:
            raise FileNotFoundError("no models manifest found: pass load_models(path)")
    return _core.load_manifest(os.fspath(manifest))
