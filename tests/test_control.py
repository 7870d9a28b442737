"""Generated control laws against the numpy/Pinocchio reference, and their closed-loop identities.

Run on every model of the suite and on the copies of planar3 with each other generation-time
choice (``[control]``: ``zeta = "eq37"``, ``base_acceleration = "neglect"`` and ``"delayed"``,
``nullspace = "beta_n"``; and a non-zero gravity, which eq. 17's ``c_m`` must cancel).
"""

from __future__ import annotations

import numpy as np
import pytest

from codegen.contract import MODES, gain_slices, output_layout
from codegen.reference.controller import ReferenceController

from helpers import ALL_MODELS, OPTION_MODELS, assert_rel, model_named, nullspace_condition, random_control_inputs


@pytest.fixture(scope="session", params=ALL_MODELS + OPTION_MODELS)
def model(request):
    return model_named(request.param, request)


def _call(f, inputs):
    out = f.call([inputs[f.name_in(i)] for i in range(f.n_in())])
    return {f.name_out(i): np.array(o).ravel() for i, o in enumerate(out)}


@pytest.fixture
def reference(model, per_model):
    return per_model("reference", model, lambda: ReferenceController(model))


@pytest.mark.parametrize("mode", MODES)
def test_generated_law_matches_the_reference(model, compiled, reference, mode):
    # VS inverts H_bm P H_bm^T, whose condition number grows without bound at the dynamic
    # singularity and amplifies rounding in both implementations alike: VS is compared away
    # from it (condition below 1e5), the other modes everywhere; 100 states each.
    compared = 0
    for inputs in random_control_inputs(model, 200):
        if compared == 100:
            break
        if mode == "vs" and nullspace_condition(reference, inputs["q_all"]) > 1e5:
            continue
        compared += 1
        got = _call(compiled[f"ctrl_{mode}"], inputs)
        want = reference.evaluate(mode, inputs["q_all"], inputs["v_all"], inputs["ref"],
                                  inputs["mom_hold"], inputs["gains"], inputs["vdot_b_meas"])
        for name, _ in output_layout(model):
            assert_rel(got[name], np.atleast_1d(want[name]), 1e-10, f"ctrl_{mode} {name}")
    assert compared == 100


@pytest.mark.parametrize("mode", MODES)
def test_perfect_model_gives_the_commanded_acceleration(model, symbolic, reference, mode):
    # eq. 17 substituted in eq. 1: H_m (qddot - qddot_r) = H_bm^T (Vdot_b,law - Vdot_b), whatever
    # base acceleration the law used; with the model-consistent one (the base row of eq. 1) both
    # vanish: qddot = qddot_r and the base acceleration is the one used. Gravity is in c_m and c_b.
    k = model.k
    for inputs in random_control_inputs(model, 32):
        q = inputs["q_all"]
        out = _call(symbolic[f"ctrl_{mode}"], inputs)
        vdot = np.array(symbolic["fd"](q, inputs["v_all"], out["tau"])).ravel()
        H_m, H_bm = reference._mass(q)[k:, k:], reference._mass(q)[:k, k:]
        residual = H_m @ (vdot[k:] - out["qddot_r"]) + H_bm.T @ (vdot[:k] - out["vdot_b"])
        scale = np.linalg.norm(H_m @ vdot[k:]) + np.linalg.norm(H_bm.T @ vdot[:k]) + np.linalg.norm(out["tau"])
        assert np.linalg.norm(residual) <= 1e-9 * scale, f"eq. 17 in eq. 1: residual {residual}"
        if model.control.base_acceleration == "model":
            assert_rel(vdot[k:], out["qddot_r"], 1e-9, "qddot vs qddot_r")
            assert_rel(vdot[:k], out["vdot_b"], 1e-9, "vdot_b")
        elif model.control.base_acceleration == "delayed":
            assert_rel(out["vdot_b"], inputs["vdot_b_meas"], 0.0, "vdot_b is the measured one")
        else:
            assert_rel(out["vdot_b"], np.zeros(k), 0.0, "vdot_b neglected")


def _in_base_frame(model, R_b, twist):
    """The task rows of a world-frame twist (or its rate) in the je_frame's axes."""
    return np.concatenate([R_b.T @ twist[:3], R_b.T @ twist[3:]])[list(model.task_rows)]


@pytest.mark.parametrize("mode", ["vs", "vs_off", "sr"])
def test_tip_acceleration_equals_the_resolved_acceleration(model, symbolic, reference, mode):
    # Outside the neighbourhood the tip obeys eq. 18: its acceleration is Vdot_r, up to what the
    # law's base acceleration leaves out (J_e (qddot - qddot_r) + J_eb (Vdot_b - Vdot_b,law), and
    # with "neglect" the drift of the base's rate too): exactly Vdot_r with the model-consistent one.
    k = model.k
    for inputs in random_control_inputs(model, 32):
        q, v = inputs["q_all"], inputs["v_all"]
        out = _call(symbolic[f"ctrl_{mode}"], inputs)
        vdot = np.array(symbolic["fd"](q, v, out["tau"])).ravel()
        J_w, drift, R_b, p, R = reference._kinematics(q, v)
        Vdot_r = _in_base_frame(model, R_b, reference._resolved_acceleration(inputs["ref"], inputs["gains"],
                                                                             p, R, J_w @ v))
        left_out = _in_base_frame(model, R_b, J_w[:, k:] @ (vdot[k:] - out["qddot_r"]) +
                                  J_w[:, :k] @ (vdot[:k] - out["vdot_b"]))
        if model.control.base_acceleration == "neglect":
            left_out = left_out + _in_base_frame(model, R_b, drift - reference._drift_still_base(q, v))
        if model.control.base_acceleration == "model":
            assert_rel(left_out, np.zeros_like(left_out), 1e-9 * np.linalg.norm(Vdot_r), "nothing left out")
        tip = _in_base_frame(model, R_b, J_w @ vdot + drift)
        assert_rel(tip, Vdot_r + left_out, 1e-9, "tip accel")


def test_vs_null_space_term_delivers_the_load_force_command(model, symbolic):
    # eqs. 19, 21 with the self-motion damping: H_bm P_Je qddot_r = F_r - Hdot_bm qdot with
    # F_r = K_vs v_b - K_L (L_bm - H_bm J_e^+ J_e qdot), so that (eq. 22)
    # H_bm qddot + Hdot_bm qdot = H_bm J_e^+ (...) + F_r; eq. 37 adds H_bm J_e^+ Jdot_e qdot to
    # F_r. The same with the planar form beta n, beta = 1 / det A (eq. 26: H_bm n = det A).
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
        if model.control.zeta == "eq37":
            F_r = F_r + H @ J_pinv @ np.array(symbolic["Jedot_qdot"](q, v)).ravel()
        expected = F_r - np.array(symbolic["Hbmdot_qdot"](q, v)).ravel()
        assert_rel(H @ P @ out["qddot_r"], expected, 1e-8, "H_bm P qddot_r")


@pytest.mark.parametrize("mode", ["vs", "sr"])
def test_self_motion_damping_adds_minus_kl_times_the_self_motion(model, symbolic, mode):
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
        on, without = _call(symbolic[f"ctrl_{mode}"], inputs), _call(symbolic[f"ctrl_{mode}"], off)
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
    # The switching-free law with no damping of its reaction (sr_eps = 0) and eq. 21's
    # Hdot_bm qdot kept (sr_h = 1) is the VS law of eqs. 19, 21 with its self-motion damping
    # (the K_L drawn, on in both): the same qddot_r where A is square (B = H_bm Q_2 invertible)
    # and where the arm has more null-space directions than flexible coordinates (both then take
    # the minimum-norm B^+ w)
    if model.control.zeta == "eq37":
        pytest.skip("only eq. 21 has the same null-space term")
    g = gain_slices(model)
    for inputs in random_control_inputs(model, 16, seed=3):
        gains = inputs["gains"].copy()
        gains[g["sr_eps"]], gains[g["sr_h"]] = 0.0, 1.0
        assert gains[g["kl"]][0] > 0
        args = dict(inputs, gains=gains)
        sr, vs = _call(symbolic["ctrl_sr"], args), _call(symbolic["ctrl_vs"], args)
        assert_rel(sr["qddot_r"], vs["qddot_r"], 1e-9, "SR without damping vs VS")


def test_sr_reaction_is_the_damped_least_squares_solution(model, symbolic, reference):
    # Where A is square, the null-space part of qddot_r is B^# w - K_L P_Je qdot with the damped
    # inverse of the margin rule; the reaction part (K_L = 0) is checked here from its normal
    # equations, (B^T B + lambda^2) z = B^T w with z = P_Je qddot_r (P_Je removes the tip's
    # share J_e^+ rhs); the K_L term has its own test above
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
