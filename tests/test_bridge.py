"""The Pinocchio-CasADi bridge: errors it reports, and agreement with pinocchio.casadi."""

from __future__ import annotations

import subprocess

import numpy as np
import pytest

import codegen.bridge as bridge
from codegen.errors import BridgeError
from codegen.paths import BRIDGE_EXE, model_dir

from conftest import assert_rel, random_states

URDF = model_dir("planar3") / "planar3.urdf"


def _run(*args):
    return subprocess.run([str(BRIDGE_EXE), *map(str, args)], capture_output=True, text=True)


def test_bridge_reports_an_unknown_frame(tmp_path):
    result = _run(URDF, tmp_path, "--frame", "gripper")
    assert result.returncode == 3
    assert "unknown frame 'gripper'" in result.stderr


def test_bridge_reports_an_unreadable_urdf(tmp_path):
    result = _run(tmp_path / "missing.urdf", tmp_path)
    assert result.returncode == 3
    assert "cannot build a model" in result.stderr


@pytest.mark.parametrize("args", [[], ["--gravity", "0", "x", "0"], ["--bogus"]])
def test_bridge_reports_usage_errors(tmp_path, args):
    result = _run(URDF, tmp_path, *args) if args else _run()
    assert result.returncode == 2
    assert "usage: pin_casadi_bridge" in result.stderr


def test_build_names_what_is_missing(monkeypatch, tmp_path):
    monkeypatch.setattr(bridge, "_prefixes", lambda: {"cmeel": tmp_path, "casadi": tmp_path})
    with pytest.raises(BridgeError) as info:
        bridge.compile_command(tmp_path / "exe")
    message = str(info.value)
    for package in ("'pin'", "'cmeel-eigen'", "'cmeel-boost'", "'casadi'", "'cmeel-urdfdom-headers'"):
        assert package in message


def test_missing_bridge_is_reported(model, tmp_path):
    with pytest.raises(BridgeError, match="not built"):
        bridge.pinocchio_functions(model, bridge=tmp_path / "no-bridge")


def test_pinocchio_casadi_gives_the_same_functions(model, symbolic, numeric):
    cpin = pytest.importorskip("pinocchio.casadi", reason="the pin wheel has no pinocchio.casadi module")
    import casadi as ca

    cmodel = cpin.Model(model.pin_model)
    cdata = cmodel.createData()
    q = ca.SX.sym("q", model.nv)
    M = cpin.crba(cmodel, cdata, q)
    f = ca.Function("M", [q], [M])
    for q_val, _, _ in random_states(model, 16):
        M_val = np.array(f(q_val))
        M_val = np.triu(M_val) + np.triu(M_val, 1).T
        assert_rel(np.array(symbolic["mass"](q_val)), M_val, 1e-12, "M vs pinocchio.casadi")
