"""Models that are not shipped in models/, written, generated and compiled by the suite.

- ``fixture_xy4r``: a 4R planar arm on a 2-DOF (x, y) flexible base. It exists to show that a
  model is data, not code: the same pipeline derives, generates, compiles and validates it with
  nothing specific to it.
- Copies of planar3 with one generation-time choice changed (:data:`PLANAR3_VARIANTS`): every
  option of ``[control]`` other than the shipped models' defaults, and a non-zero gravity. The
  shipped models all use the defaults and zero gravity, so without these the other branches of
  the derivation would never be generated.
"""

from __future__ import annotations

import shutil
import subprocess

from codegen.paths import model_dir

NAME = "fixture_xy4r"
LINK = 0.25   # m, assumption for a test fixture
MASS = 0.8    # kg per link

_LINK_TEMPLATE = """
  <joint name="joint{i}" type="revolute">
    <parent link="{parent}"/>
    <child link="link{i}"/>
    <origin xyz="{offset} 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.1416" upper="3.1416" effort="10" velocity="20"/>
  </joint>
  <link name="link{i}">
    <inertial>
      <origin xyz="{half} 0 0" rpy="0 0 0"/>
      <mass value="{mass}"/>
      <inertia ixx="1e-4" ixy="0" ixz="0" iyy="{izz}" iyz="0" izz="{izz}"/>
    </inertial>
  </link>"""


def urdf_text():
    """The fixture's URDF: world -> base_x -> base_y (flexible) -> four revolute joints -> tip."""
    links = "".join(
        _LINK_TEMPLATE.format(i=i, parent="base_link" if i == 1 else f"link{i - 1}",
                              offset=0.0 if i == 1 else LINK, half=LINK / 2, mass=MASS,
                              izz=MASS * LINK**2 / 12)
        for i in range(1, 5))
    return f"""<?xml version="1.0"?>
<robot name="{NAME}">
  <link name="world"/>
  <joint name="base_x" type="prismatic">
    <parent link="world"/><child link="carriage"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-1" upper="1" effort="100" velocity="10"/>
  </joint>
  <link name="carriage">
    <inertial><origin xyz="0 0 0"/><mass value="2.0"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="base_y" type="prismatic">
    <parent link="carriage"/><child link="base_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" effort="100" velocity="10"/>
  </joint>
  <link name="base_link">
    <inertial><origin xyz="0 0 0"/><mass value="3.0"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>{links}
  <joint name="tip_joint" type="fixed">
    <parent link="link4"/><child link="tip"/>
    <origin xyz="{LINK} 0 0" rpy="0 0 0"/>
  </joint>
  <link name="tip"/>
</robot>
"""


MODEL_TOML = f"""name = "{NAME}"
urdf = "{NAME}.urdf"
gravity = [0.0, 0.0, 0.0]
angle_unit = "deg"

[base]
frame = "base_link"
joints = ["base_x", "base_y"]
stiffness = [400.0, 250.0]
damping = [2.0, 1.0]

[arm]
joints = ["joint1", "joint2", "joint3", "joint4"]
damping = [0.1, 0.1, 0.05, 0.05]
torque_limit = [20.0, 20.0, 10.0, 10.0]

[end_effector]
frame = "tip"
task = ["x", "y"]

[posture]
base = [0.0, 0.0]
arm = [10.0, 30.0, 40.0, 20.0]

[path]
direction = [-1.0, 0.0, 0.0]
length = 0.3

[control]
mc_task = ["y"]
mc_momentum = "coupling"
"""


def write_fixture(folder):
    """Write the fixture's URDF and model file into ``folder``; return the model file."""
    folder.mkdir(parents=True, exist_ok=True)
    (folder / f"{NAME}.urdf").write_text(urdf_text())
    (folder / "model.toml").write_text(MODEL_TOML)
    return folder / "model.toml"


#: name: (the choice changed, its value). The copy of planar3 is named ``name``.
PLANAR3_VARIANTS = {
    "planar3_eq37": ("zeta", "eq37"),
    "planar3_neglect": ("base_acceleration", "neglect"),
    "planar3_delayed": ("base_acceleration", "delayed"),
    "planar3_beta_n": ("nullspace", "beta_n"),
    # in the plane of the arm, with a component along the base's axis: it loads both rows of eq. 1
    "planar3_gravity": ("gravity", [1.5, -9.81, 0.0]),
}
#: Every model the suite builds outside models/.
OUTSIDE = (NAME, *PLANAR3_VARIANTS)


def write_planar3_variant(name, folder):
    """Write a copy of planar3 with the change of :data:`PLANAR3_VARIANTS` ``name`` into
    ``folder``; return its model file."""
    key, value = PLANAR3_VARIANTS[name]
    folder.mkdir(parents=True, exist_ok=True)
    shutil.copy(model_dir("planar3") / "planar3.urdf", folder / "planar3.urdf")
    text = (model_dir("planar3") / "model.toml").read_text()
    if key == "gravity":
        edit = ("gravity = [0.0, 0.0, 0.0]", f"gravity = {value}")
    else:  # the shipped file leaves every choice of [control] at its default
        edit = ('mc_momentum = "coupling"', f'mc_momentum = "coupling"\n{key} = "{value}"')
    for old, new in (('name = "planar3"', f'name = "{name}"'), edit):
        assert text.count(old) == 1, f"planar3's model.toml no longer has {old!r} once"
        text = text.replace(old, new)
    (folder / "model.toml").write_text(text)
    return folder / "model.toml"


def write(name, folder):
    """Write model ``name`` of :data:`OUTSIDE` into ``folder``; return its model file."""
    return write_fixture(folder) if name == NAME else write_planar3_variant(name, folder)


def compile_shared(generated, library):
    """Compile generated C into a shared library with the project's flags for generated code."""
    library.parent.mkdir(parents=True, exist_ok=True)
    source = generated / library.name.removeprefix("lib").replace(".so", ".c")
    subprocess.run(["cc", "-std=c99", "-pedantic", "-Wall", "-Wextra", "-Werror",
                    "-Wno-unused-parameter", "-O1", "-fPIC", "-shared", str(source), "-o", str(library),
                    "-lm"], check=True)
    return library
