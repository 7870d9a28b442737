"""The C runtime replayed step by step over the whole of every shipped scenario.

A free-running comparison of the C and the Python closed loops diverges near the singularities
(the loop is chaotic there; tests/test_runtime.py compares the first 2 s). Here every logged row
is checked on its own, from what the log says the runtime had at that step: the state, the whole
reference, the held momentum, K_L, the law's outputs and the torque, written with 17 significant
digits, so that they read back as the very doubles the runtime had.

- The law: the generated law of the logged mode (the built library, the code the runtime ran),
  at the logged inputs, gives the logged outputs bit for bit and the logged torque once clamped,
  with the status SATURATED exactly when a torque was clamped; every row. The reference law
  (codegen/reference/controller.py, numpy and Pinocchio) gives the same outputs to 1e-10 at one
  row in ``LAW_EVERY`` and at every row next to a switch, the VS law where the null-space problem
  is conditioned below 1e5 (as tests/test_control.py: beyond, both implementations amplify their
  rounding alike).
- The supervisor and the reference: ReferenceLoop's supervisor, fed the logged law outputs of
  each row, gives the next row's mode, held momentum and K_L; its time law, re-parameterisation
  and re-plan give the logged reference; its t_in, t_out, entries and mode switches are the
  JSON's; every row.
- The plant: one RK4 step from the logged state with the logged torque gives the next logged
  state, bit for bit with the generated forward dynamics (plant.c's arithmetic, every row), and
  within 1e-12 of the step with numeric Pinocchio's ABA (one row in ``PLANT_EVERY``); a run that
  breaks down leaves the plant's bounds in the step after its last row, for the logged reason.
"""

from __future__ import annotations

import numpy as np
import pytest

from codegen.contract import MODES, STATUSES, gain_slices, input_layout, output_layout
from codegen.emit.compiled import load_compiled
from codegen.paths import BUILD_DIR
from codegen.reference.controller import ReferenceController
from codegen.reference.loop import ReferenceLoop, rk4_step
from codegen.scenario import list_scenarios, load_scenario

from helpers import SHIPPED_MODELS, NumericReference, assert_rel, nullspace_condition, require_built

SCENARIOS = [ref for model in SHIPPED_MODELS for ref in list_scenarios(model)]
LAW_EVERY = 100     # rows: the reference law costs about 1.5 ms a row on jemrms_sfa
PLANT_EVERY = 20    # rows: four ABA calls a row
STATUS = {name: value for name, value, _ in STATUSES}


class Replay:
    """One scenario's log with what replaying it needs."""

    def __init__(self, run):
        self.run = run
        self.scenario = load_scenario(run.ref)
        self.model = self.scenario.model
        library = BUILD_DIR / self.model.name / f"lib{self.model.name}.so"
        require_built(library, "make runtime")
        self.generated = load_compiled(self.model.name, library=library)
        self.q, self.v, self.tau, self.vdot_b, self.momentum, self.mom_hold = (
            self.run.stack(p) for p in ("q", "v", "tau", "vdot_b", "momentum", "mom_hold"))
        self.reference = self.run.reference
        self.mode = self.run["mode"].astype(int)

    def law_inputs(self, rows):
        """The laws' inputs of the logged rows, in the contract's order: the state, the reference,
        the held momentum, the gains with the logged K_L and the SR law's scaled damping, and as
        the measured base acceleration
        the one the law used (what it read when it reads one)."""
        # ctl_init scales sr_eps and sr_lambda by the margin at the initial posture: the first
        # row's (the margin depends on the posture only)
        gains = np.tile(self.scenario.law_gains(start_margin=self.run["margin"][0]), (len(rows), 1))
        gains[:, gain_slices(self.model)["kl"]] = self.run["kl"][rows, None]
        named = {"q_all": self.q[rows], "v_all": self.v[rows], "ref": self.reference[rows],
                 "mom_hold": self.mom_hold[rows], "gains": gains, "vdot_b_meas": self.vdot_b[rows]}
        return [named[name] for name, _ in input_layout(self.model)]

    def logged_outputs(self, rows):
        """The law's outputs as logged (the torque as applied, clamped)."""
        run = self.run
        return {"tau": self.tau[rows], "vdot_b": self.vdot_b[rows], "detA": run["detA"][rows, None],
                "margin": run["margin"][rows, None], "momentum": self.momentum[rows]}

    def outputs(self, r):
        """The law's outputs of row ``r`` as the supervisor reads them."""
        return {"detA": self.run["detA"][r], "margin": self.run["margin"][r], "vdot_b": self.vdot_b[r],
                "momentum": self.momentum[r]}

    def near_switches(self, width=2):
        """Rows within ``width`` of a change of mode."""
        changes = np.flatnonzero(np.diff(self.mode)) + 1
        rows = {r + d for r in changes for d in range(-width, width + 1)}
        return sorted(r for r in rows if 0 <= r < len(self.mode))


def mapped(f, columns):
    """``f`` evaluated at every row of the input columns (rows x size each), outputs likewise:
    the compiled function called once per row, as the runtime calls it."""
    n = len(columns[0])
    out = f.map(n).call([np.ascontiguousarray(np.asarray(c, float).T) for c in columns])
    return [np.array(o).T for o in out]


@pytest.fixture(scope="module")
def replays(logs):
    cache = {}

    def get(ref):
        if ref not in cache:
            cache[ref] = Replay(logs(ref))
        return cache[ref]
    return get


@pytest.mark.parametrize("ref", SCENARIOS)
def test_the_logged_law_outputs_are_the_generated_law_at_the_logged_inputs(replays, ref):
    replay = replays(ref)
    limit = replay.model.torque_limit
    names = [name for name, _ in output_layout(replay.model)]
    for index, mode in enumerate(MODES):
        rows = np.flatnonzero(replay.mode == index)
        if len(rows) == 0:
            continue
        got = dict(zip(names, mapped(replay.generated[f"ctrl_{mode}"], replay.law_inputs(rows))))
        clamped = np.clip(got["tau"], -limit, limit)
        logged = replay.logged_outputs(rows)
        for name in ("vdot_b", "detA", "margin", "momentum"):
            assert np.array_equal(got[name], logged[name]), f"{ref} {mode}: {name}"
        assert np.array_equal(clamped, logged["tau"]), f"{ref} {mode}: torque"
        saturated = (np.abs(got["tau"]) > limit).any(axis=1)
        expected_status = np.where(saturated, STATUS["SATURATED"], STATUS["OK"])
        assert np.array_equal(replay.run["status"][rows], expected_status), f"{ref} {mode}: status"


def _hadamard(A):
    """The Hadamard bound of the singularity measure: ``|det A| <= prod |a_i|`` (rows), and its
    square for ``det(A A^T)``: the scale on which det A is compared (it crosses zero)."""
    bound = float(np.prod(np.linalg.norm(A, axis=1)))
    return bound if A.shape[0] == A.shape[1] else bound**2


def assert_matches_the_reference(got, want, model, A, what):
    """The outputs the runtime acts on: the torque (to 1e-10, and below 1e-12 of the torque limit:
    the two implementations compute the tip apart by rounding, which the tip gains turn into
    torques of that size where the torque itself is near zero), det A (to 1e-10 of its Hadamard
    bound), the margin (in [0, 1], to 1e-10) and the momentum (to 1e-10)."""
    tau = np.array(got["tau"]).ravel()
    error = np.linalg.norm(tau - want["tau"])
    assert error <= 1e-10 * np.linalg.norm(want["tau"]) + 1e-12 * np.linalg.norm(model.torque_limit), \
        f"{what}: torque {tau} against {want['tau']}"
    assert abs(float(got["detA"]) - want["detA"]) <= 1e-10 * _hadamard(A), f"{what}: det A"
    assert abs(float(got["margin"]) - want["margin"]) <= 1e-10, f"{what}: margin"
    assert_rel(np.array(got["momentum"]).ravel(), want["momentum"], 1e-10, f"{what}: momentum")


@pytest.mark.parametrize("ref", SCENARIOS)
def test_the_reference_law_gives_the_logged_law_outputs(replays, ref):
    replay = replays(ref)
    controller, numeric = ReferenceController(replay.model), NumericReference(replay.model)
    names = [name for name, _ in output_layout(replay.model)]
    rows = sorted(set(range(0, len(replay.mode), LAW_EVERY)) | set(replay.near_switches()))
    inputs = replay.law_inputs(rows)
    skipped = 0
    for i, r in enumerate(rows):
        mode, args = MODES[replay.mode[r]], [x[i] for x in inputs]
        if mode == "vs" and nullspace_condition(controller, args[0]) > 1e5:
            skipped += 1
            continue
        got = dict(zip(names, replay.generated[f"ctrl_{mode}"].call(args)))
        assert_matches_the_reference(got, controller.evaluate(mode, *args), replay.model, numeric.A(args[0]),
                                     f"{ref} row {r} ({mode})")
    assert skipped <= len(rows) / 2, f"{ref}: VS ill-conditioned at {skipped} of {len(rows)} rows"


@pytest.mark.parametrize("ref", SCENARIOS)
def test_the_python_supervisor_and_reference_follow_the_log(replays, ref):
    replay = replays(ref)
    run = replay.run
    loop = ReferenceLoop(replay.scenario)
    kl = gain_slices(replay.model)["kl"]
    reference, mom_hold, s = replay.reference, replay.mom_hold, run["s"]
    scale = np.abs(reference).max(axis=0) + 1.0
    for r, t in enumerate(run.t):
        assert MODES[loop.mode] == MODES[replay.mode[r]], f"{ref}: mode at t = {t}"
        assert np.array_equal(loop.mom_hold, mom_hold[r]), f"{ref}: held momentum at t = {t}"
        assert loop.gains[kl][0] == run["kl"][r], f"{ref}: K_L at t = {t}"
        loop.q = replay.q[r]
        expected = loop._reference(t)
        error = np.abs(expected - reference[r]) / scale
        assert error.max() <= 1e-12 and abs(loop.s - s[r]) <= 1e-12, f"{ref}: reference at t = {t}"
        loop._supervise(t, replay.outputs(r))
    m = run.metrics
    assert (loop.t_in, loop.t_out, loop.entries, loop.switches) == (
        m["t_in"], m["t_out"], m["entries"], m["mode_switches"])


def _rk4_rows(replay, rows, fd):
    dt = replay.run.metrics["dt"]
    return [rk4_step(fd, replay.q[r], replay.v[r], replay.tau[r], dt) for r in rows]


def _generated_rk4(replay, rows):
    """plant.c's RK4 with the generated fd, every row at once (the same operations in the same
    order as plant_rk4)."""
    fd = replay.generated["fd"]
    dt = replay.run.metrics["dt"]

    def f(q, v, tau):
        return mapped(fd, [q, v, tau])[0]
    return rk4_step(f, replay.q[rows], replay.v[rows], replay.tau[rows], dt)[:2]


@pytest.mark.parametrize("ref", SCENARIOS)
def test_one_plant_step_from_each_logged_state_gives_the_next(replays, ref):
    replay = replays(ref)
    rows = np.arange(len(replay.mode) - 1)
    q1, v1 = _generated_rk4(replay, rows)
    assert np.array_equal(q1, replay.q[rows + 1]) and np.array_equal(v1, replay.v[rows + 1])
    pinocchio = ReferenceLoop(replay.scenario)._fd
    sample = rows[::PLANT_EVERY]
    for r, (q, v, _) in zip(sample, _rk4_rows(replay, sample, pinocchio)):
        step = np.concatenate([replay.q[r + 1] - replay.q[r], replay.v[r + 1] - replay.v[r]])
        error = np.concatenate([q - replay.q[r + 1], v - replay.v[r + 1]])
        bound = 1e-12 * np.linalg.norm(step) + 4 * np.finfo(float).eps * np.linalg.norm(
            np.concatenate([q, v]))
        assert np.linalg.norm(error) <= bound, f"{ref}: row {r}"


#: The plant's breakdown reasons (runtime_c/plant.c) and what each says of the state.
BREAKDOWN = {
    "non-finite state": lambda model, p, q, v: not (np.isfinite(q).all() and np.isfinite(v).all()),
    "base deflection beyond the breakdown bound":
        lambda model, p, q, v: np.abs(q[: model.k] - model.q_rest[: model.k]).max() > p["plant_max_deflection"],
    "generalised velocity beyond the breakdown bound":
        lambda model, p, q, v: np.abs(v).max() > p["plant_max_rate"],
}


@pytest.mark.parametrize("ref", SCENARIOS)
def test_a_breakdown_is_the_plant_leaving_its_bounds_after_the_last_row(replays, ref):
    replay = replays(ref)
    m, p, model = replay.run.metrics, replay.scenario.params, replay.model
    last = len(replay.mode) - 1
    if m["status"] == "completed":
        assert m["final_time"] == replay.run.t[last] == pytest.approx(p["duration"] + p["rest"], abs=1e-12)
        return
    (q, v, _), = _rk4_rows(replay, [last], ReferenceLoop(replay.scenario)._fd)
    assert m["final_time"] == pytest.approx(replay.run.t[last] + p["dt"], abs=1e-12)
    broken = [reason for reason, test in BREAKDOWN.items() if test(model, p, q, v)]
    assert broken and broken[0] == m["reason"], f"{ref}: {broken} after the last row, logged {m['reason']}"
