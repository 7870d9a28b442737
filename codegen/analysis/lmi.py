"""Stability of switching between linear modes: common quadratic Lyapunov functions as linear
matrix inequalities solved with Clarabel's semidefinite cone, and dwell-time bounds.

For a family of linear modes ``xdot = A_i x`` (the frozen linearisations of the closed loop in
the control modes the supervisor switches between):

* :func:`common_lyapunov` searches for ``P`` with ``P > 0`` and ``A_i^T P + P A_i < 0`` for every
  ``i`` (a common quadratic Lyapunov function: exponential stability under *arbitrary*
  switching), or reports that none exists;
* :func:`common_decay_rate` finds the best exponential rate a common quadratic function can
  guarantee (``A_i^T P + P A_i + 2 alpha P <= 0``, bisection on ``alpha``);
* :func:`dwell_time` gives, when every mode is stable but no common function exists, a dwell time
  that guarantees stability (the classic bound ``tau_d > ln(mu) / lambda_0``).

Clarabel solves ``min 1/2 x^T P x + q^T x`` subject to ``A x + s = b``, ``s`` in a product of
cones. Its ``PSDTriangleConeT(n)`` holds a symmetric ``n x n`` matrix ``S`` as the upper triangle
stacked column by column with the off-diagonal entries scaled by ``sqrt(2)``:
``(S_11, sqrt2 S_12, S_22, sqrt2 S_13, sqrt2 S_23, S_33, ...)`` (:func:`svec`), so that
``svec(S) . svec(T) = trace(S T)``. A test checks the convention on a problem with a known
answer (the largest eigenvalue of a full matrix).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import clarabel
import numpy as np
import scipy.linalg as sla
from scipy import sparse

SQRT2 = math.sqrt(2.0)
_SOLVED = ("Solved", "AlmostSolved")
_INFEASIBLE = ("PrimalInfeasible", "AlmostPrimalInfeasible")


def svec(S):
    """Clarabel's vectorisation of a symmetric matrix: upper triangle, by columns, off-diagonal
    entries times ``sqrt(2)``."""
    S = np.asarray(S, float)
    n = S.shape[0]
    out = np.empty(n * (n + 1) // 2)
    k = 0
    for j in range(n):
        for i in range(j + 1):
            out[k] = S[i, j] if i == j else SQRT2 * S[i, j]
            k += 1
    return out


def smat(x, n):
    """The inverse of :func:`svec`."""
    S = np.zeros((n, n))
    k = 0
    for j in range(n):
        for i in range(j + 1):
            S[i, j] = S[j, i] = x[k] if i == j else x[k] / SQRT2
            k += 1
    return S


def _svec_matrix(n):
    """``W`` with ``svec(S) = W vec(S)`` (``vec`` column-major) and ``U`` with ``vec(X) = U x``
    for the vector ``x`` of the upper-triangle entries of a symmetric ``X`` (svec order, unscaled)."""
    N = n * (n + 1) // 2
    W = np.zeros((N, n * n))
    U = np.zeros((n * n, N))
    k = 0
    for j in range(n):
        for i in range(j + 1):
            if i == j:
                W[k, j * n + i] = 1.0
                U[j * n + i, k] = 1.0
            else:
                W[k, j * n + i] = SQRT2  # S[i, j], i < j, column j
                U[j * n + i, k] = U[i * n + j, k] = 1.0
            k += 1
    return W, U


def lyapunov_operator(A):
    """The matrix of ``X -> A^T X + X A`` acting on ``vec(X)`` (column-major)."""
    n = A.shape[0]
    I = np.eye(n)
    return np.kron(I, A.T) + np.kron(A.T, I)


class _SDP:
    """A small semidefinite program in symmetric matrix variables and scalars.

    The variables of a symmetric ``X`` are its upper-triangle entries (unscaled). Every
    constraint is ``L(vars) >= 0`` (PSD) with ``L`` affine; it is added as the rows
    ``-svec(dL/dvars) vars + s = svec(L0)``, ``s`` in Clarabel's PSD triangle cone.
    """

    def __init__(self):
        self.sizes = []      # per variable: n (0 for a scalar)
        self.offsets = []    # column of its first entry
        self.n_vars = 0
        self.blocks, self.b, self.cones = [], [], []
        self._maps = {}

    def _svec_maps(self, n):
        if n not in self._maps:
            self._maps[n] = _svec_matrix(n)
        return self._maps[n]

    def matrix(self, n):
        self.sizes.append(n)
        self.offsets.append(self.n_vars)
        self.n_vars += n * (n + 1) // 2
        return len(self.sizes) - 1

    def scalar(self):
        self.sizes.append(0)
        self.offsets.append(self.n_vars)
        self.n_vars += 1
        return len(self.sizes) - 1

    def psd(self, constant, terms):
        """Add ``constant + sum_j L_j(var_j) >= 0``.

        ``terms`` is a list of ``(var, L)``: for a matrix variable ``L`` is the ``n^2 x m^2``
        matrix of the linear map on ``vec`` (column-major); for a scalar it is the symmetric
        ``n x n`` matrix multiplying it.
        """
        constant = np.asarray(constant, float)
        n = constant.shape[0]
        W, _ = self._svec_maps(n)
        cols = []
        for var, L in terms:
            size, off = self.sizes[var], self.offsets[var]
            if size == 0:
                cols.append((off, (W @ np.asarray(L, float).reshape(-1, order="F"))[:, None]))
            else:
                _, U = self._svec_maps(size)
                cols.append((off, W @ L @ U))
        self.blocks.append(cols)
        self.b.append(W @ constant.reshape(-1, order="F"))
        self.cones.append(n)

    def solve(self, objective, settings=None):
        rows = []
        for cols in self.blocks:
            m = cols[0][1].shape[0]
            block = np.zeros((m, self.n_vars))
            for off, M in cols:
                block[:, off:off + M.shape[1]] -= M
            rows.append(block)
        A = sparse.csc_matrix(np.vstack(rows))
        P = sparse.csc_matrix((self.n_vars, self.n_vars))
        s = clarabel.DefaultSettings()
        s.verbose = False
        for key, value in (settings or {}).items():
            setattr(s, key, value)
        solver = clarabel.DefaultSolver(P, np.asarray(objective, float), A, np.concatenate(self.b),
                                        [clarabel.PSDTriangleConeT(n) for n in self.cones], s)
        return solver.solve()

    def value(self, solution, var):
        size, off = self.sizes[var], self.offsets[var]
        x = np.asarray(solution.x)
        if size == 0:
            return float(x[off])
        _, U = self._svec_maps(size)
        return (U @ x[off:off + size * (size + 1) // 2]).reshape(size, size, order="F")


def _status(solution):
    return str(solution.status).split(".")[-1]


def balance(As):
    """A common diagonal similarity ``D`` for a family of matrices (``D^-1 A_i D`` balanced).

    Feasibility of the LMIs does not change under a common similarity; the balanced problem is
    better conditioned when the states have mixed units (m, rad, m/s).
    """
    M = sum(np.abs(np.asarray(A, float)) for A in As)
    n = M.shape[0]
    M = M + 1e-300 * np.eye(n)
    _, (scale, _) = sla.matrix_balance(M, permute=False, separate=True)
    return np.diag(scale)


def _prepare(As):
    As = [np.asarray(A, float) for A in As]
    D = balance(As)
    Dinv = np.diag(1.0 / np.diag(D))
    scaled = [Dinv @ A @ D for A in As]
    rho = max(np.linalg.norm(A, 2) for A in scaled) or 1.0
    return [A / rho for A in scaled], D, Dinv, rho


@dataclass
class LyapunovResult:
    """A common quadratic Lyapunov function ``V = x^T P x`` of modes ``A_i``, or its absence.

    Attributes
    ----------
    feasible : bool
        ``P > 0`` and ``A_i^T P + P A_i < 0`` for every mode (checked on the returned ``P`` in
        the original coordinates, not only by the solver's status).
    status : str
        Clarabel's status (``Solved``, ``PrimalInfeasible``, ...).
    P : ndarray or None
        The certificate in the original coordinates, normalised to ``lambda_min(P) = 1``.
    margins : list of float
        Per mode, ``-lambda_max(A_i^T P + P A_i)`` (positive when the inequality holds).
    decay_rates : list of float
        Per mode, the rate ``lambda`` with ``dV/dt <= -lambda V`` (``||x||`` decays at
        ``lambda / 2``).
    condition : float or None
        ``lambda_max(P) / lambda_min(P)``.
    """

    feasible: bool
    status: str
    P: np.ndarray | None = None
    margins: list = field(default_factory=list)
    decay_rates: list = field(default_factory=list)
    condition: float | None = None

    def to_dict(self, with_matrix=True):
        out = {"feasible": self.feasible, "status": self.status, "margins": self.margins,
               "decay_rates": self.decay_rates, "condition": self.condition}
        if with_matrix:
            out["P"] = None if self.P is None else self.P.tolist()
        return out


def check_certificate(As, P):
    """Per mode ``-lambda_max(A^T P + P A)`` and the decay rate of ``V`` for a given ``P``.

    Returns
    -------
    tuple
        (``lambda_min(P)``, margins, decay rates).
    """
    P = 0.5 * (P + P.T)
    lam_min = float(np.linalg.eigvalsh(P)[0])
    margins, rates = [], []
    for A in As:
        Q = -(A.T @ P + P @ A)
        margins.append(float(np.linalg.eigvalsh(0.5 * (Q + Q.T))[0]))
        if lam_min > 0:
            rates.append(float(sla.eigh(0.5 * (Q + Q.T), P, eigvals_only=True)[0]))
        else:
            rates.append(float("nan"))
    return lam_min, margins, rates


def common_lyapunov(As, settings=None):
    """Search for a common quadratic Lyapunov function of the modes ``A_i``.

    The LMI ``P >= I``, ``-(A_i^T P + P A_i) >= I`` (every ``i``), ``P <= t I``, minimise ``t``,
    is feasible exactly when a strict common function exists (both inequalities are homogeneous
    in ``P``); minimising ``t`` returns the best-conditioned one. It is solved in balanced
    coordinates (:func:`balance`) with the matrices scaled by their largest norm, then mapped back
    and checked in the original coordinates.

    Parameters
    ----------
    As : sequence of ndarray (n, n)
    settings : dict, optional
        Clarabel settings (attribute names of ``clarabel.DefaultSettings``).

    Returns
    -------
    LyapunovResult
    """
    scaled, D, Dinv, _ = _prepare(As)
    n = scaled[0].shape[0]
    I = np.eye(n)
    Id = np.eye(n * n)
    sdp = _SDP()
    p, t = sdp.matrix(n), sdp.scalar()
    sdp.psd(-I, [(p, Id)])                                   # P - I >= 0
    sdp.psd(np.zeros((n, n)), [(t, I), (p, -Id)])            # t I - P >= 0
    for A in scaled:
        sdp.psd(-I, [(p, -lyapunov_operator(A))])            # -(A^T P + P A) - I >= 0
    objective = np.zeros(sdp.n_vars)
    objective[sdp.offsets[t]] = 1.0
    sol = sdp.solve(objective, settings)
    status = _status(sol)
    if status not in _SOLVED:
        return LyapunovResult(feasible=False, status=status)
    P_bal = sdp.value(sol, p)
    P = Dinv.T @ P_bal @ Dinv
    P = 0.5 * (P + P.T)
    lam = np.linalg.eigvalsh(P)
    P = P / lam[0]
    lam_min, margins, rates = check_certificate([np.asarray(A, float) for A in As], P)
    feasible = lam_min > 0 and all(m > 0 for m in margins)
    return LyapunovResult(feasible=feasible, status=status, P=P, margins=margins, decay_rates=rates,
                          condition=float(lam[-1] / lam[0]))


def _rate_feasible(scaled, alpha, kappa, settings):
    n = scaled[0].shape[0]
    I = np.eye(n)
    Id = np.eye(n * n)
    sdp = _SDP()
    p = sdp.matrix(n)
    sdp.psd(-I, [(p, Id)])                                   # P - I >= 0
    sdp.psd(kappa * I, [(p, -Id)])                           # kappa I - P >= 0
    for A in scaled:                                         # -(A^T P + P A + 2 alpha P) >= 0
        sdp.psd(np.zeros((n, n)), [(p, -(lyapunov_operator(A) + 2.0 * alpha * Id))])
    sol = sdp.solve(np.zeros(sdp.n_vars), settings)
    return _status(sol) in _SOLVED


def spectral_abscissa(A):
    return float(np.max(np.linalg.eigvals(A).real))


def common_decay_rate(As, kappa=1e6, rel_tol=1e-3, settings=None):
    """The largest ``alpha`` with a common ``P`` (``I <= P <= kappa I`` in balanced coordinates)
    and ``A_i^T P + P A_i + 2 alpha P <= 0``: every switching signal gives
    ``||x(t)|| <= sqrt(kappa) exp(-alpha t) ||x(0)||`` (in balanced coordinates).

    ``alpha > 0`` is a decay rate; ``alpha < 0`` a bound on the growth rate. It is at most
    ``-max_i abscissa(A_i)`` (each mode alone) and at least ``-max_i lambda_max((A_i + A_i^T)/2)``
    (``P = I``); bisection between the two.

    Returns
    -------
    dict
        ``alpha``, the bracket ``upper`` (no common function can do better) and the number of
        SDPs solved.
    """
    scaled, _, _, rho = _prepare(As)
    upper = -max(spectral_abscissa(A) for A in scaled)
    lower = -max(float(np.linalg.eigvalsh(0.5 * (A + A.T))[-1]) for A in scaled)
    solves = 0
    if not _rate_feasible(scaled, lower, kappa, settings):  # numerically tight: back off
        lower -= 1e-6 * (abs(lower) + 1.0)
    width = max(upper - lower, 1e-12)
    while upper - lower > rel_tol * width:
        mid = 0.5 * (upper + lower)
        solves += 1
        if _rate_feasible(scaled, mid, kappa, settings):
            lower = mid
        else:
            upper = mid
    return {"alpha": float(lower * rho), "upper": float(upper * rho), "kappa": kappa, "solves": solves}


def dwell_time(As, samples=48):
    """A dwell time that guarantees exponential stability of the switched system.

    Classic bound (Morse 1996; Hespanha and Morse 1999; Liberzon 2003, sec. 3.2): if every mode
    has a Lyapunov function ``V_i = x^T P_i x`` with ``dV_i/dt <= -lambda_0 V_i`` and
    ``V_i <= mu V_j`` for all ``i, j``, then every switching signal whose intervals all last at
    least ``tau_d > ln(mu) / lambda_0`` gives exponential stability (over one interval ``V``
    shrinks by ``exp(-lambda_0 tau_d)`` and grows by at most ``mu`` at the switch); an average
    dwell time above the same value suffices too.

    Here ``P_i`` solves ``(A_i + lambda_0/2 I)^T P_i + P_i (A_i + lambda_0/2 I) = -I`` (so
    ``dV_i/dt <= -lambda_0 V_i - |x|^2``), ``mu`` is the largest generalised eigenvalue of
    ``(P_i, P_j)`` over ``i != j`` (the least ``mu`` with ``P_i <= mu P_j``, never above the
    ratio ``lambda_max(P_i) / lambda_min(P_j)``), and ``lambda_0`` is searched over
    ``(0, 2 min_i decay_i)``, ``decay_i = -abscissa(A_i)``; the smallest bound is returned.
    Computed in balanced coordinates (``mu`` does not depend on them, ``P_i`` does).

    Returns
    -------
    dict
        ``tau_d`` (s; ``None`` when a mode is not asymptotically stable), ``lambda0``, ``mu``,
        ``mu_extreme_ratio`` (``max lambda_max(P_i) / lambda_min(P_j)`` for the same ``P_i``),
        ``decay`` (per mode ``-abscissa``), ``P`` (the ``P_i``, original coordinates).
    """
    As = [np.asarray(A, float) for A in As]
    D = balance(As)
    Dinv = np.diag(1.0 / np.diag(D))
    scaled = [Dinv @ A @ D for A in As]
    decay = [-spectral_abscissa(A) for A in scaled]
    out = {"tau_d": None, "lambda0": None, "mu": None, "mu_extreme_ratio": None, "decay": decay}
    if min(decay) <= 0:
        out["reason"] = "a mode is not asymptotically stable"
        return out
    n = scaled[0].shape[0]
    best = None
    for frac in np.linspace(0.02, 0.98, samples):
        lam0 = 2.0 * min(decay) * frac
        Ps = []
        for A in scaled:
            As_ = A + 0.5 * lam0 * np.eye(n)
            P = sla.solve_continuous_lyapunov(As_.T, -np.eye(n))
            Ps.append(0.5 * (P + P.T))
        mu, ratio = 1.0, 1.0
        for i, Pi in enumerate(Ps):
            for j, Pj in enumerate(Ps):
                if i != j:
                    mu = max(mu, float(sla.eigh(Pi, Pj, eigvals_only=True)[-1]))
                    ratio = max(ratio, float(np.linalg.eigvalsh(Pi)[-1] / np.linalg.eigvalsh(Pj)[0]))
        tau = math.log(mu) / lam0
        if best is None or tau < best[0]:
            best = (tau, lam0, mu, ratio, Ps)
    tau, lam0, mu, ratio, Ps = best
    out.update(tau_d=tau, lambda0=lam0, mu=mu, mu_extreme_ratio=ratio,
               P=[Dinv.T @ P @ Dinv for P in Ps])
    return out
