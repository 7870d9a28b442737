"""The control laws of the paper, derived symbolically per model and per mode.

Every law has the same inputs and outputs, so the runtime calls any mode the same way:

inputs
    ``q_all`` (nv), ``v_all`` (nv);
    ``ref`` (24): the desired tip pose and motion, world frame: ``p_d`` (3), ``R_d`` (9,
    column-major), ``V_d`` (6, ``[v; w]``), ``Vdot_d`` (6);
    ``mom_hold`` (k_mom): the momentum sampled at ``t_in`` (read by ``ctrl_mc`` only);
    ``gains``: ``K_p`` (6), ``K_d`` (6) over the twist components (rows outside the task are
    ignored), ``K_vs`` (k), ``K_mc`` (k_mom), all diagonal, and the self-motion damping ``K_L``
    (1/s; :func:`codegen.contract.gain_layout`);
    ``vdot_b_meas`` (k): a measured base acceleration (read when ``base_acceleration = delayed``).
outputs
    ``tau`` (n, eq. 17), ``qddot_r`` (n), ``vdot_b`` (k, the ``Vdot_b`` the law used),
    ``detA`` (1), ``margin`` (1, the reaction margin ``k / (|H_bm|_F |(H_bm P_Je)^+|_F)`` in
    [0, 1], the dimensionless distance of the VS law from its singularity: docs/design.md),
    ``momentum`` (k_mom, the momentum ``ctrl_mc`` holds, for sample-and-hold).

The laws (docs/method.md; eq. N are the paper's):

* resolved acceleration, eq. 15: ``Vdot_r = Vdot_d + K_d (V_d - V_e) + K_p e`` in the world
  frame, ``e = [p_d - p; e_R]`` with the orientation error
  ``e_R = vee(skew(R_d R^T))`` (``sin(angle) axis``, exact to first order, smooth at zero);
  then rotated into the ``je_frame`` and restricted to the task rows;
* the tip equation, eq. 14: ``J_e qddot = rhs`` with ``rhs = Vdot_r - (drift + J_eb Vdot_b)``:
  Pinocchio's classical acceleration drift of the tip at ``a = 0`` and the base columns of the
  tip Jacobian; for a translating base this is exactly ``Vdot_r - Jdot_e qdot - Vdot_b``;
* VS (eqs. 12, 14, 19, 21): ``qddot_r = J_e^+ rhs + P_Je zeta``,
  ``zeta = (H_bm P_Je)^+ (F_r - Hdot_bm qdot [+ H_bm J_e^+ Jdot_e qdot, eq. 37])``,
  ``F_r = K_vs v_b``; computed as ``Q_2 (H Q_2)^+ w`` with ``J_e^T = Q [R; 0]`` (Householder) and
  ``Q_2`` the last ``n - m`` columns of ``Q`` (equal to ``P (H P)^+ w``, ``P = Q_2 Q_2^T``, for a
  full-rank ``H P``), or as ``beta n w`` with ``beta = 1/det A`` (eq. 26); plus the self-motion
  damping ``- K_L P_Je qdot`` (ours, not the paper's: docs/design.md), which for a square ``A``
  is the load-force command ``F_r = K_vs v_b - K_L (L_bm - H_bm J_e^+ J_e qdot)``;
* VS off: the null-space term removed (``beta = 0``, eq. 26);
* MC (eqs. 13, 16, 28-32, 38): ``qddot_r = A_mc^+ ([rhs_mc; F_r - Hdot_mom qdot])`` with the
  kept tip rows and the momentum rows, ``F_r = K_mc (mom_hold - L_mom)``, no null-space term;
* SR, the switching-free law (ours, docs/design.md): ``qddot_r = J_e^+ rhs + P_Je z``,
  ``z = B^# K_vs v_b - K_L P_Je qdot`` with ``B = H_bm P_Je`` and the damped inverse
  ``B^# = B^T (B B^T + lambda^2 I)^-1``, ``lambda`` rising as the reaction margin falls below
  ``sr_eps``; no ``Hdot_bm qdot`` in the reaction;
* computed torque, eq. 17: ``tau = H_m qddot_r + c_m + D_m qdot + H_bm^T Vdot_b`` with ``c_m``
  from RNEA (or, the same value, ``rnea(q, v, [Vdot_b; qddot_r])[k:] + D_m qdot``, whichever
  has fewer operations).  With ``base_acceleration = model``, ``Vdot_b`` solves the base row of eq. 1 with
  ``qddot = qddot_r`` (``qddot_r`` is affine in ``Vdot_b``), so with a perfect model the plant
  gives ``qddot = qddot_r`` exactly.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from .equivalence import sx_function
from ..contract import MODES, REF, gain_slices, input_layout, output_layout
from .linalg import (MinNormSolver, blockdiag_rotation, cofactor_null_vector, damped_least_squares,
                     frobenius_margin, gram_det, signed_det, solve_square, vee_skew)
from .options import PROJECT
from .symbolic import momentum_matrix


class _Quantities:
    """The model quantities every mode needs, as SX expressions of the inputs (``factored``:
    :attr:`codegen.derive.options.Derivation.factored`)."""

    def __init__(self, model, pf, syms, coupling_rate="rnea", factored=True):
        k = model.k
        self.model, self.factored = model, factored
        q, v = syms["q_all"], syms["v_all"]
        self.q, self.v, self.qdot, self.v_b = q, v, v[k:], v[:k]
        M = pf["crba"](q)
        b = pf["rnea"](q, v, ca.SX.zeros(model.nv))
        self.H_b, self.H_bm, self.H_m = M[:k, :k], M[:k, k:], M[k:, k:]
        self.c_b, self.c_m = b[:k], b[k:]
        p, R, J_w, _, drift = pf[f"frame_{model.ee_frame}"](q, v)
        R_b = pf[f"frame_{model.je_frame}"](q, v)[1]
        to_base = blockdiag_rotation(R_b.T)
        rows = list(model.task_rows)
        self.J_e = ca.mtimes(to_base, J_w[:, k:])[rows, :]
        self.J_eb = ca.mtimes(to_base, J_w[:, :k])[rows, :]
        self.drift = ca.mtimes(to_base, drift)[rows]
        still = ca.vertcat(ca.SX.zeros(k), self.qdot)
        self.drift_still = ca.mtimes(to_base, pf[f"frame_{model.ee_frame}"](q, still)[4])[rows]
        self.Jedot_qdot = ca.jtimes(ca.mtimes(self.J_e, self.qdot), q, v)
        self.Hbmdot_qdot = (self._coupling_rate(pf) if coupling_rate == "rnea"
                            else ca.jtimes(ca.mtimes(self.H_bm, self.qdot), q, v))
        self.A = ca.vertcat(self.J_e, self.H_bm)
        self.J_solver = MinNormSolver(self.J_e)
        square = self.A.size1() == self.A.size2()
        if factored:
            # H_bm in the null space of J_e: B = H_bm Q_2 with J_e^T = Q [R; 0] (linalg.MinNormSolver)
            self.B = self.J_solver.complement(self.H_bm)
            # |(H_bm P_Je)^+|_F = |B^+|_F: Q_2 has orthonormal columns
            self.margin = frobenius_margin(self.H_bm, self.B)
        else:
            self.margin = frobenius_margin(self.H_bm, ca.mtimes(self.H_bm, self._projector()))
        if factored and square:
            # A Q = [[R^T, 0], [H_bm Q_1, B]] and det Q = +1: det A = det R det B, from the
            # factorisation the laws already have (the same det A as a QR of A, to rounding)
            self.detA = self.J_solver.det_r() * signed_det(self.B)
        else:
            self.detA = signed_det(self.A) if square else gram_det(self.A)
        self._reference(syms["ref"], syms["gains"], p, R, J_w, to_base, rows)
        self._momentum(pf, R_b)
        self.spring = (np.diag(model.base_damping) @ self.v_b
                       + np.diag(model.base_stiffness) @ (q[:k] - model.q_rest[:k]))

    def _projector(self):
        """``P_Je = I - J_e^+ J_e``, written out."""
        return ca.SX.eye(self.model.n) - self.J_solver.solve(self.J_e)

    def _coupling_rate(self, pf):
        """``(d/dt H_bm) qdot``: the derivative along ``v`` of ``H_bm u`` with ``u = [0; qdot]``
        held, ``H_bm u`` taken from the RNEA at zero velocity (``rnea(q, 0, u) = M u + g``)
        rather than from the whole CRBA: an O(n) recursion to differentiate (jemrms_sfa: 1,282
        operations against 2,379 beside the other terms; the same value).  For a small model the
        CRBA's derivative shares more with the rest of the law: see :func:`derive_control`."""
        k, nv = self.model.k, self.model.nv
        u = ca.vertcat(ca.SX.zeros(k), self.qdot)
        zero = ca.SX.zeros(nv)
        H_bm_u = pf["rnea"](self.q, zero, u)[:k] - pf["rnea"](self.q, zero, zero)[:k]
        return ca.jtimes(H_bm_u, self.q, self.v)

    def _reference(self, ref, gains, p, R, J_w, to_base, rows):
        p_d, R_d = ref[REF["p_d"]], ca.reshape(ref[REF["R_d"]], 3, 3)
        V_d, A_d = ref[REF["V_d"]], ref[REF["Vdot_d"]]
        error = ca.vertcat(p_d - p, vee_skew(ca.mtimes(R_d, R.T)))
        V_e = ca.mtimes(J_w, self.v)
        g = gain_slices(self.model)
        Vdot_r = A_d + gains[g["kd"]] * (V_d - V_e) + gains[g["kp"]] * error
        self.Vdot_r = ca.mtimes(to_base, Vdot_r)[rows]

    def _momentum(self, pf, R_b):
        self.H_mom = momentum_matrix(self.model, pf, self.q, self.H_bm, R_b)
        self.L_mom = ca.mtimes(self.H_mom, self.qdot)
        self.Hmomdot_qdot = (self.Hbmdot_qdot if self.model.control.mc_momentum == "coupling"
                             else ca.jtimes(self.L_mom, self.q, self.v))

    def task_rhs_vdot_b(self):
        """``E`` with ``task_rhs(vdot_b) = task_rhs(0) - E vdot_b``; ``None`` when it does not
        depend on ``vdot_b``."""
        return None if self.model.control.base_acceleration == "neglect" else self.J_eb

    def task_rhs(self, vdot_b):
        """Right-hand side of ``J_e qddot = rhs`` (eq. 14) for a base acceleration."""
        if self.model.control.base_acceleration == "neglect":
            return self.Vdot_r - self.drift_still
        return self.Vdot_r - self.drift - ca.mtimes(self.J_eb, vdot_b)


class _Affine:
    """``qddot_r`` of one mode as an affine function of ``Vdot_b``, in the coordinates of the
    mode's factorisation ``M^T = Q [R; 0]`` (:class:`linalg.MinNormSolver`):

    ``qddot_r = Q [R^{-T} (b0 - E Vdot_b); tail] + extra``

    with ``E`` the ``Vdot_b`` columns of the right-hand side (``None``: it does not depend on
    ``Vdot_b``), ``tail`` the ``n - rows`` coordinates along ``Q_2`` (the null-space term) and
    ``extra`` a term outside the factorisation (eq. 26's ``beta n w``) or ``None``.
    """

    def __init__(self, solver, b0, E=None, tail=None, extra=None):
        self.solver, self.b0, self.E, self.extra = solver, b0, E, extra
        self.tail = list(tail) if tail is not None else [ca.SX(0)] * (solver.n - solver.m)

    def at(self, vdot_b):
        """``qddot_r`` for a given ``Vdot_b``."""
        b = self.b0 if self.E is None else self.b0 - ca.mtimes(self.E, vdot_b)
        return self.from_coordinates(self.solver.forward(b))

    def from_coordinates(self, y):
        """``qddot_r`` from its first ``m`` coordinates ``y`` along ``Q_1`` (the rest: ``tail``)."""
        qddot = self.solver.apply_q(list(y) + self.tail)
        return qddot if self.extra is None else qddot + self.extra


def _nullspace_term(Q, w):
    """``P_Je zeta`` for ``zeta = (H_bm P_Je)^+ w`` (eqs. 19, 21) or ``beta n w`` (eq. 26):
    ``(tail, extra)`` of :class:`_Affine`."""
    if Q.model.control.nullspace == "beta_n":
        nvec = cofactor_null_vector(Q.J_e)
        return None, nvec * (w / ca.dot(Q.H_bm.T, nvec))
    # P_Je = Q_2 Q_2^T and H_bm P_Je = B Q_2^T with B = H_bm Q_2 (k x (n - m)), so
    # P_Je (H_bm P_Je)^+ w = Q_2 B^+ w: a k x k solve when A is square (B^+ = B^-1), no product
    # with J_e and no normal equations (the conditioning of B, not of B B^T = H_bm P_Je H_bm^T).
    B = Q.B
    y = solve_square(B, w) if B.size1() == B.size2() else MinNormSolver(B).solve(w)
    return [y[i] for i in range(y.size1())], None


def _projected_terms(Q, gains, w):
    """The null-space term ``P_Je zeta`` (:func:`_nullspace_term`'s) and the self-motion damping
    ``- K_L P_Je qdot`` with the projector written out, ``zeta = (H_bm P_Je)^+ w`` from the
    normal equations of ``H_bm P_Je``: the ``extra`` of an :class:`_Affine`."""
    solve = Q.J_solver.solve
    damping = -gains[gain_slices(Q.model)["kl"]] * (Q.qdot - solve(ca.mtimes(Q.J_e, Q.qdot)))
    if Q.model.control.nullspace == "beta_n":
        return _nullspace_term(Q, w)[1] + damping
    PHt = Q.H_bm.T - solve(ca.mtimes(Q.J_e, Q.H_bm.T))
    return ca.mtimes(PHt, solve_square(ca.mtimes(Q.H_bm, PHt), w)) + damping


def _self_motion_damping(Q, gains, tail):
    """``tail - K_L Q_2^T qdot``: the null-space coordinates of ``qddot_r`` with the self-motion
    damping ``- K_L P_Je qdot`` added (``P_Je = Q_2 Q_2^T``; docs/design.md)."""
    K_L = gains[gain_slices(Q.model)["kl"]]
    u = Q.J_solver.rotated(Q.qdot.T)[0][Q.J_solver.m:]  # Q_2^T qdot
    tail = tail if tail is not None else [ca.SX(0)] * len(u)
    return [t - K_L * ui for t, ui in zip(tail, u)]


def _sr_damping(Q, gains):
    """``lambda^2`` of the SR law's damped inverse, in the units of ``B B^T``: zero while the
    reaction margin is above ``sr_eps``, rising smoothly (C^1) to ``(sr_lambda |H_bm|_F)^2`` where
    it vanishes: ``(sr_lambda |H_bm|_F)^2 (1 - (margin / sr_eps)^2)^2`` below ``sr_eps``."""
    g = gain_slices(Q.model)
    eps, lam = gains[g["sr_eps"]], gains[g["sr_lambda"]]
    x = Q.margin / ca.fmax(eps, 1e-300)
    shape = ca.if_else(x < 1, (1 - x * x) ** 2, 0)
    norm2 = ca.sumsqr(Q.H_bm)
    return lam * lam * norm2 * shape


def _sr_tail(Q, gains):
    """Null-space coordinates of the switching-free law (ours, docs/design.md):
    ``z = B^# w - K_L Q_2^T qdot``, the minimiser of ``|B (z - z_L) - w|^2 + lambda^2 |z - z_L|^2``
    with ``z_L = -K_L Q_2^T qdot`` (the self-motion damping, on the whole self-motion), ``B = H_bm Q_2``,
    the damped inverse ``B^# = (B^T B + lambda^2 I)^-1 B^T`` (:func:`_sr_damping`,
    :func:`codegen.derive.linalg.damped_least_squares`) and ``w = K_vs v_b - h Hdot_bm qdot`` with
    ``h = sr_h`` (0 by default: the velocity-product term of eq. 21 left out)."""
    g = gain_slices(Q.model)
    u = ca.vertcat(*Q.J_solver.rotated(Q.qdot.T)[0][Q.J_solver.m:])  # Q_2^T qdot
    w = gains[g["kvs"]] * Q.v_b - gains[g["sr_h"]] * Q.Hbmdot_qdot
    reaction, = damped_least_squares(Q.B, _sr_damping(Q, gains), [w])
    z = reaction - gains[g["kl"]] * u
    return [z[i] for i in range(z.size1())]


def _sr_projected(Q, gains):
    """:func:`_sr_tail`'s term with the projector written out: ``Q_2 z`` =
    ``(H_bm P_Je)^T (H_bm P_Je H_bm^T + lambda^2 I)^-1 w - K_L P_Je qdot`` (``Q_2 B^T = (H_bm
    P_Je)^T``, ``B B^T = H_bm P_Je H_bm^T``), from the normal equations: the ``extra`` of an
    :class:`_Affine`."""
    g = gain_slices(Q.model)
    solve = Q.J_solver.solve
    w = gains[g["kvs"]] * Q.v_b - gains[g["sr_h"]] * Q.Hbmdot_qdot
    PHt = Q.H_bm.T - solve(ca.mtimes(Q.J_e, Q.H_bm.T))
    k = Q.model.k
    normal = ca.mtimes(Q.H_bm, PHt) + _sr_damping(Q, gains) * ca.SX.eye(k)
    damping = -gains[g["kl"]] * (Q.qdot - solve(ca.mtimes(Q.J_e, Q.qdot)))
    return ca.mtimes(PHt, solve_square(normal, w)) + damping


def _qddot_r(Q, mode, syms):
    """Commanded joint acceleration of one mode, as an :class:`_Affine` of ``Vdot_b``."""
    model, k, gains = Q.model, Q.model.k, syms["gains"]
    g = gain_slices(model)
    rhs0, E = Q.task_rhs(ca.SX.zeros(k)), Q.task_rhs_vdot_b()
    if mode == "mc":
        F_r = gains[g["kmc"]] * (syms["mom_hold"] - Q.L_mom)
        keep = model.mc_task_rows
        A_mc = ca.vertcat(Q.J_e[keep, :], Q.H_mom)
        return _Affine(MinNormSolver(A_mc), ca.vertcat(rhs0[keep], F_r - Q.Hmomdot_qdot),
                       None if E is None else ca.vertcat(E[keep, :], ca.SX.zeros(Q.H_mom.size1(), k)))
    if mode == "vs":
        w = gains[g["kvs"]] * Q.v_b - Q.Hbmdot_qdot
        if model.control.zeta == "eq37":
            w = w + ca.mtimes(Q.H_bm, Q.J_solver.solve(Q.Jedot_qdot))
        if not Q.factored:
            return _Affine(Q.J_solver, rhs0, E, extra=_projected_terms(Q, gains, w))
        tail, extra = _nullspace_term(Q, w)
        return _Affine(Q.J_solver, rhs0, E, _self_motion_damping(Q, gains, tail), extra)
    if mode == "sr":
        if not Q.factored:
            return _Affine(Q.J_solver, rhs0, E, extra=_sr_projected(Q, gains))
        return _Affine(Q.J_solver, rhs0, E, _sr_tail(Q, gains))
    return _Affine(Q.J_solver, rhs0, E)


def _resolve_base_acceleration(Q, law, syms):
    """The ``Vdot_b`` the law uses and the resulting ``qddot_r`` (``law``: an :class:`_Affine`)."""
    k = Q.model.k
    option = Q.model.control.base_acceleration
    if option == "delayed":
        vdot_b = syms["vdot_b_meas"]
        return vdot_b, law.at(vdot_b)
    if option == "neglect":
        vdot_b = ca.SX.zeros(k)
        return vdot_b, law.at(vdot_b)
    if not Q.factored:
        return _base_row_by_jacobian(Q, law)
    # model-consistent: the base row of eq. 1 with qddot = qddot_r closes the loop,
    # H_b Vdot_b + H_bm qddot_r + c_b + spring = 0. In the factorisation's coordinates
    # (H_bm Q = [C_1, C_2], y0 = R^-T b0, Y = R^-T E): H_bm qddot_r = C_1 (y0 - Y Vdot_b)
    # + C_2 tail + H_bm extra, so (H_b - C_1 Y) Vdot_b = -(C_1 y0 + C_2 tail + H_bm extra + c_b
    # + spring): k + 1 substitutions and one application of Q instead of the k + 1 minimum-norm
    # solves of a Jacobian in Vdot_b.
    solver = law.solver
    m = solver.m
    HQ = solver.rotated(Q.H_bm)
    C1 = ca.SX(ca.vertcat(*[ca.horzcat(*row[:m]) for row in HQ]))
    y0 = ca.vertcat(*solver.forward(law.b0))
    known = ca.mtimes(C1, y0) + Q.c_b + Q.spring
    if solver.n > m:
        C2 = ca.SX(ca.vertcat(*[ca.horzcat(*row[m:]) for row in HQ]))
        known = known + ca.mtimes(C2, ca.vertcat(*law.tail))
    if law.extra is not None:
        known = known + ca.mtimes(Q.H_bm, law.extra)
    if law.E is None:
        vdot_b = solve_square(Q.H_b, -known)
        return vdot_b, law.from_coordinates([y0[i] for i in range(m)])
    Y = ca.horzcat(*[ca.vertcat(*solver.forward(law.E[:, j])) for j in range(k)])
    vdot_b = solve_square(Q.H_b - ca.mtimes(C1, Y), -known)
    y = y0 - ca.mtimes(Y, vdot_b)
    return vdot_b, law.from_coordinates([y[i] for i in range(m)])


def _base_row_by_jacobian(Q, law):
    """The model-consistent ``Vdot_b`` (the base row of eq. 1 with ``qddot = qddot_r``) from
    ``qddot_r = g0 + G Vdot_b``, ``G`` the Jacobian of ``qddot_r`` in ``Vdot_b``."""
    x = ca.SX.sym("vdot_b", Q.model.k)
    affine = law.at(x)
    G = ca.jacobian(affine, x)
    g0 = ca.substitute(affine, x, ca.SX.zeros(Q.model.k))
    vdot_b = solve_square(Q.H_b + ca.mtimes(Q.H_bm, G), -(ca.mtimes(Q.H_bm, g0) + Q.c_b + Q.spring))
    return vdot_b, g0 + ca.mtimes(G, vdot_b)


def _torque(Q, pf, qddot_r, vdot_b, form):
    """Computed torque, eq. 17: ``H_m qddot_r + c_m + D_m qdot + H_bm^T Vdot_b``, from the
    CRBA's blocks (``form = "crba"``) or as ``rnea(q, v, [Vdot_b; qddot_r])[k:]`` (``"rnea"``:
    one more recursion, and ``H_m`` is not needed)."""
    damping = np.diag(Q.model.arm_damping) @ Q.qdot
    if form == "rnea":
        return pf["rnea"](Q.q, Q.v, ca.vertcat(vdot_b, qddot_r))[Q.model.k:] + damping
    return ca.mtimes(Q.H_m, qddot_r) + Q.c_m + damping + ca.mtimes(Q.H_bm.T, vdot_b)


def derive_control(model, pin_functions, derivation=PROJECT):
    """The control laws of a model, one per mode of the contract.

    Parameters
    ----------
    model : RobotModel
    pin_functions : dict of str to casadi.Function
        The bridge's functions.
    derivation : Derivation
        The factored routes, the node merging and the names (:mod:`codegen.derive.options`).

    Returns
    -------
    dict of str to casadi.Function
        ``ctrl_<mode>`` for every mode of :data:`codegen.contract.MODES`, each named
        ``<model>_ctrl_<mode>``
        (:meth:`Derivation.function_name`).
    """
    syms = {name: ca.SX.sym(name, size) for name, size in input_layout(model)}
    names_in = [name for name, _ in input_layout(model)]
    names_out = [name for name, _ in output_layout(model)]
    laws = {}
    # (d/dt H_bm) qdot two ways and the torque two ways (the same values): each law keeps the
    # combination with the fewest operations; the equations as written take the CRBA's.
    forms = (("rnea", "crba"), ("crba", "rnea")) if derivation.factored else (("crba",), ("crba",))
    for rate in forms[0]:
        Q = _Quantities(model, pin_functions, syms, coupling_rate=rate, factored=derivation.factored)
        for mode in MODES:
            vdot_b, qddot_r = _resolve_base_acceleration(Q, _qddot_r(Q, mode, syms), syms)
            for torque in forms[1]:
                tau = _torque(Q, pin_functions, qddot_r, vdot_b, torque)
                outputs = {"tau": tau, "qddot_r": qddot_r, "vdot_b": vdot_b, "detA": Q.detA,
                           "margin": Q.margin, "momentum": Q.L_mom}
                law = sx_function(derivation.function_name(model.name, f"ctrl_{mode}"),
                                  [syms[n] for n in names_in], [outputs[n] for n in names_out],
                                  names_in, names_out, merge=derivation.merge_nodes)
                key = f"ctrl_{mode}"
                if key not in laws or law.n_instructions() < laws[key].n_instructions():
                    laws[key] = law
    return laws
