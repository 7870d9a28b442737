"""The paper's planar path: it starts at y = 0.1 m and crosses the dynamic singularity."""

from __future__ import annotations

import numpy as np
import pytest

from codegen.errors import ParameterError
from codegen.model import load_model
from codegen.logs import load_run
from codegen.sim.scan import format_run_table, format_table, scan_path, scan_run
from codegen.reference.controller import ReferenceController
from helpers import NumericReference


def test_planar3_starts_on_the_paper_path():
    model = load_model("planar3")
    p, _ = NumericReference(model).tip(model.q_rest)
    assert abs(p[1] - 0.1) < 1e-6


def test_planar3_det_a_changes_sign_along_the_path():
    model = load_model("planar3")
    rows = scan_path("planar3", samples=41)
    tips = np.array([r["tip"] for r in rows])
    np.testing.assert_allclose(tips[:, 1], 0.1, atol=1e-5)          # stays on y = 0.1 m
    np.testing.assert_allclose(tips[-1, 0], tips[0, 0] - model.path_length, atol=1e-5)
    det = np.array([r["detA"] for r in rows])
    numeric = NumericReference(model)
    for r in rows:                                                  # the C agrees with numpy
        q = np.concatenate([model.q_rest[: model.k], r["q_arm"]])
        assert abs(r["detA"] - np.linalg.det(numeric.A(q))) <= 1e-9 * abs(det).max()
    crossings = np.flatnonzero(np.sign(det[:-1]) != np.sign(det[1:]))
    assert len(crossings) >= 1
    s_cross = rows[crossings[0]]["s"]
    assert 0.2 < s_cross < 0.8, f"the singularity is crossed at s = {s_cross}, not well inside"
    assert "| s |" in format_table(rows)


def test_run_scan_follows_the_log_and_agrees_with_numpy(scenario_out):
    model = load_model("jemrms_sfa")
    rows = scan_run("jemrms_sfa/sim_b", every=2.0, out_dir=scenario_out)
    run = load_run("jemrms_sfa/sim_b", scenario_out)
    assert [r["t"] for r in rows[:-1]] == pytest.approx(np.arange(0.0, run["t"][-1], 2.0), abs=1e-9)
    assert rows[-1]["t"] == run["t"][-1]
    numeric, reference = NumericReference(model), ReferenceController(model)
    for r in rows:
        i = int(np.searchsorted(run["t"], r["t"] - 1e-9))
        q = run.stack("q")[i]
        A = numeric.A(q)
        det = np.linalg.det(A)
        assert r["mode"] == ("VS", "VS off", "MC")[int(run["mode"][i])]
        assert r["detA"] == pytest.approx(det, rel=1e-9)
        assert r["hadamard"] == pytest.approx(det / np.prod(np.linalg.norm(A, axis=1)), rel=1e-9)
        P = np.eye(model.n) - np.linalg.pinv(A[:6]) @ A[:6]
        authority = np.linalg.det(A[6:] @ P @ A[6:].T) ** (1.0 / (2 * model.k))
        assert r["authority"] == pytest.approx(authority, rel=1e-8)
        H_mom = reference.momentum_map(q)           # eq. 38: the whole tip is kept in MC
        mc_authority = np.linalg.det(H_mom @ P @ H_mom.T) ** (1.0 / (2 * len(H_mom)))
        assert r["mc_authority"] == pytest.approx(mc_authority, rel=1e-8)
        margin = model.k / (np.linalg.norm(A[6:]) * np.linalg.norm(np.linalg.pinv(A[6:] @ P)))
        assert r["margin"] == pytest.approx(margin, rel=1e-8)
        # the self-motion: the part of the logged joint rate in the null space of J_e
        qdot = run.stack("v")[i, model.k:]
        assert r["self_speed"] == pytest.approx(np.linalg.norm(P @ qdot), rel=1e-8, abs=1e-12)
        assert 0.0 <= r["self_share"] <= 1.0 + 1e-12
    assert "| t (s) | mode |" in format_run_table(rows)


def test_run_scan_refuses_a_missing_log_and_a_bad_interval(tmp_path):
    with pytest.raises(FileNotFoundError, match="fbm simulate"):
        scan_run("jemrms_sfa/sim_b", out_dir=tmp_path)
    with pytest.raises(ValueError, match="positive"):
        scan_run("jemrms_sfa/sim_b", every=0.0, out_dir=tmp_path)


def test_run_scan_refuses_an_interval_that_makes_too_many_rows(scenario_out):
    # 1e-300 s between rows of a 10 s run: an array of 1e301 times, not a table
    with pytest.raises(ParameterError, match="would be more than 100000; give a longer --every"):
        scan_run("planar3/slow_vs_off", every=1e-300, out_dir=scenario_out)
