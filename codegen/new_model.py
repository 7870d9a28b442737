"""``fbm new-model``: a model folder from a vendor URDF, ready to generate, build and run.

It writes ``<into>/<name>/``: the URDF copied unchanged, a commented ``model.toml`` (every key,
its unit and meaning, the URDF's joints and links), ``scenarios/first.toml`` and a README that
lists every value the URDF does not give, with the reasoning behind the first guess.  The
folder is written under a temporary name, loaded and validated as any model is, and only then
moved into place: a refused URDF leaves nothing behind.

The guesses, each an assumption listed in the README:

* the tip: ``--tip``, or the deepest link whose name says it is the tool (``tcp``, ``tool``,
  ``end_effector``, ``ee``, ``flange``, ``tip``, in that order), or else the deepest link;
* the actuated joints: the moving joints from the root to the tip (less the ``--flexible``
  ones); every other moving joint (a gripper's fingers, a second branch) is locked at 0, or at
  the nearer limit when 0 is outside its limits;
* the mount: ``--mount`` (default ``x,y``), each spring giving a 2 Hz base mode with the robot's
  mass (or its inertia about the axis) at the first posture, damping ratio 2 %;
* the first posture: the middle of each joint's limits (0 for a continuous joint), bent a
  little where that posture is singular for the task;
* the task: the tip's position (``x, y, z``), its full pose when the arm has ``k + 6`` joints, its
  position in the plane (``x, y``) when it has ``k + 2``;
* the path: 20 % of the tip's distance from the root, horizontally towards the root's axis;
* the first scenario: vibration suppression throughout, a 5 s motion and 1 s of rest, a tip
  loop at 20 rad/s, and ``K_vs`` raising the base's damping ratio to about 30 %.
"""

from __future__ import annotations

import json
import math
import shutil
import tempfile
import textwrap
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from .errors import ModelError, ModelFileError, UnknownNameError
from .paths import MODELS_DIR, relative
from .urdf import MOUNT_AXES, Mount, Urdf

#: Words that name the tool link, most specific first.
TIP_WORDS = ("tcp", "tool", "end_effector", "ee", "flange", "tip")
BASE_FREQUENCY = 2.0      # Hz, the guessed base mode
BASE_DAMPING_RATIO = 0.02
VS_DAMPING_RATIO = 0.3    # the base's damping ratio the first scenario's K_vs aims at
TIP_BANDWIDTH = 20.0      # rad/s, the tip loop of the first scenario
PATH_FRACTION = 0.2       # of the tip's distance from the root
DEFAULT_EFFORT = 100.0    # N m or N, where the URDF gives no effort limit
_BENDS = (0.0, 0.3, -0.3, 0.6)  # rad added to every other joint of the first posture when singular


@dataclass
class Assumption:
    """A value the URDF does not give: where it goes, what it is, why."""

    key: str
    value: str
    reason: str


@dataclass
class Draft:
    """Everything ``new-model`` writes, with the assumptions behind it."""

    name: str
    source: Urdf
    tip: str
    base_frame: str
    mount_axes: tuple
    flexible: list
    arm: list
    locked: dict           # joint name -> value, SI
    order: list            # every moving joint of the derived model, Pinocchio's order
    kinds: dict            # joint name -> 'revolute' or 'prismatic'
    stiffness: np.ndarray  # per flexible coordinate (mount axes first)
    damping: np.ndarray
    base_inertia: np.ndarray  # diagonal of the mass matrix at the flexible coordinates
    posture: np.ndarray    # arm, SI
    task: tuple
    direction: np.ndarray
    length: float
    assumptions: list = field(default_factory=list)

    @property
    def k(self):
        return len(self.mount_axes) + len(self.flexible)



def _num(x, digits=4):
    """A number as TOML, rounded to ``digits`` significant figures, always a float."""
    x = float(x)
    return repr(float(f"{x:.{digits}g}")) if x != 0.0 else "0.0"


def _list(values, digits=4):
    return "[" + ", ".join(_num(v, digits) for v in values) + "]"


def _names(values):
    return "[" + ", ".join(json.dumps(v) for v in values) + "]"


def _deg(joint_kind, value):
    """A coordinate as written in the model file (angle_unit = "deg")."""
    return math.degrees(value) if joint_kind == "revolute" else value


_UNITS = {"revolute": {"value": "deg", "stiffness": "N m/rad", "damping": "N m s/rad"},
          "prismatic": {"value": "m", "stiffness": "N/m", "damping": "N s/m"}}


def _unit(kind, quantity="value"):
    return _UNITS[kind][quantity]


def _depths(source):
    """Number of joints from the root to each link."""
    parent = {j.child: j for j in source.joints}
    depth = {}
    for link in source.links:
        d, at = 0, link
        while at in parent:
            d, at = d + 1, parent[at].parent
        depth[link] = d
    return depth


def guess_tip(source):
    """The link most likely to be the tool (see the module's docstring)."""
    depth = _depths(source)
    for word in TIP_WORDS:
        found = [link for link in source.links if word in link.lower().split("_") or
                 (len(word) > 2 and word in link.lower())]
        if found:
            return max(found, key=lambda link: depth[link])
    return max(source.links, key=lambda link: depth[link])


def _chain(source, tip):
    """The joints from the root to ``tip``, root first."""
    parent = {j.child: j for j in source.joints}
    if tip not in source.links:
        raise UnknownNameError(f"unknown tip link {tip!r}: {source.path.name} has the links {source.links}")
    chain, at = [], tip
    while at in parent:
        chain.append(parent[at])
        at = parent[at].parent
    return chain[::-1]


def _rest(joint):
    """0, or the nearer limit when 0 is outside the joint's limits."""
    if joint.type == "continuous" or joint.lower is None or joint.upper is None:
        return 0.0
    return min(max(0.0, joint.lower), joint.upper)


def _middle(joint):
    if joint.type == "continuous" or joint.lower is None or joint.upper is None:
        return 0.0
    return 0.5 * (joint.lower + joint.upper)


def _task_rows(n, k):
    if n >= k + 6:
        return ("x", "y", "z", "wx", "wy", "wz")
    if n >= k + 3:
        return ("x", "y", "z")
    if n >= k + 2:
        return ("x", "y")
    raise ModelError(f"the arm has n = {n} actuated joints and the base k = {k} flexible coordinates: "
                     f"a task of the tip's position needs n >= k + 2; declare fewer springs (--mount, --flexible)")


class _Numeric:
    """The derived model numerically: mass matrix, the tip and the dual task matrix A."""

    def __init__(self, text, tip, base_frame, k):
        self.pm = pin.buildModelFromXML(text)
        self.data = self.pm.createData()
        self.tip, self.base, self.k = self.pm.getFrameId(tip), self.pm.getFrameId(base_frame), k

    def mass(self, q):
        return pin.crba(self.pm, self.data, q)

    def tip_position(self, q):
        pin.framesForwardKinematics(self.pm, self.data, q)
        return self.data.oMf[self.tip].translation.copy()

    def conditioning(self, q, rows):
        """Smallest over largest singular value of ``A = [J_e; H_bm]`` (0: singular)."""
        pin.framesForwardKinematics(self.pm, self.data, q)
        J = pin.computeFrameJacobian(self.pm, self.data, q, self.tip, pin.LOCAL_WORLD_ALIGNED)
        R = self.data.oMf[self.base].rotation
        J_rel = np.vstack([R.T @ J[:3], R.T @ J[3:]])[list(rows), self.k:]
        A = np.vstack([J_rel, self.mass(q)[: self.k, self.k:]])
        s = np.linalg.svd(A, compute_uv=False)
        return s[-1] / s[0] if s[0] > 0 else 0.0


def _bend(posture, joints, bend):
    """The posture with every other joint turned by ``bend`` (rad), kept inside its limits."""
    out = posture.copy()
    for i, joint in enumerate(joints):
        value = out[i] + (bend if i % 2 else -bend)
        if joint.lower is not None and joint.upper is not None and joint.type != "continuous":
            value = min(max(value, joint.lower), joint.upper)
        out[i] = value
    return out


def draft(name, urdf, mount_axes=("x", "y"), flexible=(), tip=None):
    """Work out every value of a new model from its URDF (nothing is written).

    Parameters
    ----------
    name : str
        The model's name.
    urdf : Path
        The vendor URDF.
    mount_axes : sequence of str
        Springs of the mount, from ``x, y, z, rx, ry, rz`` (may be empty with ``flexible``).
    flexible : sequence of str
        Joints of the URDF itself that are flexible (springs), before the arm's.
    tip : str, optional
        The end-effector link; guessed when not given.

    Returns
    -------
    Draft
    """
    source = Urdf(Path(urdf))
    bad = [a for a in mount_axes if a not in MOUNT_AXES]
    if bad or len(set(mount_axes)) != len(mount_axes):
        raise ModelFileError(f"--mount takes distinct axes of {list(MOUNT_AXES)}, got {list(mount_axes)}")
    if not mount_axes and not flexible:
        raise ModelFileError("a flexible base needs springs: give --mount axes or --flexible joints")
    assumptions = []
    guessed_tip = tip is None
    tip = guess_tip(source) if guessed_tip else tip
    chain = _chain(source, tip)
    on_chain = {j.name for j in chain}
    for name_ in flexible:
        if name_ not in on_chain:
            raise ModelError(f"--flexible {name_!r} is not a joint between the root and the tip {tip!r}")
    moving = [j for j in source.joints if j.type != "fixed"]
    for joint in moving:
        if joint.kind is None:
            raise ModelError(f"joint {joint.name!r} of {source.path.name} is of type {joint.type!r}: the tool handles "
                             "revolute, continuous and prismatic joints; make it fixed in a copy of the URDF, and "
                             "declare a base that moves on springs with --mount")
    locked = {j.name: _rest(j) for j in moving if j.name not in on_chain}
    arm_joints = [j for j in chain if j.type != "fixed" and j.name not in flexible]
    mount = Mount(axes=tuple(mount_axes), stiffness=np.ones(len(mount_axes)),
                  damping=np.zeros(len(mount_axes))) if mount_axes else None
    text = source.derive(mount, locked)
    base_frame = arm_joints[0].parent if arm_joints else source.root
    k = len(mount_axes) + len(flexible)
    numeric = _Numeric(text, tip, base_frame, k)
    order = list(numeric.pm.names)[1:]
    arm = [n for n in order if n in {j.name for j in arm_joints}]
    flexible = [n for n in order if n in set(flexible)]
    kinds = {**{f"mount_{a}": MOUNT_AXES[a][0] for a in mount_axes},
             **{j.name: j.kind for j in moving}}
    by_name = {j.name: j for j in source.joints}
    task = _task_rows(len(arm), k)
    posture, bend = _posture(numeric, [by_name[n] for n in arm], k, task)
    q = np.concatenate([np.zeros(k), posture])
    inertia = np.diag(numeric.mass(q))[:k]
    stiffness = inertia * (2 * math.pi * BASE_FREQUENCY) ** 2
    damping = 2 * BASE_DAMPING_RATIO * np.sqrt(stiffness * inertia)
    direction, length = _path(numeric.tip_position(q))
    d = Draft(name=name, source=source, tip=tip, base_frame=base_frame, mount_axes=tuple(mount_axes),
              flexible=flexible, arm=arm, locked=locked, order=order, kinds=kinds, stiffness=stiffness,
              damping=damping, base_inertia=inertia, posture=posture, task=task, direction=direction,
              length=length, assumptions=assumptions)
    _record(d, guessed_tip, bend)
    return d


def _posture(numeric, joints, k, task):
    """The middle of the limits, bent where that is singular for the dual task."""
    middle = np.array([_middle(j) for j in joints])
    rows = [("x", "y", "z", "wx", "wy", "wz").index(c) for c in task]
    for bend in _BENDS:
        posture = _bend(middle, joints, bend)
        if numeric.conditioning(np.concatenate([np.zeros(k), posture]), rows) > 1e-3:
            return posture, bend
    raise ModelError("the arm is singular for the task at the middle of its limits and near it; "
                     "give the tip (--tip) or fewer mount axes (--mount)")


def _path(tip):
    """20 % of the tip's distance from the root, horizontally towards the root's vertical axis."""
    towards = -np.array([tip[0], tip[1], 0.0])
    horizontal = np.linalg.norm(towards)
    direction = towards / horizontal if horizontal > 1e-6 else np.array([-1.0, 0.0, 0.0])
    direction[np.abs(direction) < 1e-9] = 0.0  # no round-off in the file
    return direction, max(PATH_FRACTION * np.linalg.norm(tip), 0.01)


def _record(d, guessed_tip, bend):
    """The assumptions of a draft, in the order the README lists them."""
    def add(key, value, reason):
        d.assumptions.append(Assumption(key, value, reason))

    loaded = [a for a in d.mount_axes if a in ("z", "rx", "ry")]
    add("gravity", "[0, 0, -9.81] m/s^2", "on the ground, the URDF's z up; [0, 0, 0] in orbit or for a horizontal arm"
        + (f". It loads the springs along {', '.join(loaded)}: a run starts at the springs' rest, so the base "
           "first sags under the robot's weight (stiffen them, or start without gravity)" if loaded else ""))
    if d.mount_axes:
        add("[mount].axes", ", ".join(d.mount_axes), "the directions the base gives way in (given to new-model)")
        add("[mount].stiffness", _list(d.stiffness[: len(d.mount_axes)], 3),
            f"a base mode at {BASE_FREQUENCY:g} Hz with the robot's mass (or inertia about the axis) at the first "
            f"posture, {_list(d.base_inertia[: len(d.mount_axes)], 3)} kg or kg m^2: measure or compute the real mount")
        add("[mount].damping", _list(d.damping[: len(d.mount_axes)], 3),
            f"damping ratio {100 * BASE_DAMPING_RATIO:g} % (a lightly damped structure)")
        add("[mount].mass", "0 (none)", "a platform between the springs and the robot; only the robot's links move")
    if d.flexible:
        add("[base].stiffness, [base].damping", "as for the mount", "the same guesses for the URDF's flexible joints")
    add("[end_effector].frame", d.tip, "chosen by its name" if guessed_tip else "given to new-model")
    add("[end_effector].task", ", ".join(d.task), {2: "the tip's position in the plane x, y (the arm has n = k + 2 "
                                                       "joints)", 3: "the tip's position", 6: "the tip's pose"}[len(d.task)])
    if d.locked:
        add("[locked]", ", ".join(f"{n} = {_num(_deg(d.kinds[n], v))}" for n, v in d.locked.items()),
            f"joints off the chain from the root to {d.tip} (a gripper, another branch), held at 0 or at the "
            "nearer limit")
    add("[arm].damping", "the URDF's <dynamics damping>, else 0", "no joint friction where the URDF gives none")
    add("[arm].torque_limit", "the URDF's effort limits", f"{DEFAULT_EFFORT:g} where the URDF gives none")
    add("[posture].arm", _list([_deg(d.kinds[n], v) for n, v in zip(d.arm, d.posture)]),
        "the middle of each joint's limits (0 for a continuous joint)"
        + (f", every other joint turned by {bend:+g} rad because the middle is singular" if bend else ""))
    add("[posture].base", "all 0", "the spring's rest position, where every run starts")
    add("[path].direction", _list(d.direction, 3), "horizontally towards the root's axis")
    add("[path].length", f"{_num(d.length, 3)} m", f"{100 * PATH_FRACTION:g} % of the tip's distance from the "
        "root: check det A along the path with `fbm path-scan`")
    add("scenarios/first.toml [gains]", f"kp = {_num(TIP_BANDWIDTH ** 2)}, kd = {_num(2 * TIP_BANDWIDTH)}, "
        f"kvs for a base damping ratio of {100 * VS_DAMPING_RATIO:g} %",
        f"a tip loop at {TIP_BANDWIDTH:g} rad/s, critically damped, well above the motion's")
    add("scenarios/first.toml [gains].kl", "0, self_motion_damping = \"never\"",
        "the paper's law; where `fbm analyze` finds the self-motion of VS unstable, set kl (1/s) and "
        "self_motion_damping = \"always\" (docs/design.md)")
    add("scenarios/first.toml [initial].deflection", "all 0",
        "the motion alone excites the base; a deflected start asks the reaction null space for more (the "
        "VS law's joint rates grow as the reaction margin falls): raise it step by step")
    add("scenarios/first.toml [limits]", "0.05 / 0.1 (m or rad), 10 / 20 (m/s or rad/s)",
        "the plant's breakdown and the controller's refusal: set them from the real structure")


def _kvs(d):
    return np.maximum(2 * VS_DAMPING_RATIO * np.sqrt(d.stiffness * d.base_inertia) - d.damping, 0.0)


def _joint_line(d, joint):
    role = ("[arm]" if joint.name in d.arm else "[base]" if joint.name in d.flexible else
            "[locked]" if joint.name in d.locked else "")
    kind = joint.kind or joint.type
    parts = [f"{joint.name:<28}", f"{joint.type:<10}"]
    if joint.kind and joint.lower is not None and joint.upper is not None and joint.type != "continuous":
        parts.append(f"{_num(_deg(kind, joint.lower))} .. {_num(_deg(kind, joint.upper))} {_unit(kind)}")
    if joint.effort is not None and joint.kind:
        parts.append(f"effort {_num(joint.effort)}")
    return "#   " + "  ".join(parts) + (f"  -> {role}" if role else "")


def _effort(joint):
    return joint.effort if joint.effort is not None and joint.effort > 0 else DEFAULT_EFFORT


def _entry(assignment, comment=""):
    """``key = value``, its comment aligned after it."""
    return f"{assignment:<38} # {comment}" if comment else assignment


def _units(kinds, quantity):
    return " or ".join(dict.fromkeys(_unit(kind, quantity) for kind in kinds))


def model_toml(d, urdf_name):
    """The text of ``model.toml``."""
    by_name = {j.name: j for j in d.source.joints}
    arm = [by_name[n] for n in d.arm]
    mount_k = len(d.mount_axes)
    mount_kinds = [MOUNT_AXES[a][0] for a in d.mount_axes]
    lines = [
        f"# {d.name}: what the URDF cannot say. Written by `fbm new-model` from {urdf_name};",
        "# values marked 'assumption' are first guesses to replace: README.md lists each with its reasoning.",
        "#",
        "# The URDF's joints, in file order (limits in the units of this file; effort in N m or N):",
        *(_joint_line(d, j) for j in d.source.joints),
        f"# Its links (frames for [base].frame and [end_effector].frame): {', '.join(d.source.links)}",
        "",
        _entry(f"name = {json.dumps(d.name)}", "prefixes every generated symbol; the folder's name"),
        _entry(f"urdf = {json.dumps(urdf_name)}", "the vendor's URDF, used as it is (meshes, other tags ignored)"),
        _entry("gravity = [0.0, 0.0, -9.81]", "m/s^2, world frame (assumption)"),
        _entry('angle_unit = "deg"', 'revolute values in [posture] and [locked]: "deg" or "rad"'),
        "",
    ]
    if d.mount_axes:
        lines += [
            f"# The flexible mount: springs between the ground and the URDF's root link {d.source.root!r},",
            "# added by the tool (joints mount_<axis>, the first flexible coordinates). Axes, in this order:",
            "# x, y, z prismatic along the world's axes; rx, ry, rz revolute about them, through the root's",
            "# origin.",
            "[mount]",
            _entry(f"axes = {_names(d.mount_axes)}", "assumption"),
            _entry(f"stiffness = {_list(d.stiffness[:mount_k], 3)}",
                   f"{_units(mount_kinds, 'stiffness')} (assumption: a {BASE_FREQUENCY:g} Hz base mode)"),
            _entry(f"damping = {_list(d.damping[:mount_k], 3)}",
                   f"{_units(mount_kinds, 'damping')} (assumption: damping ratio {100 * BASE_DAMPING_RATIO:g} %)"),
            _entry("mass = 0.0", "kg, a platform fixed at the root's origin (assumption: none)"),
            _entry("inertia = [0.0, 0.0, 0.0]", "kg m^2, the platform's ixx, iyy, izz about its centre"),
            "",
        ]
    lines += ["[base]", _entry(f"frame = {json.dumps(d.base_frame)}", "J_e and the base motion are expressed in this frame")]
    if d.flexible:
        kinds = [by_name[n].kind for n in d.flexible]
        lines += [
            _entry(f"joints = {_names(d.flexible)}", "the URDF's own flexible joints, after the mount's springs"),
            _entry(f"stiffness = {_list(d.stiffness[mount_k:], 3)}", f"{_units(kinds, 'stiffness')} (assumption)"),
            _entry(f"damping = {_list(d.damping[mount_k:], 3)}", f"{_units(kinds, 'damping')} (assumption)"),
        ]
    else:
        lines += ["# joints, stiffness, damping: the URDF's own flexible joints, if any, after the mount's"]
    arm_kinds = [j.kind for j in arm]
    lines += [
        "",
        "[arm]                                  # the actuated joints, in Pinocchio's tree order",
        f"joints = {_names(d.arm)}",
        _entry(f"damping = {_list([j.damping or 0.0 for j in arm])}",
               f"D_m, {_units(arm_kinds, 'damping')}: the URDF's <dynamics damping>, else 0 (assumption)"),
        _entry(f"torque_limit = {_list([_effort(j) for j in arm])}",
               f"N m or N: the URDF's effort limits, else {DEFAULT_EFFORT:g} (assumption)"),
        "",
    ]
    if d.locked:
        lines += ["# Joints held at a value, as fixed joints (revolute in angle_unit, prismatic in m)", "[locked]"]
        lines += [_entry(f"{json.dumps(n)} = {_num(_deg(d.kinds[n], v))}", f"{_unit(d.kinds[n])} (assumption)")
                  for n, v in d.locked.items()]
        lines += [""]
    lines += [
        "[end_effector]",
        _entry(f"frame = {json.dumps(d.tip)}", "the tip (assumption)"),
        _entry(f"task = {_names(d.task)}", "rows of the tip's twist tracked: x, y, z, wx, wy, wz"),
        "",
        "[posture]                              # the springs' rest and the first posture of every run",
        _entry(f"base = {_list(np.zeros(d.k))}", "m or rad, one per flexible coordinate"),
        _entry(f"arm = {_list([_deg(d.kinds[n], v) for n, v in zip(d.arm, d.posture)])}",
               f"{_units(arm_kinds, 'value')} (assumption)"),
        "",
        "[path]                                 # a straight line from the tip's first position",
        _entry(f"direction = {_list(d.direction, 3)}", "world frame (assumption)"),
        _entry(f"length = {_num(d.length, 3)}", "m (assumption)"),
        "",
        "# [control] (optional): zeta = \"eq21\" | \"eq37\"; base_acceleration = \"model\" | \"delayed\" |",
        "# \"neglect\"; nullspace = \"pinv\" | \"beta_n\"; mc_task = the task rows MC keeps; mc_momentum =",
        "# \"coupling\" or momentum axes (docs/design.md).",
        "",
    ]
    return "\n".join(lines)


def scenario_toml(d):
    """The text of ``scenarios/first.toml``: vibration suppression all along."""
    m, k = len(d.task), d.k
    kmom = k
    deflection = np.zeros(k)
    return "\n".join([
        'description = "First run: vibration suppression along the path (written by fbm new-model)"',
        "",
        "[motion]",
        "duration = 5.0        # s, quintic time law along [path] (assumption)",
        "rest = 1.0            # s at rest at the goal",
        "dt = 0.001            # s, control and integration step",
        "retime = false        # the path-timing slack of the switching-free law (off)",
        "retime_margin = 1.0",
        "retime_min_rate = 1.0",
        "retime_time = 0.1",
        "",
        "[gains]               # over the task rows " + _names(d.task),
        f"kp = {_list([TIP_BANDWIDTH ** 2] * m)}   # 1/s^2 (assumption: tip loop at {TIP_BANDWIDTH:g} rad/s)",
        f"kd = {_list([2 * TIP_BANDWIDTH] * m)}   # 1/s (critically damped)",
        f"kvs = {_list(_kvs(d), 3)}   # N s/m or N m s/rad (assumption: base damping ratio about "
        f"{100 * VS_DAMPING_RATIO:g} %)",
        f"kmc = {_list([10.0] * kmom)}   # 1/s, momentum loop of MC (not used here)",
        "kl = 0.0              # 1/s, self-motion damping (off)",
        "sr_eps = 0.0          # the switching-free law's damping rule (not used)",
        "sr_lambda = 0.0",
        "sr_h = 0.0",
        "",
        "[neighbourhood]       # of the dynamic singularity: none here, VS all along",
        'outside = "vs"       # the law outside the neighbourhood (the paper\'s VS)',
        'inside = "vs"',
        'enter = "never"       # never, base_accel, det_below, time, margin_below',
        'exit = "never"        # never, det_above, time, margin_above',
        "a_max = 1.0           # m/s^2 (base_accel; not used)",
        "d_max = 1.0e-3        # |det A| threshold (det_below, det_above; not used)",
        "t_in = 0.0            # s (time; not used)",
        "t_out = 6.0           # s (time; not used)",
        "reparameterize = false",
        "replan = false",
        "max_entries = 1",
        'self_motion_damping = "never"   # never, after_exit, always',
        "margin_in = 0.5       # reaction-margin triggers (not used)",
        "margin_out = 0.5",
        "",
        "[limits]              # assumption: set them from the real structure",
        "max_deflection = 0.1        # m or rad: the controller refuses a base measurement beyond this",
        "max_rate = 20.0             # m/s or rad/s",
        "max_hold_steps = 10",
        "plant_max_deflection = 0.05 # m or rad: breakdown of the simulated plant",
        "plant_max_rate = 10.0       # m/s or rad/s on any coordinate: breakdown",
        "",
        "[initial]",
        f"deflection = {_list(deflection)}   # m or rad, the base's deflection at the start (assumption)",
        "",
    ])


def readme(d, urdf_name):
    """The text of the model's README: what was read, what was assumed."""
    rows = "\n".join(f"| `{a.key}` | {a.value} | {a.reason} |" for a in d.assumptions)
    locked = ", ".join(d.locked) or "none"
    mount = (f"a mount of springs along {', '.join(d.mount_axes)} under the root link `{d.source.root}`"
             if d.mount_axes else "no mount")
    flexible = f", the URDF's flexible joints {', '.join(d.flexible)}" if d.flexible else ""
    summary = textwrap.fill(
        f"Written by `fbm new-model` from `{urdf_name}` (copied here unchanged). The controller is derived "
        f"from that URDF with what `model.toml` adds: {mount}{flexible}; the locked joints ({locked}); the "
        f"actuated joints {', '.join(d.arm)} (n = {len(d.arm)}); the tip `{d.tip}` tracking "
        f"{', '.join(d.task)} (m = {len(d.task)}).", 96)
    return f"""# {d.name}: {d.source.tree.getroot().get('name', d.name)} on a flexible mount

{summary}

## Read from the URDF

Masses, inertias and link geometry; the joint axes; the effort limits (`[arm].torque_limit`,
{DEFAULT_EFFORT:g} where a joint gives none); `<dynamics damping>` (`[arm].damping`, 0 where a
joint gives none); the joint limits, for the first posture only (the controller reads no limit).

## Assumptions still to be filled in

Every value below is a first guess of `fbm new-model`, not a property of the robot. Replace each
with a measured or computed one and write its source here.

| key | value | reasoning |
|---|---|---|
{rows}

## Next steps

```
make runtime                          # generated/{d.name}/ and build/{d.name}/ (the model is discovered)
.venv/bin/fbm path-scan {d.name}          # det A along the path
.venv/bin/fbm simulate {d.name}/first     # the first run with the C runtime, logs in out/{d.name}/
.venv/bin/fbm analyze {d.name}/first --out out/{d.name} --logs out   # poles, damping: out/{d.name}/analysis/
.venv/bin/fbm report {d.name}/first       # figures and out/{d.name}/report.html
```

The walk, step by step, and what to fill in: `docs/own-robot.md`.
"""


def new_model(name, urdf, into=MODELS_DIR, mount_axes=("x", "y"), flexible=(), tip=None):
    """Write a model folder for a vendor URDF (see the module's docstring).

    Returns
    -------
    Path
        The new folder ``into/name``.

    Raises
    ------
    ModelError
        The name is taken or not a C identifier, the URDF is refused, or the model written
        does not load (nothing is left behind).
    """
    from .scenario import load_scenario

    if not name.isidentifier() or not name.islower():
        raise ModelFileError(f"a model's name must be a lower-case C identifier, got {name!r}")
    urdf, into = Path(urdf), Path(into)
    if not urdf.is_file():
        raise ModelFileError(f"URDF not found: {urdf}")
    target = into / name
    if target.exists():
        raise ModelFileError(f"{relative(target)} exists: choose another name or remove it")
    d = draft(name, urdf, tuple(mount_axes), tuple(flexible), tip)
    into.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(dir=into, prefix=f".new-{name}-"))
    try:
        folder = staging / name
        (folder / "scenarios").mkdir(parents=True)
        shutil.copyfile(urdf, folder / urdf.name)
        (folder / "model.toml").write_text(model_toml(d, urdf.name))
        (folder / "scenarios" / "first.toml").write_text(scenario_toml(d))
        (folder / "README.md").write_text(readme(d, urdf.name))
        load_scenario(folder / "scenarios" / "first.toml")  # loads and validates the model too
        folder.rename(target)
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    return target
