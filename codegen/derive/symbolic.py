"""Derive the symbolic terms of the reaction problem of a model from Pinocchio's algorithms.

Conventions (they are also written into every manifest):

* ``q_all = [q_b; q_m]`` and ``v_all = [v_b; qdot]``: the ``k`` flexible coordinates, then the
  ``n`` actuated ones; ``tau`` holds the ``n`` actuated torques.
* ``M`` is the full joint-space inertia, ``H_b = M[:k, :k]``, ``H_bm = M[:k, k:]`` and
  ``H_m = M[k:, k:]`` (eq. 1); ``b = rnea(q, v, 0)`` with the model's gravity and no springs.
* ``J_e`` maps ``qdot`` to the end-effector twist relative to the ``je_frame`` and expressed in
  it, rows ``[v; w]`` restricted to the model's task components.
* ``Jedot_qdot = (d/dt J_e) qdot`` and ``Hbmdot_qdot = (d/dt H_bm) qdot``, the time derivatives
  taken along ``v_all`` (exact, by CasADi's forward-mode AD).
* ``A = [J_e; H_bm]`` (eq. 6); ``detA`` is ``det A`` when ``m + k == n`` and ``det(A A^T)``
  otherwise (eq. 8).
* ``measures`` are two scale-aware companions of ``det A``: ``hadamard = det A / prod_i |a_i|``
  (``a_i`` the rows of ``A``; dimensionless, in [-1, 1], blind to the units of each row) and
  ``authority = det(H_bm P_Je H_bm^T)^(1/2k)`` (the geometric mean of the singular values of
  ``H_bm P_Je``: the load force the reaction null space can produce per unit null-space
  acceleration), from ``det(A A^T) = det(J_e J_e^T) det(H_bm P_Je H_bm^T)``; and
  ``mc_authority``, the same for the MC law's matrix ``A_mc = [J_e (kept rows); H_mom]``:
  ``det(H_mom P H_mom^T)^(1/2 k_mom)`` with ``P`` the null-space projector of the kept tip rows.
  It goes to zero where MC loses the momentum it holds (a rank loss of ``A_mc``, the MC law's own
  singularity), which ``det A`` does not see.  ``margin`` is the reaction margin the laws output
  and the supervisor can switch on, ``k / (|H_bm|_F |(H_bm P_Je)^+|_F)`` in [0, 1]
  (:func:`codegen.derive.linalg.frobenius_margin`): dimensionless, unchanged by the units of the tip
  rows and of ``H_bm`` (``P_Je`` depends on the row space of ``J_e`` only); ``mc_margin`` the
  same for ``H_mom`` and the kept tip rows.
* ``H_mom`` (:func:`momentum_matrix`) maps ``qdot`` to the momentum MC holds: ``H_bm`` itself, or
  the rows of the manipulator subtree's linear momentum in the ``je_frame`` (eq. 38).
* ``L_bm = H_bm qdot`` is the manipulator momentum conjugate to the flexible coordinates (eq. 4);
  its time derivative is the load force ``F_bm = H_bm qddot + Hdot_bm qdot`` (eq. 3).
* ``fd`` is the forward dynamics of eq. 1: Pinocchio's ABA with the generalised force
  ``[-K_b (q_b - q_b_rest) - D_b v_b; tau - D_m qdot]``.
* ``fd_param`` is the same with the plant's parameters as an input ``plant``
  (:func:`codegen.contract.plant_layout`: per body a mass scale, a centre-of-mass offset and a
  scale of the rotational inertia about the centre of mass, a point payload at the end-effector
  frame, scales of ``K_b``, ``D_b`` and ``D_m``): Pinocchio's ABA on symbolic inertias (the
  bridge's ``aba_param``, from each body's dynamic parameters). At the nominal ``plant``
  (:func:`codegen.contract.plant_nominal`) it equals ``fd`` to rounding.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..contract import plant_layout, plant_slices
from .equivalence import sx_function
from .linalg import (MinNormSolver, blockdiag_rotation, frobenius_margin, gram_det, gram_det_of_rows,
                     signed_det)
from .options import PROJECT


@dataclass(frozen=True)
class Term:
    """One symbolic term: a named CasADi function of the model's state."""

    name: str
    inputs: tuple
    outputs: tuple
    doc: str


def momentum_matrix(model, pin_functions, q, H_bm, R_b):
    """``H_mom``, the map from ``qdot`` to the momentum the MC law holds (k_mom x n).

    ``H_bm`` for ``mc_momentum = "coupling"``; otherwise the named rows of the manipulator
    subtree's linear momentum ``m_sub R_b^T J_com,sub``, in the ``je_frame`` (rotation ``R_b``).
    """
    if model.control.mc_momentum == "coupling":
        return H_bm
    _, J_com, mass = pin_functions["subtree"](q)
    return (mass * ca.mtimes(R_b.T, J_com[:, model.k:]))[model.mc_momentum_rows, :]


def _mc_authority(model, J_e, H_mom):
    """``det(H_mom P H_mom^T)^(1/2 k_mom)``, ``P`` the null-space projector of MC's tip rows."""
    J_keep = J_e[model.mc_task_rows, :]
    gram = gram_det_of_rows(ca.vertcat(J_keep, H_mom)) / gram_det_of_rows(J_keep)
    return gram ** (1.0 / (2 * H_mom.size1()))


def _inertia_entries(I):
    """The six entries of a symmetric 3 x 3 in the order of Pinocchio's dynamic parameters
    (``xx, xy, yy, xz, yz, zz``)."""
    return [I[0, 0], I[0, 1], I[1, 1], I[0, 2], I[1, 2], I[2, 2]]


def _point_inertia(m, c):
    """``m (|c|^2 1 - c c^T)``: the rotational inertia about the origin of a mass ``m`` at ``c``
    (3 x 3, numbers or SX)."""
    c = ca.SX(c) if not isinstance(c, ca.SX) else c
    return m * (ca.dot(c, c) * ca.SX.eye(3) - ca.mtimes(c, c.T))


def _body_parameters(pi0, mass_scale, offset, inertia_scale):
    """One body's dynamic parameters from its URDF ones (``pi0``, 10 numbers) and its mass scale,
    centre-of-mass offset (3, m) and inertia scale: ``I_c`` (about the centre of mass) scales,
    the centre of mass moves, and the inertia about the joint's origin follows. A massless body
    (a mount's intermediate link) stays massless: its offset moves nothing, its inertia scales."""
    m0 = pi0[0]
    c0 = np.asarray(pi0[1:4]) / m0 if m0 > 0 else np.zeros(3)
    d = pi0[4:]
    I_origin = np.array([[d[0], d[1], d[3]], [d[1], d[2], d[4]], [d[3], d[4], d[5]]])
    I_com = I_origin - m0 * (float(c0 @ c0) * np.eye(3) - np.outer(c0, c0))
    m, c = m0 * mass_scale, ca.SX(c0) + offset
    return m, m * c, inertia_scale * ca.SX(I_com) + _point_inertia(m, c)


def payload_placement(model):
    """The joint (index into the bodies, from 0) that carries the end-effector frame and the
    frame's position in that joint's frame: where ``fd_param`` puts the payload."""
    frame = model.pin_model.frames[model.pin_model.getFrameId(model.ee_frame)]
    return frame.parentJoint - 1, np.array(frame.placement.translation, float)


def dynamic_parameters(model, pin_functions, plant):
    """The bodies' dynamic parameters (10 nv, Pinocchio's order) as functions of ``plant``
    (:func:`codegen.contract.plant_layout`)."""
    pi0 = np.array(pin_functions["dynamic_parameters"]()["pi"], float).ravel()
    if (pi0[::10] < 0).any():
        raise ValueError(f"{model.name}: fd_param needs every body to have a mass of zero or more")
    parts = {name: plant[sl] for name, sl in plant_slices(model).items()}
    carrier, p_tip = payload_placement(model)
    out = []
    for j in range(model.nv):
        m, mc, I = _body_parameters(pi0[10 * j:10 * j + 10], parts["mass_scale"][j],
                                    parts["com_offset"][3 * j:3 * j + 3], parts["inertia_scale"][j])
        if j == carrier:
            m_p = parts["payload"][0]
            m, mc, I = m + m_p, mc + m_p * ca.DM(p_tip), I + _point_inertia(m_p, p_tip)
        out += [m, *ca.vertsplit(mc), *_inertia_entries(I)]
    return ca.vertcat(*out)


def derive(model, pin_functions, derivation=PROJECT):
    """Derive every term of the reaction problem for ``model``.

    Parameters
    ----------
    model : RobotModel
        A validated model.
    pin_functions : dict of str to casadi.Function
        The bridge's functions (:func:`codegen.derive.bridge.pinocchio_functions`).
    derivation : Derivation
        Its node merging and the functions' names (:mod:`codegen.derive.options`).

    Returns
    -------
    dict of str to casadi.Function
        Keyed by the term name (``mass``, ``Hbm``, ``detA``, ...); each function is named
        ``<model>_<term>`` (:meth:`Derivation.function_name`) and has named inputs and dense
        outputs.
    """
    k, n = model.k, model.n
    q = ca.SX.sym("q_all", model.nv)
    v = ca.SX.sym("v_all", model.nv)
    tau = ca.SX.sym("tau", n)
    qdot = v[k:]

    M = pin_functions["crba"](q)
    H_bm = M[:k, k:]
    tip_p, tip_R, tip_J, _, _ = pin_functions[f"frame_{model.ee_frame}"](q, v)
    base_p, base_R = pin_functions[f"frame_{model.je_frame}"](q, v)[:2]
    J_rel = ca.mtimes(blockdiag_rotation(base_R.T), tip_J[:, k:])
    J_e = J_rel[list(model.task_rows), :]
    A = ca.vertcat(J_e, H_bm)
    detA = signed_det(A) if A.size1() == A.size2() else gram_det(A)
    row_norms = ca.SX(1)
    for i in range(A.size1()):
        row_norms = row_norms * ca.norm_2(A[i, :])
    gram_A = detA * detA if A.size1() == A.size2() else detA
    authority = (gram_A / gram_det_of_rows(J_e)) ** (1.0 / (2 * model.k))
    H_mom = momentum_matrix(model, pin_functions, q, H_bm, base_R)
    mc_authority = _mc_authority(model, J_e, H_mom)
    margin = frobenius_margin(H_bm, MinNormSolver(J_e).complement(H_bm))
    mc_margin = frobenius_margin(H_mom, MinNormSolver(J_e[model.mc_task_rows, :]).complement(H_mom))

    q_b, v_b = q[:k], v[:k]
    spring = -np.diag(model.base_stiffness) @ (q_b - model.q_rest[:k]) - np.diag(model.base_damping) @ v_b
    generalised_force = ca.vertcat(spring, tau - np.diag(model.arm_damping) @ qdot)
    plant = ca.SX.sym("plant", sum(n for _, n in plant_layout(model)))
    scale = {name: plant[sl] for name, sl in plant_slices(model).items()}
    spring_param = (-(ca.DM(model.base_stiffness) * scale["stiffness_scale"]) * (q_b - model.q_rest[:k])
                    - (ca.DM(model.base_damping) * scale["damping_scale"]) * v_b)
    force_param = ca.vertcat(spring_param, tau - (ca.DM(model.arm_damping) * scale["joint_damping_scale"]) * qdot)
    pi = dynamic_parameters(model, pin_functions, plant)

    terms = [
        Term("mass", (("q_all", q),), (("M", M),), "full joint-space inertia (crba)"),
        Term("Hb", (("q_all", q),), (("H_b", M[:k, :k]),), "base block of M"),
        Term("Hbm", (("q_all", q),), (("H_bm", H_bm),), "coupling inertia"),
        Term("Hm", (("q_all", q),), (("H_m", M[k:, k:]),), "manipulator block of M"),
        Term("bias", (("q_all", q), ("v_all", v)),
             (("b", pin_functions["rnea"](q, v, ca.SX.zeros(model.nv))),), "rnea(q, v, 0)"),
        Term("Je", (("q_all", q),), (("J_e", J_e),), "end-effector Jacobian, base frame"),
        Term("Jedot_qdot", (("q_all", q), ("v_all", v)),
             (("Jedot_qdot", ca.jtimes(ca.mtimes(J_e, qdot), q, v)),), "(d/dt J_e) qdot"),
        Term("Hbmdot_qdot", (("q_all", q), ("v_all", v)),
             (("Hbmdot_qdot", ca.jtimes(ca.mtimes(H_bm, qdot), q, v)),), "(d/dt H_bm) qdot"),
        Term("A", (("q_all", q),), (("A", A),), "dual task matrix [J_e; H_bm]"),
        Term("detA", (("q_all", q),), (("detA", detA),), "dynamic-singularity measure"),
        Term("measures", (("q_all", q),),
             (("detA", detA), ("hadamard", detA / row_norms), ("authority", authority),
              ("mc_authority", mc_authority), ("margin", margin), ("mc_margin", mc_margin)),
             "det A, scale-aware singularity measures, the reaction margins of VS and MC"),
        Term("Jcom", (("q_all", q),), (("Jcom", pin_functions["com"](q, v)[2]),),
             "whole-system centre-of-mass Jacobian, world frame"),
        Term("Lbm", (("q_all", q), ("v_all", v)), (("L_bm", ca.mtimes(H_bm, qdot)),),
             "manipulator momentum H_bm qdot"),
        Term("fd", (("q_all", q), ("v_all", v), ("tau", tau)),
             (("vdot_all", pin_functions["aba"](q, v, generalised_force)),),
             "forward dynamics with base springs, dampers and D_m"),
        Term("fd_param", (("q_all", q), ("v_all", v), ("tau", tau), ("plant", plant)),
             (("vdot_all", pin_functions["aba_param"](q, v, force_param, pi)),),
             "forward dynamics of a plant whose parameters are an input (contract.plant_layout)"),
        Term("tip", (("q_all", q),), (("p_tip", tip_p), ("R_tip", tip_R)),
             "end-effector position and rotation, world frame"),
        Term("base", (("q_all", q),), (("p_base", base_p), ("R_base", base_R)),
             "position and rotation of the je_frame, world frame"),
    ]
    return {t.name: _function(model.name, t, derivation) for t in terms}


def _function(model_name, term, derivation):
    in_names, in_syms = zip(*term.inputs)
    out_names, out_exprs = zip(*term.outputs)
    return sx_function(derivation.function_name(model_name, term.name), in_syms, out_exprs,
                       in_names, out_names, merge=derivation.merge_nodes)
