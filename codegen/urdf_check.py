"""The URDF's numbers checked as read, before Pinocchio sees the file.

urdfdom, the parser Pinocchio uses, reports a value it cannot read on standard error and goes on:
``izz="nan"`` gives the link a zero rotational inertia, ``mass="heavy"`` a zero mass, and a zero
joint axis or an inertia no rigid body can have is taken as written. So the file is read here
first (Python's XML parser) and every number that enters the dynamics is checked: the origins of
the joints and of the inertial frames, the joint axes, the masses and the inertias. The error
names the file, the link or joint and the element.

The size of a URDF is bounded too: a file of tens of megabytes or thousands of links is not a
manipulator model, and Pinocchio would take minutes to read it.
"""

from __future__ import annotations

import math
import re
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from .errors import ModelFileError, ParameterError

#: The largest URDF read (bytes).
URDF_MAX_BYTES = 4 * 1024 * 1024
#: The largest number of links (and of joints) in a URDF.
URDF_MAX_LINKS = 1000
#: Relative tolerance of the triangle inequalities of the principal moments: room for the
#: rounding of decimals written to six digits (a plate has I_3 = I_1 + I_2 exactly).
TRIANGLE_REL_TOL = 1e-6
#: Shortest joint axis accepted (Pinocchio normalises the axis; a zero axis moves nothing).
AXIS_MIN_NORM = 1e-6

_DECIMAL = re.compile(r"[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?")
_MOVING = ("revolute", "continuous", "prismatic")
_INERTIA_KEYS = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")


def check_urdf(path):
    """Check a URDF's size, XML and dynamic numbers.

    Parameters
    ----------
    path : Path
        The URDF file.

    Raises
    ------
    ModelFileError
        The file is too large, not well-formed XML, not a ``<robot>``, has too many links, or a
        number that enters the dynamics is missing or not a finite decimal number.
    ParameterError
        A mass is not positive, an inertia is not positive definite or breaks the triangle
        inequalities, or a joint axis is zero.
    """
    path = Path(path)
    size = path.stat().st_size
    if size > URDF_MAX_BYTES:
        raise ModelFileError(f"{path.name} is {size} bytes; a URDF may have at most {URDF_MAX_BYTES} bytes here")
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as e:
        raise ModelFileError(f"{path.name}: not well-formed XML: {e}") from e
    if root.tag != "robot":
        raise ModelFileError(f"{path.name}: the root element is <{root.tag}>, expected <robot>")
    links, joints = root.findall("link"), root.findall("joint")
    for what, items in (("links", links), ("joints", joints)):
        if len(items) > URDF_MAX_LINKS:
            raise ModelFileError(f"{path.name} has {len(items)} {what}; at most {URDF_MAX_LINKS} are read")
    for link in links:
        _check_link(path.name, link)
    for joint in joints:
        _check_joint(path.name, joint)


def _numbers(where, element, attribute, count, default=None):
    """The ``count`` numbers of an attribute (whitespace-separated), checked finite decimals."""
    text = element.get(attribute)
    if text is None:
        if default is not None:
            return np.array(default, float)
        raise ModelFileError(f"{where} <{element.tag}> lacks the attribute {attribute!r}")
    tokens = text.split()
    if len(tokens) != count or not all(_DECIMAL.fullmatch(t) for t in tokens) \
            or not all(math.isfinite(float(t)) for t in tokens):
        expected = "a finite decimal number" if count == 1 else f"{count} finite decimal numbers"
        raise ModelFileError(f"{where} <{element.tag} {attribute}={text!r}>: expected {expected}")
    return np.array([float(t) for t in tokens])


def _check_origin(where, parent):
    origin = parent.find("origin")
    if origin is not None:
        _numbers(where, origin, "xyz", 3, default=(0.0, 0.0, 0.0))
        _numbers(where, origin, "rpy", 3, default=(0.0, 0.0, 0.0))


def _check_link(file, link):
    where = f"{file}: link {link.get('name')!r}"
    inertial = link.find("inertial")
    if inertial is None:
        return
    where += " <inertial>"
    _check_origin(where, inertial)
    mass_element, inertia_element = inertial.find("mass"), inertial.find("inertia")
    if mass_element is None or inertia_element is None:
        raise ModelFileError(f"{where} needs a <mass> and an <inertia>")
    mass = _numbers(where, mass_element, "value", 1)[0]
    i = {key: _numbers(where, inertia_element, key, 1)[0] for key in _INERTIA_KEYS}
    if mass == 0.0 and not any(i.values()):
        return  # a massless link written out (vendor URDFs do: a flange, a hand's frame)
    if not mass > 0.0:
        raise ParameterError(f"{where} <mass value={mass_element.get('value')!r}>: a link with an "
                             "<inertial> needs a positive mass, or a mass of 0 with a zero inertia "
                             "(a massless link)")
    tensor = np.array([[i["ixx"], i["ixy"], i["ixz"]], [i["ixy"], i["iyy"], i["iyz"]],
                       [i["ixz"], i["iyz"], i["izz"]]])
    _check_inertia(where, tensor)


def _check_inertia(where, tensor):
    """Positive definite, and the principal moments satisfy I_1 + I_2 >= I_3 (a rigid body's
    mass lies somewhere: each moment is a sum of squared distances to two axes)."""
    moments = np.linalg.eigvalsh(tensor)
    shown = ", ".join(f"{x:.6g}" for x in moments)
    if not moments[0] > 0.0:
        raise ParameterError(f"{where} <inertia>: not positive definite (principal moments {shown}); "
                             "a rigid body's inertia about its centre of mass has three positive moments")
    if moments[0] + moments[1] < moments[2] * (1.0 - TRIANGLE_REL_TOL):
        raise ParameterError(f"{where} <inertia>: the principal moments {shown} break the triangle "
                             "inequality I_1 + I_2 >= I_3; no rigid body has this inertia")


def _check_joint(file, joint):
    where = f"{file}: joint {joint.get('name')!r}"
    _check_origin(where, joint)
    if joint.get("type") not in _MOVING:
        return
    axis = joint.find("axis")
    if axis is None:
        return  # URDF's default axis, (1, 0, 0)
    xyz = _numbers(where, axis, "xyz", 3)
    if not np.linalg.norm(xyz) >= AXIS_MIN_NORM:
        raise ParameterError(f"{where} <axis xyz={axis.get('xyz')!r}>: the axis must be a non-zero "
                             "direction (it is normalised)")
