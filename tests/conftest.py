"""Shared fixtures: models, their symbolic and compiled functions, random states, assertions."""

from __future__ import annotations

import os
import subprocess
from types import SimpleNamespace

import numpy as np
import pinocchio as pin
import pytest

import fixture_models
from codegen.derive.bridge import pinocchio_functions
from codegen.emit.compiled import load_compiled
from codegen.contract import input_layout, pack_gains
from codegen.derive.control import derive_control
from codegen.emit.generate import generate
from codegen.model import load_model
from codegen.paths import REPO_ROOT, discover_models, generated_dir
from codegen.derive.symbolic import derive

#: Every model under models/ (each folder with a model.toml).
SHIPPED_MODELS = discover_models()
#: Every model the generic tests run on: the shipped ones and a fixture kept outside models/.
ALL_MODELS = SHIPPED_MODELS + [fixture_models.NAME]
N_STATES = 128


def assert_rel(actual, expected, tol, what=""):
    """Norm-wise relative error below ``tol``; on failure print both values."""
    a, e = np.atleast_1d(np.asarray(actual, float)), np.atleast_1d(np.asarray(expected, float))
    assert a.shape == e.shape, f"{what}: shape {a.shape} != expected {e.shape}"
    scale = np.linalg.norm(e)
    err = np.linalg.norm(a - e) / scale if scale > 0 else np.linalg.norm(a)
    assert err <= tol, f"{what}: relative error {err:.3e} > {tol:.1e}\nactual:\n{a}\nexpected:\n{e}"


def random_states(model, count=N_STATES, seed=0):
    """``count`` random (q_all, v_all, tau): small base deflections, arm anywhere."""
    rng = np.random.default_rng(seed)
    k, n = model.k, model.n
    states = []
    for _ in range(count):
        q = model.q_rest.copy()
        q[:k] += rng.uniform(-0.05, 0.05, k)
        q[k:] = rng.uniform(-np.pi, np.pi, n)
        v = rng.normal(0.0, 1.0, model.nv)
        tau = rng.normal(0.0, 1.0, n)
        states.append((q, v, tau))
    return states


@pytest.fixture(scope="session")
def scenario_out(tmp_path_factory):
    """Every shipped scenario run once by the C runtime; the folder of their logs."""
    from codegen.scenario import list_scenarios
    from codegen.sim.simulate import run_scenario

    out = tmp_path_factory.mktemp("out")
    for name in SHIPPED_MODELS:
        for ref in list_scenarios(name):
            run_scenario(ref, out_dir=out, progress=False)
    return out


@pytest.fixture(scope="session")
def fixture_build(tmp_path_factory):
    """The fixture model written, generated and compiled in a temporary folder."""
    root = tmp_path_factory.mktemp(fixture_models.NAME)
    model_file = fixture_models.write_fixture(root / fixture_models.NAME)
    folder = generate(model_file, destination=root / "generated")
    library = fixture_models.compile_shared(folder, root / "lib" / f"lib{fixture_models.NAME}.so")
    return model_file, folder, library


def make(*targets, **variables):
    """Run the project's Makefile as a user would (outside any make running this test)."""
    env = {k: v for k, v in os.environ.items() if k not in ("MAKEFLAGS", "MFLAGS", "MAKELEVEL")}
    command = ["make", "-C", str(REPO_ROOT), "--no-print-directory",
               *(f"{key}={value}" for key, value in variables.items()), *map(str, targets)]
    result = subprocess.run(command, capture_output=True, text=True, env=env, timeout=900)
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    return result.stdout


@pytest.fixture(scope="session")
def vendor(tmp_path_factory):
    """The own-robot walk in a temporary folder, as a user runs it: ``fbm new-model`` on the
    vendor-style URDF of fixture_models, make (generate, build), one SIL run of the first scenario."""
    from codegen.cli import main
    from codegen.sim.simulate import run_scenario

    root = tmp_path_factory.mktemp("own_robot")
    name = fixture_models.VENDOR_NAME
    urdf = fixture_models.write_vendor_urdf(root / "vendor")
    assert main(["new-model", name, "--urdf", str(urdf), "--into", str(root / "models")]) == 0
    folder = root / "models" / name
    build, generated = root / "build" / name, root / "generated" / name
    make(build / "fbm_sil", build / f"lib{name}.so", MODEL_DIRS=folder, GEN_DIR=root / "generated",
         BUILD_DIR=root / "build")
    scenario = folder / "scenarios" / "first.toml"
    metrics = run_scenario(scenario, out_dir=root / "out", progress=False, executable=build / "fbm_sil")
    model = load_model(folder)
    reference = fixture_models.pinocchio_reference(urdf, ("x", "y"), dict(model.locked), model.gravity)
    return SimpleNamespace(root=root, urdf=urdf, folder=folder, generated=generated, build=build,
                           scenario=scenario, metrics=metrics, model=model, reference=reference,
                           compiled=load_compiled(name, generated, build / f"lib{name}.so"))


@pytest.fixture(scope="session", params=ALL_MODELS)
def model(request):
    if request.param == fixture_models.NAME:
        return load_model(request.getfixturevalue("fixture_build")[0])
    return load_model(request.param)


@pytest.fixture(scope="session")
def generated_files(model, request):
    """(folder of the generated C, built shared library) of the model under test."""
    if model.name == fixture_models.NAME:
        return request.getfixturevalue("fixture_build")[1:]
    return generated_dir(model.name), REPO_ROOT / "build" / model.name / f"lib{model.name}.so"


@pytest.fixture(scope="session")
def symbolic(model):
    """Every generated function of the model, as CasADi SX functions (before code generation)."""
    pin_functions = pinocchio_functions(model)
    return {**derive(model, pin_functions), **derive_control(model, pin_functions)}


def random_control_inputs(model, count=N_STATES, seed=1):
    """Random inputs of the control laws: a state, a reference near the tip, momentum, gains."""
    rng = np.random.default_rng(seed)
    ref_model = NumericReference(model)
    out = []
    for q, v, _ in random_states(model, count, seed):
        p, R = ref_model.tip(q)
        axis = rng.normal(size=3)
        angle = rng.uniform(0.0, 0.2)
        R_d = pin.exp3(axis / np.linalg.norm(axis) * angle) @ R
        ref = np.concatenate([p + rng.normal(0, 0.01, 3), R_d.ravel(order="F"),
                              rng.normal(0, 0.1, 6), rng.normal(0, 0.5, 6)])
        sizes = dict(input_layout(model))
        mom_hold = rng.normal(0, 0.1, sizes["mom_hold"])
        gains = pack_gains(model, kp=rng.uniform(1e2, 2e4, 6), kd=rng.uniform(10, 200, 6),
                           kvs=rng.uniform(0, 20, model.k), kmc=rng.uniform(10, 200, sizes["mom_hold"]),
                           kl=rng.uniform(0.5, 5))
        vdot_b_meas = rng.normal(0, 0.1, model.k)
        out.append({"q_all": q, "v_all": v, "ref": ref, "mom_hold": mom_hold, "gains": gains,
                    "vdot_b_meas": vdot_b_meas})
    return out


@pytest.fixture(scope="session")
def compiled(model, generated_files):
    return load_compiled(model.name, *generated_files)


class NumericReference:
    """The same quantities computed with numeric Pinocchio, independently of the generator."""

    def __init__(self, model):
        self.model = model
        self.pm = model.pin_model
        self.data = self.pm.createData()
        self.ee = self.pm.getFrameId(model.ee_frame)
        self.base = self.pm.getFrameId(model.je_frame)

    def mass(self, q):
        M = pin.crba(self.pm, self.data, q)
        return np.triu(M) + np.triu(M, 1).T

    def bias(self, q, v):
        return pin.rnea(self.pm, self.data, q, v, np.zeros(self.pm.nv))

    def generalised_force(self, q, v, tau):
        m = self.model
        k = m.k
        spring = -m.base_stiffness * (q[:k] - m.q_rest[:k]) - m.base_damping * v[:k]
        return np.concatenate([spring, tau - m.arm_damping * v[k:]])

    def fd(self, q, v, tau):
        return pin.aba(self.pm, self.data, q, v, self.generalised_force(q, v, tau))

    def Je(self, q):
        pin.framesForwardKinematics(self.pm, self.data, q)
        J = pin.computeFrameJacobian(self.pm, self.data, q, self.ee, pin.LOCAL_WORLD_ALIGNED)
        R = self.data.oMf[self.base].rotation
        J_rel = np.vstack([R.T @ J[:3, self.model.k:], R.T @ J[3:, self.model.k:]])
        return J_rel[list(self.model.task_rows), :]

    def Hbm(self, q):
        return self.mass(q)[: self.model.k, self.model.k:]

    def A(self, q):
        return np.vstack([self.Je(q), self.Hbm(q)])

    def Jcom(self, q):
        return pin.jacobianCenterOfMass(self.pm, self.data, q)

    def tip(self, q):
        pin.framesForwardKinematics(self.pm, self.data, q)
        return self.data.oMf[self.ee].translation.copy(), self.data.oMf[self.ee].rotation.copy()

    def tip_relative(self, q):
        """Tip position relative to the je_frame, in its axes (for finite differences of J_e)."""
        pin.framesForwardKinematics(self.pm, self.data, q)
        b, e = self.data.oMf[self.base], self.data.oMf[self.ee]
        return b.rotation.T @ (e.translation - b.translation)


@pytest.fixture(scope="session")
def numeric(model):
    return NumericReference(model)
