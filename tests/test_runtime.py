"""The C runtime: unit tests in C, the SIL against the Python reference, closed-loop invariants."""

from __future__ import annotations

import dataclasses
import json
import subprocess

import numpy as np
import pytest

from codegen.paths import BUILD_DIR
from codegen.reference.controller import ReferenceController
from codegen.reference.loop import ReferenceLoop
from codegen.scenario import list_scenarios, load_scenario

from helpers import SHIPPED_MODELS, require_built

SCENARIOS = [ref for model in SHIPPED_MODELS for ref in list_scenarios(model)]
C_TESTS = ["test_ctl", "test_params", "test_sensors"]


@pytest.mark.parametrize("model_name", SHIPPED_MODELS)
@pytest.mark.parametrize("program", C_TESTS)
def test_c_unit_tests_pass(model_name, program):
    exe = require_built(BUILD_DIR / model_name / "tests" / program, "make ctests")
    result = subprocess.run([str(exe)], capture_output=True, text=True, timeout=600)
    last = result.stdout.strip().splitlines()[-1]
    assert result.returncode == 0 and last.endswith(" 0 failed"), result.stdout[-3000:] + result.stderr[-3000:]


def _read_log(path):
    return np.genfromtxt(path, delimiter=",", names=True)


def _columns(log, prefix, n):
    return np.column_stack([log[f"{prefix}_{i}"] for i in range(n)])


@pytest.fixture(scope="module")
def runs(scenario_out):
    return {ref: json.loads((scenario_out / f"{ref}.json").read_text())
            | {"log": str(scenario_out / f"{ref}.csv"), "metrics_file": str(scenario_out / f"{ref}.json")}
            for ref in SCENARIOS}


@pytest.mark.parametrize("ref", SCENARIOS)
def test_sil_matches_the_python_reference_over_two_seconds(runs, ref):
    scenario = load_scenario(ref)
    expected = ReferenceLoop(scenario).run(2.0)
    log = _read_log(runs[ref]["log"])
    n, nv = len(expected["t"]), scenario.model.nv
    assert len(log) >= n, f"{ref} stopped before 2 s"
    np.testing.assert_array_equal(log["mode"][:n], expected["mode"])
    for name in ("q", "v"):
        err = np.abs(_columns(log, name, nv)[:n] - expected[name]).max()
        assert err < 1e-8, f"{ref}: {name} differs by {err:.2e}"


@pytest.mark.parametrize("ref", SCENARIOS)
def test_logs_and_metrics_are_complete(runs, ref):
    metrics = runs[ref]
    log = _read_log(metrics["log"])
    assert metrics["steps"] == len(log)
    assert metrics["status"] in ("completed", "breakdown")
    assert np.all(np.isfinite(_columns(log, "tau", load_scenario(ref).model.n)))
    on_disk = json.loads(open(metrics["metrics_file"]).read())
    assert on_disk["final_time"] == pytest.approx(log["t"][-1], abs=2 * metrics["dt"])


def test_tip_error_stays_zero_outside_the_neighbourhood(runs):
    # eq. 18 with a perfect model and zero initial error: the tip tracks exactly, up to the
    # sampling of the torque (held over each 1 ms step); first 2 s, in VS, unsaturated.
    log = _read_log(runs["planar3/slow_vs_off"]["log"])
    before = (log["mode"] == 0) & (log["t"] < 2.0) & (log["health"] == 0)
    error = np.abs(_columns(log, "tip", 3) - _columns(log, "tip_ref", 3))[before]
    assert before.sum() > 1000 and error.max() < 1e-6, error.max()


def test_mc_holds_the_momentum(runs):
    # eqs. 28-32: inside the neighbourhood the coupling momentum stays at its value at t_in
    log = _read_log(runs["planar3/fast_mc"]["log"])
    inside = np.flatnonzero(log["mode"] == 2)
    assert len(inside) > 100, "fast_mc never entered MC"
    held = log["momentum_0"][inside[0] - 1]
    drift = np.abs(log["momentum_0"][inside] - held).max()
    assert drift <= 0.01 * abs(held), f"momentum moved by {drift:.3g} from {held:.3g}"


def test_vs_adds_its_gain_to_the_base_damping():
    # eq. 23: with the tip held, the base obeys m_eff xddot + (d_b + k_vs) xdot + k_b x = 0 to
    # first order, m_eff = H_b - H_bm J_e^+ J_eb (the tip's compensation of the base motion).
    # The coefficients are fitted to a run at dt = 0.2 ms: at the scenarios' 1 ms the sampled
    # tip loop (K_p = 2e4) takes about 0.5 N s/m of the damping (docs/design.md).
    base = load_scenario("planar3/slow_vs")
    x0 = 1e-6
    params = dict(base.params, duration=1e4, dt=2e-4, initial_deflection=np.array([x0]))
    result = ReferenceLoop(dataclasses.replace(base, params=params)).run(1.5)
    model = base.model
    ctrl = ReferenceController(model)
    J_w = ctrl._kinematics(result["q"][0], np.zeros(model.nv))[0]
    rows = list(model.task_rows)
    M = ctrl._mass(result["q"][0])
    m_eff = M[0, 0] - (M[:1, 1:] @ np.linalg.pinv(J_w[rows, 1:]) @ J_w[rows, :1])[0, 0]
    t, x, v = result["t"], result["q"][:, 0], result["v"][:, 0]
    a = np.gradient(v, t)
    fit = np.linalg.lstsq(np.column_stack([a, v])[5:-5], -model.base_stiffness[0] * x[5:-5], rcond=None)[0]
    damping = model.base_damping[0] + params["kvs"][0]
    assert fit[0] == pytest.approx(m_eff, rel=0.01)
    assert fit[1] == pytest.approx(damping, rel=0.02), f"fitted damping {fit[1]:.3f}, eq. 23 gives {damping}"


_INIT_ONLY = r"""
#include <stdio.h>
#include "ctl.h"
int main(void)
{
    static const double q0[FBM_NV] = FBM_Q_REST;
    ctl_params_t p;
    ctl_params_default(&p);
    printf("%d\n", (int)ctl_init(&p, q0));
    return 0;
}
"""


def _init_status(tmp_path, generated_c):
    """``ctl_init``'s status for the runtime compiled against the shipped planar3 header and
    linked with the generated C in ``generated_c``."""
    from codegen.paths import REPO_ROOT

    main = tmp_path / "init_only.c"
    main.write_text(_INIT_ONLY)
    exe = tmp_path / "init_only"
    runtime = [str(REPO_ROOT / "runtime_c" / f) for f in ("ctl.c", "ctl_params.c", "genfn.c", "traj.c")]
    subprocess.run(["cc", "-std=c99", "-O0", "-DFBM_MODEL_HEADER=\"planar3_model.h\"",
                    f"-I{REPO_ROOT / 'generated' / 'planar3'}", f"-I{REPO_ROOT / 'runtime_c'}", str(main),
                    *runtime, str(generated_c), "-o", str(exe), "-lm"], check=True, capture_output=True)
    return int(subprocess.run([str(exe)], capture_output=True, text=True, check=True).stdout)


def test_ctl_init_refuses_a_library_with_another_layout(tmp_path, monkeypatch):
    # The header says the laws take the gains of codegen/contract.py; C generated for a layout
    # with one gain more is linked against it: ctl_init must refuse it, not let the law read past
    # the end of the runtime's gains. The shipped C under the same build is accepted (the control).
    from codegen import contract
    from codegen.contract import STATUSES
    from codegen.emit.generate import generate
    from codegen.paths import REPO_ROOT

    status = {name: value for name, value, _ in STATUSES}
    assert _init_status(tmp_path, REPO_ROOT / "generated" / "planar3" / "planar3.c") == status["OK"]
    layout = contract.gain_layout
    monkeypatch.setattr(contract, "gain_layout", lambda model: layout(model) + (("spare", 1),))
    other = generate("planar3", destination=tmp_path / "other")
    assert _init_status(tmp_path, other / "planar3.c") == status["ERR_LAYOUT"]
