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


# --- A vendor-style URDF, used as it is: fixed joints, a gripper, meshes, a continuous joint ---

VENDOR_NAME = "acme6"
#: The arm's joints: name, type, axis, origin (xyz from the parent), limits (rad), mass of the
#: link it moves (kg), length of that link along z (m). Assumptions for a test fixture: a 6-joint
#: arm of about 1 m reach, upright when every joint is at 0 (a singular posture for the tip).
VENDOR_JOINTS = (
    ("shoulder_pan_joint", "continuous", "0 0 1", "0 0 0.12", None, 3.5, 0.12),
    ("shoulder_lift_joint", "revolute", "0 1 0", "0 0.13 0.12", (-3.1, 3.1), 8.0, 0.42),
    ("elbow_joint", "revolute", "0 1 0", "0 -0.12 0.42", (-2.9, 2.9), 2.3, 0.39),
    ("wrist_1_joint", "revolute", "0 1 0", "0 0.1 0.39", (-3.1, 3.1), 1.2, 0.1),
    ("wrist_2_joint", "revolute", "0 0 1", "0 0 0.1", (-3.1, 3.1), 1.2, 0.1),
    ("wrist_3_joint", "revolute", "0 1 0", "0 0.09 0.1", (-3.1, 3.1), 0.3, 0.05),
)


def _vendor_link(name, mass, length, mesh=True):
    visual = (f'<visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry>'
              f'<mesh filename="package://acme_description/meshes/visual/{name}.dae" scale="0.001 0.001 0.001"/>'
              f'</geometry><material name="acme_grey"><color rgba="0.7 0.7 0.7 1.0"/></material></visual>'
              f'<collision><geometry><mesh filename="package://acme_description/meshes/collision/{name}.stl"/>'
              f'</geometry></collision>') if mesh else ""
    i_axial, i_lateral = 0.5 * mass * 0.05**2, mass * (3 * 0.05**2 + length**2) / 12
    return (f'  <link name="{name}">{visual}<inertial><origin xyz="0 0 {length / 2}" rpy="0 0 0"/>'
            f'<mass value="{mass}"/><inertia ixx="{i_lateral}" ixy="0" ixz="0" iyy="{i_lateral}" iyz="0" '
            f'izz="{i_axial}"/></inertial></link>\n')


def vendor_urdf_text():
    """A URDF as vendors ship them: a ``world`` root with a fixed joint to the base, visual and
    collision meshes, materials, ``<dynamics>``, transmissions and Gazebo tags, a continuous
    joint, a flange and ``tool0`` on fixed joints, and a two-finger gripper (one finger a mimic)."""
    parts = ['<?xml version="1.0"?>\n<robot name="acme6" xmlns:xacro="http://www.ros.org/wiki/xacro">\n',
             '  <material name="acme_grey"><color rgba="0.7 0.7 0.7 1.0"/></material>\n',
             '  <link name="world"/>\n',
             '  <joint name="world_joint" type="fixed"><parent link="world"/><child link="base_link"/>'
             '<origin xyz="0 0 0" rpy="0 0 0"/></joint>\n',
             _vendor_link("base_link", 4.0, 0.08)]
    parent = "base_link"
    for name, kind, axis, xyz, limits, mass, length in VENDOR_JOINTS:
        child = name.replace("_joint", "_link")
        limit = ('<limit effort="150.0" velocity="3.15"/>' if limits is None else
                 f'<limit lower="{limits[0]}" upper="{limits[1]}" effort="{28.0 if "wrist" in name else 150.0}" '
                 f'velocity="3.2"/>')
        parts.append(f'  <joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
                     f'<origin xyz="{xyz}" rpy="0 0 0"/><axis xyz="{axis}"/>{limit}'
                     f'<dynamics damping="0.2" friction="0.0"/></joint>\n')
        parts.append(_vendor_link(child, mass, length))
        parts.append(f'  <transmission name="{name}_trans"><type>transmission_interface/SimpleTransmission</type>'
                     f'<joint name="{name}"><hardwareInterface>hardware_interface/EffortJointInterface'
                     f'</hardwareInterface></joint><actuator name="{name}_motor"><mechanicalReduction>1'
                     f'</mechanicalReduction></actuator></transmission>\n')
        parent = child
    parts += [
        '  <joint name="flange_joint" type="fixed"><parent link="wrist_3_link"/><child link="flange"/>'
        '<origin xyz="0 0.05 0" rpy="0 0 1.5707963267948966"/></joint>\n  <link name="flange"/>\n',
        '  <joint name="tool0_joint" type="fixed"><parent link="flange"/><child link="tool0"/>'
        '<origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/></joint>\n  <link name="tool0"/>\n',
        '  <joint name="gripper_mount" type="fixed"><parent link="tool0"/><child link="gripper_base"/>'
        '<origin xyz="0 0 0.02" rpy="0 0 0"/></joint>\n',
        _vendor_link("gripper_base", 0.6, 0.06),
    ]
    for side, sign, mimic in (("left", 1, ""), ("right", -1, '<mimic joint="finger_left_joint" multiplier="1"/>')):
        parts.append(f'  <joint name="finger_{side}_joint" type="prismatic"><parent link="gripper_base"/>'
                     f'<child link="finger_{side}"/><origin xyz="0 {sign * 0.01} 0.06" rpy="0 0 0"/>'
                     f'<axis xyz="0 {sign} 0"/><limit lower="0.0" upper="0.03" effort="40" velocity="0.1"/>'
                     f'{mimic}</joint>\n')
        parts.append(_vendor_link(f"finger_{side}", 0.05, 0.04))
    parts += ['  <gazebo reference="base_link"><material>Gazebo/Grey</material></gazebo>\n',
              '  <gazebo><plugin name="ros_control" filename="libgazebo_ros_control.so"/></gazebo>\n',
              '</robot>\n']
    return "".join(parts)


def write_vendor_urdf(folder):
    """Write the vendor URDF into ``folder``; return its path."""
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{VENDOR_NAME}.urdf"
    path.write_text(vendor_urdf_text())
    return path


_MOUNT_JOINTS = {"x": "JointModelPX", "y": "JointModelPY", "z": "JointModelPZ",
                 "rx": "JointModelRX", "ry": "JointModelRY", "rz": "JointModelRZ"}


def pinocchio_reference(urdf, mount_axes, locked, gravity, platform=(0.0, (0.0, 0.0, 0.0))):
    """The model the tool should derive, built the Pinocchio way and independently of it: the
    vendor URDF as Pinocchio reads it (a continuous joint has nq = 2, (cos, sin)), appended to a
    model of the mount's joints (``appendModel``; the platform's inertia on the last one), then
    reduced by the locked joints (``buildReducedModel``)."""
    import numpy as np
    import pinocchio as pin

    robot = pin.buildModelFromUrdf(str(urdf))
    mount, parent = pin.Model(), 0
    for axis in mount_axes:
        parent = mount.addJoint(parent, getattr(pin, _MOUNT_JOINTS[axis])(), pin.SE3.Identity(), f"mount_{axis}")
    mass, inertia = platform
    mount.appendBodyToJoint(parent, pin.Inertia(mass, np.zeros(3), np.diag(inertia)), pin.SE3.Identity())
    top = mount.addFrame(pin.Frame("mount_top", parent, pin.SE3.Identity(), pin.FrameType.OP_FRAME))
    full = pin.appendModel(mount, robot, top, pin.SE3.Identity())
    q_locked, ids = pin.neutral(full), []
    for name, value in locked.items():
        jid = full.getJointId(name)
        ids.append(jid)
        q_locked[full.joints[jid].idx_q] = value
    reduced = pin.buildReducedModel(full, ids, q_locked)
    reduced.gravity.linear = np.asarray(gravity, float)
    return reduced


def reference_configuration(reference, q):
    """A configuration of the derived model (one angle per joint) as one of ``reference``
    (``(cos, sin)`` for a continuous joint)."""
    import numpy as np

    out = np.zeros(reference.nq)
    for joint in reference.joints[1:]:
        angle = q[joint.idx_v]
        out[joint.idx_q:joint.idx_q + joint.nq] = [np.cos(angle), np.sin(angle)] if joint.nq == 2 else [angle]
    return out
