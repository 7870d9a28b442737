"""The paper's six simulations: each outcome is measured from the logs of the C runtime."""

from __future__ import annotations

import json
import re

import matplotlib
import numpy as np
import pytest

from codegen.paper import figures, outcomes
from codegen.paper.report import COMPARISONS, SCENARIOS, write_report

OUTCOME_KEYS = ["slow_deflection", "slow_crossing", "fast_deflection", "fast_tracking", "fast_smoothness",
                "fast_completes", "sim_a_breakdown", "sim_b_completes", "sim_b_momentum", "sim_b_tip",
                "sim_b_decay"]


@pytest.fixture(scope="module")
def runs(logs):
    return {ref: logs(ref) for ref in SCENARIOS}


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


@pytest.mark.slow  # 10 to 25 s
def test_report_shows_every_figure_and_outcome(scenario_out, results):
    path, listed = write_report(scenario_out)
    text = path.read_text()
    for _, _, _, name in COMPARISONS:
        assert f"figures/{name}.png" in text
        assert (scenario_out / "figures" / f"{name}.png").stat().st_size > 10_000
        assert (scenario_out / "figures" / f"{name}.svg").is_file()
    assert len(re.findall(r'class="(pass|fail)"', text)) >= 2 * len(OUTCOME_KEYS)
    assert {o.key for o in listed} == set(results)


def test_report_reads_the_analysis_of_the_same_code_and_the_sweep(scenario_out, tmp_path):
    # the frozen-pole table takes an analysis only when it was made with the generated code of
    # the log; the sweep table lists what the sweep's JSON says
    import shutil

    from codegen.paper.report import BEYOND_COMPARISONS

    out = tmp_path / "out"
    shutil.copytree(scenario_out, out)
    refs = list(dict.fromkeys(r for _, rs, _, _ in BEYOND_COMPARISONS for r in rs))
    for i, ref in enumerate(refs):
        digest = json.loads((out / f"{ref}.json").read_text())["code_digest"]
        growth = {g: {"max_re": 0.25 + i, "integral": 0.5, "factor": 1.5} for g in ("base", "tip", "self")}
        (out / "analysis" / ref).parent.mkdir(parents=True, exist_ok=True)
        (out / "analysis" / f"{ref}.json").write_text(json.dumps({"code_digest": digest, "frozen_growth": growth}))
    summary = {"paper": {"completed": {"MC": 3, "switching-free": 5}, "missed": [4], "paths": 6,
                         "switching_free": "switching-free"}}
    (out / "sweep").mkdir()
    (out / "sweep" / "toy.json").write_text(json.dumps({"model": "toy", "summary": summary}))
    text = write_report(out)[0].read_text()
    assert text.count("x1.5</td>") == 3 * len(refs) and f"{0.25 + len(refs) - 1:.3g} 1/s" in text
    assert "<td>toy</td><td>paper</td><td>MC 3/6, switching-free 5/6</td><td>[4]</td>" in text

    stale = out / "analysis" / f"{refs[0]}.json"
    stale.write_text(json.dumps({"code_digest": "sha256:other", "frozen_growth": {}}))
    text = write_report(out)[0].read_text()
    assert f"{refs[0]} is not analysed with the generated code of its log" in text and "x1.5</td>" not in text


@pytest.mark.parametrize("key", OUTCOME_KEYS)
def test_outcome_is_reproduced(results, key):
    outcome = results[key]
    assert outcome.passed, f"{key}: {outcome.paper}\nmeasured: {outcome.measured}"


#: Sim. B's outcomes that the printed equations fail: they break down after MC (docs/outcomes.md).
PRINTED_FAILS = {"sim_b_completes", "sim_b_tip", "sim_b_decay"}


@pytest.mark.parametrize("key", sorted(k for k in OUTCOME_KEYS if k.startswith("sim_b_")))
def test_sim_b_versions_side_by_side(results, key):
    # the finding stays reproducible: the printed equations hold the momentum but break down
    # after VS resumes; the automatic switching passes every outcome of Sim. B
    variants = {scenario: passed for _, scenario, _, passed in results[key].variants}
    assert variants["jemrms_sfa/sim_b_printed"] == (key not in PRINTED_FAILS)
    assert variants["jemrms_sfa/sim_b_auto"]


def test_printed_sim_b_breaks_down_after_vs_resumes(runs):
    m = runs["jemrms_sfa/sim_b_printed"].metrics
    assert m["status"] == "breakdown" and m["t_out"] > 0 and m["t_out"] < m["final_time"] < 20.0


def test_automatic_switching_follows_the_margin(runs):
    # from the definition of the triggers: the entry is decided at the first row whose logged
    # margin is <= margin_in and acts from the next row; the exit likewise on margin_out
    from codegen.scenario import load_scenario

    run = runs["jemrms_sfa/sim_b_auto"]
    p = load_scenario("jemrms_sfa/sim_b_auto").params
    margin, mode = run["margin"], run["mode"]
    enter = int(np.flatnonzero(margin <= p["margin_in"])[0])
    assert run.metrics["t_in"] == pytest.approx(run.t[enter], abs=1e-9)
    assert (mode[: enter + 1] == 0).all() and mode[enter + 1] != 0
    leave = enter + int(np.flatnonzero(margin[enter:] >= p["margin_out"])[0])
    assert run.metrics["t_out"] == pytest.approx(run.t[leave], abs=1e-9)
    assert (mode[enter + 1: leave + 1] != 0).all() and (mode[leave + 1:] == 0).all()
