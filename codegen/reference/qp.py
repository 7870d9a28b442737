"""The switching-free law as an optimisation with the torque limits: the offline reference of its
closed form (codegen/derive/control.py, mode ``sr``), solved with Clarabel.

At a state the law has two priorities. The tip first: the resolved acceleration of the task rows
(eq. 14, with the base acceleration ``Vdot_b`` that the base row of eq. 1 gives). Then the
reaction: the null-space acceleration ``x = P_Je qddot`` minimising
``|B x - w|^2 + lam2 |x - target|^2`` (:meth:`ReferenceController.sr_objective`: the damped load
force of the reaction and the self-motion damping). The closed form solves both exactly and
clamps the torque afterwards; here the torques ``tau`` of eq. 17 are constraints of both stages:

1. the tip: minimise ``|J_e qddot + J_eb Vdot_b - rhs|^2`` over ``(qddot, Vdot_b)`` with the base
   row ``H_b Vdot_b + H_bm qddot = -(c_b + spring)`` and ``|tau| <= tau_max``;
2. the reaction: minimise its objective with the same constraints and the tip acceleration of
   stage 1 held.

Where no torque limit binds, both give the closed form's ``qddot_r`` (the tip equality is met
and the reaction's minimiser is unique): :func:`compare_along_run` checks it along a logged run.
Where a limit binds, the QP keeps the tip first and gives up reaction, which the clamped closed
form does not.
"""

from __future__ import annotations

import clarabel
import numpy as np
from scipy import sparse

from ..contract import MODES, STATUS_ERROR_FIRST, gain_slices
from .controller import ReferenceController


def _solve(P, q, A_eq, b_eq, G, h):
    """``min 1/2 x^T P x + q^T x`` s.t. ``A_eq x = b_eq``, ``G x <= h`` (Clarabel): ``x`` and the
    solver's status. Every constraint row is scaled to unit norm and the objective to a unit
    largest diagonal first (the rows mix N m, m/s^2 and kg m^2 quantities)."""
    def unit_rows(M, rhs):
        norms = np.maximum(np.linalg.norm(M, axis=1), 1e-300)
        return M / norms[:, None], rhs / norms

    A_eq, b_eq = unit_rows(A_eq, b_eq)
    G, h = unit_rows(G, h)
    scale = max(np.abs(np.diag(P)).max(), 1e-300)
    P, q = P / scale, q / scale
    A = sparse.csc_matrix(np.vstack([A_eq, G]))
    cones = [clarabel.ZeroConeT(len(b_eq)), clarabel.NonnegativeConeT(len(h))]
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    settings.tol_gap_abs = settings.tol_gap_rel = settings.tol_feas = 1e-12
    solution = clarabel.DefaultSolver(sparse.csc_matrix(np.triu(P)), q, A, np.concatenate([b_eq, h]),
                                      cones, settings).solve()
    return np.array(solution.x), str(solution.status)


class SrQp:
    """The two-stage QP of the switching-free law for a model.

    Parameters
    ----------
    model : RobotModel
        Its ``base_acceleration`` must be ``model`` (the closed loop the QP writes).
    """

    def __init__(self, model):
        if model.control.base_acceleration != "model":
            raise ValueError("the QP reference writes the model-consistent base acceleration only")
        self.model = model
        self.ctrl = ReferenceController(model)

    def solve(self, q, v, ref, gains, torque_limit=None):
        """The QP's ``qddot``, ``vdot_b``, ``tau``, the tip residual and which limits bind.

        Parameters
        ----------
        q, v, ref, gains : array
            As :meth:`ReferenceController.evaluate` (``gains`` with the absolute ``sr_eps``,
            ``sr_lambda``).
        torque_limit : array (n,), optional
            The model's by default.
        """
        model, k, n = self.model, self.model.k, self.model.n
        c = self.ctrl.quantities(q, v, ref, gains)
        limit = model.torque_limit if torque_limit is None else np.asarray(torque_limit, float)
        # x = [qddot; vdot_b]; tau = T x + tau0; the base row; the tip acceleration (J x = rhs)
        T = np.hstack([c["H_m"], c["H_bm"].T])
        tau0 = self.ctrl.torque(c, np.zeros(n), np.zeros(k))
        A_base, b_base = np.hstack([c["H_bm"], c["H_b"]]), -(c["c_b"] + c["spring"])
        J, rhs = np.hstack([c["J_e"], c["J_eb"]]), c["Vdot_r"] - c["drift"]
        G, h = np.vstack([T, -T]), np.concatenate([limit - tau0, limit + tau0])
        reg = 1e-12 * np.eye(n + k)  # the tip stage leaves the null space free: keep P positive definite
        x1, status1 = _solve(J.T @ J + reg, -J.T @ rhs, A_base, b_base, G, h)
        B, w, lam2, target = self.ctrl.sr_objective(c)
        S = np.hstack([c["P"], np.zeros((n, k))])  # x -> P_Je qddot
        BS = B @ S
        P2 = BS.T @ BS + lam2 * S.T @ S + reg
        q2 = -(BS.T @ w + lam2 * S.T @ target)
        x2, status2 = _solve(P2, q2, np.vstack([A_base, J]), np.concatenate([b_base, J @ x1]), G, h)
        tau = T @ x2 + tau0
        return {"qddot": x2[:n], "vdot_b": x2[n:], "tau": tau, "tip_residual": J @ x2 - rhs,
                "binding": np.abs(tau) >= limit * (1 - 1e-9), "status": (status1, status2)}


def compare_along_run(run, scenario, every=50):
    """The QP against the closed form, at every ``every``-th row of a logged run in mode ``sr``
    (rows with the law's own outputs), at the logged state, reference and ``K_L``. The closed form
    is the numpy one (:class:`ReferenceController`, equal to the generated C to 1e-10:
    tests/test_control.py); the logged torque itself is not the comparison, since the tip gains
    (``K_p`` up to 2e4) turn the two implementations' rounding of a 1e-10 m tip error into 1e-5 of
    a small torque.

    Returns
    -------
    dict
        ``rows`` compared, the largest relative difference of ``qddot`` over the rows where no
        limit binds for the QP (``max_rel_diff``), the number of rows where one binds
        (``binding_rows``), the largest tip residual of the QP (``max_tip_residual``) and the
        largest torque over the limit (``max_torque_ratio``).
    """
    model = scenario.model
    qp = SrQp(model)
    zeros_mom, zeros_b = np.zeros(model.control.momentum_rows(model.k)), np.zeros(model.k)
    gains = scenario.law_gains(start_margin=float(run["margin"][0]))  # the margin ctl_init latched
    kl = gain_slices(model)["kl"]
    q, v, refs, kls = run.stack("q"), run.stack("v"), run.reference, run["kl"]
    own = (run["status"] < STATUS_ERROR_FIRST) & (run["mode"] == MODES.index("sr"))
    out = {"rows": 0, "max_rel_diff": 0.0, "binding_rows": 0, "max_tip_residual": 0.0, "max_torque_ratio": 0.0}
    for i in np.flatnonzero(own)[::every]:
        gains[kl] = kls[i]
        sol = qp.solve(q[i], v[i], refs[i], gains)
        closed = qp.ctrl.evaluate("sr", q[i], v[i], refs[i], zeros_mom, gains, zeros_b)["qddot_r"]
        out["rows"] += 1
        out["max_tip_residual"] = max(out["max_tip_residual"], float(np.abs(sol["tip_residual"]).max()))
        out["max_torque_ratio"] = max(out["max_torque_ratio"], float(np.max(np.abs(sol["tau"]) / model.torque_limit)))
        if sol["binding"].any():
            out["binding_rows"] += 1
            continue
        scale = max(np.linalg.norm(closed), 1e-12)
        out["max_rel_diff"] = max(out["max_rel_diff"], float(np.linalg.norm(sol["qddot"] - closed) / scale))
    return out
