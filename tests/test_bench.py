"""Smoke test of `make bench`: the harness runs (one repeat, short batches), its JSON has the
documented shape, and every pair it times computed the same numbers.

The harness executables are built by `make bench-build` (about three minutes, so not by the
test suite); the test is skipped when they are missing or older than their sources (a failure
under `make test`, which builds them first).
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from codegen.paths import REPO_ROOT
from helpers import require_built

MODELS = ("planar3", "jemrms_sfa")
VARIANTS = ("shipped", "tuned")
KEYS = ("ctrl_speedup_vs_pinocchio", "fd_speedup_vs_pinocchio", "rk4_speedup_vs_pinocchio",
        "speedup_vs_casadi_vm", "speedup_vs_python", "realtime_factor", "speedup_vs_mujoco_rk4",
        "ops_per_cycle")
GROUPS = {"mass": ("generated", "pinocchio"), "bias": ("generated", "pinocchio"),
          "Je": ("generated", "pinocchio"), "detA": ("generated", "pinocchio"),
          "fd": ("generated", "pinocchio"), "rk4": ("generated", "pinocchio"),
          "ctrl_vs": ("generated", "pinocchio", "casadi_vm", "clock"),
          "ctrl_vs_off": ("generated", "pinocchio", "casadi_vm", "clock"),
          "ctrl_mc": ("generated", "pinocchio", "casadi_vm", "clock"),
          "closed_loop": ("closed_loop",), "clock": ("dependent_add_x64",)}
#: The generated C, numeric Pinocchio, CasADi's VM and MuJoCo agree to rounding; the Python
#: reference's MC momentum rate of jemrms_sfa is a 4th-order finite difference (about 1e-10).
TOLERANCE = 1e-9


def _sources():
    return [REPO_ROOT / "bench" / f for f in ("harness.cpp", "baseline.cpp", "baseline.hpp", "vm.cpp",
                                               "mujoco_rk4.c", "config.hpp")]


@pytest.fixture(scope="module")
def bench_result(tmp_path_factory):
    for m in MODELS:
        for v in VARIANTS:
            require_built(REPO_ROOT / "build" / "bench" / m / f"harness_{v}", "make bench-build", _sources())
    tmp = tmp_path_factory.mktemp("bench")
    out = tmp / "bench.json"
    proc = subprocess.run([sys.executable, str(REPO_ROOT / "bench" / "run.py"), "--quick", "--no-doc",
                           "--no-pipeline", "--out", str(out), "--work-dir", str(tmp / "inputs")],
                          capture_output=True, text=True, cwd=REPO_ROOT, timeout=300)
    assert proc.returncode == 0, proc.stderr
    return json.loads(out.read_text())


def test_json_has_every_key_per_model(bench_result):
    assert set(bench_result["models"]) == set(MODELS)
    for name, r in bench_result["models"].items():
        for key in KEYS:
            assert key in r, f"{name}: {key} missing"
            if key == "speedup_vs_mujoco_rk4" and r[key] is None:
                assert r["speedup_vs_mujoco_rk4_reason"], f"{name}: null MuJoCo figure without a reason"
            else:
                assert isinstance(r[key], float) and r[key] > 0, f"{name}: {key} = {r[key]}"
        assert set(r["builds"]) == set(VARIANTS)
        for build in r["builds"].values():
            for group, members in GROUPS.items():
                for member in members:
                    assert build["medians_ns"][group][member] > 0, f"{name}: {group}/{member}"
            assert set(build["by_mode"]) == {"vs", "vs_off", "mc"}
            assert build["closed_loop_faults"] == 0


def test_generated_and_baselines_compute_the_same_numbers(bench_result):
    for name, r in bench_result["models"].items():
        checks = r["checks"]
        for what in ("mass", "bias", "Je", "detA", "fd", "rk4_step", "ctrl_vs", "ctrl_vs_off", "ctrl_mc"):
            for v in VARIANTS:
                assert f"{what}_generated_vs_pinocchio [{v}]" in checks
        for mode in ("vs", "vs_off", "mc"):
            assert f"ctrl_{mode}_generated_vs_casadi_vm [shipped]" in checks
            assert f"ctrl_{mode}_generated_vs_python" in checks
        for key, value in checks.items():
            assert value is not None and value <= TOLERANCE, f"{name}: {key} = {value}"


def test_no_timed_call_allocates(bench_result):
    for name, r in bench_result["models"].items():
        for build in r["builds"].values():
            for member, allocs in build["allocations_per_call"].items():
                if member.startswith("closed_loop"):
                    continue  # one ctl_init per sample, outside the timed steps
                assert allocs == 0, f"{name}: {member} allocates {allocs} times per call"
