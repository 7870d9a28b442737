"""The switching-free law (ctrl_sr, ours): its claims on the paper's paths, and its closed form
against the reference QP with the torque limits (codegen/reference/qp.py)."""

from __future__ import annotations

import numpy as np
import pytest

from codegen.logs import load_run
from codegen.paper import outcomes
from codegen.reference.qp import SrQp, compare_along_run
from codegen.scenario import load_scenario

from helpers import random_control_inputs

SR_RUNS = ("planar3/slow_sr", "planar3/fast_sr", "planar3/fast_sr_retime", "jemrms_sfa/sim_sr")


@pytest.fixture(scope="module")
def claims(scenario_out):
    runs = {ref: load_run(ref, scenario_out) for ref in outcomes.BEYOND_SCENARIOS}
    return {o.key: o for o in outcomes.beyond_the_paper(runs)}


@pytest.mark.parametrize("key", ["sr_slow", "sr_fast", "sr_fast_retime", "sr_jemrms"])
def test_claim_of_the_switching_free_law_holds(claims, key):
    # completes with no switch, no saturation, a final tip error under 1 mm, and the deflection
    # and tip error bounds against the paper's best mode on the same path
    assert claims[key].passed, f"{key}: {claims[key].paper}\nmeasured: {claims[key].measured}"


@pytest.mark.parametrize("ref", SR_RUNS)
def test_closed_form_is_the_qp_optimum_along_the_run(scenario_out, ref):
    # where no torque limit binds, the prioritised QP (tip first, then the damped reaction) has
    # the closed form as its solution: an interior-point solution against a QR one
    c = compare_along_run(load_run(ref, scenario_out), load_scenario(ref), every=400)
    assert c["rows"] >= 10 and c["binding_rows"] == 0 and c["max_torque_ratio"] < 1.0
    assert c["max_rel_diff"] <= 1e-6
    assert c["max_tip_residual"] <= 1e-8


def test_qp_keeps_the_limits_and_gives_up_reaction_first():
    # with limits below the closed form's torque the QP stays inside them, keeps the tip (it can:
    # the null space absorbs the cut) and pays in the reaction objective, never below its
    # unconstrained optimum (the closed form)
    model = load_scenario("planar3/fast_sr").model
    qp = SrQp(model)
    checked = 0
    for inputs in random_control_inputs(model, 12, seed=9):
        q, v, ref, gains = inputs["q_all"], inputs["v_all"], inputs["ref"], inputs["gains"]
        closed = qp.ctrl.evaluate("sr", q, v, ref, inputs["mom_hold"], gains, inputs["vdot_b_meas"])
        limit = 0.9 * np.max(np.abs(closed["tau"])) * np.ones(model.n)
        sol = qp.solve(q, v, ref, gains, torque_limit=limit)
        if sol["status"][1] != "Solved" or np.abs(sol["tip_residual"]).max() > 1e-7:
            continue  # the tip itself does not fit the cut limits here
        checked += 1
        assert np.all(np.abs(sol["tau"]) <= limit * (1 + 1e-7))
        c = qp.ctrl.quantities(q, v, ref, gains)
        B, w, lam2, target = qp.ctrl.sr_objective(c)

        def objective(qddot):
            x = c["P"] @ qddot
            return np.sum((B @ x - w) ** 2) + lam2 * np.sum((x - target) ** 2)

        assert objective(sol["qddot"]) >= objective(closed["qddot_r"]) * (1 - 1e-9)
    assert checked >= 3
