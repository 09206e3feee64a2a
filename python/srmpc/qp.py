"""``srmpc.qp.solve``: the dense dual active-set QP solver (srmpc::qp::Solver, docs/qp.md).

    minimize 1/2 x'Px + q'x   subject to   l <= A x <= u

with an OSQP-like result: ``res.x``, ``res.y`` (OSQP's sign convention: y_i > 0 when the upper
bound of row i is active), ``res.info.status``, ``res.info.iter``, ``res.info.obj_val``,
``res.prim_inf_cert``, ``res.dual_inf_cert``.
"""

import numpy as np

from . import _core

__all__ = ["solve", "read_problem", "Result", "Info", "scaled_constraint_violation"]


class Info:
    """Solver information (OSQP names plus srmpc's)."""

    def __init__(self, d):
        self.status = d["status"]            # "solved", "primal_infeasible", ...
        self.message = d["message"]
        self.iter = d["iterations"]          # active-set changes (adds + drops)
        self.prox_iter = d["prox_iterations"]
        self.obj_val = d["objective"]        # 1/2 x'Px + q'x
        self.pri_res = d["primal_residual"]  # max violation of l <= Ax <= u
        self.dua_res = d["dual_residual"]    # |Px + q + A'y|_inf
        self.solve_time = d["solve_time"]
        self.setup_time = d["setup_time"]
        self.proximal = d["proximal"]
        self.elastic_penalty = d["elastic_penalty"]

    def __repr__(self):
        return (f"Info(status={self.status!r}, iter={self.iter}, obj_val={self.obj_val!r}, "
                f"pri_res={self.pri_res:.3g}, dua_res={self.dua_res:.3g})")


class Result:
    """The outcome of :func:`solve`."""

    def __init__(self, d):
        self.info = Info(d)
        self.status = d["status"]
        self.usable = d["usable"]            # solved or solved_inaccurate
        self.x = d["x"]
        self.y = d["y"]
        self.iterations = d["iterations"]
        self.objective = d["objective"]
        self.working_set = np.asarray(d["working_set"], dtype=np.int8)
        self.elastic_slack = d["elastic_slack"]
        # Certificates (None unless the status says infeasible): y with A'y = 0 and
        # u'max(y,0) + l'min(y,0) < 0; d with Pd = 0, q'd < 0, Ad in the recession cone.
        self.prim_inf_cert = d["primal_certificate"]
        self.dual_inf_cert = d["dual_certificate"]

    def __repr__(self):
        return f"Result(status={self.status!r}, objective={self.objective!r}, iterations={self.iterations})"


def _matrix(a, shape, name):
    a = np.asarray(a, dtype=np.float64)
    if a.size == 0 and len(shape) == 2:
        a = a.reshape(shape)
    if a.shape != shape:
        raise ValueError(f"{name} has shape {a.shape}, expected {shape}")
    return np.ascontiguousarray(a)


def solve(P, q, A=None, l=None, u=None, soft_rows=(), **settings):
    """Solves the QP. P (n x n, only its upper triangle is read), q (n), A (m x n), l and u (m;
    +-inf for absent bounds, l_i == u_i for an equality). ``soft_rows`` lists rows whose bounds
    may be violated at the L1 price ``elastic_weight``. ``settings`` are the fields of
    srmpc::qp::Settings (max_iter, eps_primal, eps_dual, time_limit_s, ...); an unknown name is
    a TypeError. Returns a :class:`Result`; the algorithm's outcome is in ``status``, misuse
    (shapes, l > u, NaN) raises."""
    q = np.ascontiguousarray(np.asarray(q, dtype=np.float64).ravel())
    n = q.shape[0]
    P = _matrix(P, (n, n), "P")
    if A is None:
        A = np.zeros((0, n))
    A = np.asarray(A, dtype=np.float64)
    m = A.shape[0] if A.ndim == 2 else -1
    A = _matrix(A, (m, n), "A")
    l = np.full(m, -np.inf) if l is None else np.ascontiguousarray(np.asarray(l, dtype=np.float64).ravel())
    u = np.full(m, np.inf) if u is None else np.ascontiguousarray(np.asarray(u, dtype=np.float64).ravel())
    return Result(_core.solve_qp(P, q, A, l, u, [int(i) for i in soft_rows], dict(settings)))


def read_problem(path):
    """Reads a QP problem JSON file (docs/formats.md, e.g. tests/data/qp/maros_meszaros/HS21.json)
    as a dict of dense arrays: name, P, q, r, A, l, u, reference_objective (includes r)."""
    return _core.read_qp_problem(str(path))


def scaled_constraint_violation(A, l, u, x):
    """The Maros–Mészáros acceptance measure of srmpc::qp::ScaledConstraintViolation."""
    return _core.scaled_constraint_violation(np.asarray(A, float), np.asarray(l, float),
                                             np.asarray(u, float), np.asarray(x, float))
