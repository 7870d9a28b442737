"""A model that is not shipped in models/: a 4R planar arm on a 2-DOF (x, y) flexible base.

It exists to show that a model is data, not code: the same pipeline derives, generates,
compiles and validates it with nothing specific to it.
"""

from __future__ import annotations

import subprocess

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


def compile_shared(generated, library):
    """Compile generated C into a shared library with the project's flags for generated code."""
    library.parent.mkdir(parents=True, exist_ok=True)
    source = generated / f"{NAME}.c"
    subprocess.run(["cc", "-std=c99", "-pedantic", "-Wall", "-Wextra", "-Werror",
                    "-Wno-unused-parameter", "-O1", "-fPIC", "-shared", str(source), "-o", str(library),
                    "-lm"], check=True)
    return library
