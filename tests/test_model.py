"""Loading a model validates it: good models load, bad ones raise the documented errors."""

from __future__ import annotations

import shutil

import numpy as np
import pytest

from codegen.errors import DimensionError, ModelError, ModelFileError, ParameterError, UnknownNameError
from codegen.model import load_model
from codegen.paths import model_dir


def test_planar3_loads_with_the_paper_posture():
    m = load_model("planar3")
    assert (m.k, m.n, m.m) == (1, 3, 2)
    assert m.flexible_joints == ("base_x",)
    assert m.actuated_joints == ("joint1", "joint2", "joint3")
    np.testing.assert_allclose(np.degrees(m.q_rest[1:]), [0.0, 20.0, 20.0])
    np.testing.assert_allclose(m.arm_damping, [0.05, 0.05, 0.05])


@pytest.fixture
def planar3_copy(tmp_path):
    dst = tmp_path / "planar3"
    shutil.copytree(model_dir("planar3"), dst)
    return dst


def _edit(path, old, new):
    text = path.read_text()
    assert old in text, f"fixture edit: {old!r} not in {path.name}"
    path.write_text(text.replace(old, new, 1))


BAD_MODEL_FILES = [
    ('joints = ["joint1", "joint2", "joint3"]', 'joints = ["joint1", "joint2", "elbow"]',
     UnknownNameError, "unknown joint 'elbow'"),
    ('frame = "tip"', 'frame = "gripper"', UnknownNameError, "unknown frame 'gripper'"),
    ("stiffness = [300.0]", "stiffness = [0.0]", ParameterError, r"\[base\].stiffness must be positive"),
    ("stiffness = [300.0]", "stiffness = [-5.0]", ParameterError, "must be positive"),
    ("damping = [1.0]", "damping = [-1.0]", ParameterError, r"\[base\].damping must be non-negative"),
    ("torque_limit = [5.0, 5.0, 5.0]", "torque_limit = [5.0, 5.0]", DimensionError,
     r"\[arm\].torque_limit has 2 entries, expected 3"),
    ("arm = [0.0, 20.0, 20.0]", "arm = [0.0, 20.0]", DimensionError, r"\[posture\].arm has 2 entries"),
    ("gravity = [0.0, 0.0, 0.0]", "gravity = [0.0, 0.0]", DimensionError, "gravity has 2 entries"),
    ('task = ["x", "y"]', 'task = ["x", "y", "wz"]', DimensionError, "m \\+ k = 3 \\+ 1"),
    ('task = ["x", "y"]', 'task = ["x", "q"]', ModelFileError, r"\[end_effector\].task must be"),
    ("[path]", "[path]\nspeed = 3", ModelFileError, r"unknown key 'speed' in \[path\]"),
    ("length = 0.5495", "", ModelFileError, r"missing key 'length' in \[path\]"),
    ("length = 0.5495", "length = -1.0", ParameterError, r"\[path\].length must be a positive number"),
    ("stiffness = [300.0]", 'stiffness = "stiff"', ModelFileError, "must be a list of finite numbers"),
    ("stiffness = [300.0]", "stiffness = [300.0", ModelFileError, "malformed TOML"),
    ('joints = ["base_x"]', 'joints = []', ModelFileError, "must be a non-empty list of names"),
    ('joints = ["joint1", "joint2", "joint3"]', 'joints = ["joint2", "joint1", "joint3"]',
     ModelError, "tree order"),
    ('joints = ["joint1", "joint2", "joint3"]', 'joints = ["joint1", "joint2"]', ModelError,
     "'joint3' of planar3.urdf is in neither"),
    ('name = "planar3"', 'name = "Planar 3"', ModelFileError, "lower-case C identifier"),
    ('name = "planar3"', 'name = "planar4"', ModelFileError, "the model's folder is 'planar3'"),
    ('angle_unit = "deg"', 'angle_unit = "grad"', ModelFileError, "angle_unit must be one of"),
    ('urdf = "planar3.urdf"', 'urdf = "missing.urdf"', ModelFileError, "URDF not found"),
]


@pytest.mark.parametrize("old,new,error,message", BAD_MODEL_FILES)
def test_bad_model_file_raises_a_typed_error_naming_the_problem(planar3_copy, old, new, error, message):
    _edit(planar3_copy / "model.toml", old, new)
    with pytest.raises(error, match=message):
        load_model(planar3_copy)


BAD_URDFS = [
    ('<mass value="1.0"/>', '<mass value="0.0"/>', ParameterError, "positive mass"),
    ('<mass value="1.0"/>', '<mass value="-2.0"/>', ParameterError, "positive mass"),
    ('<joint name="joint2" type="revolute">', '<joint name="joint2" type="floating">', ModelError,
     "only one-degree-of-freedom joints are supported .* declare those axes as a \\[mount\\]"),
    ("</robot>", "", ModelFileError, "not a URDF: malformed XML"),
]


@pytest.mark.parametrize("old,new,error,message", BAD_URDFS)
def test_bad_urdf_raises_a_typed_error(planar3_copy, old, new, error, message):
    _edit(planar3_copy / "planar3.urdf", old, new)
    with pytest.raises(error, match=message):
        load_model(planar3_copy)


def test_missing_model_file_is_reported(tmp_path):
    with pytest.raises(ModelFileError, match="model file not found"):
        load_model(tmp_path / "nothing")


def test_model_errors_are_value_errors():
    for error in (ModelFileError, UnknownNameError, ParameterError, DimensionError):
        assert issubclass(error, ModelError) and issubclass(error, ValueError)
