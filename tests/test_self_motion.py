"""tools/self_motion_at_rest.py: the printed VS law leaves a self-motion undamped, the damping K_L
stops it (docs/outcomes.md, docs/design.md)."""

from __future__ import annotations

import importlib.util

import numpy as np

from codegen.emit.compiled import load_compiled
from codegen.contract import gain_slices
from codegen.paths import REPO_ROOT
from codegen.scenario import load_scenario
from helpers import NumericReference

_spec = importlib.util.spec_from_file_location("self_motion_at_rest", REPO_ROOT / "tools" / "self_motion_at_rest.py")
tool = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(tool)


def _setup(ref):
    scenario = load_scenario(ref)
    return scenario.model, load_compiled(scenario.model.name), scenario.law_gains()


def test_at_rest_without_momentum_nothing_moves():
    model, f, gains = _setup("planar3/slow_vs")
    norms, broke = tool.run(model, f, gains, np.zeros(model.k), 1.0, max_rate=2.0)
    assert broke is None
    assert max(norms.values()) < 1e-9


def test_a_coupling_momentum_at_rest_is_a_self_motion_that_vs_does_not_stop():
    model, f, gains = _setup("planar3/slow_vs")
    L0 = np.full(model.k, 1e-3)
    norms, broke = tool.run(model, f, gains, L0, 1.0, max_rate=2.0)
    # the start: the tip at rest and the coupling momentum L0, from numeric Pinocchio
    A = NumericReference(model).A(model.q_rest)
    expected = np.linalg.norm(np.linalg.solve(A, np.concatenate([np.zeros(model.m), L0])))
    assert abs(norms[0] - expected) <= 1e-9 * expected
    assert broke is None and norms[1000] > 0.5 * norms[0]      # after 1 s the arm still moves


def test_the_self_motion_damping_stops_it():
    # the same start as above, which the printed law lets grow to a breakdown within 1.5 s: with
    # K_L = 3 1/s the self-motion decays (its rate at rest is -K_L, tests/test_analysis.py)
    model, f, gains = _setup("planar3/slow_vs")
    L0 = np.full(model.k, 1e-3)
    norms, broke = tool.run(model, f, gains, L0, 2.0, max_rate=2.0)
    assert broke is not None and broke < 2.0
    gains[gain_slices(model)["kl"]] = 3.0
    norms, broke = tool.run(model, f, gains, L0, 2.0, max_rate=2.0)
    assert broke is None
    assert norms[2000] < 0.1 * norms[1000] < 0.1 * norms[0]
