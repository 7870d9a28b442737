"""Load a model (URDF plus model file) and validate it before anything is derived from it."""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from .errors import DimensionError, ModelError, ModelFileError, ParameterError, UnknownNameError
from .paths import model_dir
from .urdf_check import check_urdf

#: Components of a twist, in the order of Pinocchio's motion vectors: linear, then angular.
TWIST_COMPONENTS = ("x", "y", "z", "wx", "wy", "wz")

_SCHEMA = {
    "": {"name", "urdf", "gravity", "angle_unit", "base", "arm", "end_effector", "posture", "path",
         "control"},
    "base": {"frame", "joints", "stiffness", "damping"},
    "arm": {"joints", "damping", "torque_limit"},
    "end_effector": {"frame", "task"},
    "posture": {"base", "arm"},
    "path": {"direction", "length"},
    "control": {"zeta", "base_acceleration", "nullspace", "mc_task", "mc_momentum"},
}
_OPTIONAL = {"": {"angle_unit", "control"},
             "control": {"zeta", "base_acceleration", "nullspace", "mc_task", "mc_momentum"}}
_CHOICES = {"zeta": ("eq21", "eq37"), "base_acceleration": ("model", "delayed", "neglect"),
            "nullspace": ("pinv", "beta_n")}
_ANGLE_UNITS = {"deg": math.pi / 180.0, "rad": 1.0}
_ONE_DOF_JOINTS = {
    "JointModelRX": "revolute", "JointModelRY": "revolute", "JointModelRZ": "revolute",
    "JointModelRevoluteUnaligned": "revolute",
    "JointModelPX": "prismatic", "JointModelPY": "prismatic", "JointModelPZ": "prismatic",
    "JointModelPrismaticUnaligned": "prismatic",
}


@dataclass(frozen=True)
class ControlOptions:
    """Generation-time choices of the control laws (``[control]``, all optional).

    Attributes
    ----------
    zeta : str
        'eq21' (default, matches the closed loop of eqs. 22-24) or 'eq37' (adds
        ``H_bm J_e^+ Jdot_e qdot`` inside zeta, the paper's JEMRMS form).
    base_acceleration : str
        ``Vdot_b`` in eqs. 14 and 17: 'model' (default: solved from the equation of motion with
        ``qddot = qddot_r``), 'delayed' (the ``vdot_b_meas`` input, e.g. last step's value) or
        'neglect' (zero, the paper's ``Vdot_M ~= 0`` for JEMRMS).
    nullspace : str
        'pinv' (default: ``P_Je (H_bm P_Je)^+ (...)``, eq. 21) or 'beta_n' (eq. 26, ``beta n``
        with ``beta = 1/det A``; needs ``n - m = 1`` and ``k = 1``).
    mc_task : tuple of str
        End-effector rows still tracked during momentum conservation (planar: ``y``).
    mc_momentum : str or tuple of str
        'coupling' (``L_bm = H_bm qdot``, k rows) or rows of the manipulator's linear momentum
        relative to the ``je_frame``, in its axes (JEMRMS: ``("y", "z")``, eq. 38).
    """

    zeta: str = "eq21"
    base_acceleration: str = "model"
    nullspace: str = "pinv"
    mc_task: tuple = ()
    mc_momentum: object = "coupling"

    def momentum_rows(self, k):
        """Number of momentum rows held during momentum conservation."""
        return k if self.mc_momentum == "coupling" else len(self.mc_momentum)


@dataclass(frozen=True)
class RobotModel:
    """A validated flexible-base manipulator model.

    Generalised coordinates are ``q_all = [q_b; q_m]``: the ``k`` flexible (passive) coordinates
    first, then the ``n`` actuated ones, in the order of Pinocchio's joints (``nq == nv``).

    Attributes
    ----------
    name : str
        Model name; prefix of every generated symbol.
    model_file, urdf : Path
        The two files the model was read from.
    pin_model : pinocchio.Model
        The numeric model, gravity set from the model file.
    flexible_joints, actuated_joints : tuple of str
        URDF joint names, in the order of the generalised coordinates.
    joint_kinds : tuple of str
        'revolute' or 'prismatic' for every coordinate of ``q_all``.
    base_stiffness, base_damping : ndarray (k,)
        Diagonal ``K_b`` and ``D_b`` (N/m or N m/rad; N s/m or N m s/rad).
    arm_damping : ndarray (n,)
        Diagonal ``D_m`` (N m s/rad or N s/m).
    torque_limit : ndarray (n,)
        Saturation of the actuated torques (N m or N).
    je_frame : str
        Frame in which ``J_e`` and the base motion are expressed.
    ee_frame : str
        The end-effector frame.
    task : tuple of str
        Rows of the end-effector twist that form the task, from :data:`TWIST_COMPONENTS`.
    q_rest : ndarray (nq,)
        The spring rest position of the flexible coordinates and the initial arm posture, SI units.
    path_direction : ndarray (3,)
        Unit vector of the straight tip path, world frame.
    path_length : float
        Length of the tip path (m).
    """

    name: str
    model_file: Path
    urdf: Path
    pin_model: pin.Model = field(repr=False)
    gravity: np.ndarray
    flexible_joints: tuple
    actuated_joints: tuple
    joint_kinds: tuple
    base_stiffness: np.ndarray
    base_damping: np.ndarray
    arm_damping: np.ndarray
    torque_limit: np.ndarray
    je_frame: str
    ee_frame: str
    task: tuple
    q_rest: np.ndarray
    path_direction: np.ndarray
    path_length: float
    control: ControlOptions = ControlOptions()

    @property
    def k(self):
        """Number of flexible coordinates."""
        return len(self.flexible_joints)

    @property
    def n(self):
        """Number of actuated joints."""
        return len(self.actuated_joints)

    @property
    def m(self):
        """Dimension of the end-effector task."""
        return len(self.task)

    @property
    def nv(self):
        """Number of generalised coordinates (``k + n``)."""
        return self.k + self.n

    @property
    def task_rows(self):
        """Indices of the task rows in a twist ``[v; w]``."""
        return tuple(TWIST_COMPONENTS.index(c) for c in self.task)

    @property
    def mc_task_rows(self):
        """Indices, into the rows of ``J_e``, of the tip rows the MC law keeps (``[control].mc_task``)."""
        return [self.task.index(c) for c in self.control.mc_task]

    @property
    def mc_momentum_rows(self):
        """Indices, into a linear momentum ``[x, y, z]``, of the rows the MC law holds when
        ``[control].mc_momentum`` names axes (empty for ``"coupling"``)."""
        if self.control.mc_momentum == "coupling":
            return []
        return [TWIST_COMPONENTS.index(a) for a in self.control.mc_momentum]

    @property
    def subtree_joint(self):
        """The first actuated joint: the root of the manipulator's subtree."""
        return self.actuated_joints[0]


def load_model(path):
    """Read and validate a model.

    Parameters
    ----------
    path : str or Path
        A model file (``model.toml``), a model folder, or the name of a folder under ``models/``.

    Returns
    -------
    RobotModel
        The validated model.

    Raises
    ------
    ModelFileError
        The file is missing or malformed, a key is missing, unknown or of the wrong type.
    UnknownNameError
        A joint or frame of the model file is not in the URDF.
    ParameterError
        A mass, stiffness, damping or limit is out of range.
    DimensionError
        A list has the wrong length.
    ModelError
        The joints do not form a flexible-base manipulator this tool can handle.

    Examples
    --------
    >>> model = load_model("planar3")
    >>> model.k, model.n, model.m
    (1, 3, 2)
    """
    model_file = _resolve(path)
    doc = _read_toml(model_file)
    _check_keys(doc, "")
    for section in ("base", "arm", "end_effector", "posture", "path"):
        _check_keys(_table(doc, section), section)
    if "control" in doc:
        _check_keys(_table(doc, "control"), "control")

    urdf = model_file.parent / _string(doc, "", "urdf")
    gravity = _vector(doc, "", "gravity", 3)
    pin_model = _build_pin_model(urdf, gravity)

    base, arm, ee = doc["base"], doc["arm"], doc["end_effector"]
    flexible = _names(base, "base", "joints")
    actuated = _names(arm, "arm", "joints")
    kinds = _check_joints(pin_model, urdf, flexible, actuated)
    for section, key in (("base", "frame"), ("end_effector", "frame")):
        _check_frame(pin_model, urdf, section, _string(doc[section], section, key))
    _check_inertias(pin_model, urdf)

    k, n = len(flexible), len(actuated)
    task = _task(ee, k, n)
    unit = _angle_unit(doc)
    q_rest = np.concatenate([
        _scaled(_vector(doc["posture"], "posture", "base", k), kinds[:k], unit),
        _scaled(_vector(doc["posture"], "posture", "arm", n), kinds[k:], unit),
    ])
    _check_mass_matrix(pin_model, urdf, q_rest)
    direction = _vector(doc["path"], "path", "direction", 3)
    if np.linalg.norm(direction) == 0.0:
        raise ParameterError("[path].direction must be a non-zero vector, got [0, 0, 0]")

    return RobotModel(
        name=_model_name(doc, model_file),
        model_file=model_file,
        urdf=urdf,
        pin_model=pin_model,
        gravity=gravity,
        flexible_joints=flexible,
        actuated_joints=actuated,
        joint_kinds=kinds,
        base_stiffness=_positive(base, "base", "stiffness", k, strict=True),
        base_damping=_positive(base, "base", "damping", k, strict=False),
        arm_damping=_positive(arm, "arm", "damping", n, strict=False),
        torque_limit=_positive(arm, "arm", "torque_limit", n, strict=True),
        je_frame=base["frame"],
        ee_frame=ee["frame"],
        task=task,
        q_rest=q_rest,
        path_direction=direction / np.linalg.norm(direction),
        path_length=_positive_scalar(doc["path"], "path", "length"),
        control=_control(doc.get("control", {}), task, k, n),
    )


def _resolve(path):
    p = Path(path)
    if not p.exists() and len(p.parts) == 1:
        p = model_dir(str(path))
    if p.is_dir():
        p = p / "model.toml"
    if not p.is_file():
        raise ModelFileError(f"model file not found: {p} (expected a model.toml or a model folder)")
    return p.resolve()


def _read_toml(model_file):
    try:
        with open(model_file, "rb") as f:
            return tomllib.load(f)
    except tomllib.TOMLDecodeError as e:
        raise ModelFileError(f"{model_file}: malformed TOML: {e}") from e
    except UnicodeDecodeError as e:
        raise ModelFileError(f"{model_file}: not UTF-8 text (byte {e.object[e.start]:#04x} at offset "
                             f"{e.start}); a model file is TOML, which is UTF-8") from e


def _where(section, key=None):
    place = f"[{section}]" if section else "the top level"
    return f"{place}.{key}" if key and section else (key if key else place)


def _check_keys(table, section):
    allowed = _SCHEMA[section]
    unknown = sorted(set(table) - allowed)
    if unknown:
        raise ModelFileError(
            f"unknown key {unknown[0]!r} in {_where(section)}; expected one of {sorted(allowed)}")
    missing = sorted(allowed - _OPTIONAL.get(section, set()) - set(table))
    if missing:
        raise ModelFileError(f"missing key {missing[0]!r} in {_where(section)}")


def _table(doc, section):
    value = doc[section]
    if not isinstance(value, dict):
        raise ModelFileError(f"[{section}] must be a table, got {type(value).__name__}")
    return value


def _string(table, section, key):
    value = table[key]
    if not isinstance(value, str) or not value:
        raise ModelFileError(f"{_where(section, key)} must be a non-empty string, got {value!r}")
    return value


def is_finite_number(x):
    """Whether a TOML value is a finite number (an int too large for a double is not)."""
    if isinstance(x, bool) or not isinstance(x, (int, float)):
        return False
    try:
        return math.isfinite(x)
    except OverflowError:
        return False


def _vector(table, section, key, length):
    value = table[key]
    if not isinstance(value, list) or not all(is_finite_number(x) for x in value):
        raise ModelFileError(f"{_where(section, key)} must be a list of finite numbers, got {value!r}")
    if len(value) != length:
        raise DimensionError(
            f"{_where(section, key)} has {len(value)} entries, expected {length}")
    return np.array(value, dtype=float)


def _names(table, section, key):
    value = table[key]
    if not isinstance(value, list) or not value or not all(isinstance(x, str) for x in value):
        raise ModelFileError(f"{_where(section, key)} must be a non-empty list of names, got {value!r}")
    if len(set(value)) != len(value):
        raise ModelFileError(f"{_where(section, key)} names a joint twice: {value!r}")
    return tuple(value)


def _positive(table, section, key, length, strict):
    values = _vector(table, section, key, length)
    bad = values <= 0.0 if strict else values < 0.0
    if bad.any():
        bound = "positive" if strict else "non-negative"
        raise ParameterError(
            f"{_where(section, key)} must be {bound}, got {values[bad][0]!r} "
            f"at index {int(np.argmax(bad))}")
    return values


def _positive_scalar(table, section, key):
    value = table[key]
    if not is_finite_number(value) or value <= 0.0:
        raise ParameterError(f"{_where(section, key)} must be a positive number, got {value!r}")
    return float(value)


def _angle_unit(doc):
    unit = doc.get("angle_unit", "rad")
    if not isinstance(unit, str) or unit not in _ANGLE_UNITS:
        raise ModelFileError(f"angle_unit must be one of {sorted(_ANGLE_UNITS)}, got {unit!r}")
    return _ANGLE_UNITS[unit]


def _scaled(values, kinds, angle_scale):
    return np.array([v * (angle_scale if kind == "revolute" else 1.0) for v, kind in zip(values, kinds)])


def _model_name(doc, model_file):
    name = _string(doc, "", "name")
    if not name.isidentifier() or not name.islower():
        raise ModelFileError(
            f"name must be a lower-case C identifier (it prefixes every generated symbol), got {name!r}")
    folder = model_file.parent.name
    if name != folder:
        # the folder names the model on the command line, the name its generated code and build:
        # two that differ would run or overwrite another model's code
        raise ModelFileError(
            f"{model_file}: name = {name!r} but the model's folder is {folder!r}; they must agree "
            f"(rename the folder or set name = {folder!r})")
    return name


def _build_pin_model(urdf, gravity):
    if not urdf.is_file():
        raise ModelFileError(f"URDF not found: {urdf}")
    check_urdf(urdf)
    try:
        model = pin.buildModelFromUrdf(str(urdf))
    except Exception as e:  # Pinocchio raises plain RuntimeError/ValueError on bad URDF
        raise ModelFileError(f"{urdf}: cannot build a Pinocchio model: {e}") from e
    model.gravity.linear = gravity
    return model


def _check_joints(model, urdf, flexible, actuated):
    tree_order = list(model.names)[1:]
    for name in flexible + actuated:
        if name not in tree_order:
            raise UnknownNameError(
                f"unknown joint {name!r}: {urdf.name} has the moving joints {tree_order}")
    listed = list(flexible) + list(actuated)
    unlisted = [j for j in tree_order if j not in listed]
    if unlisted:
        raise ModelError(
            f"joint {unlisted[0]!r} of {urdf.name} is in neither [base].joints nor [arm].joints")
    if listed != tree_order:
        raise ModelError(
            f"joints must be listed in the URDF's tree order with the flexible ones first: "
            f"expected {tree_order}, got {listed}")
    kinds = []
    for jid in range(1, model.njoints):
        shortname = model.joints[jid].shortname()
        if shortname not in _ONE_DOF_JOINTS:
            raise ModelError(
                f"joint {model.names[jid]!r} is of type {shortname}; only one-degree-of-freedom "
                "revolute or prismatic joints are supported (a 'continuous' URDF joint has nq = 2)")
        kinds.append(_ONE_DOF_JOINTS[shortname])
    return tuple(kinds)


def _check_frame(model, urdf, section, frame):
    if not model.existFrame(frame):
        names = [f.name for f in model.frames]
        raise UnknownNameError(f"unknown frame {frame!r} in [{section}]: {urdf.name} has {names}")


def _check_inertias(model, urdf):
    for jid in range(1, model.njoints):
        inertia = model.inertias[jid]
        if inertia.mass <= 0.0:
            raise ParameterError(
                f"the body moved by joint {model.names[jid]!r} in {urdf.name} has mass "
                f"{inertia.mass!r}; every moving body needs a positive mass")
        if np.linalg.eigvalsh(inertia.inertia).min() < 0.0:
            raise ParameterError(
                f"the body moved by joint {model.names[jid]!r} in {urdf.name} has an inertia "
                "matrix that is not positive semi-definite")


def _check_mass_matrix(model, urdf, q_rest):
    """The joint-space mass matrix at the rest posture must be positive definite: otherwise a
    joint moves no inertia (a zero axis, a massless chain) and the forward dynamics divides by
    zero."""
    M = pin.crba(model, model.createData(), q_rest)
    M = np.triu(M) + np.triu(M, 1).T
    if not np.isfinite(M).all():
        raise ParameterError(f"{urdf.name}: the mass matrix at the rest posture is not finite")
    w, vectors = np.linalg.eigh(M)
    if not w[0] > 1e-12 * max(w[-1], 0.0):
        joint = model.names[1 + int(np.argmax(np.abs(vectors[:, 0])))]
        raise ParameterError(
            f"{urdf.name}: the mass matrix at the rest posture is singular (smallest eigenvalue "
            f"{w[0]:.3g}, largest {w[-1]:.3g}), mostly along joint {joint!r}: it moves no mass or "
            "inertia about its axis")


def _task(ee, k, n):
    task = ee["task"]
    if not isinstance(task, list) or not task or not all(c in TWIST_COMPONENTS for c in task):
        raise ModelFileError(
            f"[end_effector].task must be a non-empty list of {list(TWIST_COMPONENTS)}, got {task!r}")
    if len(set(task)) != len(task):
        raise ModelFileError(f"[end_effector].task names a component twice: {task!r}")
    if len(task) + k > n:
        raise DimensionError(
            f"the dual task has m + k = {len(task)} + {k} rows but only n = {n} actuated joints; "
            "the method needs m + k <= n")
    return tuple(task)


def _str_list(value):
    return isinstance(value, list) and all(isinstance(x, str) for x in value)


def _choice(table, key):
    value = table.get(key, ControlOptions.__dataclass_fields__[key].default)
    if value not in _CHOICES[key]:
        raise ModelFileError(f"[control].{key} must be one of {list(_CHOICES[key])}, got {value!r}")
    return value


def _control(table, task, k, n):
    options = {key: _choice(table, key) for key in _CHOICES}
    mc_task = table.get("mc_task", list(task))
    if not _str_list(mc_task) or not set(mc_task) <= set(task) or len(set(mc_task)) != len(mc_task):
        raise ModelFileError(f"[control].mc_task must list distinct rows of the task {list(task)}, got {mc_task!r}")
    momentum = table.get("mc_momentum", "coupling")
    if momentum != "coupling":
        if not _str_list(momentum) or not momentum or not set(momentum) <= {"x", "y", "z"} \
                or len(set(momentum)) != len(momentum):
            raise ModelFileError(
                f"[control].mc_momentum must be 'coupling' or distinct rows of ['x', 'y', 'z'], got {momentum!r}")
        momentum = tuple(momentum)
    result = ControlOptions(mc_task=tuple(c for c in task if c in mc_task), mc_momentum=momentum, **options)
    rows = len(result.mc_task) + result.momentum_rows(k)
    if rows > n:
        raise DimensionError(f"momentum conservation stacks {rows} rows on n = {n} actuated joints")
    if result.nullspace == "beta_n" and (n - len(task) != 1 or k != 1):
        raise ModelFileError("[control].nullspace = 'beta_n' needs n - m = 1 and k = 1 (eq. 26)")
    return result
