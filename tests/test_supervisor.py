"""The supervisor tested from its definition (runtime_c/ctl.h, docs/design.md "The C runtime").

One table of scripted steps: at each, the law's outputs (det A, the reaction margin, the base
acceleration, the momentum) at a time, and by hand the steps whose outputs decide an entry or an
exit. What follows from the definition is derived from those decisions alone: a decision acts
from the next step (one step of latency), the held momentum is the momentum of the entry step,
``t_in`` is the first entry and ``t_out`` the last exit, ``mode_switches`` counts entries and
exits, and ``K_L`` is given from the step after the first exit on (``after_exit``), always or
never. Both supervisors are driven through the same table:

- the C one: ``runtime_c/ctl.c`` linked with a test double of the generated laws
  (``runtime_c/tests/model_double.c``: every law of the contract returns the scripted outputs
  and records which law ran, with which held momentum and ``K_L``), driven by
  ``runtime_c/tests/test_supervisor.c``, for both models' dimensions;
- the Python one: ``ReferenceLoop._supervise`` of ``codegen/reference/loop.py``.

The inside modes are named, never numbered, and one case runs with every mode of the contract
inside, so a mode added to ``codegen/contract.py`` is covered without an edit here.
"""

from __future__ import annotations

import dataclasses
import subprocess
from dataclasses import dataclass, field

import numpy as np
import pytest

from codegen.contract import ENTER_TRIGGERS, EXIT_TRIGGERS, MODES, SELF_MOTION_DAMPING, gain_slices
from codegen.model import load_model
from codegen.paths import BUILD_DIR
from codegen.reference.loop import ReferenceLoop
from codegen.scenario import list_scenarios, load_scenario

from helpers import SHIPPED_MODELS, require_built

DT = 0.0625  # s: a power of two, so that t = i dt and the time thresholds compare exactly
#: The thresholds every case shares: t_in and t_out are steps 4 and 8.
BASE = dict(enter="never", exit="never", inside_mode="mc", a_max=1.0, d_max=0.5, margin_in=0.2,
            margin_out=0.4, t_in=4 * DT, t_out=8 * DT, max_entries=1, self_motion_damping="never",
            kl=0.0)
#: The measures of a step a case does not script: far from every threshold.
QUIET = dict(det=1.0, margin=0.9, accel=0.0)


@dataclass(frozen=True)
class Case:
    """A scripted run of the supervisor.

    ``det``, ``margin``, ``accel``: the law's outputs of the first steps (the rest: QUIET); the
    base acceleration is put in the last base coordinate, the others zero. The momentum of step
    ``i`` is ``100 (j + 1) + i`` in row ``j``, so a held sample names its step. ``enters`` and
    ``exits``: the steps whose outputs decide an entry or an exit, read by hand from the rules.
    """

    key: str
    why: str
    params: dict
    steps: int
    enters: tuple = ()
    exits: tuple = ()
    det: tuple = ()
    margin: tuple = ()
    accel: tuple = ()

    def measure(self, key, i):
        values = getattr(self, key)
        return values[i] if i < len(values) else QUIET[key]

    def settings(self):
        return BASE | self.params


CASES = [
    Case("enter_never",
         "enter never: det A, the margin and the base acceleration all past their thresholds",
         {"enter": "never", "exit": "det_above"}, steps=5,
         det=(0.1,) * 5, margin=(0.1,) * 5, accel=(5.0,) * 5),
    Case("base_accel-det_above",
         "base_accel entry on |vdot_b| >= a_max (0.999 a_max is not, -a_max is); the det_above exit "
         "is armed only once |det A| has been <= d_max inside: det A above d_max is not left at once",
         {"enter": "base_accel", "exit": "det_above", "inside_mode": "vs_off"}, steps=9,
         enters=(2,), exits=(6,),
         accel=(0.0, 0.999, -1.0, 0.0, 0.0, 0.0, 0.0, 2.0),
         det=(1.0, 1.0, 1.0, 0.9, 0.7, 0.45, 0.5, 1.0, 0.1)),
    Case("det_below-det_above",
         "det_below entry at |det A| = d_max (det A counts by its magnitude: -0.6 is not below, "
         "-0.5 is), armed at the entry step, det_above exit at |det A| = d_max; K_L never given "
         "although kl is set",
         {"enter": "det_below", "exit": "det_above", "kl": 3.0, "self_motion_damping": "never"},
         steps=8, enters=(2,), exits=(5,),
         det=(1.0, -0.6, -0.5, 0.3, -0.49, 0.5, 0.2, 0.2)),
    Case("time-time",
         "time entry at t = t_in, time exit at t = t_out, whatever det A does",
         {"enter": "time", "exit": "time", "inside_mode": "vs_off"}, steps=11,
         enters=(4,), exits=(8,), det=(0.1,) * 11),
    Case("time-det_above_armed_later",
         "time entry with det A above d_max: the det_above exit waits until det A has been below",
         {"enter": "time", "exit": "det_above"}, steps=11, enters=(4,), exits=(9,),
         det=(1.0, 1.0, 1.0, 1.0, 1.0, 0.8, 0.8, 0.3, 0.4, 0.6)),
    Case("det_above_at_d_max",
         "det_above exit: |det A| = d_max inside arms the exit and leaves on the same step",
         {"enter": "time", "exit": "det_above"}, steps=8, enters=(4,), exits=(5,),
         det=(1.0, 1.0, 1.0, 1.0, 1.0, 0.5)),
    Case("margin_below-margin_above",
         "margin_below entry at margin = margin_in, margin_above exit at margin = margin_out; "
         "between the two it stays inside (hysteresis)",
         {"enter": "margin_below", "exit": "margin_above"}, steps=8, enters=(2,), exits=(5,),
         margin=(0.9, 0.3, 0.2, 0.25, 0.39, 0.4, 0.1, 0.1)),
    Case("time-margin_above_armed_later",
         "time entry with the margin above margin_out: the margin_above exit waits until the "
         "margin has been <= margin_in inside",
         {"enter": "time", "exit": "margin_above"}, steps=10, enters=(4,), exits=(8,),
         margin=(0.9, 0.9, 0.9, 0.9, 0.9, 0.9, 0.15, 0.3, 0.45)),
    Case("exit_never",
         "exit never: entered once and never left",
         {"enter": "det_below", "exit": "never"}, steps=6, enters=(1,),
         det=(1.0, 0.2, 1.0, 1.0, 0.2, 1.0)),
    Case("max_entries_2",
         "max_entries = 2: entered and left twice, the third dip ignored, the momentum sampled at "
         "each entry, t_in the first entry, t_out the last exit, K_L from the first exit on",
         {"enter": "det_below", "exit": "det_above", "max_entries": 2, "kl": 1.5,
          "self_motion_damping": "after_exit"}, steps=12, enters=(1, 5), exits=(3, 6),
         det=(1.0, 0.4, 0.3, 0.6, 1.0, 0.2, 0.7, 1.0, 0.1, 0.1, 1.0, 1.0)),
    Case("max_entries_3_time",
         "max_entries = 3 on time: past t_out every step decides (leave, enter, leave, ...) until "
         "the entries are used up; K_L always given",
         {"enter": "time", "exit": "time", "max_entries": 3, "kl": 2.0,
          "self_motion_damping": "always"}, steps=15, enters=(4, 9, 11), exits=(8, 10, 12)),
    Case("det_below-det_above_inside_vs",
         "inside = vs: entries and exits are decisions (counted, momentum held) though the mode "
         "stays vs",
         {"enter": "det_below", "exit": "det_above", "inside_mode": "vs"}, steps=6,
         enters=(1,), exits=(3,), det=(1.0, 0.3, 0.4, 0.8)),
] + [
    Case(f"inside_{mode}", "every mode of the contract inside",
         {"enter": "time", "exit": "time", "inside_mode": mode}, steps=10, enters=(4,), exits=(8,))
    for mode in MODES
]


def _momentum(rows, i):
    return np.array([100.0 * (j + 1) + i for j in range(rows)])


@dataclass
class Observed:
    """Per step: the mode the law ran in, the K_L and held momentum it was given, and after the
    step the supervisor's t_in, t_out, entries and mode switches."""

    mode: list = field(default_factory=list)
    kl: list = field(default_factory=list)
    mom_hold: list = field(default_factory=list)
    t_in: list = field(default_factory=list)
    t_out: list = field(default_factory=list)
    entries: list = field(default_factory=list)
    switches: list = field(default_factory=list)


def expected(case, k_mom):
    """What the definition gives from the case's decisions."""
    s, n = case.settings(), case.steps
    inside = np.zeros(n, bool)
    for a, e in enumerate(case.enters):
        inside[e + 1: case.exits[a] + 1 if a < len(case.exits) else n] = True
    out = Observed()
    for i in range(n):
        entered = [e for e in case.enters if e < i]
        done = [x for x in case.exits if x < i]
        on = s["self_motion_damping"] == "always" or (s["self_motion_damping"] == "after_exit" and bool(done))
        out.mode.append(s["inside_mode"] if inside[i] else "vs")
        out.kl.append(s["kl"] if on else 0.0)
        out.mom_hold.append(_momentum(k_mom, entered[-1]) if entered else np.zeros(k_mom))
        upto_enter = [e for e in case.enters if e <= i]
        upto_exit = [x for x in case.exits if x <= i]
        out.t_in.append(upto_enter[0] * DT if upto_enter else -1.0)
        out.t_out.append(upto_exit[-1] * DT if upto_exit else -1.0)
        out.entries.append(len(upto_enter))
        out.switches.append(len(upto_enter) + len(upto_exit))
    return out


def _outputs(case, i, k, k_mom):
    accel = np.zeros(k)
    accel[-1] = case.measure("accel", i)
    return {"detA": case.measure("det", i), "margin": case.measure("margin", i), "vdot_b": accel,
            "momentum": _momentum(k_mom, i)}


def run_python(model_name, case):
    """The case through ReferenceLoop's supervisor (the laws' outputs given, not computed)."""
    scenario = load_scenario(list_scenarios(model_name)[0])
    params = scenario.params | case.settings() | dict(dt=DT, replan=0, reparameterize=0)
    loop = ReferenceLoop(dataclasses.replace(scenario, params=params))
    kl = gain_slices(scenario.model)["kl"]
    out = Observed()
    for i in range(case.steps):
        out.mode.append(MODES[loop.mode])
        out.kl.append(float(loop.gains[kl][0]))
        out.mom_hold.append(loop.mom_hold.copy())
        loop._supervise(i * DT, _outputs(case, i, scenario.model.k, len(loop.mom_hold)))
        for key, value in (("t_in", loop.t_in), ("t_out", loop.t_out), ("entries", loop.entries),
                           ("switches", loop.switches)):
            getattr(out, key).append(value)
    return out


def _c_script(case, k, k_mom):
    s = case.settings()
    numbers = dict(enter=ENTER_TRIGGERS.index(s["enter"]), exit=EXIT_TRIGGERS.index(s["exit"]),
                   inside_mode=MODES.index(s["inside_mode"]),
                   self_motion_damping=SELF_MOTION_DAMPING.index(s["self_motion_damping"]))
    values = s | numbers | dict(dt=DT, duration=100.0, replan=0)
    lines = [f"set {key} {value!r}" for key, value in values.items()] + ["init"]
    for i in range(case.steps):
        o = _outputs(case, i, k, k_mom)
        numbers = [i * DT, o["detA"], o["margin"], *o["vdot_b"], *o["momentum"]]
        lines.append("step " + " ".join(repr(float(x)) for x in numbers))
    return "\n".join(lines) + "\n"


def run_c(model_name, case):
    """The case through ctl.c's supervisor, linked with the test double of the laws."""
    exe = require_built(BUILD_DIR / model_name / "tests" / "test_supervisor", "make ctests")
    model = load_model(model_name)
    k, k_mom = model.k, model.control.momentum_rows(model.k)
    result = subprocess.run([str(exe)], input=_c_script(case, k, k_mom), capture_output=True,
                            text=True, timeout=60)
    assert result.returncode == 0, result.stderr
    lines = result.stdout.splitlines()
    assert lines[0].split() == ["dims", str(k), str(k_mom)]
    out = Observed()
    for line in lines[1:]:
        f = line.split()
        status, mode, law, kl = int(f[1]), int(f[2]), int(f[3]), float(f[4])
        assert status == 0 and law == mode, f"{line}: the law that ran is not the telemetry's mode"
        hold = np.array([float(x) for x in f[5:5 + k_mom]])
        t_in, t_out, entries, switches = float(f[-4]), float(f[-3]), int(f[-2]), int(f[-1])
        for key, value in (("mode", MODES[mode]), ("kl", kl), ("mom_hold", hold), ("t_in", t_in),
                           ("t_out", t_out), ("entries", entries), ("switches", switches)):
            getattr(out, key).append(value)
    assert len(out.mode) == case.steps
    return out


def assert_same(got, want, case):
    for key in ("mode", "kl", "t_in", "t_out", "entries", "switches"):
        assert getattr(got, key) == getattr(want, key), f"{case.key}: {key}"
    assert np.array_equal(np.array(got.mom_hold), np.array(want.mom_hold)), f"{case.key}: mom_hold"


@pytest.mark.parametrize("model_name", SHIPPED_MODELS)
@pytest.mark.parametrize("case", CASES, ids=lambda c: c.key)
@pytest.mark.parametrize("supervisor", ["c", "python"])
def test_supervisor_follows_its_definition(supervisor, case, model_name):
    model = load_model(model_name)
    run = run_c if supervisor == "c" else run_python
    assert_same(run(model_name, case), expected(case, model.control.momentum_rows(model.k)), case)


def test_every_entry_and_exit_kind_is_in_the_table():
    kinds = {(c.settings()["enter"], c.settings()["exit"]) for c in CASES}
    assert {e for e, _ in kinds} == set(ENTER_TRIGGERS)
    assert {x for _, x in kinds} == set(EXIT_TRIGGERS)
    assert any(c.settings()["max_entries"] > 1 and len(c.enters) > 1 for c in CASES)
    assert {c.settings()["self_motion_damping"] for c in CASES} == set(SELF_MOTION_DAMPING)
