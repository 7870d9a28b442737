"""The path sweep (codegen/sim/sweep.py): the per-run path reaches the runtime as drawn, the
thinned log keeps what it says, the drawn paths meet their criteria, and the summary counts."""

from __future__ import annotations

import re

import numpy as np
import pytest

from codegen.logs import load_run
from codegen.model import load_model
from codegen.scenario import load_scenario
from codegen.sim import sweep
from codegen.sim.simulate import run_scenario, sil_executable

from helpers import NumericReference, require_built


def _record(**outcomes):
    """A sweep record whose runs complete (``True``) or break down (``False``)."""
    def run(ok):
        return {"status": "completed" if ok else "breakdown", "final_tip_error": 1e-6 if ok else 0.1}
    return {"runs": {"paper": {law: run(ok) for law, ok in outcomes.items()}}}


def test_summary_counts_the_completed_paths_and_the_misses():
    sf = "switching-free"
    records = [_record(**{"A": True, "B": False, sf: True}),
               _record(**{"A": True, "B": True, sf: False}),
               _record(**{"A": False, "B": False, sf: True}),
               _record(**{"A": False, "B": False, sf: False})]
    s = sweep.summarise(records, {"paper": sf})["paper"]
    assert s["completed"] == {"A": 2, "B": 1, sf: 2}
    assert s["missed"] == [1] and s["only_switching_free"] == [2] and s["paths"] == 4
    # without a switching-free law there is nothing to compare
    assert "missed" not in sweep.summarise(records, {"paper": None})["paper"]


def test_sweep_laws_come_from_the_model_file_in_its_order():
    laws, sf = sweep.sweep_laws("planar3")
    assert list(laws) == ["slow", "fast"]
    assert laws["slow"] == (("VS", "planar3/slow_vs"), ("VS off inside", "planar3/slow_vs_off"),
                            ("switching-free", "planar3/slow_sr"))
    assert sf == {"slow": "switching-free", "fast": "switching-free"}


@pytest.mark.parametrize("text, message", [
    ("[slow]\nVS = 3\n", "[slow] must be a table of label"),
    ("slow = 1\n", "[slow] must be a table of label"),
    ("", "no duration"),
    ("[slow\n", "not TOML"),
    ('[slow]\na = "slow_sr"\nb = "fast_sr"\n', "has 2 switching-free laws"),
])
def test_a_bad_sweep_file_is_refused_with_what_was_expected(tmp_path, monkeypatch, text, message):
    import shutil

    folder = tmp_path / "planar3"
    shutil.copytree(sweep.model_dir("planar3"), folder)
    (folder / "sweep.toml").write_text(text)
    monkeypatch.setattr(sweep, "model_dir", lambda name: folder)
    with pytest.raises(sweep.SweepError, match=re.escape(message)):
        sweep.sweep_laws("planar3")


def test_a_run_that_ends_off_its_goal_is_not_completed():
    assert not sweep.completed({"status": "completed", "final_tip_error": 2e-3})
    assert sweep.completed({"status": "completed", "final_tip_error": 5e-4})


def test_drawn_paths_are_reproducible_and_pass_near_the_singularity():
    require_built(sil_executable("planar3"), "make runtime")
    model = load_model("planar3")
    first, again = sweep.draw_paths("planar3", 3, seed=5), sweep.draw_paths("planar3", 3, seed=5)
    for a, b in zip(first, again):
        assert np.array_equal(a.start, b.start) and np.array_equal(a.direction, b.direction)
    for p in first:
        assert p.crossings > 0 or p.margin_ratio < 0.25
        assert abs(np.linalg.norm(p.direction) - 1.0) < 1e-12
        # planar3's MC keeps the tip's y: the paths run along x (as the paper's)
        assert abs(p.direction[1]) < 1e-12 and abs(p.direction[2]) < 1e-12
        assert 0.5 * model.path_length <= p.length <= model.path_length
        assert np.all(np.abs(p.start - model.q_rest[model.k:]) <= 0.4)


def test_the_runtime_follows_the_path_it_is_given(tmp_path):
    # A drawn path through the C runtime: the arm starts where it was told, the reference runs
    # from the numeric tip of that posture along the direction for the length, and the log keeps
    # every 50th step and the last one.
    require_built(sil_executable("planar3"), "make runtime")
    model = load_model("planar3")
    start = model.q_rest[model.k:] + np.array([0.2, -0.3, 0.25])
    direction, length, every = np.array([-1.0, 0.0, 0.0]), 0.3, 50
    scenario = load_scenario("planar3/slow_sr").with_params(
        "path", initial_arm=start, path_direction=direction, path_length=length, log_every=every)
    run_scenario(scenario, out_dir=tmp_path, progress=False)
    run = load_run("planar3/path", tmp_path)

    steps = run.metrics["steps"]
    expected_rows = sorted(set(range(0, steps, every)) | {steps - 1})
    assert len(run.t) == len(expected_rows)
    assert np.allclose(run.t, np.array(expected_rows) * run.metrics["dt"], atol=1e-9)

    q0 = model.q_rest.copy()
    q0[model.k:] = start
    assert np.allclose(run.stack("q")[0, model.k:], start, atol=1e-12)
    p0, _ = NumericReference(model).tip(q0)
    p_d = run.reference[:, :3]
    assert np.allclose(p_d[0], p0, atol=1e-9)
    travel = p_d - p0
    assert np.allclose(travel - np.outer(travel @ direction, direction), 0.0, atol=1e-9)
    assert abs((p_d[-1] - p0) @ direction - length) < 1e-9
    assert run.metrics["status"] == "completed" and run.metrics["final_tip_error"] < 1e-6


def test_metrics_only_runs_log_no_rows_and_keep_the_metrics(tmp_path):
    require_built(sil_executable("planar3"), "make runtime")
    full = run_scenario("planar3/slow_sr", out_dir=tmp_path / "full", progress=False)
    scenario = load_scenario("planar3/slow_sr").with_params("quiet", log_every=0)
    run_scenario(scenario, out_dir=tmp_path, progress=False)
    run = load_run("planar3/quiet", tmp_path)
    assert len(run.t) == 0 and run.metrics["log_every"] == 0
    for key in ("steps", "max_base_deflection", "max_tip_error", "final_tip_error", "max_torque_ratio"):
        assert run.metrics[key] == pytest.approx(full[key], rel=0, abs=0), key
