"""The interface between the generated laws, the Python tools and the C runtime, in one place.

Every layout the two languages share is defined here and nowhere else: the generator writes it
into ``<model>_model.h`` (offsets and sizes as macros) and into the manifest, the C runtime reads
the macros, and the Python side (the laws, the references, the analysis, the tests) reads these
functions.
"""

from __future__ import annotations

#: The control modes, in the order of the runtime's ``ctl_mode_t`` and of the log's ``mode``
#: column.
MODES = ("vs", "vs_off", "mc", "sr")

#: The runtime's status codes (``ctl_status_t``): name, value, what it says. Values below
#: :data:`STATUS_ERROR_FIRST` mean the outputs are the law's own.
STATUSES = (
    ("OK", 0, "ok"),
    ("SATURATED", 1, "saturated"),
    ("ERR_NULL", 16, "null pointer argument"),
    ("ERR_NOT_INITIALISED", 17, "not initialised"),
    ("ERR_ALREADY_INITIALISED", 18, "already initialised"),
    ("ERR_PARAMS", 19, "invalid parameter table"),
    ("ERR_WORK", 20, "work memory too small"),
    ("ERR_SPARSITY", 21, "generated output not dense"),
    ("ERR_INPUT", 22, "invalid input"),
    ("ERR_OUTPUT", 23, "non-finite law output"),
    ("ERR_LAYOUT", 24, "law interface differs from the generated header"),
)
STATUS_ERROR_FIRST = 16

#: The reference of one step, world frame: the desired tip position, rotation (column-major),
#: twist ``[v; w]`` and its derivative.
REF_LAYOUT = (("p_d", 3), ("R_d", 9), ("V_d", 6), ("Vdot_d", 6))

#: When the self-motion damping ``K_L`` of the VS law acts (the runtime's ``ctl_damping_t``).
SELF_MOTION_DAMPING = ("never", "after_exit", "always")

#: How the supervisor enters and leaves the neighbourhood (``ctl_enter_t``, ``ctl_exit_t``; the
#: meaning of each is in runtime_c/ctl.h).
ENTER_TRIGGERS = ("never", "base_accel", "det_below", "time", "margin_below")
EXIT_TRIGGERS = ("never", "det_above", "time", "margin_above")


class Range:
    """The values one run parameter may take (a key of the SIL's parameter file,
    runtime_c/params.h, and of the scenario it is rendered from): ``low`` and ``high`` (None: no
    bound), ``low`` excluded when ``low_open``; ``unit`` ends the words of the messages, and
    ``words`` replaces them where the range is checked together with other keys."""

    def __init__(self, low=None, high=None, low_open=False, unit="", words=""):
        self.low, self.high, self.low_open, self.unit, self._words = low, high, low_open, unit, words

    def __contains__(self, x):
        if x != x or x in (float("inf"), float("-inf")):  # not math.isfinite: an int beyond a double's range
            return False
        above = self.low is None or (x > self.low if self.low_open else x >= self.low)
        return above and (self.high is None or x <= self.high)

    @property
    def text(self):
        """What a value must be, as both languages' messages say it: ``in [1e-6, 0.1] s``."""
        if self._words:
            return self._words
        lo = _number_text(self.low)
        if self.high is None:
            words = f"{'>' if self.low_open else '>='} {lo}"
        else:
            words = f"in {'(' if self.low_open else '['}{lo}, {_number_text(self.high)}]"
        return f"{words} {self.unit}" if self.unit else words


def _number_text(x):
    """A bound as the messages write it: ``1e-6``, ``0.1``, ``10``, ``1e4``, ``1000000``."""
    if isinstance(x, int):
        return str(x)
    text = f"{x:.0e}" if abs(x) >= 1e3 and float(f"{x:.0e}") == x else f"{x:g}"
    mantissa, _, exponent = text.partition("e")
    return mantissa + (f"e{int(exponent)}" if exponent else "")


_TIMES_MARGIN = "(times the margin at the start)"
_TIMES_TORQUE = "(times the torque limit)"

#: The range of every bounded run parameter: the Python validator (codegen/scenario.py) and the C
#: parser and table check (runtime_c/params.c, ctl_params.c, through ``FBM_RANGE_<PARAM>`` of the
#: generated header) both read this table. The control step: below 1e-6 s the time of a step loses
#: its resolution and the run its meaning, above 0.1 s the laws are sampled too coarsely.
PARAMETER_RANGES = {
    "dt": Range(1e-6, 0.1, unit="s"),
    "duration": Range(0.0, 1e4, low_open=True, unit="s"),
    "rest": Range(0.0, 1e4, unit="s"),
    "kp": Range(0.0), "kd": Range(0.0), "kvs": Range(0.0), "kmc": Range(0.0),
    "a_max": Range(0.0, low_open=True), "d_max": Range(0.0, low_open=True),
    "t_in": Range(0.0, unit="s"),
    "t_out": Range(words="> t_in"),
    "reparameterize": Range(0, 1, words="0 or 1"), "replan": Range(0, 1, words="0 or 1"),
    "max_deflection": Range(0.0, low_open=True), "max_rate": Range(0.0, low_open=True),
    "max_hold_steps": Range(0, 1_000_000),
    "plant_max_deflection": Range(0.0, low_open=True), "plant_max_rate": Range(0.0, low_open=True),
    "initial_deflection": Range(words="with |x| < plant_max_deflection"),
    "max_entries": Range(1, 1_000_000),
    "kl": Range(0.0, unit="(1/s)"),
    "margin_in": Range(0.0, 1.0, low_open=True),
    "margin_out": Range(0.0, 1.0, low_open=True, words="in [margin_in, 1]"),
    "sr_eps": Range(0.0, unit=_TIMES_MARGIN), "sr_lambda": Range(0.0, unit=_TIMES_MARGIN),
    "sr_h": Range(0.0, 1.0),
    "retime": Range(0, 1, words="0 or 1"),
    "retime_margin": Range(0.0, low_open=True, unit=_TIMES_MARGIN),
    "retime_min_rate": Range(0.0, 1.0, low_open=True),
    "retime_time": Range(0.0, low_open=True, unit="s"),
    "path_direction": Range(-1.0, 1.0, words="in [-1, 1], together a unit vector"),
    "path_length": Range(0.0, 1e3, low_open=True, unit="m"),
    "initial_arm": Range(-1e3, 1e3, unit="(rad or m)"),
    "log_every": Range(0, 1_000_000),
    "plant_mass_scale": Range(0.1, 10.0),
    "plant_com_offset": Range(-10.0, 10.0, unit="m"),
    "plant_inertia_scale": Range(0.1, 10.0),
    "plant_payload": Range(0.0, 1e5, unit="kg"),
    "plant_stiffness_scale": Range(0.1, 10.0),
    "plant_damping_scale": Range(0.0, 10.0),
    "plant_joint_damping_scale": Range(0.0, 10.0),
    "sensor_seed": Range(0, 999_999_999),
    **{f"sensor_{s}": Range(0.0, 1.0) for s in ("base_quantum", "base_noise", "base_rate_quantum",
                                                  "base_rate_noise", "rate_quantum", "rate_noise")},
    "sensor_base_delay": Range(0, 100, unit="steps"),
    "torque_quantum": Range(0.0, 1.0, unit=_TIMES_TORQUE),
    "torque_bias": Range(-1.0, 1.0, unit=_TIMES_TORQUE),
}

#: The most control steps of a run, ``(duration + rest) / dt``.
MAX_STEPS = 10**8


def _offsets(layout):
    out, start = {}, 0
    for name, size in layout:
        out[name] = slice(start, start + size)
        start += size
    return out


def size(layout):
    """Total length of a layout."""
    return sum(s for _, s in layout)


REF_SIZE = size(REF_LAYOUT)
REF = _offsets(REF_LAYOUT)


def gain_layout(model):
    """The laws' ``gains`` input: ``K_p`` (6) and ``K_d`` (6) over the twist components ``[v; w]``
    (rows outside the task are ignored), ``K_vs`` (k), ``K_mc`` (k_mom), all diagonal, the
    self-motion damping ``K_L`` (1, 1/s) of the VS and SR laws, and the SR law's damping rule:
    the margin below which it damps its reaction and the largest damping, both in units of the
    reaction margin (``sr_eps``, ``sr_lambda``; the runtime scales the scenario's values by the
    margin at the start of the run), and the weight ``sr_h`` of eq. 21's ``Hdot_bm qdot`` in its
    reaction (0 by default: docs/design.md)."""
    return (("kp", 6), ("kd", 6), ("kvs", model.k), ("kmc", model.control.momentum_rows(model.k)),
            ("kl", 1), ("sr_eps", 1), ("sr_lambda", 1), ("sr_h", 1))


def gain_slices(model):
    """``{name: slice}`` of :func:`gain_layout` in the ``gains`` vector."""
    return _offsets(gain_layout(model))


def pack_gains(model, **values):
    """The ``gains`` vector from named parts of :func:`gain_layout` (a part not given is zero)."""
    import numpy as np

    unknown = set(values) - {name for name, _ in gain_layout(model)}
    if unknown:
        raise ValueError(f"unknown gains {sorted(unknown)}; expected {[n for n, _ in gain_layout(model)]}")
    parts = []
    for name, n in gain_layout(model):
        part = np.broadcast_to(np.asarray(values.get(name, 0.0), float), (n,))
        parts.append(part)
    return np.concatenate(parts)


def plant_layout(model):
    """The parametric plant's ``plant`` input (``<model>_fd_param``, the SIL's ``plant_*`` keys and a
    scenario's ``[plant]`` table), every entry relative to the model file and the URDF so that the
    nominal plant is ones and zeros (:func:`plant_nominal`): per body (one per joint, in the order
    of ``q_all``) the mass scale, the offset of the centre of mass (m, three per body, in the body's
    joint frame) and the scale of the rotational inertia about the centre of mass; a point payload
    (kg) at the end-effector frame; per flexible coordinate the scales of the base stiffness and
    damping; per actuated joint the scale of its damping ``D_m``."""
    nv, k, n = model.nv, model.k, model.n
    return (("mass_scale", nv), ("com_offset", 3 * nv), ("inertia_scale", nv), ("payload", 1),
            ("stiffness_scale", k), ("damping_scale", k), ("joint_damping_scale", n))


def plant_slices(model):
    """``{name: slice}`` of :func:`plant_layout` in the ``plant`` vector."""
    return _offsets(plant_layout(model))


#: The nominal value of each part of :func:`plant_layout` (scales 1, offsets and payload 0).
PLANT_NOMINAL = {"mass_scale": 1.0, "com_offset": 0.0, "inertia_scale": 1.0, "payload": 0.0,
                 "stiffness_scale": 1.0, "damping_scale": 1.0, "joint_damping_scale": 1.0}


def plant_nominal(model):
    """The ``plant`` vector of the nominal plant (the one ``<model>_fd`` has compiled in)."""
    import numpy as np

    return np.concatenate([np.full(n, PLANT_NOMINAL[name]) for name, n in plant_layout(model)])


def input_layout(model):
    """Names and sizes of the control laws' inputs, in order."""
    k, k_mom = model.k, model.control.momentum_rows(model.k)
    return (("q_all", model.nv), ("v_all", model.nv), ("ref", REF_SIZE), ("mom_hold", k_mom),
            ("gains", size(gain_layout(model))), ("vdot_b_meas", k))


def output_layout(model):
    """Names and sizes of the control laws' outputs, in order."""
    return (("tau", model.n), ("qddot_r", model.n), ("vdot_b", model.k), ("detA", 1),
            ("margin", 1), ("momentum", model.control.momentum_rows(model.k)))


def c_macros(model):
    """The layouts as C macros for ``<model>_model.h`` (``FBM_GAIN_KP``, ..., ``FBM_NGAIN``,
    ``FBM_REF_P_D``, ..., ``FBM_NREF``, ``FBM_LAW_N_IN``, ``FBM_LAW_IN_<NAME>``, ...)."""
    lines = []
    for prefix, layout in (("GAIN", gain_layout(model)), ("REF", REF_LAYOUT), ("PLANT", plant_layout(model))):
        for name, sl in _offsets(layout).items():
            lines.append(f"#define FBM_{prefix}_{name.upper()} {sl.start} /* {sl.stop - sl.start} entries */")
    lines.append(f"#define FBM_NGAIN {size(gain_layout(model))}")
    lines.append(f"#define FBM_NREF {REF_SIZE}")
    lines.append(f"#define FBM_NPLANT {size(plant_layout(model))}")
    lines.append("#define FBM_PLANT_NOMINAL {" + ", ".join(repr(float(x)) for x in plant_nominal(model)) + "}")
    for kind, layout in (("IN", input_layout(model)), ("OUT", output_layout(model))):
        lines.append(f"#define FBM_LAW_N_{kind} {len(layout)}")
        for i, (name, n) in enumerate(layout):
            lines.append(f"#define FBM_LAW_{kind}_{name.upper()} {i} /* size {n} */")
        sizes = [n for _, n in layout]
        offsets = [sum(sizes[:i]) for i in range(len(sizes))]
        lines.append(f"#define FBM_LAW_{kind}_SIZES {{{', '.join(map(str, sizes))}}}")
        lines.append(f"#define FBM_LAW_{kind}_OFFSETS {{{', '.join(map(str, offsets))}}}")
        lines.append(f"#define FBM_LAW_{kind}_TOTAL {sum(sizes)}")
    for i, name in enumerate(MODES):
        lines.append(f"#define FBM_MODE_{name.upper()} {i}")
    lines.append(f"#define FBM_N_MODES {len(MODES)}")
    lines.append("/* X(mode, law term, name) for every mode, in order */")
    lines.append("#define FBM_MODES(X) " + " ".join(f'X({m.upper()}, ctrl_{m}, "{m}")' for m in MODES))
    lines.append("/* X(name, value, text) for every status of the runtime */")
    lines.append("#define FBM_STATUSES(X) " + " ".join(f'X({n}, {v}, "{t}")' for n, v, t in STATUSES))
    lines.append(f"#define FBM_STATUS_ERROR_FIRST {STATUS_ERROR_FIRST}")
    for macro, names in (("FBM_DAMPING", SELF_MOTION_DAMPING), ("FBM_ENTER", ENTER_TRIGGERS),
                         ("FBM_EXIT", EXIT_TRIGGERS)):
        lines.append(f"/* X(name, text) for every choice of {macro.lower()[4:]}, numbered from 0 */")
        lines.append(f"#define {macro}(X) " + " ".join(f'X({n.upper()}, "{n}")' for n in names))
    return lines + _range_macros()


def _range_macros():
    """:data:`PARAMETER_RANGES` and :data:`MAX_STEPS` as C macros: ``FBM_RANGE_<PARAM>`` is the
    initialiser of the runtime's ``ctl_range_t`` (low kind, low, high kind, high, text), with
    ``FBM_RANGE_<PARAM>_LO``, ``_HI`` (where bounded) and ``_TEXT`` for the C that needs one part."""
    lines = ["/* The bounds of the run parameters: kinds of a bound, then per parameter its range */",
             "#define FBM_BOUND_NONE 0", "#define FBM_BOUND_INCL 1", "#define FBM_BOUND_EXCL 2"]
    for param, r in PARAMETER_RANGES.items():
        name = f"FBM_RANGE_{param.upper()}"
        lo_kind = "NONE" if r.low is None else "EXCL" if r.low_open else "INCL"
        hi_kind = "NONE" if r.high is None else "INCL"
        for part, value in (("LO", r.low), ("HI", r.high)):
            if value is not None:
                lines.append(f"#define {name}_{part} {value!r}")
        lines.append(f'#define {name}_TEXT "{r.text}"')
        lo = f"{name}_LO" if r.low is not None else "0.0"
        hi = f"{name}_HI" if r.high is not None else "0.0"
        lines.append(f"#define {name} {{FBM_BOUND_{lo_kind}, {lo}, FBM_BOUND_{hi_kind}, {hi}, {name}_TEXT}}")
    lines.append("/* X(PARAM) for every parameter with a range, in order */")
    lines.append("#define FBM_RANGES(X) " + " ".join(f"X({param.upper()})" for param in PARAMETER_RANGES))
    lines.append(f"#define FBM_MAX_STEPS {float(MAX_STEPS)!r} /* control steps of a run at most */")
    lines.append(f'#define FBM_MAX_STEPS_TEXT "{_number_text(float(MAX_STEPS))}"')
    return lines
