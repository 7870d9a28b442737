"""Load a model (URDF plus model file) and validate it before anything is derived from it."""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from .errors import DimensionError, ModelError, ModelFileError, ParameterError, UnknownNameError
from .paths import discover_models, model_dir
from .urdf import MOUNT_AXES, Mount, Urdf
from .urdf_check import check_urdf

#: Components of a twist, in the order of Pinocchio's motion vectors: linear, then angular.
TWIST_COMPONENTS = ("x", "y", "z", "wx", "wy", "wz")

_SCHEMA = {
    "": {"name", "urdf", "gravity", "angle_unit", "mount", "base", "arm", "locked", "end_effector",
         "posture", "path", "control"},
    "mount": {"axes", "stiffness", "damping", "mass", "inertia"},
    "base": {"frame", "joints", "stiffness", "damping"},
    "arm": {"joints", "damping", "torque_limit"},
    "end_effector": {"frame", "task"},
    "posture": {"base", "arm"},
    "path": {"direction", "length"},
    "control": {"zeta", "base_acceleration", "nullspace", "mc_task", "mc_momentum"},
}
_OPTIONAL = {"": {"angle_unit", "mount", "locked", "control"},
             "mount": {"mass", "inertia"},
             # [base] names the URDF's own flexible joints; with a [mount] there may be none
             "base": {"joints", "stiffness", "damping"},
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
    mount : codegen.urdf.Mount or None
        The flexible mount of ``[mount]``: its joints (``mount_<axis>``) are the first flexible
        coordinates.
    locked : tuple of (str, float)
        Joints of ``[locked]`` and the value they are held at (rad or m).
    urdf_text : str or None
        The derived URDF both Pinocchio models are built from (:mod:`codegen.urdf`), or None when
        the URDF is used as it is (no mount, no locked or continuous joint).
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
    mount: Mount | None = None
    locked: tuple = ()
    urdf_text: str | None = field(default=None, repr=False)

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
    for section in ("mount", "control"):
        if section in doc:
            _check_keys(_table(doc, section), section)

    urdf = model_file.parent / _string(doc, "", "urdf")
    gravity = _vector(doc, "", "gravity", 3)
    unit = _angle_unit(doc)
    source = _read_urdf(urdf)
    mount = _mount(doc)
    locked = _locked(doc, source, unit)
    urdf_text = source.derive(mount, locked) if source.needs_derivation(mount, locked) else None
    pin_model = _build_pin_model(urdf, urdf_text, gravity)

    base, arm, ee = doc["base"], doc["arm"], doc["end_effector"]
    own_flexible, own_stiffness, own_damping = _base_joints(base, mount)
    flexible = (mount.joints if mount else ()) + own_flexible
    actuated = _names(arm, "arm", "joints")
    _check_not_locked(locked, own_flexible, actuated)
    kinds = _check_joints(pin_model, urdf, flexible, actuated)
    for section, key in (("base", "frame"), ("end_effector", "frame")):
        _check_frame(pin_model, urdf, section, _string(doc[section], section, key))
    _check_inertias(pin_model, urdf, skip=mount.joints if mount else ())

    k, n = len(flexible), len(actuated)
    task = _task(ee, k, n)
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
        base_stiffness=np.concatenate([mount.stiffness, own_stiffness]) if mount else own_stiffness,
        base_damping=np.concatenate([mount.damping, own_damping]) if mount else own_damping,
        arm_damping=_positive(arm, "arm", "damping", n, strict=False),
        torque_limit=_positive(arm, "arm", "torque_limit", n, strict=True),
        je_frame=base["frame"],
        ee_frame=ee["frame"],
        task=task,
        q_rest=q_rest,
        path_direction=direction / np.linalg.norm(direction),
        path_length=_positive_scalar(doc["path"], "path", "length"),
        control=_control(doc.get("control", {}), task, k, n),
        mount=mount,
        locked=tuple(locked.items()),
        urdf_text=urdf_text,
    )


def _resolve(path):
    p = Path(path)
    if not p.exists() and len(p.parts) == 1:
        p = model_dir(str(path))
    if p.is_dir():
        p = p / "model.toml"
    if not p.is_file():
        known = ", ".join(discover_models()) or "none"
        raise ModelFileError(f"model file not found: {p} (expected a model.toml, a model folder or "
                             f"the name of a model in models/: {known})")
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


def _read_urdf(urdf):
    if not urdf.is_file():
        raise ModelFileError(f"URDF not found: {urdf}")
    check_urdf(urdf)
    return Urdf(urdf)


def _mount(doc):
    """``[mount]``: springs between the ground and the URDF's root link (codegen/urdf.py)."""
    if "mount" not in doc:
        return None
    table = doc["mount"]
    axes = table["axes"]
    if not isinstance(axes, list) or not axes or not set(axes) <= set(MOUNT_AXES) or len(set(axes)) != len(axes):
        raise ModelFileError(f"[mount].axes must list distinct axes of {list(MOUNT_AXES)}, got {axes!r}")
    k = len(axes)
    mass = table.get("mass", 0.0)
    if not is_finite_number(mass) or mass < 0.0:
        raise ParameterError(f"[mount].mass must be a non-negative number (kg), got {mass!r}")
    inertia = _positive(table, "mount", "inertia", 3, strict=False) if "inertia" in table else np.zeros(3)
    if inertia.any() and mass == 0.0:
        raise ParameterError("[mount].inertia is that of the platform: it needs a positive [mount].mass")
    return Mount(axes=tuple(axes), stiffness=_positive(table, "mount", "stiffness", k, strict=True),
                 damping=_positive(table, "mount", "damping", k, strict=False), mass=float(mass),
                 inertia=tuple(float(x) for x in inertia))


def _locked(doc, source, angle_scale):
    """``[locked]``: joint name -> value in SI units (revolute in angle_unit, prismatic in m)."""
    table = doc.get("locked", {})
    if not isinstance(table, dict):
        raise ModelFileError(f"[locked] must be a table of joint = value, got {table!r}")
    locked = {}
    for name, value in table.items():
        joint = source.joint(name)
        if joint.kind is None:
            raise ModelError(f"[locked].{name}: the joint is of type {joint.type!r}; only revolute, "
                             "continuous and prismatic joints can be locked")
        if not is_finite_number(value):
            raise ModelFileError(f"[locked].{name} must be a finite number, got {value!r}")
        locked[name] = float(value) * (angle_scale if joint.kind == "revolute" else 1.0)
    return locked


def _base_joints(base, mount):
    """The URDF's own flexible joints of ``[base]``, their stiffness and damping (none with a mount)."""
    own = ("joints", "stiffness", "damping")
    missing = [key for key in own if key not in base]
    if not missing:
        joints = _names(base, "base", "joints")
        return (joints, _positive(base, "base", "stiffness", len(joints), strict=True),
                _positive(base, "base", "damping", len(joints), strict=False))
    if mount is None or len(missing) < len(own):
        hint = "" if mount else " (or declare the flexible coordinates as springs of a [mount])"
        raise ModelFileError(f"missing key {missing[0]!r} in [base]{hint}")
    return (), np.zeros(0), np.zeros(0)


def _check_not_locked(locked, flexible, actuated):
    for name in locked:
        for section, names in (("base", flexible), ("arm", actuated)):
            if name in names:
                raise ModelError(f"joint {name!r} is in [locked] and in [{section}].joints: a locked "
                                 "joint does not move; keep it in one of them")


def _build_pin_model(urdf, urdf_text, gravity):
    try:
        if urdf_text is None:
            model = pin.buildModelFromUrdf(str(urdf))
        else:
            model = pin.buildModelFromXML(urdf_text)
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
            f"joint {unlisted[0]!r} of {urdf.name} is in neither [base].joints nor [arm].joints: list it "
            "there (flexible or actuated) or hold it at a value in [locked]")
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
                "joints are supported (URDF revolute, continuous, prismatic): make it fixed in a copy "
                "of the URDF, and if it let the base move, declare those axes as a [mount]")
        kinds.append(_ONE_DOF_JOINTS[shortname])
    return tuple(kinds)


def _check_frame(model, urdf, section, frame):
    if not model.existFrame(frame):
        names = [f.name for f in model.frames]
        raise UnknownNameError(f"unknown frame {frame!r} in [{section}]: {urdf.name} has {names}")


def _check_inertias(model, urdf, skip=()):
    """Every moving body has a positive mass, but the massless links between the mount's springs."""
    for jid in range(1, model.njoints):
        if model.names[jid] in skip:
            continue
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
