"""Smoke test of `make bench`: the harness runs (one round, short batches), its JSON has the
documented keys, every pair it times computed the same numbers, no timed call allocates, and the
report renders from the JSON.

The harness executables are built by `make bench-build` (a few minutes, so not by the test
suite itself); the test is skipped when they are missing or older than their sources (a failure
under `make test`, which builds them first).
"""

from __future__ import annotations

import json
import statistics
import subprocess
import sys

import pytest

from codegen.contract import MODES
from codegen.paths import REPO_ROOT
from helpers import require_built

sys.path.insert(0, str(REPO_ROOT / "bench"))

from report import render  # noqa: E402

MODELS = ("planar3", "jemrms_sfa")
BUILDS = ("generic", "tuned")
#: Every mode of the contract has its law timed (the harness takes them from the generated header).
LAWS = tuple(f"ctrl_{m}" for m in MODES)
FUNCTIONS = ("fd", "rk4", *LAWS)
COLUMNS = ("generated", "plain", "expert")
PER_BUILD_KEYS = ("ctrl_speedup_vs_expert_same_flags", "fd_speedup_vs_expert_same_flags",
                  "rk4_speedup_vs_expert_same_flags", "speedup_vs_plain_codegen", "cold_tick_speedup_vs_expert")
#: The generated C, the plain code generation, the expert baseline, CasADi's VM and MuJoCo agree to
#: rounding; the Python reference's MC momentum rate of jemrms_sfa is a 4th-order finite
#: difference (about 1e-10).
TOLERANCE = 1e-9


def _sources():
    names = ("harness.cpp", "expert.cpp", "expert.hpp", "columns.cpp", "columns.hpp", "pin_model.cpp",
             "pin_model.hpp", "timing.cpp", "timing.hpp", "rk4.hpp", "vm.cpp", "mujoco_rk4.c", "config.hpp")
    return [REPO_ROOT / "bench" / f for f in names]


@pytest.fixture(scope="module")
def bench_result(tmp_path_factory):
    for m in MODELS:
        for b in BUILDS:
            require_built(REPO_ROOT / "build" / "bench" / m / f"harness_{b}", "make bench-build", _sources())
    tmp = tmp_path_factory.mktemp("bench")
    out = tmp / "bench.json"
    proc = subprocess.run([sys.executable, str(REPO_ROOT / "bench" / "run.py"), "--quick", "--no-doc",
                           "--no-pipeline", "--out", str(out), "--work-dir", str(tmp / "inputs")],
                          capture_output=True, text=True, cwd=REPO_ROOT, timeout=600)
    assert proc.returncode == 0, proc.stderr
    return json.loads(out.read_text())


def test_json_has_every_key_per_model(bench_result):
    assert set(bench_result["models"]) == set(MODELS)
    for name, r in bench_result["models"].items():
        for key in PER_BUILD_KEYS:
            assert set(r[key]) == set(BUILDS), f"{name}: {key}"
            assert all(isinstance(v, float) and v > 0 for v in r[key].values()), f"{name}: {key} = {r[key]}"
        assert r["realtime_factor_generic"] > 0
        assert r["cpu"] == bench_result["machine"]["cpu"]
        assert tuple(r["laws"]) == LAWS, f"{name}: {r['laws']}"
        assert set(r["builds"]) == set(BUILDS)
        for build in r["builds"].values():
            for f in FUNCTIONS:
                for part in ("hot", "cold"):
                    for c in COLUMNS:
                        d = build[part][f][c]
                        assert 0 < d["p50_ns"] <= d["p99_ns"] <= d["max_ns"], f"{name}: {part} {f} {c}"
            assert build["hot"]["closed_loop"]["generated"]["p50_ns"] > 0
            assert build["closed_loop_faults"] == 0


def test_every_pair_computes_the_same_numbers(bench_result):
    for name, r in bench_result["models"].items():
        checks = r["checks"]
        for b in BUILDS:
            assert f"rk4_step_generated_vs_runtime [{b}]" in checks
            for f in ("fd", "rk4_step", *LAWS):
                for other in ("plain", "expert"):
                    assert f"{f}_generated_vs_{other} [{b}]" in checks
            for f in LAWS:
                assert f"{f}_generated_vs_casadi_vm [{b}]" in checks
        for f in LAWS:
            assert f"{f}_generated_vs_python" in checks
        for key, value in checks.items():
            assert value is not None and value <= TOLERANCE, f"{name}: {key} = {value}"


def test_no_timed_call_allocates(bench_result):
    for name, r in bench_result["models"].items():
        for build in r["builds"].values():
            for member, allocs in build["allocations_per_call"].items():
                if member.startswith("closed_loop"):
                    continue  # one ctl_init per restart of the loop, outside its steps
                assert allocs == 0, f"{name}: {member} allocates {allocs} times per call"


def test_report_renders_every_key_from_the_json(bench_result):
    text = render(bench_result)
    assert bench_result["machine"]["cpu"] in text
    for key in (*PER_BUILD_KEYS, "realtime_factor_generic"):
        assert f"`{key}`" in text


def test_a_missed_target_is_not_rounded_onto_it():
    # a value just below its threshold keeps the digits that show it below (3.997, not 4)
    from report import _against

    assert _against(3.997046, 4.0) == "3.997"
    assert _against(4.0004, 4.0) == "4"
    assert _against(1.4999, 1.5) == "1.4999"
    assert _against(None, 4.0) == "n/a"


def test_campaign_throughput_takes_its_ratios_within_rounds_and_from_the_fastest():
    """bench/campaign.py on made-up times: the rounds keep each pair of ways adjacent, every ratio
    is taken within a round (its median and range), and "best" is the ratio of the fastest rounds."""
    import campaign as bench_campaign

    units = [("1 worker", "2 workers"), ("SIL alone", "SIL, 2 at once"), ("bare",)]
    for order in bench_campaign._rounds(units, 6):
        assert sorted(order) == sorted(w for u in units for w in u)
        for first, second in units[:2]:
            assert abs(order.index(first) - order.index(second)) == 1
    # round r: the machine slowed by (1 + r) for everything; the engine's speed-up 1.8, 1.6, 1.75;
    # the ceiling 2.0, 1.6, 1.9
    speedups, ceilings = (1.8, 1.6, 1.75), (2.0, 1.6, 1.9)
    rounds = [{"bare": 9.0 * (1 + r), "1 worker": 10.0 * (1 + r), "2 workers": 10.0 * (1 + r) / speedups[r],
               "SIL alone": 8.0 * (1 + r), "SIL, 2 at once": 8.0 * (1 + r) / ceilings[r]} for r in range(3)]
    c = bench_campaign.summarise(rounds, 40)
    assert c["speedup_2"] == pytest.approx(1.75) and c["speedup_2_range"] == pytest.approx([1.6, 1.8])
    assert c["ceiling_2"] == pytest.approx(1.9)
    assert c["efficiency_2"] == pytest.approx(statistics.median([1.8 / 2.0, 1.0, 1.75 / 1.9]))
    assert c["per_core_1"] == pytest.approx(0.9) and c["per_core_2"] == pytest.approx(0.9 * 1.75 / 2)
    # the fastest rounds: bare, 1 worker and SIL alone in round 0; 2 workers and 2 SIL at once too
    assert c["best"]["speedup_2"] == pytest.approx(1.8) and c["best"]["ceiling_2"] == pytest.approx(2.0)
    assert c["per_run_ms"]["SIL alone"] == pytest.approx(1e3 * 16.0 / 40)
    # against the SIL alone: 8 / 10 on one worker; (8 / ceiling) / (10 / speed-up) on two
    assert c["sil_per_core_1"] == pytest.approx(0.8)
    assert c["sil_per_core_2"] == pytest.approx(statistics.median([0.8 * s / c_ for s, c_ in zip(speedups, ceilings)]))
    assert c["targets_met"] == {"per_core_1": True, "sil_per_core_1": True, "sil_per_core_2": False,
                                "speedup_2": True, "speedup_2_measurable": True}
