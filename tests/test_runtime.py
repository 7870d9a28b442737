"""The C runtime: unit tests in C, the SIL against the Python reference, closed-loop invariants."""

from __future__ import annotations

import dataclasses
import subprocess

import numpy as np
import pytest

from codegen.contract import STATUSES
from codegen.paths import BUILD_DIR
from codegen.reference.controller import ReferenceController
from codegen.reference.loop import ReferenceLoop, rk4_step
from codegen.scenario import list_scenarios, load_scenario

from helpers import SHIPPED_MODELS, require_built

SCENARIOS = [ref for model in SHIPPED_MODELS for ref in list_scenarios(model)]
C_TESTS = ["test_ctl", "test_params", "test_sensors", "test_traj", "test_plant"]


@pytest.mark.parametrize("model_name", SHIPPED_MODELS)
@pytest.mark.parametrize("program", C_TESTS)
def test_c_unit_tests_pass(model_name, program):
    exe = require_built(BUILD_DIR / model_name / "tests" / program, "make ctests")
    result = subprocess.run([str(exe)], capture_output=True, text=True, timeout=600)
    last = result.stdout.strip().splitlines()[-1]
    assert result.returncode == 0 and last.endswith(" 0 failed"), result.stdout[-3000:] + result.stderr[-3000:]


@pytest.mark.parametrize("ref", SCENARIOS)
def test_sil_matches_the_python_reference_over_two_seconds(logs, ref):
    scenario = load_scenario(ref)
    expected = ReferenceLoop(scenario).run(2.0)
    run = logs(ref)
    n = len(expected["t"])
    assert len(run.t) >= n, f"{ref} stopped before 2 s"
    np.testing.assert_array_equal(run["mode"][:n], expected["mode"])
    for name in ("q", "v"):
        err = np.abs(run.stack(name)[:n] - expected[name]).max()
        assert err < 1e-8, f"{ref}: {name} differs by {err:.2e}"


#: The runs documented to break down: Sim. A and Sim. B as printed (docs/outcomes.md), and
#: slow_vs, VS kept on through the singularity (Fig. 5, models/planar3/README.md); the others
#: complete.
BREAKS_DOWN = {"planar3/slow_vs", "jemrms_sfa/sim_a", "jemrms_sfa/sim_b_printed"}
#: plant.c's breakdown reasons.
BREAKDOWN_REASONS = {"non-finite state", "base deflection beyond the breakdown bound",
                     "generalised velocity beyond the breakdown bound"}


def _supervisor_from_modes(run):
    """t_in, t_out, entries and mode switches read from the mode column: an entry decided at row
    r shows from row r + 1 (the scenarios' inside modes are not VS)."""
    inside = run["mode"] != 0
    changes = np.flatnonzero(inside[1:] != inside[:-1])  # the deciding rows
    enters = [r for r in changes if inside[r + 1]]
    exits = [r for r in changes if not inside[r + 1]]
    t = run.t
    return (t[enters[0]] if enters else -1.0, t[exits[-1]] if exits else -1.0, len(enters), len(changes))


@pytest.mark.parametrize("ref", SCENARIOS)
def test_the_metrics_are_those_of_the_logged_rows(logs, ref):
    run, scenario = logs(ref), load_scenario(ref)
    m, p, model = run.metrics, scenario.params, scenario.model
    t, status = run.t, run["status"]
    assert m["steps"] == len(t)
    assert m["status"] == ("breakdown" if ref in BREAKS_DOWN else "completed")
    planned = p["duration"] + p["rest"]
    assert m["planned_time"] == pytest.approx(planned, abs=1e-12)
    if m["status"] == "completed":
        assert m["reason"] == "motion completed" and m["final_time"] == t[-1] == pytest.approx(planned, abs=1e-9)
    else:
        assert m["reason"] in BREAKDOWN_REASONS and m["final_time"] == pytest.approx(t[-1] + p["dt"], abs=1e-12)
        assert m["final_time"] < planned
    tau = run.stack("tau")
    assert (np.abs(tau) <= model.torque_limit).all()
    counts = {name: int(np.count_nonzero(status == value)) for name, value, _ in STATUSES}
    assert (m["saturations"], m["input_faults"], m["output_faults"]) == (
        counts["SATURATED"], counts["ERR_INPUT"], counts["ERR_OUTPUT"])
    assert counts["OK"] + counts["SATURATED"] == len(t)
    deflection = np.abs(run.stack("q")[:, : model.k] - model.q_rest[: model.k])
    assert m["max_base_deflection"] == deflection.max(axis=0).tolist()
    e = np.abs(run.stack("tip") - run.stack("tip_ref"))
    norm = np.sqrt(e[:, 0] * e[:, 0] + e[:, 1] * e[:, 1] + e[:, 2] * e[:, 2])  # sil.c's order
    assert (m["max_tip_error"], m["final_tip_error"]) == (norm.max(), norm[-1])
    assert m["max_tip_error_axis"] == e.max(axis=0).tolist()
    assert (m["t_in"], m["t_out"], m["entries"], m["mode_switches"]) == _supervisor_from_modes(run)


def test_tip_error_stays_zero_outside_the_neighbourhood(logs):
    # eq. 18 with a perfect model and zero initial error: the tip tracks exactly, up to the
    # sampling of the torque (held over each 1 ms step); first 2 s, in VS, unsaturated.
    run = logs("planar3/slow_vs_off")
    before = (run["mode"] == 0) & (run.t < 2.0) & (run["health"] == 0)
    error = np.abs(run.stack("tip") - run.stack("tip_ref"))[before]
    assert before.sum() > 1000 and error.max() < 1e-6, error.max()


def test_mc_holds_the_momentum(logs):
    # eqs. 28-32: inside the neighbourhood the coupling momentum stays at its value at t_in
    run = logs("planar3/fast_mc")
    inside = np.flatnonzero(run["mode"] == 2)
    assert len(inside) > 100, "fast_mc never entered MC"
    held = run["momentum_0"][inside[0] - 1]
    drift = np.abs(run["momentum_0"][inside] - held).max()
    assert drift <= 0.01 * abs(held), f"momentum moved by {drift:.3g} from {held:.3g}"


def _step_jacobian(scenario, dt):
    """The Jacobian of one step of the Python closed loop (the law at the start of the step, the
    torque held, RK4) at rest on the start of the path, in VS, by central differences; and the
    step map itself."""
    params = dict(scenario.params, duration=1e4, dt=dt)
    loop = ReferenceLoop(dataclasses.replace(scenario, params=params))
    ref, nv = loop._reference(0.0), scenario.model.nv

    def step(x):
        q, v = x[:nv], x[nv:]
        tau = loop.ctrl.evaluate("vs", q, v, ref, loop.mom_hold, loop.gains, np.zeros(scenario.model.k))["tau"]
        return np.concatenate(rk4_step(loop._fd, q, v, tau, dt)[:2])

    x0, h = np.concatenate([loop.q, loop.v]), 1e-7
    J = np.column_stack([(step(x0 + h * e) - step(x0 - h * e)) / (2 * h) for e in np.eye(2 * nv)])
    return J, step, x0


def _base_pole(J, dt, wn):
    """The base pole pair of the sampled loop, s = ln(z) / dt: the complex one nearest |s| = wn."""
    s = np.log(np.linalg.eigvals(J).astype(complex)) / dt
    s = s[np.abs(s.imag) > 1.0]
    return s[np.argmin(np.abs(np.abs(s) - wn))]


def test_vs_adds_its_gain_to_the_base_damping():
    # eq. 23: with the tip held, the base obeys m_eff xddot + (d_b + k_vs) xdot + k_b x = 0 to
    # first order, m_eff = H_b - H_bm J_e^+ J_eb (the tip's compensation of the base motion). The
    # loop holds the torque over each step, which costs damping in proportion to dt: the base
    # poles of the sampled loop (the eigenvalues of one step's Jacobian, the exact linear model
    # of the loop at rest) tend to eq. 23's as dt -> 0, first order in dt, and the Richardson
    # extrapolation of dt and dt/2 gives eq. 23's damping and stiffness. The Python loop is the
    # runtime's twin step for step (tests/test_replay.py).
    scenario = load_scenario("planar3/slow_vs")
    model = scenario.model
    ctrl = ReferenceController(model)
    q0, rows = model.q_rest, list(model.task_rows)
    J_w, M = ctrl._kinematics(q0, np.zeros(model.nv))[0], ctrl._mass(q0)
    m_eff = M[0, 0] - (M[:1, 1:] @ np.linalg.pinv(J_w[rows, 1:]) @ J_w[rows, :1])[0, 0]
    damping, stiffness = model.base_damping[0] + scenario.params["kvs"][0], model.base_stiffness[0]
    steps = (5e-4, 2.5e-4, 1.25e-4)
    poles = [_base_pole(_step_jacobian(scenario, dt)[0], dt, np.sqrt(stiffness / m_eff)) for dt in steps]
    d = np.array([-2 * m_eff * s.real for s in poles])
    k = np.array([m_eff * abs(s) ** 2 for s in poles])
    for measured, exact in ((d, damping), (k, stiffness)):
        gaps = exact - measured
        assert gaps[0] / gaps[1] == pytest.approx(2.0, abs=0.1) and gaps[1] / gaps[2] == pytest.approx(2.0, abs=0.1)
        assert 2 * measured[2] - measured[1] == pytest.approx(exact, rel=1e-3)
    assert damping - d[-1] > 0  # the held torque takes damping, it does not add it


def test_a_small_deflection_follows_the_sampled_linear_loop():
    # the run itself, from a base deflection of 1 um at the scenarios' 1 ms: the closed loop is
    # linear at that size, so its base coordinate is the linear model's J^k x0 (to 1e-4)
    scenario = load_scenario("planar3/slow_vs")
    J, step, x0 = _step_jacobian(scenario, 1e-3)
    x = x0.copy()
    x[0] += 1e-6
    linear = x - x0
    for _ in range(400):
        x, linear = step(x), J @ linear
        assert abs(x[0] - x0[0] - linear[0]) <= 1e-4 * np.abs(linear).max()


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


@pytest.mark.parametrize("model_name", SHIPPED_MODELS)
def test_the_runtime_headers_link_from_cpp(tmp_path, model_name):
    # A C++ flight computer or test bench includes the runtime's headers as they are: every
    # function they declare must keep its C name (extern "C"), or the link against the C fails.
    import shutil

    from codegen.paths import REPO_ROOT, generated_dir

    cxx = shutil.which("c++") or shutil.which("g++")
    if cxx is None:
        pytest.skip("no C++ compiler")
    lib = require_built(BUILD_DIR / model_name / "libfbm_ctl.a", "make runtime")
    source = tmp_path / "use.cpp"
    source.write_text('#include "ctl.h"\n#include "params.h"\n#include "plant.h"\n#include "traj.h"\n'
                      "int main() { ctl_params_t p; ctl_params_default(&p); return ctl_params_check(&p, 0) == CTL_OK ? 0 : 1; }\n")
    exe = tmp_path / "use"
    build = subprocess.run([cxx, "-std=c++17", "-Wall", "-Werror", f"-DFBM_MODEL_HEADER=\"{model_name}_model.h\"",
                            f"-I{generated_dir(model_name)}", f"-I{REPO_ROOT / 'runtime_c'}", str(source), str(lib),
                            str(BUILD_DIR / model_name / f"lib{model_name}.a"), "-lm", "-o", str(exe)],
                           capture_output=True, text=True)
    assert build.returncode == 0, build.stderr
    assert subprocess.run([str(exe)]).returncode == 0
