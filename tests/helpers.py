"""What the tests share besides fixtures: the model lists, random states and inputs, a norm-wise
assertion, and the numeric Pinocchio reference of the generated terms."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import fixture_models
from codegen.contract import input_layout, pack_gains, plant_nominal, plant_slices
from codegen.paths import discover_models

#: Every model under models/ (each folder with a model.toml).
SHIPPED_MODELS = discover_models()
#: Every model the generic tests run on: the shipped ones and two kept outside models/, the 4R
#: arm on an x-y base and the vendor-style URDF taken through `fbm new-model` (a mount, a locked
#: gripper, a continuous joint; more null-space directions than flexible coordinates).
ALL_MODELS = SHIPPED_MODELS + [fixture_models.NAME, fixture_models.VENDOR_NAME]
#: Copies of planar3 with each other generation-time choice (fixture_models.PLANAR3_VARIANTS).
OPTION_MODELS = list(fixture_models.PLANAR3_VARIANTS)
N_STATES = 128


def require_built(path, command, newer_than=()):
    """``path`` if it is built (and not older than the files ``newer_than``); otherwise skip the
    test with the command that builds it, or fail under ``make test`` (``FBM_REQUIRE_BUILDS``
    set: there everything is built first, and a missing build is a failure, not a skip)."""
    path = Path(path)
    if not path.is_file():
        reason = f"{path} is not built: run `{command}`"
    elif any(Path(p).stat().st_mtime > path.stat().st_mtime for p in newer_than):
        reason = f"{path} is older than its sources: run `{command}`"
    else:
        return path
    if os.environ.get("FBM_REQUIRE_BUILDS"):
        pytest.fail(reason)
    pytest.skip(reason)


def model_named(name, request):
    """The validated model ``name``: shipped, or one the suite builds outside models/ (the
    ``build_outside`` and ``vendor`` fixtures)."""
    from codegen.model import load_model

    if name in fixture_models.OUTSIDE:
        return load_model(request.getfixturevalue("build_outside")(name)[0])
    if name == fixture_models.VENDOR_NAME:
        return request.getfixturevalue("vendor").model
    return load_model(name)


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
                           kl=rng.uniform(0.5, 5), sr_eps=10 ** rng.uniform(-4, 0), sr_lambda=10 ** rng.uniform(-4, 0),
                           sr_h=rng.uniform(0, 1))
        vdot_b_meas = rng.normal(0, 0.1, model.k)
        out.append({"q_all": q, "v_all": v, "ref": ref, "mom_hold": mom_hold, "gains": gains,
                    "vdot_b_meas": vdot_b_meas})
    plants = random_plants(model, count, seed + 1000)
    for inputs, plant in zip(out, plants):
        inputs["plant"] = plant
    return out


def random_plants(model, count, seed=0):
    """``count`` random ``plant`` inputs of ``fd_param`` (codegen.contract.plant_layout): scales
    within 20 % of 1, centres of mass moved by up to 2 cm, a payload up to 2 % of the total mass."""
    rng = np.random.default_rng(seed)
    total = sum(i.mass for i in model.pin_model.inertias)
    out = []
    for _ in range(count):
        p = plant_nominal(model)
        for name, sl in plant_slices(model).items():
            if name == "com_offset":
                p[sl] = rng.uniform(-0.02, 0.02, sl.stop - sl.start)
            elif name == "payload":
                p[sl] = rng.uniform(0.0, 0.02 * total)
            else:
                p[sl] = rng.uniform(0.8, 1.2, sl.stop - sl.start)
        out.append(p)
    return out


def nullspace_condition(reference, q):
    """Condition number of ``H_bm P_Je H_bm^T``, what the VS law inverts (k x k): it grows without
    bound at the dynamic singularity and amplifies rounding in every implementation alike, so VS
    is compared with its reference where it is below 1e5. ``reference``: a
    :class:`codegen.reference.controller.ReferenceController`."""
    model, k = reference.model, reference.model.k
    M = reference._mass(q)
    J_w, _, R_b, _, _ = reference._kinematics(q, np.zeros(model.nv))
    J = np.vstack([R_b.T @ J_w[:3, k:], R_b.T @ J_w[3:, k:]])[list(model.task_rows)]
    H = M[:k, k:]
    P = np.eye(model.n) - np.linalg.pinv(J) @ J
    return np.linalg.cond(H @ P @ H.T)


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

    def fd_param(self, q, v, tau, plant):
        """The forward dynamics of the plant ``plant`` (codegen.contract.plant_layout), from a copy
        of the numeric model whose inertias are rebuilt with Pinocchio's own Inertia."""
        m, s = self.model, {name: plant[sl] for name, sl in plant_slices(self.model).items()}
        pm = self.pm.copy()
        for j in range(1, pm.njoints):
            I = pm.inertias[j]
            b = j - 1
            pm.inertias[j] = pin.Inertia(I.mass * s["mass_scale"][b], I.lever + s["com_offset"][3 * b:3 * b + 3],
                                         I.inertia * s["inertia_scale"][b])
        frame = pm.frames[pm.getFrameId(m.ee_frame)]
        pm.inertias[frame.parentJoint] += pin.Inertia(float(s["payload"][0]), frame.placement.translation,
                                                      np.zeros((3, 3)))
        k = m.k
        spring = (-m.base_stiffness * s["stiffness_scale"] * (q[:k] - m.q_rest[:k])
                  - m.base_damping * s["damping_scale"] * v[:k])
        force = np.concatenate([spring, tau - m.arm_damping * s["joint_damping_scale"] * v[k:]])
        return pin.aba(pm, pm.createData(), q, v, force)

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


#: ``fbm`` in a fresh process, with some of ``codegen.paths``'s folders replaced first
#: (``NAME=PATH`` arguments before ``--``): a command run as a user runs it, on copies.
_FBM = """
import sys
from pathlib import Path
import codegen.paths as paths
split = sys.argv.index("--")
for name, value in (a.split("=", 1) for a in sys.argv[1:split]):
    setattr(paths, name, Path(value))
from codegen.cli import main
sys.exit(main(sys.argv[split + 1:]))
"""


def fbm_command(args, **folders):
    """The command line of ``fbm ARGS`` in a fresh Python, with ``codegen.paths`` folders
    replaced (``MODELS_DIR=...``, ``GENERATED_DIR=...``)."""
    import sys

    return [sys.executable, "-c", _FBM, *(f"{k}={v}" for k, v in folders.items()), "--", *map(str, args)]


def linked_model(folder, name="planar3"):
    """A model folder ``folder/<name>`` whose model file and URDF are links to the shipped ones
    (so its input hash is theirs: the built executable accepts it) and whose ``scenarios/`` is
    a copy, free to change. Returns the folder."""
    from codegen.paths import MODELS_DIR

    shipped = MODELS_DIR / name
    target = Path(folder) / name
    (target / "scenarios").mkdir(parents=True)
    for path in shipped.iterdir():
        if path.is_file():
            (target / path.name).symlink_to(path)
    for path in (shipped / "scenarios").glob("*.toml"):
        (target / "scenarios" / path.name).write_bytes(path.read_bytes())
    return target
