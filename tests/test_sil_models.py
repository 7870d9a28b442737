"""The SIL with a plant that differs from the controller and with its sensor and actuator models
(runtime_c/plant.c, runtime_c/sensors.c): each logged step is one RK4 step of the plant it was
given with the torque the joints applied; the input guard refuses the noisy samples at the rate
the Gaussian gives; the same seed gives the same log; the scenario tables and the parameter file
refuse the same values with the same words."""

from __future__ import annotations

import dataclasses
import math
import subprocess

import numpy as np
import pytest

from codegen.contract import PARAMETER_RANGES, plant_slices
from codegen.emit.compiled import load_compiled
from codegen.errors import ModelError
from codegen.paths import BUILD_DIR
from codegen.scenario import _RUNTIME_KEYS, load_scenario, render_params
from codegen.sim.simulate import run_scenario, sil_executable

from helpers import require_built


@pytest.fixture(scope="module")
def planar3():
    require_built(BUILD_DIR / "planar3" / "fbm_sil", "make runtime")
    return load_compiled("planar3")


def _log(path):
    return np.genfromtxt(path, delimiter=",", names=True)


def _cols(log, name, n):
    return np.column_stack([log[f"{name}_{i}"] for i in range(n)])


def _rk4(f, q, v, tau, dt):
    """plant_rk4 (runtime_c/plant.c) in Python: the torque held over the step."""
    def acc(qs, vs):
        return np.array(f(qs, vs, tau)).ravel()
    k1q, k1v = v, acc(q, v)
    k2q, k2v = v + 0.5 * dt * k1v, acc(q + 0.5 * dt * k1q, v + 0.5 * dt * k1v)
    k3q, k3v = v + 0.5 * dt * k2v, acc(q + 0.5 * dt * k2q, v + 0.5 * dt * k2v)
    k4q, k4v = v + dt * k3v, acc(q + dt * k3q, v + dt * k3v)
    return q + dt / 6 * (k1q + 2 * k2q + 2 * k3q + k4q), v + dt / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)


def _step_errors(log, model, fd, applied, dt, steps):
    """The largest relative difference between each logged next state and one RK4 step of ``fd``
    from the logged state with the torque ``applied(tau)``."""
    q, v, tau = _cols(log, "q", model.nv), _cols(log, "v", model.nv), _cols(log, "tau", model.n)
    worst = 0.0
    for i in steps:
        qn, vn = _rk4(fd, q[i], v[i], applied(tau[i]), dt)
        worst = max(worst, np.abs(qn - q[i + 1]).max() / (np.abs(q[i + 1]).max() + 1e-3),
                    np.abs(vn - v[i + 1]).max() / (np.abs(v[i + 1]).max() + 1e-3))
    return worst


def test_the_sil_plant_is_fd_param_with_the_given_plant(planar3, tmp_path):
    base = load_scenario("planar3/slow_sr")
    model = base.model
    s = base.with_params("plant", log_every=1, plant_mass_scale=[1.1, 0.92, 1.05, 0.9],
                         plant_com_offset=np.linspace(-0.01, 0.01, 12), plant_inertia_scale=[0.9, 1.1, 1.08, 0.95],
                         plant_payload=0.05, plant_stiffness_scale=[1.2], plant_damping_scale=[0.5],
                         plant_joint_damping_scale=[1.5, 0.8, 1.2])
    log = _log(run_scenario(s, out_dir=tmp_path, progress=False)["log"])
    plant = np.concatenate([np.ravel(s.params[f"plant_{name}"]) for name in plant_slices(model)])
    fd_param = lambda q, v, tau: planar3["fd_param"](q, v, tau, plant)  # noqa: E731
    steps = range(0, 3000, 29)
    # one RK4 step of fd_param from each logged state gives the next, to the log's 12 digits
    assert _step_errors(log, model, fd_param, lambda t: t, 1e-3, steps) < 1e-9
    # and the nominal fd does not (the plant really differs from the controller's model)
    assert _step_errors(log, model, planar3["fd"], lambda t: t, 1e-3, steps) > 1e-6


def test_the_joints_apply_the_quantised_biased_torque(planar3, tmp_path):
    base = load_scenario("planar3/slow_sr")
    model = base.model
    quantum, bias = 1.0 / 256.0, np.array([1e-3, -2e-3, 5e-4])
    s = base.with_params("torque", log_every=1, torque_quantum=quantum, torque_bias=bias)
    log = _log(run_scenario(s, out_dir=tmp_path, progress=False)["log"])
    limit = model.torque_limit

    def applied(tau):
        return np.clip(quantum * limit * np.floor(tau / (quantum * limit) + 0.5) + bias * limit, -limit, limit)

    steps = range(0, 3000, 29)
    assert _step_errors(log, model, planar3["fd"], applied, 1e-3, steps) < 1e-9
    assert _step_errors(log, model, planar3["fd"], lambda t: t, 1e-3, steps) > 1e-6


def _still(name, **sensors):
    """planar3 at rest (no tip gains, a path of 1 nm): the base stays within a few 1e-7 m of its
    rest position whatever the controller measures, so the noise is what moves the measurement."""
    base = load_scenario("planar3/slow_vs")
    return base.with_params(name, kp=np.zeros(6), kd=np.zeros(6), path_length=1e-9, log_every=0, **sensors)


@pytest.mark.parametrize("quantum, guard, expected", [
    (0.0, 2.0, 2 * (1 - 0.5 * math.erfc(-2.0 / math.sqrt(2)))),    # P(|n| > 2 sigma)
    (1.0, 1.2, 2 * (1 - 0.5 * math.erfc(-1.5 / math.sqrt(2)))),    # |Q(n)| >= 2 sigma iff |n| >= 1.5 sigma
])
def test_the_input_guard_refuses_noisy_samples_at_the_gaussian_rate(planar3, tmp_path, quantum, guard, expected):
    sigma = 1e-4
    s = _still("guard", sensor_seed=99, sensor_base_noise=sigma, sensor_base_quantum=quantum * sigma,
               max_deflection=guard * sigma, plant_max_deflection=guard * sigma)  # guard >= plant bound
    m = run_scenario(s, out_dir=tmp_path, progress=False)
    n = m["steps"]
    rate = m["input_faults"] / n
    sd = math.sqrt(expected * (1 - expected) / n)
    # the base itself stays within 0.01 sigma of rest: that moves the refused rate by less than
    # 2 phi(guard) 0.01 < 1e-3, a fraction of its standard error (about 2e-3 and 3.4e-3)
    assert m["status"] == "completed" and max(m["max_base_deflection"]) < 0.01 * sigma
    assert abs(rate - expected) < 4 * sd, f"refused {rate:.4f} of {n} samples, the Gaussian gives {expected:.4f}"


def test_the_same_seed_gives_the_same_log(planar3, tmp_path):
    def log_of(seed, folder):
        s = load_scenario("planar3/slow_sr").with_params(
            "seeded", duration=1.0, rest=0.0, log_every=1, sensor_seed=seed, sensor_base_noise=1e-6,
            sensor_base_rate_noise=1e-4, sensor_rate_noise=1e-4, sensor_rate_quantum=1e-4, sensor_base_delay=2)
        return open(run_scenario(s, out_dir=tmp_path / folder, progress=False)["log"], "rb").read()
    assert log_of(7, "a") == log_of(7, "b")
    assert log_of(7, "a") != log_of(8, "c")


def _outside(low, integer):
    """A value just below a key's range."""
    return low - 1 if integer else low - 0.5


@pytest.mark.parametrize("param, section, key, integer", _RUNTIME_KEYS, ids=[k[0] for k in _RUNTIME_KEYS])
def test_scenario_and_parameter_file_refuse_the_same_values(planar3, tmp_path, param, section, key, integer):
    low, expect = PARAMETER_RANGES[param].low, PARAMETER_RANGES[param].text
    base = load_scenario("planar3/slow_vs")
    bad = np.array(base.params[param], float)
    if bad.ndim:
        bad[-1] = _outside(low, integer)
    else:
        bad = _outside(low, integer)
    with pytest.raises(ModelError) as e:
        base.with_params("bad", **{param: bad})
    assert f"[{section}].{key}" in str(e.value) and f"must be {expect}" in str(e.value), str(e.value)
    params = dict(base.params, **{param: bad})
    path = tmp_path / "bad.params"
    path.write_text(render_params(dataclasses.replace(base, params=params)))
    result = subprocess.run([str(sil_executable("planar3")), str(path), str(tmp_path / "bad")],
                            capture_output=True, text=True, timeout=60)
    assert result.returncode == 2 and f"{param}" in result.stderr and f"must be {expect}" in result.stderr, result.stderr
