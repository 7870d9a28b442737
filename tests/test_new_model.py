"""Bring your own robot: a vendor-style URDF (fixed joints, a gripper, meshes, a continuous
joint) through ``fbm new-model``, generation, the build and a SIL run with no edit, the
generated functions against numeric Pinocchio built independently of the tool."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import fixture_models as fx
from codegen.emit.generate import generate
from codegen.errors import ModelError
from codegen.logs import load_run
from codegen.new_model import new_model
from codegen.reference.loop import ReferenceLoop
from codegen.scenario import load_scenario

from helpers import assert_rel

NAME = fx.VENDOR_NAME
FINGERS = ("finger_left_joint", "finger_right_joint")
# The walk itself (new-model, make, one SIL run) is the session fixture `vendor` of conftest.py.


def test_new_model_reads_what_the_urdf_says_and_guesses_the_rest(vendor):
    m = vendor.model
    assert (vendor.folder / f"{NAME}.urdf").read_bytes() == vendor.urdf.read_bytes()  # used as it is
    assert m.flexible_joints == ("mount_x", "mount_y")
    assert m.actuated_joints == tuple(j[0] for j in fx.VENDOR_JOINTS)   # the continuous joint included
    assert [name for name, _ in m.locked] == list(FINGERS)                # the gripper, off the chain
    assert (m.ee_frame, m.je_frame, m.task) == ("tool0", "base_link", ("x", "y", "z"))
    np.testing.assert_allclose(m.torque_limit, [150.0, 150.0, 150.0, 28.0, 28.0, 28.0])  # URDF effort
    np.testing.assert_allclose(m.arm_damping, 0.2)                                       # <dynamics>
    # the mount's springs give the 2 Hz base mode the README states, with the mass the robot has
    total = pin.computeTotalMass(m.pin_model)
    np.testing.assert_allclose(m.base_stiffness, total * (2 * np.pi * 2.0) ** 2, rtol=2e-3)


def test_every_assumption_of_the_model_file_is_listed_in_the_readme(vendor):
    readme = (vendor.folder / "README.md").read_text()
    listed = [row.split("|")[1].strip().strip("`") for row in readme.splitlines() if row.startswith("| `")]
    section, marked = "", []
    for line in (vendor.folder / "model.toml").read_text().splitlines():
        if line.startswith("["):
            section = line.split("]")[0] + "]"
        elif "(assumption" in line and not line.startswith("#"):
            key = line.split("=")[0].strip().strip('"')
            marked.append(f"{section}.{key}" if section else key)
    assert len(marked) >= 10
    for key in marked:
        assert key in listed or key.split(".")[0] in listed, f"{key} is an assumption the README does not list"
    assert "scenarios/first.toml [gains]" in listed


def _states(model, count=24, seed=5):
    rng = np.random.default_rng(seed)
    for _ in range(count):
        q = np.concatenate([rng.uniform(-0.05, 0.05, model.k), rng.uniform(-np.pi, np.pi, model.n)])
        yield q, rng.normal(size=model.nv), rng.normal(size=model.n)


def test_generated_functions_match_numeric_pinocchio(vendor):
    """mass, bias, fd, tip and J_e of the compiled C against appendModel + buildReducedModel on
    the vendor URDF as Pinocchio reads it (the continuous joint as (cos, sin))."""
    m, ref, f = vendor.model, vendor.reference, vendor.compiled
    data = ref.createData()
    tip, base, k = ref.getFrameId("tool0"), ref.getFrameId("base_link"), m.k
    for q, v, tau in _states(m):
        qr = fx.reference_configuration(ref, q)
        M = pin.crba(ref, data, qr)
        M = np.triu(M) + np.triu(M, 1).T
        assert_rel(np.array(f["mass"](q)), M, 1e-12, "mass")
        assert_rel(np.array(f["bias"](q, v)).ravel(), pin.rnea(ref, data, qr, v, np.zeros(m.nv)), 1e-12, "bias")
        force = np.concatenate([-m.base_stiffness * q[:k] - m.base_damping * v[:k], tau - m.arm_damping * v[k:]])
        assert_rel(np.array(f["fd"](q, v, tau)).ravel(), pin.aba(ref, data, qr, v, force), 1e-10, "fd")
        pin.framesForwardKinematics(ref, data, qr)
        p, R = (np.array(x) for x in f["tip"](q))
        assert_rel(p.ravel(), data.oMf[tip].translation, 1e-12, "tip position")
        assert_rel(R, data.oMf[tip].rotation, 1e-12, "tip rotation")
        J = pin.computeFrameJacobian(ref, data, qr, tip, pin.LOCAL_WORLD_ALIGNED)[:3, k:]
        assert_rel(np.array(f["Je"](q)), data.oMf[base].rotation.T @ J, 1e-12, "J_e")


def test_the_sil_run_completes_and_matches_the_python_loop(vendor):
    metrics = vendor.metrics
    assert metrics["status"] == "completed" and metrics["saturations"] == 0
    assert metrics["max_tip_error"] < 1e-3                                 # m: the tip followed the path
    run = load_run(f"{NAME}/first", vendor.root / "out")
    expected = ReferenceLoop(load_scenario(vendor.scenario)).run(1.0)
    n = len(expected["t"])
    for name in ("q", "v"):
        err = np.abs(run.stack(name)[:n] - expected[name]).max()
        assert err < 1e-8, f"{name} differs from the Python loop by {err:.2e}"


def test_the_derived_urdf_is_written_and_regeneration_is_byte_identical(vendor, tmp_path):
    assert (vendor.generated / f"{NAME}.urdf").read_text() == vendor.model.urdf_text
    fresh = generate(vendor.folder, destination=tmp_path / NAME)
    for path in sorted(vendor.generated.iterdir()):
        assert (fresh / path.name).read_bytes() == path.read_bytes(), path.name


def test_new_model_refuses_a_taken_name_and_leaves_nothing_on_a_bad_urdf(vendor, tmp_path):
    with pytest.raises(ModelError, match="exists: choose another name"):
        new_model(NAME, vendor.urdf, into=vendor.folder.parent)
    bad = tmp_path / "bad.urdf"
    bad.write_text(vendor.urdf.read_text().replace('type="prismatic"', 'type="floating"', 1))
    with pytest.raises(ModelError, match="is of type 'floating': the tool handles revolute"):
        new_model("broken", bad, into=tmp_path / "models")
    assert not (tmp_path / "models" / "broken").exists()
    assert not list((tmp_path / "models").glob(".new-*"))
    with pytest.raises(ModelError, match="--mount takes distinct axes"):
        new_model("other", vendor.urdf, into=tmp_path / "models", mount_axes=("x", "w"))
