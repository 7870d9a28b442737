"""The paper's six simulations: each outcome is measured from the logs of the C runtime."""

from __future__ import annotations

import re

import matplotlib
import numpy as np
import pytest

from codegen import figures, outcomes
from codegen.logs import load_run
from codegen.report import COMPARISONS, SCENARIOS, write_report

OUTCOME_KEYS = ["slow_deflection", "slow_crossing", "fast_deflection", "fast_tracking", "fast_smoothness",
                "fast_completes", "sim_a_breakdown", "sim_b_completes", "sim_b_momentum", "sim_b_tip",
                "sim_b_decay"]


@pytest.fixture(scope="module")
def runs(scenario_out):
    return {ref: load_run(ref, scenario_out) for ref in SCENARIOS}


@pytest.fixture(scope="module")
def results(runs):
    return {o.key: o for o in outcomes.evaluate(runs)}


def test_every_outcome_is_checked(results):
    assert sorted(results) == sorted(OUTCOME_KEYS)


def _lines_with_data(ax):
    return [line for line in ax.get_lines() if len(line.get_xdata()) > 1 and np.isfinite(line.get_ydata()).any()]


@pytest.mark.parametrize("index", range(len(COMPARISONS)))
def test_comparison_figure_has_every_series(runs, index):
    title, refs, kind, _ = COMPARISONS[index]
    pair = [runs[r] for r in refs]
    fig = (figures.planar_comparison(pair, title) if kind == "planar"
           else figures.jemrms_comparison(pair, 5.0e6, title))
    try:
        for ax in fig.axes:
            lines = _lines_with_data(ax)
            labels = {line.get_label() for line in lines}
            assert {r.split("/")[1] for r in refs} <= labels | {line.get_label() for line in ax.get_lines()}
            assert len(lines) >= 2, f"panel '{ax.get_ylabel()}' lacks a run"
            assert ax.get_ylabel()
        shaded = sum(len(ax.patches) for ax in fig.axes)
        assert shaded > 0 or all(runs[r].metrics["t_in"] < 0 for r in refs)
    finally:
        matplotlib.pyplot.close(fig)


def test_singularity_locus_figure_draws_the_locus(runs):
    fig = figures.singularity_snapshots(runs["planar3/slow_vs_off"], (0.0, 2.0))
    try:
        for ax in fig.axes:
            assert len(_lines_with_data(ax)) >= 4  # locus segment(s), arm, workspace, path
    finally:
        matplotlib.pyplot.close(fig)


def test_report_shows_every_figure_and_outcome(scenario_out, results):
    path, listed = write_report(scenario_out)
    text = path.read_text()
    for _, _, _, name in COMPARISONS:
        assert f"figures/{name}.png" in text
        assert (scenario_out / "figures" / f"{name}.png").stat().st_size > 10_000
        assert (scenario_out / "figures" / f"{name}.svg").is_file()
    assert len(re.findall(r'class="(pass|fail)"', text)) >= 2 * len(OUTCOME_KEYS)
    assert {o.key for o in listed} == set(results)


# Sim. B's stability after MC is measured and reported but not reproduced (docs/outcomes.md)
NOT_REPRODUCED = {"sim_b_completes", "sim_b_tip", "sim_b_decay"}
REPRODUCED = [key for key in OUTCOME_KEYS if key not in NOT_REPRODUCED]


@pytest.mark.parametrize("key", REPRODUCED)
def test_outcome_is_reproduced(results, key):
    outcome = results[key]
    assert outcome.passed, f"{key}: {outcome.paper}\nmeasured: {outcome.measured}"
