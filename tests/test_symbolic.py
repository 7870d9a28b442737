"""Symbolic terms (Pinocchio on casadi::SX through the bridge) against numeric Pinocchio."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from codegen.reference.controller import ReferenceController
from helpers import assert_rel, random_states

RTOL = 1e-12


def _eval(f, *args):
    out = f(*args)
    return [np.array(o) for o in out] if isinstance(out, tuple) else np.array(out)


def test_mass_matrix_matches_crba(model, symbolic, numeric):
    for q, _, _ in random_states(model):
        assert_rel(_eval(symbolic["mass"], q), numeric.mass(q), RTOL, "M")


def test_mass_blocks_partition_the_mass_matrix(model, symbolic, numeric):
    k = model.k
    for q, _, _ in random_states(model, 16):
        M = numeric.mass(q)
        assert_rel(_eval(symbolic["Hb"], q), M[:k, :k], RTOL, "H_b")
        assert_rel(_eval(symbolic["Hbm"], q), M[:k, k:], RTOL, "H_bm")
        assert_rel(_eval(symbolic["Hm"], q), M[k:, k:], RTOL, "H_m")


def test_mass_matrix_is_symmetric_positive_definite(model, symbolic):
    for q, _, _ in random_states(model):
        M = _eval(symbolic["mass"], q)
        np.testing.assert_array_equal(M, M.T)
        assert np.linalg.eigvalsh(M).min() > 0.0


def test_bias_matches_rnea_at_zero_acceleration(model, symbolic, numeric):
    for q, v, _ in random_states(model):
        b = _eval(symbolic["bias"], q, v).ravel()
        assert_rel(b, numeric.bias(q, v), RTOL, "b")
        assert_rel(b, pin.nonLinearEffects(model.pin_model, numeric.data, q, v), RTOL, "b vs nle")


def test_forward_dynamics_matches_aba(model, symbolic, numeric):
    for q, v, tau in random_states(model):
        assert_rel(_eval(symbolic["fd"], q, v, tau).ravel(), numeric.fd(q, v, tau), RTOL, "fd")


def test_forward_dynamics_satisfies_the_equation_of_motion(model, symbolic, numeric):
    # M vdot + b + [K_b dx + D_b v_b; D_m qdot] = [0; tau]   (eq. 1)
    for q, v, tau in random_states(model):
        vdot = _eval(symbolic["fd"], q, v, tau).ravel()
        M, b, f = numeric.mass(q), numeric.bias(q, v), numeric.generalised_force(q, v, 0 * tau)
        lhs = M @ vdot + b - f
        rhs = np.concatenate([np.zeros(model.k), tau])
        scale = np.abs(M).max() * np.abs(vdot).max() + np.abs(b).max() + np.abs(f).max() + np.abs(tau).max()
        assert np.abs(lhs - rhs).max() <= 1e-12 * scale


def test_end_effector_jacobian_matches_frame_jacobian(model, symbolic, numeric):
    for q, _, _ in random_states(model):
        assert_rel(_eval(symbolic["Je"], q), numeric.Je(q), RTOL, "J_e")


def test_end_effector_jacobian_matches_finite_differences(model, symbolic, numeric):
    linear = [i for i, r in enumerate(model.task_rows) if r < 3]
    rows = [model.task_rows[i] for i in linear]
    h = 1e-6
    for q, _, _ in random_states(model, 16):
        fd = np.zeros((len(rows), model.n))
        for j in range(model.n):
            dq = np.zeros(model.nv)
            dq[model.k + j] = h
            fd[:, j] = (numeric.tip_relative(q + dq) - numeric.tip_relative(q - dq))[rows] / (2 * h)
        assert_rel(_eval(symbolic["Je"], q)[linear, :], fd, 1e-8, "J_e vs finite differences")


def test_centre_of_mass_jacobian_matches(model, symbolic, numeric):
    for q, _, _ in random_states(model):
        assert_rel(_eval(symbolic["Jcom"], q), numeric.Jcom(q), RTOL, "Jcom")


def test_tip_pose_matches_frame_placement(model, symbolic, numeric):
    for q, _, _ in random_states(model):
        p, R = _eval(symbolic["tip"], q)
        p_ref, R_ref = numeric.tip(q)
        assert_rel(p.ravel(), p_ref, RTOL, "tip position")
        assert_rel(R, R_ref, RTOL, "tip rotation")


def test_dual_task_matrix_and_its_determinant(model, symbolic, numeric):
    for q, _, _ in random_states(model):
        A = numeric.A(q)
        assert_rel(_eval(symbolic["A"], q), A, RTOL, "A")
        expected = np.linalg.det(A) if A.shape[0] == A.shape[1] else np.linalg.det(A @ A.T)
        assert_rel(float(symbolic["detA"](q)), expected, 1e-9, "det A")


def _trajectory(model, seed=3):
    """An analytic smooth trajectory q(t) = q0 + a sin(w t + phi) and its derivatives."""
    rng = np.random.default_rng(seed)
    q0 = random_states(model, 1, seed)[0][0]
    a = rng.uniform(0.1, 0.5, model.nv) * np.where(np.array(model.joint_kinds) == "prismatic", 0.05, 1)
    w, phi = rng.uniform(0.5, 3.0, model.nv), rng.uniform(0, 2 * np.pi, model.nv)

    def at(t):
        return (q0 + a * np.sin(w * t + phi), a * w * np.cos(w * t + phi), -a * w**2 * np.sin(w * t + phi))
    return at


def test_time_derivative_terms_match_finite_differences(model, symbolic):
    at, h, k = _trajectory(model), 1e-5, model.k
    for t in np.linspace(0.0, 2.0, 12):
        q, v, _ = at(t)
        (qp, _, _), (qm, _, _) = at(t + h), at(t - h)
        Je_dot = (_eval(symbolic["Je"], qp) - _eval(symbolic["Je"], qm)) / (2 * h)
        Hbm_dot = (_eval(symbolic["Hbm"], qp) - _eval(symbolic["Hbm"], qm)) / (2 * h)
        assert_rel(_eval(symbolic["Jedot_qdot"], q, v).ravel(), Je_dot @ v[k:], 1e-7, "Jdot_e qdot")
        assert_rel(_eval(symbolic["Hbmdot_qdot"], q, v).ravel(), Hbm_dot @ v[k:], 1e-7, "Hdot_bm qdot")


def test_momentum_derivative_equals_load_force(model, symbolic):
    # d/dt L_bm = F_bm = H_bm qddot + Hdot_bm qdot   (eqs. 3, 4)
    at, h, k = _trajectory(model, seed=5), 1e-5, model.k
    for t in np.linspace(0.0, 2.0, 12):
        q, v, a = at(t)
        dL = (_eval(symbolic["Lbm"], *at(t + h)[:2]) - _eval(symbolic["Lbm"], *at(t - h)[:2])) / (2 * h)
        load = _eval(symbolic["Hbm"], q) @ a[k:] + _eval(symbolic["Hbmdot_qdot"], q, v).ravel()
        assert_rel(dL.ravel(), load, 1e-7, "dL_bm/dt vs F_bm")


def test_momentum_is_the_centre_of_mass_momentum_for_a_translating_base(model, symbolic, numeric):
    # For a prismatic joint i at the root, (M v)_i = a_i . P_i with a_i its axis and P_i the linear
    # momentum of the bodies it moves (Pinocchio's subtree centre of mass), so
    # L_bm = (a_i . P_i)_i - H_b v_b: the manipulator's share of the momentum (eq. 4).
    if any(kind != "prismatic" for kind in model.joint_kinds[: model.k]):
        pytest.skip(f"{model.name} has a revolute base joint")
    pm, data, k = model.pin_model, numeric.data, model.k
    for q, v, _ in random_states(model):
        share = []
        for i, name in enumerate(model.flexible_joints):
            jid = pm.getJointId(name)
            J_sub = pin.jacobianSubtreeCenterOfMass(pm, data, q, jid)
            share.append(J_sub[:, i] @ (data.mass[jid] * J_sub @ v))
        expected = np.array(share) - numeric.mass(q)[:k, :k] @ v[:k]
        assert_rel(_eval(symbolic["Lbm"], q, v).ravel(), expected, 1e-11, "L_bm vs subtree momentum")


def test_scale_aware_measures(model, symbolic, numeric):
    k = model.k
    reference = ReferenceController(model)
    keep = model.mc_task_rows
    for q, _, _ in random_states(model, 32):
        A, J, H = numeric.A(q), numeric.Je(q), numeric.Hbm(q)
        detA, hadamard, authority, mc_authority, margin, mc_margin = (float(x) for x in symbolic["measures"](q))
        det = np.linalg.det(A) if A.shape[0] == A.shape[1] else np.linalg.det(A @ A.T)
        assert_rel(detA, det, 1e-9, "measures.detA")
        assert_rel(hadamard, det / np.prod(np.linalg.norm(A, axis=1)), 1e-9, "hadamard")
        P = np.eye(model.n) - np.linalg.pinv(J) @ J
        assert_rel(authority, np.linalg.det(H @ P @ H.T) ** (1 / (2 * k)), 1e-8, "authority")
        assert abs(hadamard) <= 1.0
        H_mom, J_keep = reference.momentum_map(q), J[keep]
        P_keep = np.eye(model.n) - np.linalg.pinv(J_keep) @ J_keep
        expected = np.linalg.det(H_mom @ P_keep @ H_mom.T) ** (1 / (2 * len(H_mom)))
        assert_rel(mc_authority, expected, 1e-8, "mc_authority")
        # the reaction margins from their definition, k / (|H|_F |(H P)^+|_F), by numpy's SVD
        assert_rel(margin, k / (np.linalg.norm(H) * np.linalg.norm(np.linalg.pinv(H @ P))), 1e-8, "margin")
        expected = len(H_mom) / (np.linalg.norm(H_mom) * np.linalg.norm(np.linalg.pinv(H_mom @ P_keep)))
        assert_rel(mc_margin, expected, 1e-8, "mc_margin")
        assert 0.0 < margin <= 1.0 and 0.0 < mc_margin <= 1.0


def _segment_with_sign_change(model, numeric, seed, points, single=False):
    """A segment between two random postures on which numpy's det A changes sign (once, with
    ``single``): ``(qa, qb, grid, dets, change indices)``, or ``None`` after 50 tries."""
    rng = np.random.default_rng(seed)
    for _ in range(50):
        (qa, _, _), (qb, _, _) = random_states(model, 2, int(rng.integers(1 << 30)))
        grid = np.linspace(0.0, 1.0, points)
        dets = np.array([np.linalg.det(numeric.A(qa + u * (qb - qa))) for u in grid])
        change = np.flatnonzero(np.sign(dets[:-1]) != np.sign(dets[1:]))
        if len(change) == 1 or (len(change) and not single):
            return qa, qb, grid, dets, change
    return None


def test_margin_vanishes_where_det_a_changes_sign(model, symbolic, numeric):
    # On a segment through a sign change of det A, the reaction margin is smallest at the
    # crossing: both measure the same rank loss of H_bm P_Je, one with units, one without.
    if model.m + model.k != model.n:
        pytest.skip("det(A A^T) is not signed")
    found = _segment_with_sign_change(model, numeric, seed=5, points=401, single=True)
    if found is None:
        pytest.skip("no segment with one sign change found")
    qa, qb, grid, _, change = found
    margins = np.array([float(symbolic["measures"](qa + u * (qb - qa))[4]) for u in grid])
    assert abs(int(np.argmin(margins)) - change[0]) <= 1
    assert margins.min() <= 0.05 * np.median(margins)


def test_det_a_sign_is_right_across_a_sign_change(model, symbolic, numeric):
    # Find a sign change of numpy's det A on a segment between two random postures, then check
    # the generated measure's sign on a fine grid across it.
    found = _segment_with_sign_change(model, numeric, seed=11, points=201) if model.m + model.k == model.n else None
    if found is None:
        pytest.skip("no sign change found (det(A A^T) is not signed)")
    qa, qb, grid, dets, change = found
    lo, hi = grid[change[0]], grid[change[0] + 1]
    scale = np.abs(dets).max()
    for u in np.linspace(lo - 0.01, hi + 0.01, 101):
        q = qa + u * (qb - qa)
        expected = np.linalg.det(numeric.A(q))
        got = float(symbolic["detA"](q))
        if abs(expected) > 1e-10 * scale:
            assert np.sign(got) == np.sign(expected), f"sign of det A wrong at u = {u}"
        assert abs(got - expected) <= 1e-9 * scale
