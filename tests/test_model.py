"""Loading a model validates it: good models load, bad ones raise the documented errors."""

from __future__ import annotations

import shutil

import numpy as np
import pinocchio as pin
import pytest

from codegen.errors import DimensionError, ModelError, ModelFileError, ParameterError, UnknownNameError
from codegen.model import load_model
from codegen.paths import model_dir
from codegen.urdf_check import URDF_MAX_BYTES, URDF_MAX_LINKS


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
    # wrongly typed values: a typed error, not a TypeError
    ('angle_unit = "deg"', 'angle_unit = ["deg"]', ModelFileError, "angle_unit must be one of"),
    ('mc_task = ["y"]', 'mc_task = [["y"]]', ModelFileError, r"\[control\].mc_task must list"),
    ('mc_momentum = "coupling"', 'mc_momentum = [["x"]]', ModelFileError, r"\[control\].mc_momentum must be"),
    ("stiffness = [300.0]", "stiffness = [1" + "0" * 400 + "]", ModelFileError, "must be a list of finite numbers"),
    ("length = 0.5495", "length = 1" + "0" * 400, ParameterError, "must be a positive number"),
    # the folder names the model: a copy that keeps the name would run or overwrite the original
    ('name = "planar3"', 'name = "bad1"', ModelFileError, "name = 'bad1' but the model's folder is 'planar3'"),
]


@pytest.mark.parametrize("old,new,error,message", BAD_MODEL_FILES)
def test_bad_model_file_raises_a_typed_error_naming_the_problem(planar3_copy, old, new, error, message):
    _edit(planar3_copy / "model.toml", old, new)
    with pytest.raises(error, match=message):
        load_model(planar3_copy)


CONTROL = 'mc_momentum = "coupling"'
#: [control] options no shipped model uses, refused with the reason (one or more edits each).
BAD_CONTROL = [
    ([(CONTROL, CONTROL + '\nzeta = "eq99"')], r"\[control\]\.zeta must be one of \['eq21', 'eq37'\]"),
    ([(CONTROL, CONTROL + '\nbase_acceleration = "measured"')],
     r"\[control\]\.base_acceleration must be one of \['model', 'delayed', 'neglect'\]"),
    ([(CONTROL, CONTROL + '\nnullspace = "svd"')], r"\[control\]\.nullspace must be one of \['pinv', 'beta_n'\]"),
    ([(CONTROL, CONTROL + "\nzeta = 37")], r"\[control\]\.zeta must be one of"),
    # eq. 26 needs one redundant degree of freedom and one flexible coordinate
    ([('task = ["x", "y"]', 'task = ["y"]'), (CONTROL, CONTROL + '\nnullspace = "beta_n"')],
     r"nullspace = 'beta_n' needs n - m = 1 and k = 1"),
    ([(CONTROL, CONTROL + '\nsmoothing = "yes"')], r"unknown key 'smoothing' in \[control\]"),
]


@pytest.mark.parametrize("edits,message", BAD_CONTROL)
def test_bad_control_option_is_refused_naming_it(planar3_copy, edits, message):
    for old, new in edits:
        _edit(planar3_copy / "model.toml", old, new)
    with pytest.raises(ModelFileError, match=message):
        load_model(planar3_copy)


def test_beta_n_is_refused_with_two_flexible_coordinates(tmp_path):
    import fixture_models

    model_file = fixture_models.write_fixture(tmp_path / fixture_models.NAME)
    _edit(model_file, 'mc_momentum = "coupling"', 'mc_momentum = "coupling"\nnullspace = "beta_n"')
    with pytest.raises(ModelFileError, match=r"needs n - m = 1 and k = 1"):
        load_model(model_file)


BAD_URDFS = [
    ('<mass value="1.0"/>', '<mass value="0.0"/>', ParameterError, "positive mass"),
    ('<mass value="1.0"/>', '<mass value="-2.0"/>', ParameterError, "positive mass"),
    ('<joint name="joint2" type="revolute">', '<joint name="joint2" type="floating">', ModelError,
     "only one-degree-of-freedom joints are supported .* declare those axes as a \\[mount\\]"),
    ("</robot>", "", ModelFileError, "not well-formed XML: no element found: line"),
    ('<parent link="link1"/>', '<parent link="no_such_link"/>', ModelFileError, "cannot build a Pinocchio model"),
    # every number that enters the dynamics, checked as read (urdfdom would take these as 0)
    ('izz="1.875e-3"', 'izz="nan"', ModelFileError, r"link 'link1' <inertial> <inertia izz='nan'>: expected a finite"),
    ('<mass value="1.0"/>', '<mass value="nan"/>', ModelFileError, r"link 'link1' <inertial> <mass value='nan'>"),
    ('<mass value="1.0"/>', '<mass value="inf"/>', ModelFileError, r"<mass value='inf'>: expected a finite"),
    ('<mass value="1.0"/>', '<mass value="heavy"/>', ModelFileError, r"<mass value='heavy'>: expected a finite"),
    ('<mass value="1.0"/>', '<mass value="1e999"/>', ModelFileError, r"<mass value='1e999'>: expected a finite"),
    ('<mass value="1.0"/>', '<mass value="1_0"/>', ModelFileError, r"<mass value='1_0'>: expected a finite"),
    ('<mass value="1.0"/>', '<mass/>', ModelFileError, r"link 'link1' <inertial> <mass> lacks the attribute 'value'"),
    ('izz="1.875e-3"/>', '/>', ModelFileError, r"<inertia> lacks the attribute 'izz'"),
    ('<origin xyz="0.06 0 0" rpy="0 0 0"/>', '<origin xyz="0.06 0" rpy="0 0 0"/>', ModelFileError,
     r"link 'link1' <inertial> <origin xyz='0.06 0'>: expected 3 finite"),
    ('<origin xyz="0.15 0 0" rpy="0 0 0"/>', '<origin xyz="0.15 0 0" rpy="0 nan 0"/>', ModelFileError,
     r"joint 'joint2' <origin rpy='0 nan 0'>"),
    # a zero axis moves nothing: a singular mass matrix
    ('<axis xyz="0 0 1"/>', '<axis xyz="0 0 0"/>', ParameterError, r"joint 'joint1' <axis xyz='0 0 0'>: the axis must be a non-zero"),
    ('<axis xyz="0 0 1"/>', '<axis xyz="0 0 z"/>', ModelFileError, r"joint 'joint1' <axis xyz='0 0 z'>"),
    # inertias no rigid body has
    ('ixx="1e-5" ixy="0" ixz="0" iyy="1.875e-3" iyz="0" izz="1.875e-3"',
     'ixx="1e-5" ixy="0" ixz="0" iyy="1.875e-3" iyz="0" izz="4e-3"', ParameterError,
     r"link 'link1' <inertial> <inertia>: the principal moments .* break the triangle inequality"),
    ('ixx="1e-5" ixy="0" ixz="0" iyy="1.875e-3"', 'ixx="-1e-5" ixy="0" ixz="0" iyy="1.875e-3"', ParameterError,
     r"link 'link1' <inertial> <inertia>: not positive definite"),
    ('ixx="1e-5" ixy="0" ixz="0" iyy="1.875e-3"', 'ixx="1e-5" ixy="0.01" ixz="0" iyy="1.875e-3"', ParameterError,
     "not positive definite"),
    ('ixx="1e-5" ixy="0" ixz="0" iyy="1.875e-3" iyz="0" izz="1.875e-3"',
     'ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"', ParameterError, "not positive definite"),
    ('<robot name="planar3">', '<model name="planar3">', ModelFileError, "not well-formed XML"),
]


@pytest.mark.parametrize("old,new,error,message", BAD_URDFS)
def test_bad_urdf_raises_a_typed_error(planar3_copy, old, new, error, message):
    _edit(planar3_copy / "planar3.urdf", old, new)
    with pytest.raises(error, match=message):
        load_model(planar3_copy)


def test_urdf_with_a_massless_inertial_is_refused(planar3_copy):
    # mass 0 with link1's inertia: no rigid body has inertia without mass
    _edit(planar3_copy / "planar3.urdf", '<mass value="1.0"/>', '<mass value="0"/>')
    with pytest.raises(ParameterError, match=r"link 'link1' <inertial> <mass value='0'>: a link with an "
                                             r"<inertial> needs a positive mass, or a mass of 0 with a zero inertia"):
        load_model(planar3_copy)


def test_urdf_with_a_massless_link_written_out_is_read_as_one_without_inertial(planar3_copy):
    # vendor URDFs write a massless link as mass 0 and a zero inertia (the Panda's link8): the
    # same model as that link without <inertial>
    urdf = planar3_copy / "planar3.urdf"
    text = urdf.read_text()
    _edit(urdf, "</robot>", '<link name="flange"><inertial><mass value="0"/><origin xyz="0 0 0"/>'
          '<inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial></link>'
          '<joint name="to_flange" type="fixed"><parent link="link3"/><child link="flange"/></joint></robot>')
    with_inertial = load_model(planar3_copy)
    urdf.write_text(text.replace("</robot>", '<link name="flange"/><joint name="to_flange" type="fixed">'
                                 '<parent link="link3"/><child link="flange"/></joint></robot>'))
    without = load_model(planar3_copy)
    q = np.array([0.01, 0.3, -0.2, 0.5])
    assert np.array_equal(pin.crba(with_inertial.pin_model, with_inertial.pin_model.createData(), q),
                          pin.crba(without.pin_model, without.pin_model.createData(), q))


def test_a_plate_at_the_triangle_bound_is_accepted(planar3_copy):
    # a thin plate has I_z = I_x + I_y exactly; written to six digits it may miss by rounding
    _edit(planar3_copy / "planar3.urdf", 'ixx="1e-5" ixy="0" ixz="0" iyy="1.875e-3" iyz="0" izz="1.875e-3"',
          'ixx="1.23457e-3" ixy="0" ixz="0" iyy="6.54321e-4" iyz="0" izz="1.88889e-3"')
    assert load_model(planar3_copy).name == "planar3"


def test_a_non_unit_axis_is_normalised_like_its_unit_one(planar3_copy):
    # Pinocchio normalises the axis (only a zero axis is refused): the same mass matrix
    q = load_model("planar3").q_rest
    _edit(planar3_copy / "planar3.urdf", '<axis xyz="0 0 1"/>', '<axis xyz="0 0 2.5"/>')
    import pinocchio as pin
    m_scaled, m_unit = load_model(planar3_copy), load_model("planar3")
    M = [pin.crba(m.pin_model, m.pin_model.createData(), q) for m in (m_scaled, m_unit)]
    np.testing.assert_allclose(M[0], M[1], rtol=1e-15, atol=1e-18)


def test_a_joint_that_moves_no_inertia_gives_a_singular_mass_matrix(planar3_copy):
    # joint3 turns link3 about the z axis through link3's own centre of mass, which is a point
    # mass in z (a needle along z): no inertia about the axis, nothing for the torque to move
    _edit(planar3_copy / "planar3.urdf",
          '<origin xyz="0.050772 0 0" rpy="0 0 0"/>\n      <mass value="0.3"/>\n      '
          '<inertia ixx="1e-5" ixy="0" ixz="0" iyy="2.578e-4" iyz="0" izz="2.578e-4"/>',
          '<origin xyz="0 0 0" rpy="0 0 0"/>\n      <mass value="0.3"/>\n      '
          '<inertia ixx="1e-3" ixy="0" ixz="0" iyy="1e-3" iyz="0" izz="1e-30"/>')
    with pytest.raises(ParameterError, match="mass matrix at the rest posture is singular .* joint 'joint3'"):
        load_model(planar3_copy)


def test_a_urdf_beyond_the_size_limit_is_refused_before_it_is_parsed(planar3_copy):
    urdf = planar3_copy / "planar3.urdf"
    text = urdf.read_text()
    padding = "<!-- " + "x" * (URDF_MAX_BYTES - len(text)) + " -->\n"
    urdf.write_text(text.replace("</robot>", padding + "</robot>"))
    with pytest.raises(ModelFileError, match=f"a URDF may have at most {URDF_MAX_BYTES} bytes"):
        load_model(planar3_copy)


def test_a_urdf_with_too_many_links_is_refused(planar3_copy):
    fixed = "".join(f'<joint name="f{i}" type="fixed"><parent link="tip"/><child link="x{i}"/></joint>'
                    f'<link name="x{i}"/>' for i in range(URDF_MAX_LINKS))
    shipped = (planar3_copy / "planar3.urdf").read_text().count("<link ")
    _edit(planar3_copy / "planar3.urdf", "</robot>", fixed + "</robot>")
    with pytest.raises(ModelFileError, match=f"planar3.urdf has {URDF_MAX_LINKS + shipped} links; at most "
                                             f"{URDF_MAX_LINKS} are read"):
        load_model(planar3_copy)


@pytest.mark.parametrize("name", ["model.toml", "planar3.urdf"])
def test_a_file_that_is_not_utf8_is_refused(planar3_copy, name):
    path = planar3_copy / name
    path.write_bytes(path.read_bytes().replace(b"planar3:", b"planar3\xff\xfe:", 1))
    error = "not UTF-8 text" if name == "model.toml" else "not well-formed XML"
    with pytest.raises(ModelFileError, match=error):
        load_model(planar3_copy)


WRONG_TYPES = ['["x"]', '[["x"]]', "{ a = 1 }", "true", '"text"', "1", "[]", "1" + "0" * 400, "nan"]


def _values(doc, prefix=()):
    for key, value in doc.items():
        if isinstance(value, dict):
            yield from _values(value, prefix + (key,))
        else:
            yield prefix + (key,)


def test_every_key_with_every_wrong_type_gives_a_model_error(planar3_copy):
    # a TOML value of the wrong type anywhere: a ModelError naming the problem, never a
    # TypeError, OverflowError or KeyError
    import tomllib
    original = (planar3_copy / "model.toml").read_text()
    accepted = set()
    for path in _values(tomllib.loads(original)):
        for wrong in WRONG_TYPES:
            (planar3_copy / "model.toml").write_text(_replaced(original, path, wrong))
            try:
                load_model(planar3_copy)
                accepted.add((".".join(path), wrong))
            except ModelError:
                pass
    # the replacements that are valid values: a positive length, rows of the task, an axis
    assert accepted == {("path.length", "1"), ("control.mc_task", '["x"]'), ("control.mc_task", "[]"),
                        ("control.mc_momentum", '["x"]')}


def _replaced(text, path, value):
    """The model file with the entry ``path`` (section, key) set to the TOML ``value``."""
    section, key = (("",) + path)[-2:]
    lines, current = [], ""
    for line in text.splitlines():
        stripped = line.split("#")[0].strip()
        if stripped.startswith("["):
            current = stripped.strip("[]")
        elif current == section and stripped.split("=")[0].strip() == key and "=" in stripped:
            line = f"{key} = {value}"
        lines.append(line)
    return "\n".join(lines) + "\n"


def test_missing_model_file_is_reported(tmp_path):
    with pytest.raises(ModelFileError, match="model file not found"):
        load_model(tmp_path / "nothing")


def test_model_errors_are_value_errors():
    for error in (ModelFileError, UnknownNameError, ParameterError, DimensionError):
        assert issubclass(error, ModelError) and issubclass(error, ValueError)
