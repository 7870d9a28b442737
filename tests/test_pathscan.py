"""The paper's planar path: it starts at y = 0.1 m and crosses the dynamic singularity."""

from __future__ import annotations

import numpy as np

from codegen.model import load_model
from codegen.pathscan import format_table, scan_path
from conftest import NumericReference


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
