"""The linearised stability analysis (codegen/analysis/) and the switching LMIs (codegen/analysis/lmi.py).

The linearisation is checked against the paper's closed loops (eqs. 18, 23, 24) at rest and
against central differences of an independent nonlinear model (numpy/Pinocchio controller of
codegen/reference/controller.py with Pinocchio's ABA); python-control against numpy/scipy; the LMI against
systems whose answer is known.
"""

from __future__ import annotations

import argparse
import json

import control
import numpy as np
import pinocchio as pin
import pytest
import scipy.linalg as sla
import scipy.signal
import scipy.optimize
from scipy.optimize import linear_sum_assignment

from codegen.analysis import lmi
from codegen.analysis import ClosedLoop, add_parser, analyze, closed_loop, modal_analysis, write_index
from codegen.contract import gain_slices, pack_gains
from codegen.model import load_model
from codegen.reference.controller import ReferenceController
from codegen.reference.loop import ReferenceLoop
from codegen.scenario import load_scenario

GAIN_SCENARIO = {"planar3": "planar3/slow_vs", "jemrms_sfa": "jemrms_sfa/sim_b"}


@pytest.fixture(scope="module", params=["planar3", "jemrms_sfa"])
def loop(request):
    return closed_loop(load_model(request.param))


@pytest.fixture(scope="module")
def planar():
    return closed_loop(load_model("planar3"))


def _held_reference(loop, q):
    p, R = (np.array(x) for x in loop.terms["tip"](q))
    return np.concatenate([p.ravel(), R.ravel(order="F"), np.zeros(12)])


def _match(a, b):
    """Largest distance between two sets of eigenvalues, paired optimally."""
    D = np.abs(np.asarray(a)[:, None] - np.asarray(b)[None, :])
    r, c = linear_sum_assignment(D)
    return D[r, c].max()


def _numeric_mass(model, q):
    d = model.pin_model.createData()
    M = pin.crba(model.pin_model, d, q)
    return np.triu(M) + np.triu(M, 1).T


# -- eq. 23 (and eqs. 18, 24) at rest ------------------------------------------------------------
def _effective_mass(model, q):
    """``H_b - H_bm J_e^+ J_eb`` (test_runtime's eq. 23 check), numeric Pinocchio."""
    pm = model.pin_model
    d = pm.createData()
    pin.framesForwardKinematics(pm, d, q)
    J = pin.computeFrameJacobian(pm, d, q, pm.getFrameId(model.ee_frame), pin.LOCAL_WORLD_ALIGNED)
    J = J[list(model.task_rows)]
    M = _numeric_mass(model, q)
    k = model.k
    return M[:k, :k] - M[:k, k:] @ np.linalg.pinv(J[:, k:]) @ J[:, :k]


@pytest.mark.parametrize("mode", ["vs", "vs_off", "mc"])
def test_base_poles_at_rest_are_the_paper_closed_loop(planar, mode):
    # planar3 at rest at its initial posture, tip reference held. eq. 23: the base obeys
    # m_eff s^2 + (d_b + k_vs) s + k_b (VS; k_vs = 0 with VS off, beta = 0); eq. 18: each tip
    # row s^2 + k_d s + k_p; the self-motion of the redundancy (n - m = 1) is a double zero.
    # MC (eq. 24 with L_bm held): the tip's y row, the momentum decaying at -k_mc, the base with its
    # whole inertia H_b (the arm's relative momentum is held), and three zeros (tip x is free).
    model = planar.model
    gains = load_scenario("planar3/slow_vs").law_gains()
    g = gain_slices(model)
    kp, kd, kvs, kmc = gains[g["kp"]][0], gains[g["kd"]][0], gains[g["kvs"]][0], gains[g["kmc"]][0]
    q0, v0 = model.q_rest.copy(), np.zeros(model.nv)
    sys, info = planar.linearize(mode, q0, v0, _held_reference(planar, q0), np.zeros(1), gains, details=True)
    d_b, k_b = model.base_damping[0], model.base_stiffness[0]
    tip = np.roots([1.0, kd, kp])
    if mode == "mc":
        base = np.roots([_numeric_mass(model, q0)[0, 0], d_b, k_b])
        others = np.concatenate([tip, [-kmc], np.zeros(3)])
    else:
        base = np.roots([_effective_mass(model, q0)[0, 0], d_b + (kvs if mode == "vs" else 0.0), k_b])
        others = np.concatenate([tip, tip, np.zeros(2)])
    modal = modal_analysis(sys, info["coordinates"], model.k)
    found = modal["poles"][modal["base"]]
    assert _match(found, base) <= 1e-9 * np.abs(base).max(), f"base poles {found}, eq. 23/24 gives {base}"
    assert [modal["group"][i] for i in modal["base"]] == ["base", "base"]
    assert modal["base_poles"][0]["zeta"] == pytest.approx(-base[0].real / abs(base[0]), rel=1e-9)
    everything = np.concatenate([base, others])
    assert _match(modal["poles"], everything) <= 1e-4, np.sort_complex(modal["poles"])
    assert abs(modal["abscissa"]) <= modal["marginal_tol"], "the zeros of the self-motion must read as marginal"


@pytest.mark.parametrize("kl", [0.5, 2.0, 7.0])
def test_self_motion_damping_at_rest_gives_its_closed_form(planar, kl):
    # At rest with the tip held, the damping -K_L P_Je qdot makes the load force of VS
    # K_vs v_b - K_L L_s, L_s = H_bm P_Je qdot the self-motion's coupling momentum, which then
    # obeys dL_s/dt = K_vs v_b - K_L L_s (to first order at rest). With eq. 23 for the base:
    #   m_eff xddot + (d_b + K_vs) xdot + k_b x = K_L L_s,
    # the base and the self-motion share the cubic m_eff s^3 + (m_eff K_L + d_b + K_vs) s^2
    # + (d_b K_L + k_b) s + k_b K_L; the tip rows keep eq. 18 and the self-motion's position a zero.
    model = planar.model
    gains = load_scenario("planar3/slow_vs").law_gains()
    g = gain_slices(model)
    gains[g["kl"]] = kl
    kp, kd, kvs = gains[g["kp"]][0], gains[g["kd"]][0], gains[g["kvs"]][0]
    q0 = model.q_rest.copy()
    sys, coords = _linearized(planar, "vs", (q0, np.zeros(model.nv), _held_reference(planar, q0), np.zeros(1)),
                              gains)
    m_eff, d_b, k_b = _effective_mass(model, q0)[0, 0], model.base_damping[0], model.base_stiffness[0]
    cubic = np.roots([m_eff, m_eff * kl + d_b + kvs, d_b * kl + k_b, k_b * kl])
    tip = np.roots([1.0, kd, kp])
    expected = np.concatenate([cubic, tip, tip, [0.0]])
    poles = modal_analysis(sys, coords, model.k)["poles"]
    assert _match(poles, expected) <= 1e-7 * np.abs(expected).max()


def _linearized(loop, mode, args, gains):
    sys, info = loop.linearize(mode, *args, gains, details=True)
    return sys, info["coordinates"]


def test_vs_gain_adds_exactly_to_the_base_damping(planar):
    # eq. 23 for several gains: the base pole pair's sum is -(d_b + k_vs) / m_eff
    model = planar.model
    gains = load_scenario("planar3/slow_vs").law_gains()
    q0 = model.q_rest.copy()
    m_eff = _effective_mass(model, q0)[0, 0]
    for kvs in (0.0, 3.0, 10.0, 40.0):
        g = gains.copy()
        g[gain_slices(model)["kvs"]] = kvs
        sys, info = planar.linearize("vs", q0, np.zeros(model.nv), _held_reference(planar, q0), np.zeros(1), g,
                                     details=True)
        modal = modal_analysis(sys, info["coordinates"], model.k)
        total = modal["poles"][modal["base"]].sum().real
        assert total == pytest.approx(-(model.base_damping[0] + kvs) / m_eff, rel=1e-9)


# -- against finite differences of an independent nonlinear model ------------------------------
def _independent_xdot(model, ctrl, data, mode, x, ref, mom, gains, u, w):
    """The nonlinear closed loop from codegen/reference/controller.py's numpy controller and Pinocchio's ABA."""
    k, nv = model.k, model.nv
    q, v = x[:nv], x[nv:]
    r = ref.copy()
    for i, row in enumerate(model.task_rows):
        r[18 + row] += u[i]
    tau = ctrl.evaluate(mode, q, v, r, mom, gains, np.zeros(k))["tau"]
    force = np.concatenate([-model.base_stiffness * (q[:k] - model.q_rest[:k]) - model.base_damping * v[:k] + w,
                            tau - model.arm_damping * v[k:]])
    return np.concatenate([v, pin.aba(model.pin_model, data, q, v, force)])


def _moving_point(loop, seed):
    model = loop.model
    rng = np.random.default_rng(seed)
    q = model.q_rest.copy()
    q[:model.k] += rng.uniform(-0.01, 0.01, model.k)
    q[model.k:] += rng.normal(0.0, 0.2, model.n)
    v = rng.normal(0.0, 0.2, model.nv)
    ref = _held_reference(loop, q)
    ref[:3] += rng.normal(0.0, 0.002, 3)
    ref[12:] = rng.normal(0.0, 0.1, 12)
    mom = rng.normal(0.0, 0.05, loop.k_mom)
    return q, v, ref, mom


@pytest.mark.parametrize("mode", ["vs", "vs_off", "mc"])
def test_linearisation_agrees_with_finite_differences_of_the_nonlinear_model(loop, mode):
    model = loop.model
    ctrl = ReferenceController(model)
    data = model.pin_model.createData()
    gains = load_scenario(GAIN_SCENARIO[model.name]).law_gains()
    q, v, ref, mom = _moving_point(loop, seed=7)
    sys = loop.linearize(mode, q, v, ref, mom, gains)
    x0 = np.concatenate([q, v])
    u0, w0 = np.zeros(model.m), np.zeros(model.k)

    def f(x, u, w):
        return _independent_xdot(model, ctrl, data, mode, x, ref, mom, gains, u, w)

    def central(fun, z0):
        # Richardson-extrapolated central differences (fourth order): the plain second-order one
        # is off by about 2e-7 relative on jemrms_sfa's input matrix
        cols = []
        for j in range(len(z0)):
            h = 1e-4 * max(1.0, abs(z0[j]))
            e = np.zeros(len(z0))
            e[j] = 1.0

            def diff(step):
                return (fun(z0 + step * e) - fun(z0 - step * e)) / (2 * step)
            cols.append((4 * diff(h / 2) - diff(h)) / 3)
        return np.column_stack(cols)

    A_fd = central(lambda x: f(x, u0, w0), x0)
    B_fd = np.hstack([central(lambda u: f(x0, u, w0), u0), central(lambda w: f(x0, u0, w), w0)])
    assert np.linalg.norm(sys.A - A_fd) <= 1e-7 * np.linalg.norm(A_fd)
    assert np.linalg.norm(sys.B - B_fd) <= 1e-7 * np.linalg.norm(B_fd)
    poles, poles_fd = np.linalg.eigvals(sys.A), np.linalg.eigvals(A_fd)
    assert _match(poles, poles_fd) <= 1e-5 * max(1.0, np.abs(poles).max())
    # the drift of the frozen point is the nonlinear model's own
    assert np.allclose(loop.xdot(mode, q, v, ref, mom, gains), f(x0, u0, w0), rtol=1e-9, atol=1e-9)


def test_outputs_are_the_base_deflection_and_the_tip_error(planar):
    model = planar.model
    gains = load_scenario("planar3/slow_vs").law_gains()
    q, v, ref, mom = _moving_point(planar, seed=3)
    sys = planar.linearize("vs", q, v, ref, mom, gains)
    joints = ("base_x", "joint1", "joint2", "joint3")
    assert sys.state_labels == [f"q_{j}" for j in joints] + [f"v_{j}" for j in joints]
    assert sys.input_labels == ["vdot_d_x", "vdot_d_y", "f_base_x"]
    assert sys.output_labels == ["defl_base_x", "e_x", "e_y"]
    pm = model.pin_model
    data = pm.createData()
    tip = pm.getFrameId(model.ee_frame)

    def tip_xy(qq):
        pin.framesForwardKinematics(pm, data, qq)
        return data.oMf[tip].translation[:2].copy()

    h = 1e-7
    for j in range(model.nv):
        dq = np.zeros(model.nv)
        dq[j] = h
        de = -(tip_xy(q + dq) - tip_xy(q - dq)) / (2 * h)  # e = p_d - p
        assert np.allclose(sys.C[1:, j], de, atol=1e-7)
    assert np.allclose(sys.C[1:, model.nv:], 0.0)
    assert np.allclose(sys.C[0], np.eye(1, 2 * model.nv)[0])
    assert np.all(sys.D == 0)


# -- python-control against numpy / scipy --------------------------------------------------------
def test_python_control_poles_frequency_and_time_responses_agree_with_numpy_and_scipy(planar):
    gains = load_scenario("planar3/slow_vs").law_gains()
    q, v, ref, mom = _moving_point(planar, seed=11)
    sys = planar.linearize("vs", q, v, ref, mom, gains)
    A, B, C, D = (np.asarray(m) for m in (sys.A, sys.B, sys.C, sys.D))
    assert _match(sys.poles(), np.linalg.eigvals(A)) <= 1e-9 * np.abs(np.linalg.eigvals(A)).max()
    omega = np.logspace(-1, 3, 60)
    G = control.frequency_response(sys, omega, squeeze=False).complex
    direct = np.stack([C @ np.linalg.solve(1j * w * np.eye(A.shape[0]) - A, B) + D for w in omega], axis=-1)
    assert np.allclose(G, direct, rtol=1e-9, atol=1e-14)
    # scipy's freqresp goes through transfer-function coefficients of degree 8, whose rounding
    # (about 3e-8 here) says nothing about python-control; compare in the time domain instead,
    # where both integrate the state space exactly with a matrix exponential
    i, j = sys.output_labels.index("defl_base_x"), sys.input_labels.index("f_base_x")
    t = np.linspace(0.0, 5.0, 501)
    u = np.sin(3.0 * t)
    B_j, C_i, D_ij = B[:, [j]], C[[i]], D[[i]][:, [j]]
    _, y_scipy, _ = scipy.signal.lsim(scipy.signal.StateSpace(A, B_j, C_i, D_ij), u, t)
    y_control = control.forced_response(control.ss(A, B_j, C_i, D_ij), t, u).outputs
    assert np.max(np.abs(y_control - y_scipy)) <= 1e-10 * np.max(np.abs(y_scipy))


# -- the LMI --------------------------------------------------------------------------------------
def test_clarabel_psd_triangle_convention():
    # min t subject to t I - M >= 0 is lambda_max(M): only right with the scaled upper triangle
    rng = np.random.default_rng(0)
    S = rng.normal(size=(5, 5))
    S = S + S.T
    W, U = lmi._svec_matrix(5)
    assert np.allclose(W @ S.reshape(-1, order="F"), lmi.svec(S))
    assert np.allclose(lmi.smat(lmi.svec(S), 5), S)
    assert lmi.svec(S) @ lmi.svec(S) == pytest.approx(np.trace(S @ S))
    for n in (2, 4, 7):
        M = rng.normal(size=(n, n))
        M = M + M.T
        sdp = lmi._SDP()
        t = sdp.scalar()
        sdp.psd(-M, [(t, np.eye(n))])
        objective = np.zeros(sdp.n_vars)
        objective[0] = 1.0
        sol = sdp.solve(objective)
        assert sdp.value(sol, t) == pytest.approx(np.linalg.eigvalsh(M)[-1], rel=1e-6)


def _pair_with_common_function(seed, n=4):
    rng = np.random.default_rng(seed)
    T = rng.normal(size=(n, n)) + 2 * np.eye(n)
    out = []
    for _ in range(2):
        S = rng.normal(size=(n, n))
        S = S @ S.T + 0.3 * np.eye(n)
        K = rng.normal(size=(n, n))
        out.append(np.linalg.solve(T, (-S + (K - K.T)) @ T))  # V = |T x|^2 decreases in both
    return out, T.T @ T


def test_lmi_finds_a_valid_certificate_for_a_pair_with_a_common_lyapunov_function():
    As, _ = _pair_with_common_function(seed=4)
    result = lmi.common_lyapunov(As)
    assert result.status == "Solved" and result.feasible
    P = result.P
    assert np.allclose(P, P.T)
    assert np.linalg.eigvalsh(P)[0] > 0
    for A in As:
        assert np.linalg.eigvalsh(A.T @ P + P @ A)[-1] < 0
    assert all(m > 0 for m in result.margins) and all(r > 0 for r in result.decay_rates)
    rate = lmi.common_decay_rate(As)
    assert rate["alpha"] > 0
    assert rate["alpha"] <= -max(lmi.spectral_abscissa(A) for A in As) + 1e-9


CLASSIC = [np.array([[-0.1, 1.0], [-10.0, -0.1]]), np.array([[-0.1, 10.0], [-1.0, -0.1]])]


def _worst_switching(As, x0, t_end, dt=1e-3):
    """Switch to the mode that makes |x| grow fastest (A_i + A_i^T): state-dependent switching."""
    x = np.array(x0, float)
    steps = [sla.expm(A * dt) for A in As]
    for _ in range(int(t_end / dt)):
        i = int(np.argmax([x @ (A + A.T) @ x for A in As]))
        x = steps[i] @ x
    return np.linalg.norm(x)


def test_lmi_is_infeasible_for_a_pair_that_fast_switching_destabilises():
    # each mode alone is stable (-0.1 +- j sqrt(10)); switching on the state makes it diverge, so
    # no common quadratic Lyapunov function can exist
    for A in CLASSIC:
        assert lmi.spectral_abscissa(A) == pytest.approx(-0.1)
    assert _worst_switching(CLASSIC, [1.0, 0.0], 10.0) > 1e3
    result = lmi.common_lyapunov(CLASSIC)
    assert not result.feasible and result.status in ("PrimalInfeasible", "AlmostPrimalInfeasible")
    rate = lmi.common_decay_rate(CLASSIC)
    assert rate["alpha"] < 0  # a common quadratic function can only bound a growth
    assert rate["alpha"] == pytest.approx(-4.4, abs=0.01)  # P = I, the symmetric parts' largest eigenvalue


def test_dwell_time_bound_holds_for_the_classic_pair():
    out = lmi.dwell_time(CLASSIC)
    tau, lam0, mu = out["tau_d"], out["lambda0"], out["mu"]
    assert 0 < tau < 100 and tau == pytest.approx(np.log(mu) / lam0)
    P = out["P"]
    for i, A in enumerate(CLASSIC):
        # dV_i/dt <= -lambda0 V_i
        assert sla.eigh(A.T @ P[i] + P[i] @ A, P[i], eigvals_only=True)[-1] <= -lam0 + 1e-9
        for j in range(2):
            if i != j:  # V_i <= mu V_j
                assert sla.eigh(P[i], P[j], eigvals_only=True)[-1] <= mu * (1 + 1e-9)
    # any switching with intervals >= tau_d contracts V: one interval in mode i then the switch to j
    for i, j in ((0, 1), (1, 0)):
        for length in (tau, 1.5 * tau, 3.0 * tau):
            Phi = sla.expm(CLASSIC[i] * length)
            gain = sla.eigh(Phi.T @ P[j] @ Phi, P[i], eigvals_only=True)[-1]  # V_j(after) / V_i(before)
            assert gain < 1.0 + 1e-9


def test_dwell_time_is_not_offered_for_an_unstable_mode():
    out = lmi.dwell_time([CLASSIC[0], np.array([[0.1, 1.0], [-1.0, 0.1]])])
    assert out["tau_d"] is None


def test_certificate_check_on_known_candidates():
    # -(A^T P + P A) for A = -diag(1, 3), P = diag(2, 1) is diag(4, 6): margin 4, and dV/dt <= -2 V
    # (the generalised eigenvalues 4/2 and 6/1); for an unstable mode the margin is negative; a
    # candidate that is not positive definite has no decay rate
    A = -np.diag([1.0, 3.0])
    lam_min, margins, rates = lmi.check_certificate([A], np.diag([2.0, 1.0]))
    assert (lam_min, margins[0], rates[0]) == pytest.approx((1.0, 4.0, 2.0), rel=1e-12)
    _, margins, rates = lmi.check_certificate([np.diag([0.5, -1.0])], np.eye(2))
    assert margins[0] == pytest.approx(-1.0, rel=1e-12) and rates[0] == pytest.approx(-1.0, rel=1e-12)
    lam_min, _, rates = lmi.check_certificate([A], np.diag([1.0, -1.0]))
    assert lam_min == -1.0 and np.isnan(rates[0])


class _Solved:
    """What Clarabel returns, reduced to what common_lyapunov reads: a status, no solution."""
    status = "SolverStatus.Solved"
    x = ()


@pytest.mark.parametrize("candidate", [np.eye(2), np.diag([1.0, -1.0]), np.diag([1.0, 1e-9])])
def test_feasibility_is_the_checked_certificate_not_the_solver_status(monkeypatch, candidate):
    # the classic pair has no common function (P = I fails: A_i + A_i^T has the eigenvalue 8.8);
    # a solver that says Solved with any candidate must still give infeasible
    assert np.linalg.eigvalsh(CLASSIC[0] + CLASSIC[0].T)[-1] == pytest.approx(8.8)
    monkeypatch.setattr(lmi._SDP, "solve", lambda self, objective, settings=None: _Solved())
    monkeypatch.setattr(lmi._SDP, "value", lambda self, solution, var: candidate if self.sizes[var] else 1.0)
    result = lmi.common_lyapunov(CLASSIC)
    assert result.status == "Solved" and not result.feasible
    assert min(result.margins) < 0 or np.linalg.eigvalsh(result.P)[0] <= 0


def test_best_common_rate_of_a_pair_sharing_a_lyapunov_function():
    # A_i = T^-1 (-a_i I + K_i) T (K_i skew) share V = |T x|^2 with dV/dt = -2 a_i V: the best
    # common rate is min a_i, which is also each mode's bound (abscissa -a_i)
    rng = np.random.default_rng(3)
    T = rng.normal(size=(4, 4)) + 3 * np.eye(4)
    As = []
    for a in (0.7, 1.9):
        K = rng.normal(size=(4, 4))
        As.append(np.linalg.solve(T, (-a * np.eye(4) + K - K.T) @ T))
    rate = lmi.common_decay_rate(As)
    assert rate["upper"] == pytest.approx(0.7, rel=1e-9)
    # bisected from the P = I rate (balanced coordinates) to 1e-3 of the bracket
    D = lmi.balance(As)
    lower = -max(np.linalg.eigvalsh(0.5 * (M + M.T))[-1] for M in (np.linalg.solve(D, A @ D) for A in As))
    assert 0.7 - 1e-3 * (0.7 - lower) <= rate["alpha"] <= 0.7 + 1e-9
    assert lmi.common_lyapunov(As).feasible


def test_dwell_time_of_a_diagonal_pair_against_its_closed_form():
    # A_1 = diag(-1, -4), A_2 = diag(-4, -1): P_i(l) = diag(1 / (2 a_ij - l)) solve the shifted
    # Lyapunov equations, mu(l) = (8 - l) / (2 - l), and the bound is min over 0 < l < 2 of
    # ln(mu(l)) / l; the reported one is on a grid of l, so it is at least the minimum and close
    As = [np.diag([-1.0, -4.0]), np.diag([-4.0, -1.0])]
    out = lmi.dwell_time(As)
    lam = out["lambda0"]
    assert out["mu"] == pytest.approx((8 - lam) / (2 - lam), rel=1e-12)
    assert out["tau_d"] == pytest.approx(np.log(out["mu"]) / lam, rel=1e-12)
    np.testing.assert_allclose(out["P"][0], np.diag([1 / (2 - lam), 1 / (8 - lam)]), rtol=1e-12)
    best = scipy.optimize.minimize_scalar(lambda x: np.log((8 - x) / (2 - x)) / x, bounds=(1e-9, 2 - 1e-9),
                                          method="bounded", options={"xatol": 1e-12})
    assert best.fun <= out["tau_d"] <= best.fun * (1 + 1e-3)


# -- the analysis along a run ---------------------------------------------------------------------
class _RecordingLoop(ReferenceLoop):
    def _reference(self, t):
        ref = super()._reference(t)
        self.refs.append(ref)
        return ref


def test_logged_reference_matches_the_python_closed_loop(scenario_out):
    # planar3/fast_mc re-parameterises inside MC and re-plans after t_out: the reference the C
    # runtime logs (and the analysis freezes) is the one the Python loop builds independently
    from codegen.logs import load_run

    scenario = load_scenario("planar3/fast_mc")
    run = load_run(scenario.ref, scenario_out)
    loop = _RecordingLoop(scenario)
    loop.refs = []
    until = min(1.5, run.t[-2])
    loop.run(until)
    expected = np.array(loop.refs)
    assert np.abs(run.reference[: len(expected)] - expected).max() < 1e-6
    assert np.abs(run.stack("tip_ref") - run.reference[:, :3]).max() == 0.0


@pytest.mark.slow  # 10 to 25 s
@pytest.mark.parametrize("ref", ["planar3/fast_mc", "jemrms_sfa/sim_b"])
def test_analyze_writes_the_json_and_the_figures(scenario_out, tmp_path, ref):
    model = ref.split("/")[0]
    figures = model == "planar3"
    result = analyze(ref, tmp_path, log_dir=scenario_out, points=12, figures=figures, rates="auto",
                     bode_times=None)
    path = tmp_path / "analysis" / model / f"{ref.split('/')[1]}.json"
    assert path.is_file()
    data = json.loads(path.read_text())
    nv = load_model(model).nv
    assert data["ref"] == ref and len(data["points"]) >= 12
    assert data["linearisation"]["states"][0].startswith("q_") and len(data["linearisation"]["states"]) == 2 * nv
    for point in data["points"]:
        for mode in ("vs", "vs_off", "mc"):
            rec = point["modes"][mode]
            assert len(rec["poles"]) == 2 * nv
            assert rec["abscissa"] == pytest.approx(max(p[0] for p in rec["poles"]))
            assert rec["unstable"] == (rec["abscissa"] > rec["marginal_tol"])
    for sw in data["switching"]:  # whatever the tuning, a certificate must check out
        if sw["lmi"]["feasible"]:
            P = np.array(sw["lmi"]["P"])
            assert np.linalg.eigvalsh(P)[0] > 0
        assert sw["verdict"]
    assert data["bode"] and all(len(b["modes"]["vs"]["omega"]) == len(b["modes"]["vs"]["sigma_max"])
                                for b in data["bode"])
    if figures:
        for key in ("poles", "damping", "bode"):
            png = tmp_path / "analysis" / data["figures"][key]
            assert png.is_file() and png.with_suffix(".svg").is_file()
    index = write_index([result], tmp_path)
    text = index.read_text()
    assert index == tmp_path / "analysis" / "analysis.html"
    assert ref in text
    if figures:
        assert data["figures"]["damping"] in text


@pytest.mark.slow  # 10 to 25 s
def test_analyze_subcommand_parses_and_runs(scenario_out, tmp_path, capsys):
    parser = argparse.ArgumentParser(prog="fbm")
    sub = parser.add_subparsers(dest="command", required=True)
    add_parser(sub)
    args = parser.parse_args(["analyze", "planar3/slow_vs", "--points", "8", "--out", str(tmp_path),
                              "--logs", str(scenario_out), "--rates", "never", "--bode-times", "0.5"])
    assert args.points == 8 and args.bode_times == [0.5]
    args.run(args)
    out = capsys.readouterr().out
    assert "analyze planar3/slow_vs" in out and "analysis.html" in out
    assert (tmp_path / "analysis" / "planar3" / "slow_vs.json").is_file()
    assert (tmp_path / "analysis" / "analysis.html").is_file()


def test_closed_loop_builds_for_any_model(fixture_build):
    # a model that is data, not code: a 2-DOF base (k = 2) under a 4R arm
    model = load_model(fixture_build[0])
    cl = ClosedLoop(model)
    kp, kd = np.r_[400.0, 400.0, 0, 0, 0, 0], np.r_[40.0, 40.0, 0, 0, 0, 0]
    gains = pack_gains(model, kp=kp, kd=kd, kvs=[5.0, 5.0], kmc=[20.0, 20.0])
    q0 = model.q_rest.copy()
    sys, info = cl.linearize("vs", q0, np.zeros(model.nv), _held_reference(cl, q0), np.zeros(cl.k_mom), gains,
                             details=True)
    modal = modal_analysis(sys, info["coordinates"], model.k)
    m_eff = _effective_mass(model, q0)
    D = np.diag(model.base_damping) + np.diag(gains[gain_slices(model)["kvs"]])
    K = np.diag(model.base_stiffness)
    # eq. 23 in k = 2: the base poles are the eigenvalues of the quadratic pencil m_eff s^2 + D s + K
    pencil = np.block([[np.zeros((2, 2)), np.eye(2)], [-np.linalg.solve(m_eff, K), -np.linalg.solve(m_eff, D)]])
    assert _match(modal["poles"][modal["base"]], np.linalg.eigvals(pencil)) <= 1e-8


def test_clamped_torques_do_not_respond_to_the_state(planar):
    # with every torque beyond its limit, the clamped closed loop is the plant under constant torques
    model = planar.model
    gains = load_scenario("planar3/slow_vs").law_gains()
    q, v, ref, mom = _moving_point(planar, seed=5)
    ref[:2] += 0.5  # a large tip error: the law asks for far more than 5 N m
    sys, info = planar.linearize("vs", q, v, ref, mom, gains, clamp=True, details=True)
    assert info["saturated"].all()
    tau = np.clip(info["tau"], -model.torque_limit, model.torque_limit)
    data = model.pin_model.createData()
    k = model.k

    def plant(x):
        qq, vv = x[:model.nv], x[model.nv:]
        force = np.concatenate([-model.base_stiffness * (qq[:k] - model.q_rest[:k]) - model.base_damping * vv[:k],
                                tau - model.arm_damping * vv[k:]])
        return np.concatenate([vv, pin.aba(model.pin_model, data, qq, vv, force)])

    x0 = np.concatenate([q, v])
    cols = []
    for j in range(len(x0)):
        e = np.zeros(len(x0))
        e[j] = 1e-6
        cols.append((plant(x0 + e) - plant(x0 - e)) / 2e-6)
    A_open = np.column_stack(cols)
    assert np.linalg.norm(sys.A - A_open) <= 1e-7 * np.linalg.norm(A_open)
    assert np.allclose(sys.B[:, :model.m], 0.0)  # the tip command has no way in
    unclamped = planar.linearize("vs", q, v, ref, mom, gains)
    assert np.linalg.norm(unclamped.A - A_open) > 1e-3 * np.linalg.norm(A_open)
