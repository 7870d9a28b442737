"""A vendor URDF used as it is: the mount, locked and continuous joints that the model file adds
(codegen/urdf.py), against the same model built the Pinocchio way (appendModel and
buildReducedModel on the URDF as Pinocchio reads it)."""

from __future__ import annotations

import json

import numpy as np
import pinocchio as pin
import pytest

import fixture_models as fx
from codegen.errors import ModelError, ModelFileError, ParameterError, UnknownNameError
from codegen.model import load_model

ARM = ["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint", "wrist_2_joint"]
LOCKED = {"wrist_3_joint": 30.0, "finger_left_joint": 0.02, "finger_right_joint": 0.01}  # deg, m, m
PLATFORM = (5.0, (0.1, 0.1, 0.2))


def _model_toml(axes, locked=LOCKED, extra=""):
    k = len(axes)
    task = ["x", "y", "z"][: 5 - k]  # m + k <= n = 5
    locked_lines = "\n".join(f"{name} = {value}" for name, value in locked.items())
    return f"""name = "acme6"
urdf = "acme6.urdf"
gravity = [0.0, 0.0, -9.81]
angle_unit = "deg"

[mount]
axes = {json.dumps(list(axes))}
stiffness = {[3000.0 + 100 * i for i in range(k)]}
damping = {[10.0] * k}
mass = {PLATFORM[0]}
inertia = {list(PLATFORM[1])}

[base]
frame = "base_link"

[arm]
joints = {json.dumps(ARM)}
damping = [0.2, 0.2, 0.2, 0.2, 0.2]
torque_limit = [150.0, 150.0, 150.0, 28.0, 28.0]

[locked]
{locked_lines}

[end_effector]
frame = "tool0"
task = {json.dumps(task)}

[posture]
base = {[0.0] * k}
arm = [10.0, 20.0, -30.0, 40.0, 15.0]

[path]
direction = [-1.0, 0.0, 0.0]
length = 0.2
{extra}"""


def _write(tmp_path, text):
    folder = tmp_path / "acme6"
    fx.write_vendor_urdf(folder)
    (folder / "model.toml").write_text(text)
    return folder


@pytest.mark.parametrize("axes", [("x", "y"), ("rz",), ("z", "rx", "ry")])
def test_the_derived_model_is_pinocchios_append_and_reduce(tmp_path, axes):
    model = load_model(_write(tmp_path, _model_toml(axes)))
    locked_si = {name: np.radians(v) if name == "wrist_3_joint" else v for name, v in LOCKED.items()}
    reference = fx.pinocchio_reference(tmp_path / "acme6" / "acme6.urdf", axes, locked_si, model.gravity,
                                       PLATFORM)
    pm = model.pin_model
    assert list(pm.names) == list(reference.names)
    assert (pm.nq, pm.nv, reference.nv) == (pm.nv, len(axes) + 5, len(axes) + 5)  # continuous: one angle
    assert reference.nq == reference.nv + 1                                       # Pinocchio's: (cos, sin)
    data, ref_data = pm.createData(), reference.createData()
    rng = np.random.default_rng(3)
    for _ in range(20):
        q = np.concatenate([rng.uniform(-0.1, 0.1, len(axes)), rng.uniform(-np.pi, np.pi, 5)])
        v, a = rng.normal(size=pm.nv), rng.normal(size=pm.nv)
        q_ref = fx.reference_configuration(reference, q)
        np.testing.assert_allclose(pin.crba(pm, data, q), pin.crba(reference, ref_data, q_ref), atol=1e-12)
        np.testing.assert_allclose(pin.rnea(pm, data, q, v, a), pin.rnea(reference, ref_data, q_ref, v, a),
                                   rtol=1e-12, atol=1e-10)
        pin.framesForwardKinematics(pm, data, q)
        pin.framesForwardKinematics(reference, ref_data, q_ref)
        for frame in ("tool0", "base_link", "finger_left", "gripper_base"):
            np.testing.assert_allclose(data.oMf[pm.getFrameId(frame)].homogeneous,
                                       ref_data.oMf[reference.getFrameId(frame)].homogeneous, atol=1e-12)
    assert pin.computeTotalMass(pm) == pytest.approx(pin.computeTotalMass(reference))


def test_the_vendor_urdf_is_used_as_it_is(tmp_path):
    folder = _write(tmp_path, _model_toml(("x", "y")))
    before = (folder / "acme6.urdf").read_bytes()
    model = load_model(folder)
    assert (folder / "acme6.urdf").read_bytes() == before
    assert model.flexible_joints == ("mount_x", "mount_y") and model.actuated_joints == tuple(ARM)
    assert model.joint_kinds == ("prismatic",) * 2 + ("revolute",) * 5
    assert dict(model.locked)["wrist_3_joint"] == pytest.approx(np.radians(30.0))
    assert "mesh" in model.urdf_text and 'type="continuous"' not in model.urdf_text
    np.testing.assert_allclose(model.base_stiffness, [3000.0, 3100.0])


def test_shipped_models_use_their_urdf_as_it_is():
    for name in ("planar3", "jemrms_sfa"):
        assert load_model(name).urdf_text is None


BAD = [
    ('axes = ["x", "y"]', 'axes = ["x", "q"]', ModelFileError, r"\[mount\].axes must list distinct axes"),
    ('axes = ["x", "y"]', 'axes = ["x", "x"]', ModelFileError, r"\[mount\].axes must list distinct axes"),
    ("stiffness = [3000.0, 3100.0]", "stiffness = [3000.0]", ModelError, r"\[mount\].stiffness has 1 entries"),
    ("stiffness = [3000.0, 3100.0]", "stiffness = [3000.0, 0.0]", ParameterError, "must be positive"),
    ("mass = 5.0", "mass = -1.0", ParameterError, r"\[mount\].mass must be a non-negative"),
    ("mass = 5.0", "mass = 0.0", ParameterError, "needs a positive \\[mount\\].mass"),
    ("wrist_3_joint = 30.0", "wrist_9_joint = 30.0", UnknownNameError, "unknown joint 'wrist_9_joint'"),
    ("wrist_3_joint = 30.0", "tool0_joint = 30.0", ModelError, "of type 'fixed'; only revolute"),
    ("wrist_3_joint = 30.0", 'wrist_3_joint = "closed"', ModelFileError, r"\[locked\].wrist_3_joint must be"),
    ("wrist_3_joint = 30.0", "elbow_joint = 30.0", ModelError, "'elbow_joint' is in \\[locked\\] and in \\[arm\\]"),
    ("finger_right_joint = 0.01\n", "", ModelError, "'finger_right_joint' .* or hold it at a value in \\[locked\\]"),
    ('[base]\nframe = "base_link"', '[base]\nframe = "base_link"\njoints = ["wrist_3_joint"]', ModelFileError,
     "missing key 'stiffness' in \\[base\\]"),
]


@pytest.mark.parametrize("old,new,error,message", BAD)
def test_bad_mount_or_locked_joints_are_refused_with_what_to_write(tmp_path, old, new, error, message):
    text = _model_toml(("x", "y"))
    assert old in text
    with pytest.raises(error, match=message):
        load_model(_write(tmp_path, text.replace(old, new, 1)))


def test_a_model_without_mount_needs_its_flexible_joints(tmp_path):
    text = _model_toml(("x", "y"))
    start, end = text.index("[mount]"), text.index("[base]")
    with pytest.raises(ModelFileError, match=r"missing key 'joints' in \[base\] \(or declare .* \[mount\]\)"):
        load_model(_write(tmp_path, text[:start] + text[end:]))


def test_a_mount_name_already_in_the_urdf_is_refused(tmp_path):
    folder = _write(tmp_path, _model_toml(("x", "y")))
    urdf = folder / "acme6.urdf"
    urdf.write_text(urdf.read_text().replace('"flange"', '"mount_ground"'))
    with pytest.raises(ModelError, match="already has a joint or link named 'mount_ground'"):
        load_model(folder)
