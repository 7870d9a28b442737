"""The Pinocchio-CasADi bridge: errors it reports, its snapping of round-off, and agreement with
pinocchio.casadi."""

from __future__ import annotations

import subprocess

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest

import codegen.derive.bridge as bridge
from codegen.errors import BridgeError
from codegen.paths import BRIDGE_EXE, model_dir

from helpers import assert_rel, random_states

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


_RIGHT_ANGLE_URDF = """<robot name="right_angle">
  <link name="base"/>
  <link name="arm"><inertial><origin xyz="0.5 0 0"/><mass value="2"/>
    <inertia ixx="0.1" iyy="0.2" izz="0.3" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="tool"><inertial><origin xyz="0 0 0.1"/><mass value="1"/>
    <inertia ixx="0.01" iyy="0.02" izz="0.03" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="arm"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="mount" type="fixed"><parent link="arm"/><child link="tool"/>
    <origin xyz="1 0 0" rpy="0 PITCH 0"/></joint>
</robot>
"""


@pytest.mark.parametrize("pitch, snapped", [("1.5707963267948966", True), ("0.3", False)])
def test_bridge_snaps_the_roundoff_of_right_angles_only(tmp_path, pitch, snapped):
    urdf = tmp_path / "right_angle.urdf"
    urdf.write_text(_RIGHT_ANGLE_URDF.replace("PITCH", pitch))
    assert _run(urdf, tmp_path, "--frame", "tool").returncode == 0
    frame = ca.Function.load(str(tmp_path / "frame_tool.casadi"))
    q, v = ca.SX.sym("q", 1), ca.SX.sym("v", 1)
    R = frame(q, v)[1]
    # R = Rz(q) Ry(pitch): its (2, 2) entry is cos(pitch), 6e-17 for pi/2 unless snapped
    assert R[2, 2].is_zero() == snapped
    assert R[2, 1].is_zero()                       # sin(0) of the rpy's roll: exact already
    numeric = pin.buildModelFromUrdf(str(urdf))
    data = numeric.createData()
    for angle in (0.3, -2.0):
        pin.framesForwardKinematics(numeric, data, np.array([angle]))
        expected = data.oMf[numeric.getFrameId("tool")].rotation
        assert np.abs(np.array(ca.DM(ca.substitute(R, q, angle))) - expected).max() <= 1e-15
