"""Scenarios as files: ``models/<model>/scenarios/<name>.toml``, validated and rendered into the
parameter file of the C runtime (the format documented in ``runtime_c/params.h``)."""

from __future__ import annotations

import dataclasses
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .contract import (ENTER_TRIGGERS, EXIT_TRIGGERS, MAX_STEPS, MODES, PARAMETER_RANGES, PLANT_NOMINAL,
                       SELF_MOTION_DAMPING, pack_gains, plant_layout)
from .errors import ModelFileError, ParameterError
from .model import TWIST_COMPONENTS, is_finite_number, load_model
from .paths import model_dir, relative


# The ranges are codegen/contract.py's PARAMETER_RANGES, which the C parser reads from the generated
# header (runtime_c/params.c, ctl_params.c); tests/test_limits.py feeds one table of cases to both.

_SCHEMA = {
    "": {"description", "motion", "gains", "neighbourhood", "limits", "initial"},
    "motion": {"duration", "rest", "dt", "retime", "retime_margin", "retime_min_rate", "retime_time"},
    "gains": {"kp", "kd", "kvs", "kmc", "kl", "sr_eps", "sr_lambda", "sr_h"},
    "neighbourhood": {"outside", "inside", "enter", "exit", "a_max", "d_max", "t_in", "t_out",
                      "reparameterize", "replan", "max_entries", "self_motion_damping",
                      "margin_in", "margin_out"},
    "limits": {"max_deflection", "max_rate", "max_hold_steps", "plant_max_deflection",
               "plant_max_rate"},
    "initial": {"deflection"},
    "path": {"direction", "length", "start"},
    "plant": {"mass_scale", "com_offset", "inertia_scale", "payload", "stiffness_scale", "damping_scale",
              "joint_damping_scale"},
    "sensors": {"seed", "base_quantum", "base_noise", "base_rate_quantum", "base_rate_noise", "rate_quantum",
                "rate_noise", "base_delay", "torque_quantum", "torque_bias"},
}
#: Sections and keys a scenario may leave out: its path is the model's unless it says otherwise,
#: its plant is the nominal one and it has no sensor models unless ``[plant]`` and ``[sensors]`` say.
_OPTIONAL = {"": {"path", "plant", "sensors"}, "path": {"direction", "length", "start"},
             "plant": _SCHEMA["plant"], "sensors": _SCHEMA["sensors"]}

#: The runtime keys of ``[plant]`` and ``[sensors]`` (runtime_c/params.h): (parameter, section, key,
#: integer). A list's length is the layout's (codegen/contract.py, plant_layout) or the number of
#: actuated joints (torque_bias); absent from a scenario, the value is the nominal plant's or off.
_RUNTIME_KEYS = (
    ("plant_mass_scale", "plant", "mass_scale", False),
    ("plant_com_offset", "plant", "com_offset", False),
    ("plant_inertia_scale", "plant", "inertia_scale", False),
    ("plant_payload", "plant", "payload", False),
    ("plant_stiffness_scale", "plant", "stiffness_scale", False),
    ("plant_damping_scale", "plant", "damping_scale", False),
    ("plant_joint_damping_scale", "plant", "joint_damping_scale", False),
    ("sensor_seed", "sensors", "seed", True),
    ("sensor_base_quantum", "sensors", "base_quantum", False),
    ("sensor_base_noise", "sensors", "base_noise", False),
    ("sensor_base_rate_quantum", "sensors", "base_rate_quantum", False),
    ("sensor_base_rate_noise", "sensors", "base_rate_noise", False),
    ("sensor_rate_quantum", "sensors", "rate_quantum", False),
    ("sensor_rate_noise", "sensors", "rate_noise", False),
    ("sensor_base_delay", "sensors", "base_delay", True),
    ("torque_quantum", "sensors", "torque_quantum", False),
    ("torque_bias", "sensors", "torque_bias", False),
)


class ScenarioError(ModelFileError):
    """A scenario file is missing, malformed, or has an entry out of range."""


@dataclass(frozen=True)
class Scenario:
    """A validated scenario: the model it runs on and every runtime parameter."""

    model: object
    name: str
    path: Path
    description: str
    params: dict

    @property
    def ref(self):
        """``<model>/<name>``."""
        return f"{self.model.name}/{self.name}"

    def with_params(self, name, **changes):
        """A copy named ``name`` with some runtime parameters changed (the keys of
        :attr:`params`; lists as arrays), checked as a scenario file would be."""
        unknown = sorted(set(changes) - set(self.params))
        if unknown:
            raise ScenarioError(f"unknown parameter {unknown[0]!r}; expected one of {sorted(self.params)}")
        params = dict(self.params)
        for key, value in changes.items():
            params[key] = np.asarray(value, float).ravel() if isinstance(self.params[key], np.ndarray) else value
        if "path_direction" in changes:
            params["path_direction"] = params["path_direction"] / np.linalg.norm(params["path_direction"])
        _check_consistency(self.model, params)
        return dataclasses.replace(self, name=name, params=params)

    def law_gains(self, exited=False, start_margin=1.0):
        """The control laws' ``gains`` input as the runtime packs it
        (:func:`codegen.contract.gain_layout`): ``K_p``, ``K_d`` over the six twist components,
        ``K_vs``, ``K_mc``; ``K_L``, which is ``kl`` where the self-motion damping acts
        (``always``, or ``after_exit`` once the neighbourhood has been left: ``exited``) and 0
        elsewhere; the SR law's ``sr_eps`` and ``sr_lambda`` times the reaction margin at the
        start of the run (``start_margin``: what ``ctl_init`` finds at the initial posture)."""
        p = self.params
        on = p["self_motion_damping"] == "always" or (p["self_motion_damping"] == "after_exit" and exited)
        return pack_gains(self.model, kp=p["kp"], kd=p["kd"], kvs=p["kvs"], kmc=p["kmc"],
                          kl=p["kl"] if on else 0.0, sr_eps=p["sr_eps"] * start_margin,
                          sr_lambda=p["sr_lambda"] * start_margin, sr_h=p["sr_h"])


def scenario_path(ref):
    """The file of scenario ``<model>/<name>``, or ``ref`` itself when it names a ``.toml`` file
    (``<model folder>/scenarios/<name>.toml``: a model kept outside ``models/``)."""
    if str(ref).endswith(".toml"):
        return Path(ref)
    model, sep, name = str(ref).partition("/")
    if not sep or not model or not name:
        raise ScenarioError(f"a scenario is named <model>/<name> or is a path to its .toml file, got {ref!r}")
    return model_dir(model) / "scenarios" / f"{name}.toml"


def list_scenarios(model_name):
    """Names ``<model>/<name>`` of the scenarios shipped with a model, sorted.

    Raises
    ------
    ScenarioError
        There is no such model, or it has no scenario: a command given it would do nothing.
    """
    if not model_name or not model_dir(model_name).is_dir():
        raise ScenarioError(f"no model {model_name!r} in {relative(model_dir(''))}/: expected a model "
                            f"name or <model>/<scenario>")
    folder = model_dir(model_name) / "scenarios"
    refs = sorted(f"{model_name}/{p.stem}" for p in folder.glob("*.toml"))
    if not refs:
        raise ScenarioError(f"model {model_name!r} has no scenario in {relative(folder)}/")
    return refs


def expand_refs(names):
    """Scenario arguments: ``<model>/<name>`` or a scenario file as they are, ``<model>`` as every
    scenario of the model."""
    refs = []
    for name in names:
        refs += [name] if "/" in name or name.endswith(".toml") else list_scenarios(name)
    return refs


def _number(table, section, key, param=""):
    """A finite number within the range of ``param`` (codegen/contract.py; by default the key's,
    None for no range)."""
    value = table[key]
    if not is_finite_number(value):
        raise ScenarioError(f"[{section}].{key} must be a finite number, got {value!r}")
    _check_range(section, key, param, value)
    return float(value)


def _check_range(section, key, param, value, where=""):
    param = param if param != "" else key
    if param is not None and value not in PARAMETER_RANGES[param]:
        raise ParameterError(f"[{section}].{key}{where} must be {PARAMETER_RANGES[param].text}, got {value!r}")


def _list(table, section, key, length):
    value = table[key]
    if not isinstance(value, list) or not all(is_finite_number(x) for x in value):
        raise ScenarioError(f"[{section}].{key} must be a list of finite numbers, got {value!r}")
    if len(value) != length:
        raise ScenarioError(f"[{section}].{key} has {len(value)} entries, expected {length}")
    return np.array(value, dtype=float)


def _integer(table, section, key, param=""):
    """An integer within the range of ``param`` (as :func:`_number`)."""
    value = table[key]
    if isinstance(value, bool) or not isinstance(value, int):
        raise ScenarioError(f"[{section}].{key} must be an integer, got {value!r}")
    _check_range(section, key, param, value)
    return value


def _choice(table, section, key, choices):
    value = table[key]
    if value not in choices:
        raise ScenarioError(f"[{section}].{key} must be one of {list(choices)}, got {value!r}")
    return value


def _flag(table, section, key):
    value = table[key]
    if not isinstance(value, bool):
        raise ScenarioError(f"[{section}].{key} must be true or false, got {value!r}")
    return int(value)


def _check_keys(table, section):
    allowed = _SCHEMA[section]
    where = f"[{section}]" if section else "the top level"
    unknown = sorted(set(table) - allowed)
    if unknown:
        raise ScenarioError(f"unknown key {unknown[0]!r} in {where}; expected {sorted(allowed)}")
    missing = sorted(allowed - set(table) - _OPTIONAL.get(section, set()))
    if missing:
        raise ScenarioError(f"missing key {missing[0]!r} in {where}")


def _task_gains(model, values):
    """Gains given over the task rows, spread over the six twist components."""
    full = np.zeros(6)
    for row, value in zip(model.task_rows, values):
        full[row] = value
    return full


def load_scenario(ref):
    """Read and validate scenario ``<model>/<name>``.

    Parameters
    ----------
    ref : str or Path
        ``<model>/<name>``, for ``models/<model>/scenarios/<name>.toml``, or the path of a
        scenario file in the ``scenarios/`` folder of a model folder.

    Returns
    -------
    Scenario

    Raises
    ------
    ScenarioError, ParameterError
        The file is missing or malformed, or an entry is missing, unknown or out of range.
    """
    path = scenario_path(ref)
    if not path.is_file():
        raise ScenarioError(f"scenario file not found: {path}")
    try:
        doc = tomllib.loads(path.read_bytes().decode("utf-8"))
    except tomllib.TOMLDecodeError as e:
        raise ScenarioError(f"{path}: malformed TOML: {e}") from e
    except UnicodeDecodeError as e:
        raise ScenarioError(f"{path}: not UTF-8 text (byte {e.object[e.start]:#04x} at offset {e.start}); "
                            "a scenario file is TOML, which is UTF-8") from e
    if path.parent.name != "scenarios":
        raise ScenarioError(f"{path}: a scenario file lives in the scenarios/ folder of its model")
    return validate_scenario(load_model(path.parent.parent), path, doc)


def validate_scenario(model, path, doc):
    """Validate a scenario's TOML document (:func:`load_scenario` without the file).

    Parameters
    ----------
    model : RobotModel
    path : Path
        The scenario's file (its stem is the scenario's name).
    doc : dict
        The parsed TOML.

    Returns
    -------
    Scenario
    """
    _check_keys(doc, "")
    for section in _OPTIONAL[""]:
        doc.setdefault(section, {})
    for section in _SCHEMA:
        if section:
            if not isinstance(doc[section], dict):
                raise ScenarioError(f"[{section}] must be a table")
            _check_keys(doc[section], section)
    k, k_mom = model.k, model.control.momentum_rows(model.k)
    mo, ga, nb, li = doc["motion"], doc["gains"], doc["neighbourhood"], doc["limits"]
    params = {
        "model": model.name,
        "dt": _number(mo, "motion", "dt"),
        "duration": _number(mo, "motion", "duration"),
        "rest": _number(mo, "motion", "rest"),
        "kp": _task_gains(model, _all_in_range(_list(ga, "gains", "kp", model.m), "gains", "kp")),
        "kd": _task_gains(model, _all_in_range(_list(ga, "gains", "kd", model.m), "gains", "kd")),
        "kvs": _all_in_range(_list(ga, "gains", "kvs", k), "gains", "kvs"),
        "kmc": _all_in_range(_list(ga, "gains", "kmc", k_mom), "gains", "kmc"),
        "inside_mode": _choice(nb, "neighbourhood", "inside", MODES),
        "outside_mode": _choice(nb, "neighbourhood", "outside", MODES),
        "enter": _choice(nb, "neighbourhood", "enter", ENTER_TRIGGERS),
        "exit": _choice(nb, "neighbourhood", "exit", EXIT_TRIGGERS),
        "a_max": _number(nb, "neighbourhood", "a_max"),
        "d_max": _number(nb, "neighbourhood", "d_max"),
        "t_in": _number(nb, "neighbourhood", "t_in"),
        "t_out": _number(nb, "neighbourhood", "t_out"),
        "reparameterize": _flag(nb, "neighbourhood", "reparameterize"),
        "replan": _flag(nb, "neighbourhood", "replan"),
        "max_deflection": _number(li, "limits", "max_deflection"),
        "max_rate": _number(li, "limits", "max_rate"),
        "max_hold_steps": _integer(li, "limits", "max_hold_steps"),
        "plant_max_deflection": _number(li, "limits", "plant_max_deflection"),
        "plant_max_rate": _number(li, "limits", "plant_max_rate"),
        "initial_deflection": _list(doc["initial"], "initial", "deflection", k),
        "max_entries": _integer(nb, "neighbourhood", "max_entries"),
        "kl": _number(ga, "gains", "kl"),
        "self_motion_damping": _choice(nb, "neighbourhood", "self_motion_damping", SELF_MOTION_DAMPING),
        "margin_in": _number(nb, "neighbourhood", "margin_in"),
        "margin_out": _number(nb, "neighbourhood", "margin_out"),
        "sr_eps": _number(ga, "gains", "sr_eps"),
        "sr_lambda": _number(ga, "gains", "sr_lambda"),
        "sr_h": _number(ga, "gains", "sr_h"),
        "retime": _flag(mo, "motion", "retime"),
        "retime_margin": _number(mo, "motion", "retime_margin"),
        "retime_min_rate": _number(mo, "motion", "retime_min_rate"),
        "retime_time": _number(mo, "motion", "retime_time"),
        **_path(doc["path"], model),
        "log_every": 1,  # the SIL's logging, not the scenario's: codegen.sim.simulate.run_scenario
        **_runtime_params(doc, model),
    }
    _check_consistency(model, params)
    description = doc["description"]
    if not isinstance(description, str):
        raise ScenarioError("description must be a string")
    return Scenario(model=model, name=path.stem, path=path, description=description, params=params)


def _path(table, model):
    """The path and the arm's start posture: the model's, or the scenario's ``[path]`` (``direction``
    a non-zero vector, normalised; ``length`` in m; ``start`` the actuated joints at t = 0, SI:
    rad for revolute joints, m for prismatic ones)."""
    direction = model.path_direction
    if "direction" in table:
        direction = _list(table, "path", "direction", 3)
        norm = float(np.linalg.norm(direction))
        if norm == 0.0:
            raise ParameterError("[path].direction must be a non-zero vector, got [0, 0, 0]")
        direction = direction / norm
    length = _number(table, "path", "length", "path_length") if "length" in table else model.path_length
    start = model.q_rest[model.k:]
    if "start" in table:
        start = _all_in_range(_list(table, "path", "start", model.n), "path", "start", "initial_arm")
    return {"path_direction": np.asarray(direction, float), "path_length": float(length),
            "initial_arm": np.asarray(start, float)}


def _runtime_length(model, param):
    """Entries of a ``[plant]`` or ``[sensors]`` parameter: 0 for a number (the payload and the
    sensors' own), else the list's length (one per body, flexible coordinate or joint, even when
    there is one)."""
    if param.startswith("plant_") and param != "plant_payload":
        return dict(plant_layout(model))[param[len("plant_"):]]
    return model.n if param == "torque_bias" else 0


def _runtime_default(model, param, integer):
    """The nominal plant's value, or off."""
    n = _runtime_length(model, param)
    value = PLANT_NOMINAL[param[len("plant_"):]] if param.startswith("plant_") else 0.0
    if integer:
        return 0
    return np.full(n, value) if n else value


def _runtime_params(doc, model):
    """The runtime's ``plant_*``, ``sensor_*`` and ``torque_*`` parameters from ``[plant]`` and
    ``[sensors]`` (``com_offset`` as one ``[x, y, z]`` per body); the ranges are checked by
    :func:`_check_runtime_ranges`."""
    out = {}
    for param, section, key, integer in _RUNTIME_KEYS:
        table, n = doc[section], _runtime_length(model, param)
        if key not in table:
            out[param] = _runtime_default(model, param, integer)
        elif integer:
            out[param] = _integer(table, section, key, None)  # ranges: _check_runtime_ranges
        elif key == "com_offset":
            value = table[key]
            if not isinstance(value, list) or not all(isinstance(row, list) and len(row) == 3 for row in value):
                raise ScenarioError(f"[{section}].{key} must be a list of [x, y, z] offsets (m), one per body, "
                                    f"got {value!r}")
            out[param] = _list({key: [x for row in value for x in row]}, section, key, n)
        elif n:
            out[param] = _list(table, section, key, n)
        else:
            out[param] = _number(table, section, key, None)
    return out


def _check_runtime_ranges(model, p):
    """The ranges of ``[plant]`` and ``[sensors]``, entry by entry, with the C parser's words."""
    for param, section, key, integer in _RUNTIME_KEYS:
        n = _runtime_length(model, param)
        values = np.atleast_1d(np.asarray(p[param], float))
        if integer and (isinstance(p[param], bool) or not isinstance(p[param], (int, np.integer))):
            raise ScenarioError(f"[{section}].{key} must be an integer, got {p[param]!r}")
        if values.size != max(n, 1):
            raise ScenarioError(f"[{section}].{key} has {values.size} entries, expected {max(n, 1)}")
        for i, x in enumerate(values):
            _check_range(section, key, param, p[param] if not n else float(x), f" value {i + 1}" if n else "")


def _all_in_range(values, section, key, param=""):
    """A list whose every entry is within the range of ``param`` (by default the key's)."""
    param = param or key
    if not all(float(x) in PARAMETER_RANGES[param] for x in values):
        raise ParameterError(f"[{section}].{key} must be {PARAMETER_RANGES[param].text}, got {values.tolist()}")
    return values


def _check_consistency(model, p):
    _check_runtime_ranges(model, p)
    end = p["duration"] + p["rest"]
    if p["dt"] > p["duration"]:
        raise ParameterError(f"[motion].dt = {p['dt']} s is longer than the motion ({p['duration']} s)")
    if end / p["dt"] > MAX_STEPS:
        raise ParameterError(f"[motion] gives {end / p['dt']:.3g} steps of dt = {p['dt']} s "
                             f"(duration + rest = {end} s); at most {MAX_STEPS:.0e} are run")
    if p["t_in"] >= end:
        raise ParameterError(f"[neighbourhood].t_in = {p['t_in']} s is not before the end of the run "
                             f"(duration + rest = {end} s)")
    if p["t_out"] <= p["t_in"]:
        raise ParameterError(f"[neighbourhood] needs t_in < t_out, got {p['t_in']} and {p['t_out']}")
    if p["margin_out"] < p["margin_in"]:
        raise ParameterError(f"[neighbourhood] needs margin_in <= margin_out, got {p['margin_in']} "
                             f"and {p['margin_out']}")
    if p["retime"] and p["enter"] != "never":
        raise ParameterError("[motion].retime needs [neighbourhood].enter = 'never': it is the "
                             "switching-free path-timing slack")
    if p["reparameterize"] and p["inside_mode"] != "mc":
        raise ParameterError("[neighbourhood].reparameterize needs inside = 'mc'")
    if p["reparameterize"]:
        # The re-parameterised reference has no velocity along the tracked rows (runtime_c/ctl.c):
        # the rows MC keeps must be orthogonal to the path.
        axes = [TWIST_COMPONENTS.index(c) for c in model.control.mc_task if c in ("x", "y", "z")]
        if any(abs(p["path_direction"][a]) > 1e-12 for a in axes):
            raise ParameterError("reparameterize needs the rows MC tracks to be orthogonal to the path")
    if (np.abs(p["initial_deflection"]) >= p["plant_max_deflection"]).any():
        raise ParameterError("[initial].deflection must be smaller than [limits].plant_max_deflection")
    if (np.abs(p["initial_deflection"]) >= p["max_deflection"]).any():
        raise ParameterError("[initial].deflection must be smaller than [limits].max_deflection (the "
                             "controller would refuse its first measurement)")
    for key in ("deflection", "rate"):
        guard, plant = p[f"max_{key}"], p[f"plant_max_{key}"]
        if guard < plant:
            # the controller would refuse, as a sensor fault, states the simulated plant survives
            raise ParameterError(f"[limits].max_{key} = {guard} (the controller's input guard) is below "
                                 f"plant_max_{key} = {plant} (the plant's breakdown bound); expected "
                                 f"max_{key} >= plant_max_{key}")


def _format(value):
    if isinstance(value, np.ndarray):
        return " ".join(repr(float(x)) for x in value)
    if isinstance(value, float):
        return repr(value)
    return str(value)


def render_params(scenario):
    """The runtime's parameter file for a scenario (text, keys in ``runtime_c/params.h`` order)."""
    lines = [f"# {scenario.ref}: rendered from {scenario.path.name} by codegen.scenario; do not edit"]
    lines += [f"{key} = {_format(value)}" for key, value in scenario.params.items()]
    return "\n".join(lines) + "\n"
