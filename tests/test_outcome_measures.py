"""The outcome measures (codegen/paper/outcomes.py) on small synthetic logs whose answers are
known by construction: every measure, the edge cases (a window outside the run, MC from the first
row or never, det A through an exact zero, two MC windows) and each paper check at its threshold.
"""

from __future__ import annotations

import numpy as np
import pytest

from codegen.contract import MODES
from codegen.logs import Run
from codegen.model import load_model
from codegen.paper import outcomes

MC, VS_OFF = MODES.index("mc"), MODES.index("vs_off")
DT = 1.0 / 64.0  # s: exact in binary, so that the time windows compare exactly
U = 1.0 / 1024.0  # a unit of deflection or tip error, exact in binary: ratios compare exactly


def synthetic(n=None, t=None, metrics=None, **stacked):
    """A Run of ``n`` rows at ``DT`` (or at the times ``t``): each keyword a column, or rows x k
    for the numbered columns ``<name>_0..``; the metrics default to a completed run."""
    t = np.arange(n) * DT if t is None else np.asarray(t, float)
    columns = {"t": t}
    for name, value in stacked.items():
        value = np.asarray(value, float)
        if value.ndim == 1:
            columns[name] = value
        else:
            columns.update({f"{name}_{i}": value[:, i] for i in range(value.shape[1])})
    base = {"dt": DT, "status": "completed", "final_time": float(t[-1]), "reason": "motion completed",
            "final_tip_error": 0.0, "t_in": -1.0, "t_out": -1.0}
    return Run(ref="synthetic/run", columns=columns, metrics=base | (metrics or {}))


@pytest.fixture(scope="module")
def planar():
    return load_model("planar3")


@pytest.fixture(scope="module")
def jemrms():
    return load_model("jemrms_sfa")


# -- the measures ----------------------------------------------------------------------------------
def test_peak_deflection_over_the_run_and_in_a_window(jemrms):
    t = np.arange(101) * DT
    q = np.tile(jemrms.q_rest, (len(t), 1))
    q[:, 0] += 0.002 * np.sin(2 * np.pi * t)          # peak 2e-3 at t = 0.25 s
    q[:, 2] -= 0.003 * (t >= 0.8)                     # -3e-3 from 0.8 s on
    run = synthetic(t=t, q=q)
    assert outcomes.peak_deflection(run, jemrms) == pytest.approx(0.003, abs=1e-15)
    assert outcomes.peak_deflection(run, jemrms, (0.0, 0.7)) == pytest.approx(0.002, abs=1e-15)
    assert outcomes.peak_deflection(run, jemrms, (0.5, 0.625)) == pytest.approx(0.002 * np.sin(np.pi / 4),
                                                                               rel=1e-12)
    q[:, 3] += 1.0  # an arm joint: not a deflection
    assert outcomes.peak_deflection(synthetic(t=t, q=q), jemrms) == pytest.approx(0.003, abs=1e-15)
    assert np.isnan(outcomes.peak_deflection(run, jemrms, (2.0, 3.0)))  # the run ended before


def test_peak_tip_error_along_one_axis():
    tip = np.array([[0.0, 1.0, 5.0], [0.0, 1.001, 5.0], [9.0, 0.997, -5.0], [0.0, 1.002, 5.0]])
    ref = np.array([[0.0, 1.0, 0.0]] * 4)
    run = synthetic(4, tip=tip, tip_ref=ref)
    assert outcomes.peak_tip_error(run, 1) == pytest.approx(0.003, abs=1e-15)
    assert outcomes.peak_tip_error(run, 0) == 9.0


def test_smoothness_is_the_peak_joint_acceleration_and_torque_step(planar):
    v = np.zeros((5, planar.nv))
    v[:, 0] = [0.0, 50.0, -50.0, 0.0, 0.0]            # the base rate: not a joint
    v[:, 1] = [0.0, 0.01, 0.03, 0.02, 0.02]           # largest change 0.02 per step
    v[:, 3] = [0.0, 0.0, 0.0, 0.0, -0.015]
    tau = np.zeros((5, planar.n))
    tau[:, 2] = [0.0, 0.1, 0.1, -0.2, -0.2]           # largest step 0.3
    accel, torque = outcomes.smoothness(synthetic(5, v=v, tau=tau), planar)
    assert accel == pytest.approx(0.02 / DT, rel=1e-12) and torque == pytest.approx(0.3, rel=1e-12)


@pytest.mark.parametrize("det,changes", [
    ([1.0, 2.0, -1.0, -2.0, 3.0], 2),
    ([1.0, np.nan, -1.0], 1),                          # a missing value does not hide a change
    ([3.0, 0.0, -1.0], 1),                             # through an exact zero: one change
    ([3.0, 0.0, 0.0, 2.0], 0),                         # touching zero: none
    ([1.0, 2.0, 3.0], 0),
])
def test_det_sign_changes(det, changes):
    assert outcomes.det_sign_changes(synthetic(len(det), detA=det)) == changes


def _momentum_run(mode, p):
    return synthetic(len(mode), mode=mode, momentum=p)


def test_momentum_hold_is_the_largest_drift_from_the_entry_sample():
    p = np.array([[1.0, 2.0]] * 8)
    p[0] = [7.0, 7.0]                                  # before the entry: not held
    p[4] = [1.0 + 0.006, 2.0 - 0.008]                 # |drift| = 0.01 at row 4
    p[6] = [1.0, 2.0 + 0.005]
    p[7] = [9.0, 9.0]                                  # after the exit: not held
    mode = [0, 0, MC, MC, MC, MC, MC, 0]               # entry decided at row 1, sample p[1]
    assert outcomes.momentum_hold(_momentum_run(mode, p)) == pytest.approx(0.01 / np.sqrt(5.0), rel=1e-12)


def test_momentum_hold_measures_each_mc_window_against_its_own_entry_sample():
    # max_entries > 1: the runtime samples the momentum anew at every entry (runtime_c/ctl.h)
    p = np.array([[1.0], [1.0], [1.01], [1.0], [5.0], [5.0], [5.05], [5.0]])
    mode = [0, MC, MC, 0, 0, MC, MC, 0]
    assert outcomes.momentum_hold(_momentum_run(mode, p)) == pytest.approx(0.01, rel=1e-12)


@pytest.mark.parametrize("mode", [[MC, MC, 0, 0], [0, 0, 0, 0], [0, VS_OFF, VS_OFF, 0]])
def test_momentum_hold_without_a_sample_before_mc_is_infinite(mode):
    # MC from the first row has no entry step before it (the index must not wrap to the last row)
    p = np.array([[1.0], [1.0], [1.0], [1.0]])
    assert outcomes.momentum_hold(_momentum_run(mode, p)) == np.inf


def test_momentum_decay_is_the_last_over_the_peak():
    p = np.array([[0.0, 0.0], [3.0, 4.0], [0.3, 0.0]])
    assert outcomes.momentum_decay(synthetic(3, momentum=p)) == pytest.approx(0.3 / 5.0, rel=1e-12)
    assert np.isnan(outcomes.momentum_decay(synthetic(3, momentum=np.zeros((3, 2)))))


# -- the paper's checks at their thresholds --------------------------------------------------------
def _planar_run(planar, peak, n=11, metrics=None, **stacked):
    q = np.tile(planar.q_rest, (n, 1))
    q[n // 2, 0] += peak
    return synthetic(n, q=q, metrics=metrics, **stacked)


@pytest.mark.parametrize("ratio,passed", [(3.0, True), (2.99, False)])
def test_planar_slow_deflection_ratio_threshold(planar, ratio, passed):
    vs = _planar_run(planar, U * ratio)
    vs_off = _planar_run(planar, U, detA=[1.0] * 5 + [-1.0] * 6)
    result = {o.key: o for o in outcomes.planar_slow(vs, vs_off)}
    assert result["slow_deflection"].passed is passed
    assert result["slow_crossing"].passed


def test_planar_slow_crossing_needs_a_sign_change_and_completion(planar):
    vs = _planar_run(planar, 1e-2)
    no_change = _planar_run(planar, 1e-3, detA=[1.0] * 11)
    broken = _planar_run(planar, 1e-3, detA=[1.0] * 5 + [-1.0] * 6, metrics={"status": "breakdown"})
    for run in (no_change, broken):
        assert not {o.key: o for o in outcomes.planar_slow(vs, run)}["slow_crossing"].passed


def _fast_pair(planar, mc_peak, mc_tip, mc_torque_step, mc_status="completed"):
    n = 11
    tip_ref = np.zeros((n, 3))
    rates, torques = np.zeros((n, planar.nv)), np.zeros((n, planar.n))

    def run(peak, tip_error, torque_step, status):
        tip = tip_ref.copy()
        tip[3, 1] = tip_error
        tau = torques.copy()
        tau[6:, 0] = torque_step
        v = rates.copy()
        v[6:, 1] = torque_step * 1e-3  # the rate step follows the torque step
        return _planar_run(planar, peak, n, metrics={"status": status}, tip=tip, tip_ref=tip_ref, v=v, tau=tau)
    return run(3 * U, U, 0.5, "completed"), run(mc_peak, mc_tip, mc_torque_step, mc_status)


@pytest.mark.parametrize("mc,failing", [
    ((U, 2 * U, 0.4), set()),                           # every threshold met (ratio 3, tip 2 x)
    ((1.01 * U, 2 * U, 0.4), {"fast_deflection"}),
    ((U, 2.01 * U, 0.4), {"fast_tracking"}),
    ((U, 2 * U, 0.5), {"fast_smoothness"}),             # equal is not smoother
])
def test_planar_fast_thresholds(planar, mc, failing):
    result = {o.key: o.passed for o in outcomes.planar_fast(*_fast_pair(planar, *mc))}
    assert {key for key, passed in result.items() if not passed} == failing


def test_fast_completes_needs_completion(planar):
    pair = _fast_pair(planar, U, U, 0.1, mc_status="breakdown")
    assert not {o.key: o for o in outcomes.planar_fast(*pair)}["fast_completes"].passed


@pytest.mark.parametrize("status,time,passed", [
    ("breakdown", 9.0, True), ("breakdown", 20.0, True), ("breakdown", 8.99, False),
    ("breakdown", 20.01, False), ("completed", 12.0, False)])
def test_sim_a_breaks_down_between_9_and_20_s(status, time, passed):
    run = synthetic(2, metrics={"status": status, "final_time": time})
    assert outcomes.jemrms_sim_a(run)[0].passed is passed


def _sim_b(jemrms, late=1e-4, middle=1e-2, drift=0.005, final=1e-4, end_momentum=0.005, status="completed"):
    """A 40 s Sim. B at 0.5 s rows: MC from the row after 8 s to 15 s, known deflections and
    momentum."""
    t = np.arange(81) * 0.5
    q = np.tile(jemrms.q_rest, (len(t), 1))
    q[t == 17.0, 1] += middle
    q[t == 37.0, 2] -= late
    mode = np.where((t > 8.0) & (t <= 15.0), MC, 0)
    p = np.tile([3.0, 4.0], (len(t), 1))             # held: 5 at 8 s
    p[t == 10.0] = [3.0, 4.0 + 5.0 * drift]
    p[t == 20.0] = [30.0, 40.0]                      # the peak, 50
    p[-1] = [0.0, 50.0 * end_momentum]
    metrics = {"status": status, "final_time": float(t[-1]), "final_tip_error": final, "dt": 0.5}
    return synthetic(t=t, metrics=metrics, q=q, mode=mode, momentum=p)


@pytest.mark.parametrize("change,failing", [
    ({}, set()),
    ({"drift": 0.0101}, {"sim_b_momentum"}),
    ({"final": 1e-3}, {"sim_b_tip"}),
    ({"late": 1e-2}, {"sim_b_decay"}),
    ({"end_momentum": 0.0101}, {"sim_b_decay"}),
    ({"status": "breakdown"}, {"sim_b_completes", "sim_b_tip", "sim_b_decay"}),
])
def test_sim_b_thresholds(jemrms, change, failing):
    result = {o.key: o for o in outcomes.jemrms_sim_b(_sim_b(jemrms, **change))}
    assert {key for key, o in result.items() if not o.passed} == failing
    if not change:
        assert outcomes.momentum_hold(_sim_b(jemrms)) == pytest.approx(0.005, rel=1e-12)
