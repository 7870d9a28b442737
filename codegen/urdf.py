"""A vendor URDF used as it is: what the tool reads from it, and the URDF it derives from it.

The model file says what a URDF cannot (:mod:`codegen.model`): a flexible mount under the root
link, joints locked at a value, and that ``continuous`` joints are revolute ones.  The tool does
not edit the vendor's file; it derives a second URDF in memory, which Pinocchio (numeric,
``buildModelFromXML``) and the bridge (symbolic, from a temporary file) both read, so the two
models are one.  Generation writes it beside the C (``generated/<model>/<model>.urdf``).  The
derived text is a function of the URDF and the model file alone, which the input hash covers.

What the derivation does:

* **mount**: a new root link ``mount_ground`` (the ground), then one joint per axis of
  ``[mount].axes`` in the order given, ``mount_<axis>``: ``x``, ``y``, ``z`` prismatic along the
  world's axes, ``rx``, ``ry``, ``rz`` revolute about them, through the root link's origin.
  Between two mount joints is a massless link ``mount_<axis>_link``; the last one carries the
  URDF's root link, and a platform of ``[mount].mass`` (link ``mount_platform``) fixed at the
  root's origin when that mass is positive;
* **locked joints**: the joint becomes ``fixed`` with the placement it has at its value (origin
  times the joint's motion), as Pinocchio's ``buildReducedModel`` does;
* **continuous joints**: ``revolute`` with position limits of +-1.8e308 (the largest double: no
  limit; the URDF format needs the element, the tool reads no position limit).  Its coordinate
  is the angle, where Pinocchio's continuous joint has ``(cos, sin)`` and nq = 2.

Everything else (meshes, materials, transmissions, Gazebo tags, mimic tags of joints that are
not locked) is kept as it is and ignored by Pinocchio's model builder: a mimic tag does not tie
the joints together, each mimic joint is a joint of its own (lock it or list it).
"""

from __future__ import annotations

import math
import sys
import xml.etree.ElementTree as ET
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from .errors import ModelError, ModelFileError, UnknownNameError

#: Axes a mount spring can act along: prismatic along, or revolute about, a world axis.
MOUNT_AXES = {"x": ("prismatic", (1, 0, 0)), "y": ("prismatic", (0, 1, 0)), "z": ("prismatic", (0, 0, 1)),
              "rx": ("revolute", (1, 0, 0)), "ry": ("revolute", (0, 1, 0)), "rz": ("revolute", (0, 0, 1))}
MOUNT_ROOT = "mount_ground"
MOUNT_PLATFORM = "mount_platform"
#: URDF joint types with one coordinate, as the tool handles them (continuous becomes revolute).
ONE_DOF_TYPES = {"revolute": "revolute", "continuous": "revolute", "prismatic": "prismatic"}
_NO_LIMIT = repr(sys.float_info.max)
#: Children of a joint element that mean nothing once the joint is fixed.
_MOVING_ONLY = ("axis", "limit", "mimic", "dynamics", "calibration", "safety_controller")


@dataclass(frozen=True)
class Joint:
    """A joint element of a URDF, as read: names, type, placement, axis, limits, damping
    (``<dynamics damping>``); None where the URDF gives none."""

    name: str
    type: str
    parent: str
    child: str
    xyz: tuple
    rpy: tuple
    axis: tuple
    lower: float | None
    upper: float | None
    effort: float | None
    damping: float | None

    @property
    def kind(self):
        """'revolute' or 'prismatic' for a one-coordinate joint, else None."""
        return ONE_DOF_TYPES.get(self.type)


@dataclass(frozen=True)
class Mount:
    """The flexible mount of ``[mount]``: axes in order, springs, platform."""

    axes: tuple
    stiffness: np.ndarray
    damping: np.ndarray
    mass: float = 0.0
    inertia: tuple = (0.0, 0.0, 0.0)

    @property
    def joints(self):
        """Names of the joints the mount adds, in order."""
        return tuple(f"mount_{a}" for a in self.axes)

    @property
    def kinds(self):
        return tuple(MOUNT_AXES[a][0] for a in self.axes)


class Urdf:
    """A URDF file parsed as XML: its joints and links in file order, its root link.

    The order of the coordinates is Pinocchio's (``pinocchio.Model.names``), not the file's.
    """

    def __init__(self, path):
        self.path = path
        try:
            self.tree = ET.parse(path)
        except (ET.ParseError, OSError) as e:
            raise ModelFileError(f"{path}: not a URDF: malformed XML ({e})") from e
        robot = self.tree.getroot()
        if robot.tag != "robot":
            raise ModelFileError(f"{path}: the root element is <{robot.tag}>, expected <robot>")
        self.links = [link.get("name") for link in robot.findall("link")]
        self.joints = [_read_joint(path, j) for j in robot.findall("joint")]  # in file order
        children = {j.child for j in self.joints}
        roots = [name for name in self.links if name not in children]
        if len(roots) != 1:
            raise ModelFileError(f"{path}: expected one root link (a link that is no joint's child), got {roots}")
        self.root = roots[0]

    def joint(self, name):
        for j in self.joints:
            if j.name == name:
                return j
        moving = [j.name for j in self.joints if j.type != "fixed"]
        raise UnknownNameError(f"unknown joint {name!r}: {self.path.name} has the moving joints {moving}")

    def needs_derivation(self, mount, locked):
        """Whether a URDF must be derived: a mount, a locked joint or a continuous joint (else the
        file is read as it is)."""
        return mount is not None or bool(locked) or any(j.type == "continuous" for j in self.joints)

    def derive(self, mount, locked):
        """The derived URDF text (see the module's docstring).

        Parameters
        ----------
        mount : Mount or None
        locked : dict of str to float
            Joint name to its value (rad or m).
        """
        robot = ET.fromstring(ET.tostring(self.tree.getroot()))  # a copy: the parsed file stays as read
        for element in robot.findall("joint"):
            name = element.get("name")
            if name in locked:
                _lock(element, self.joint(name), locked[name])
            elif element.get("type") == "continuous":
                _as_revolute(element)
        if mount is not None:
            self._add_mount(robot, mount)
        ET.indent(robot)
        return ET.tostring(robot, encoding="unicode") + "\n"

    def _add_mount(self, robot, mount):
        added = {MOUNT_ROOT, MOUNT_PLATFORM, *mount.joints, *(f"{j}_link" for j in mount.joints)}
        taken = sorted(added & ({j.name for j in self.joints} | set(self.links)))
        if taken:
            raise ModelError(f"{self.path.name} already has a joint or link named {taken[0]!r}, a name "
                             "the [mount] adds; rename it in a copy of the URDF")
        parent = MOUNT_ROOT
        elements = [_link(MOUNT_ROOT)]
        for i, (joint, (kind, axis)) in enumerate(zip(mount.joints, (MOUNT_AXES[a] for a in mount.axes))):
            child = self.root if i == len(mount.axes) - 1 else f"{joint}_link"
            elements.append(_joint(joint, kind, parent, child, axis))
            if child != self.root:
                elements.append(_link(child))
            parent = child
        if mount.mass > 0.0:
            elements += [_joint(f"{MOUNT_PLATFORM}_joint", "fixed", self.root, MOUNT_PLATFORM),
                         _link(MOUNT_PLATFORM, mount.mass, mount.inertia)]
        for position, element in enumerate(elements):
            robot.insert(position, element)


def _numbers(text, count, default, what):
    if text is None:
        return default
    try:
        values = tuple(float(x) for x in text.split())
    except ValueError:
        values = ()
    if len(values) != count or not all(math.isfinite(v) for v in values):
        raise ModelFileError(f"{what}: expected {count} finite numbers, got {text!r}")
    return values


def _optional_float(element, key, what):
    if element is None or element.get(key) is None:
        return None
    return _numbers(element.get(key), 1, None, f"{what} {key}")[0]


def _read_joint(path, element):
    name = element.get("name")
    where = f"{path.name}: joint {name!r}"
    parent, child, origin = element.find("parent"), element.find("child"), element.find("origin")
    if not name or parent is None or child is None:
        raise ModelFileError(f"{path.name}: a joint needs a name, a <parent link> and a <child link>")
    limit, axis, dynamics = element.find("limit"), element.find("axis"), element.find("dynamics")
    return Joint(
        name=name, type=element.get("type", ""), parent=parent.get("link"), child=child.get("link"),
        xyz=_numbers(origin.get("xyz") if origin is not None else None, 3, (0.0, 0.0, 0.0), f"{where} origin xyz"),
        rpy=_numbers(origin.get("rpy") if origin is not None else None, 3, (0.0, 0.0, 0.0), f"{where} origin rpy"),
        axis=_numbers(axis.get("xyz") if axis is not None else None, 3, (1.0, 0.0, 0.0), f"{where} axis"),
        lower=_optional_float(limit, "lower", where), upper=_optional_float(limit, "upper", where),
        effort=_optional_float(limit, "effort", where), damping=_optional_float(dynamics, "damping", where))


def _format(values):
    return " ".join(repr(float(v)) for v in values)


def _link(name, mass=0.0, inertia=(0.0, 0.0, 0.0)):
    link = ET.Element("link", name=name)
    if mass > 0.0:
        inertial = ET.SubElement(link, "inertial")
        ET.SubElement(inertial, "origin", xyz="0 0 0", rpy="0 0 0")
        ET.SubElement(inertial, "mass", value=repr(float(mass)))
        ixx, iyy, izz = (repr(float(x)) for x in inertia)
        ET.SubElement(inertial, "inertia", ixx=ixx, iyy=iyy, izz=izz, ixy="0.0", ixz="0.0", iyz="0.0")
    return link


def _joint(name, kind, parent, child, axis=None):
    joint = ET.Element("joint", name=name, type=kind)
    ET.SubElement(joint, "parent", link=parent)
    ET.SubElement(joint, "child", link=child)
    ET.SubElement(joint, "origin", xyz="0 0 0", rpy="0 0 0")
    if axis is not None:
        ET.SubElement(joint, "axis", xyz=_format(axis))
        ET.SubElement(joint, "limit", lower="-" + _NO_LIMIT, upper=_NO_LIMIT, effort=_NO_LIMIT,
                      velocity=_NO_LIMIT)
    return joint


def joint_motion(joint, value):
    """The placement a one-coordinate joint adds at ``value`` (rad or m), as a pinocchio.SE3."""
    axis = np.array(joint.axis) / np.linalg.norm(joint.axis)
    if joint.kind == "revolute":
        return pin.SE3(pin.exp3(axis * value), np.zeros(3))
    return pin.SE3(np.eye(3), axis * value)


def _lock(element, joint, value):
    placement = pin.SE3(pin.rpy.rpyToMatrix(*joint.rpy), np.array(joint.xyz)) * joint_motion(joint, value)
    for tag in _MOVING_ONLY:
        for child in element.findall(tag):
            element.remove(child)
    origin = element.find("origin")
    if origin is None:
        origin = ET.SubElement(element, "origin")
    origin.set("xyz", _format(placement.translation))
    origin.set("rpy", _format(pin.rpy.matrixToRpy(placement.rotation)))
    element.set("type", "fixed")


def _as_revolute(element):
    element.set("type", "revolute")
    limit = element.find("limit")
    if limit is None:
        limit = ET.SubElement(element, "limit")
    limit.set("lower", "-" + _NO_LIMIT)
    limit.set("upper", _NO_LIMIT)
    for key in ("effort", "velocity"):
        limit.set(key, limit.get(key, _NO_LIMIT))
