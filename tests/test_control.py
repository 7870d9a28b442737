"""Generated control laws against the numpy/Pinocchio reference, and their closed-loop identities."""

from __future__ import annotations

import numpy as np
import pytest

from codegen.contract import MODES, gain_slices, output_layout
from codegen.reference.controller import ReferenceController

from helpers import assert_rel, random_control_inputs


def _call(f, inputs):
    out = f.call([inputs[f.name_in(i)] for i in range(f.n_in())])
    return {f.name_out(i): np.array(o).ravel() for i, o in enumerate(out)}


@pytest.fixture(scope="session")
def reference(model):
    return ReferenceController(model)


def _nullspace_condition(reference, q):
    """Condition number of ``H_bm P_Je H_bm^T``, what VS inverts (k x k)."""
    k = reference.model.k
    M = reference._mass(q)
    J_w, _, R_b, _, _ = reference._kinematics(q, np.zeros(reference.model.nv))
    J = np.vstack([R_b.T @ J_w[:3, k:], R_b.T @ J_w[3:, k:]])[list(reference.model.task_rows)]
    H = M[:k, k:]
    P = np.eye(reference.model.n) - np.linalg.pinv(J) @ J
    return np.linalg.cond(H @ P @ H.T)


@pytest.mark.parametrize("mode", MODES)
def test_generated_law_matches_the_reference(model, compiled, reference, mode):
    # VS inverts H_bm P H_bm^T, whose condition number grows without bound at the dynamic
    # singularity and amplifies rounding in both implementations alike: VS is compared away
    # from it (condition below 1e5), the other modes everywhere; 100 states each.
    compared = 0
    for inputs in random_control_inputs(model, 200):
        if compared == 100:
            break
        if mode == "vs" and _nullspace_condition(reference, inputs["q_all"]) > 1e5:
            continue
        compared += 1
        got = _call(compiled[f"ctrl_{mode}"], inputs)
        want = reference.evaluate(mode, inputs["q_all"], inputs["v_all"], inputs["ref"],
                                  inputs["mom_hold"], inputs["gains"], inputs["vdot_b_meas"])
        for name, _ in output_layout(model):
            assert_rel(got[name], np.atleast_1d(want[name]), 1e-10, f"ctrl_{mode} {name}")
    assert compared == 100


@pytest.mark.parametrize("mode", MODES)
def test_perfect_model_gives_the_commanded_acceleration(model, symbolic, mode):
    # eq. 17 substituted in eq. 1: qddot = qddot_r, and the base acceleration is the one used.
    if model.control.base_acceleration != "model":
        pytest.skip("only the model-consistent base acceleration closes the loop exactly")
    k = model.k
    for inputs in random_control_inputs(model, 32):
        out = _call(symbolic[f"ctrl_{mode}"], inputs)
        vdot = np.array(symbolic["fd"](inputs["q_all"], inputs["v_all"], out["tau"])).ravel()
        assert_rel(vdot[k:], out["qddot_r"], 1e-9, "qddot vs qddot_r")
        assert_rel(vdot[:k], out["vdot_b"], 1e-9, "vdot_b")


def _tip_acceleration(model, symbolic, reference, q, v, vdot):
    """Task-row tip acceleration in the je_frame, from the plant's accelerations."""
    J_w, drift, R_b, _, _ = reference._kinematics(q, v)
    a = J_w @ vdot + drift
    return np.concatenate([R_b.T @ a[:3], R_b.T @ a[3:]])[list(model.task_rows)]


@pytest.mark.parametrize("mode", ["vs", "vs_off", "sr"])
def test_tip_acceleration_equals_the_resolved_acceleration(model, symbolic, reference, mode):
    # Outside the neighbourhood the tip obeys eq. 18: its acceleration is Vdot_r exactly.
    if model.control.base_acceleration != "model":
        pytest.skip("only the model-consistent base acceleration closes the loop exactly")
    for inputs in random_control_inputs(model, 32):
        q, v = inputs["q_all"], inputs["v_all"]
        out = _call(symbolic[f"ctrl_{mode}"], inputs)
        vdot = np.array(symbolic["fd"](q, v, out["tau"])).ravel()
        _, _, R_b, p, R = reference._kinematics(q, v)
        Vdot_r = reference._resolved_acceleration(inputs["ref"], inputs["gains"], p, R,
                                                  reference._kinematics(q, v)[0] @ v)
        Vdot_r = np.concatenate([R_b.T @ Vdot_r[:3], R_b.T @ Vdot_r[3:]])[list(model.task_rows)]
        assert_rel(_tip_acceleration(model, symbolic, reference, q, v, vdot), Vdot_r, 1e-9, "tip accel")


def test_vs_null_space_term_delivers_the_load_force_command(model, symbolic):
    # eqs. 19, 21 with the self-motion damping: H_bm P_Je qddot_r = F_r - Hdot_bm qdot with
    # F_r = K_vs v_b - K_L (L_bm - H_bm J_e^+ J_e qdot), so that (eq. 22)
    # H_bm qddot + Hdot_bm qdot = H_bm J_e^+ (...) + F_r.
    if model.control.zeta == "eq37":
        pytest.skip("eq. 37 adds H_bm J^+ Jdot qdot to the commanded load force")
    k, g = model.k, gain_slices(model)
    for inputs in random_control_inputs(model, 32):
        q, v = inputs["q_all"], inputs["v_all"]
        out = _call(symbolic["ctrl_vs"], inputs)
        J = np.array(symbolic["Je"](q))
        J_pinv = np.linalg.pinv(J)
        P = np.eye(model.n) - J_pinv @ J
        H = np.array(symbolic["Hbm"](q))
        L_bm = np.array(symbolic["Lbm"](q, v)).ravel()
        F_r = inputs["gains"][g["kvs"]] * v[:k] - inputs["gains"][g["kl"]] * (L_bm - H @ J_pinv @ J @ v[k:])
        expected = F_r - np.array(symbolic["Hbmdot_qdot"](q, v)).ravel()
        assert_rel(H @ P @ out["qddot_r"], expected, 1e-8, "H_bm P qddot_r")


def test_self_motion_damping_adds_minus_kl_times_the_self_motion(model, symbolic):
    # The term is -K_L P_Je qdot in qddot_r, for every k (also where A is not square): the
    # null-space part of qddot_r changes by exactly that, whatever Vdot_b the law resolves
    # (a change of Vdot_b moves qddot_r along J_e^+ only, and P_Je J_e^+ = 0). The tip rows
    # keep eq. 18 with the term on: test_tip_acceleration_equals_the_resolved_acceleration
    # draws K_L > 0.
    g = gain_slices(model)
    for inputs in random_control_inputs(model, 16, seed=7):
        q, v = inputs["q_all"], inputs["v_all"]
        J = np.array(symbolic["Je"](q))
        P = np.eye(model.n) - np.linalg.pinv(J) @ J
        off = dict(inputs, gains=inputs["gains"].copy())
        off["gains"][g["kl"]] = 0.0
        on, without = _call(symbolic["ctrl_vs"], inputs), _call(symbolic["ctrl_vs"], off)
        kl = inputs["gains"][g["kl"]][0]
        assert_rel(P @ (on["qddot_r"] - without["qddot_r"]), -kl * (P @ v[model.k:]), 1e-9,
                   "P_Je (qddot_r(K_L) - qddot_r(0))")


def test_mc_commands_the_momentum_rate(model, symbolic, reference):
    # MC (eq. 13): dL/dt = K_mc (L_hold - L) on the held momentum rows.
    for inputs in random_control_inputs(model, 32):
        q, v = inputs["q_all"], inputs["v_all"]
        out = _call(symbolic["ctrl_mc"], inputs)
        H_mom = reference.momentum_map(q)
        rate = H_mom @ out["qddot_r"] + reference.momentum_map_dot_qdot(q, v)
        expected = inputs["gains"][gain_slices(model)["kmc"]] * (inputs["mom_hold"] - out["momentum"])
        assert_rel(rate, expected, 1e-8, "momentum rate")


def test_sr_without_damping_is_the_printed_vs(model, symbolic):
    # The switching-free law with no damping of its reaction (sr_eps = 0), eq. 21's Hdot_bm qdot
    # kept (sr_h = 1) and no self-motion damping is the VS law of eqs. 19, 21: the same qddot_r,
    # where A is square (B = H_bm Q_2 invertible) and where the arm has more null-space directions
    # than flexible coordinates (both then take the minimum-norm B^+ w)
    if model.control.zeta == "eq37":
        pytest.skip("only eq. 21 has the same null-space term")
    g = gain_slices(model)
    for inputs in random_control_inputs(model, 16, seed=3):
        gains = inputs["gains"].copy()
        gains[g["sr_eps"]], gains[g["sr_h"]], gains[g["kl"]] = 0.0, 1.0, 0.0
        args = dict(inputs, gains=gains)
        sr, vs = _call(symbolic["ctrl_sr"], args), _call(symbolic["ctrl_vs"], args)
        assert_rel(sr["qddot_r"], vs["qddot_r"], 1e-9, "SR without damping vs VS")


def test_sr_reaction_is_the_damped_least_squares_solution(model, symbolic, reference):
    # Where A is square, H_bm P_Je qddot_r = B B^# w - K_L B (I - B^# B) u with the damped inverse
    # of the margin rule; checked here from its normal equations: (B^T B + lambda^2) z = B^T w
    # for the reaction part (K_L = 0), z = Q_2^T qddot_r - (the tip's share, J_e^+ rhs, which
    # P_Je removes)
    if model.m + model.k != model.n:
        pytest.skip("A is not square")
    g, k = gain_slices(model), model.k
    for inputs in random_control_inputs(model, 16, seed=4):
        q, v = inputs["q_all"], inputs["v_all"]
        gains = inputs["gains"].copy()
        gains[g["kl"]] = 0.0
        out = _call(symbolic["ctrl_sr"], dict(inputs, gains=gains))
        J = np.array(symbolic["Je"](q))
        P = np.eye(model.n) - np.linalg.pinv(J) @ J
        H = np.array(symbolic["Hbm"](q))
        B = H @ P
        margin = float(symbolic["measures"](q)[4])
        eps, lam = gains[g["sr_eps"]][0], gains[g["sr_lambda"]][0]
        x = margin / eps
        lam2 = (lam * np.linalg.norm(H)) ** 2 * ((1 - x * x) ** 2 if x < 1 else 0.0)
        w = gains[g["kvs"]] * v[:k] - gains[g["sr_h"]] * np.array(symbolic["Hbmdot_qdot"](q, v)).ravel()
        z = P @ out["qddot_r"]
        assert_rel((B.T @ B + lam2 * P) @ z, B.T @ w, 1e-8, "normal equations of the damped reaction")
