"""Build and run the C++ bridge that instantiates Pinocchio's algorithms on ``casadi::SX``.

The PyPI ``pin`` wheels ship Pinocchio's C++ headers but no ``pinocchio.casadi`` module, so a
small C++ program (``codegen/derive/bridge/pin_casadi_bridge.cpp``) is compiled once against the
headers and libraries of the ``pin``, ``casadi`` and ``cmeel-*`` wheels.  It reads any URDF and
writes serialised ``casadi.Function`` objects that :func:`pinocchio_functions` loads.
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sysconfig
import tempfile
from pathlib import Path

import casadi as ca

from ..errors import BridgeError
from ..paths import BRIDGE_EXE, BRIDGE_SOURCE

#: Compile definitions of Pinocchio's CMake targets (lib/cmake/pinocchio/pinocchioTargets.cmake).
PINOCCHIO_DEFINITIONS = (
    "BOOST_MPL_LIMIT_LIST_SIZE=30",
    "BOOST_MPL_LIMIT_VECTOR_SIZE=30",
    "BOOST_MPL_CFG_NO_PREPROCESSED_HEADERS",
    "BOOST_FUSION_INVOKE_MAX_ARITY=12",
    "PINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION",
    "PINOCCHIO_WITH_URDFDOM",
    "PINOCCHIO_URDFDOM_HEADERS_MAJOR_VERSION=3",
    "PINOCCHIO_URDFDOM_HEADERS_MINOR_VERSION=0",
    "PINOCCHIO_URDFDOM_HEADERS_PATCH_VERSION=0",
)
_LIBRARIES = ("pinocchio_parsers", "pinocchio_default", "urdfdom_model", "casadi")
# Each needed file, the wheel that provides it, and the prefix it lives under.
_REQUIRED = (
    ("cmeel", "include/pinocchio/autodiff/casadi.hpp", "pin"),
    ("cmeel", "include/eigen3/Eigen/Core", "cmeel-eigen"),
    ("cmeel", "include/boost/variant.hpp", "cmeel-boost"),
    ("cmeel", "include/urdfdom_headers/urdf_model/model.h", "cmeel-urdfdom-headers"),
    ("cmeel", "lib/libpinocchio_parsers.so", "pin"),
    ("cmeel", "lib/libpinocchio_default.so", "pin"),
    ("cmeel", "lib/liburdfdom_model.so", "cmeel-urdfdom"),
    ("casadi", "include/casadi/casadi.hpp", "casadi"),
    ("casadi", "libcasadi.so", "casadi"),
)


def _prefixes():
    site = Path(sysconfig.get_paths()["purelib"])
    return {"cmeel": site / "cmeel.prefix", "casadi": Path(ca.__file__).resolve().parent}


def compile_command(output=BRIDGE_EXE):
    """Return the compiler command line that builds the bridge.

    Parameters
    ----------
    output : Path
        Where the executable goes.

    Returns
    -------
    list of str
        The ``g++`` command.

    Raises
    ------
    BridgeError
        A header or library the bridge needs is not installed; the message names the file and
        the PyPI package that provides it.
    """
    prefixes = _prefixes()
    missing = [(prefixes[p] / rel, pkg) for p, rel, pkg in _REQUIRED if not (prefixes[p] / rel).exists()]
    if missing:
        lines = "\n".join(f"  {path} (from the PyPI package '{pkg}')" for path, pkg in missing)
        raise BridgeError(f"cannot build the Pinocchio-CasADi bridge, missing:\n{lines}\n"
                          "run `make setup` to install the packages")
    cxx = os.environ.get("CXX", "g++")
    if shutil.which(cxx) is None:
        raise BridgeError(f"cannot build the bridge: no C++ compiler '{cxx}' on PATH")
    cmeel, casadi_dir = prefixes["cmeel"], prefixes["casadi"]
    include_dirs = [cmeel / "include", cmeel / "include/eigen3", cmeel / "include/urdfdom_headers",
                    casadi_dir / "include"]
    lib_dirs = [cmeel / "lib", casadi_dir]
    return ([cxx, "-std=c++17", "-O1", "-w"]
            + [f"-D{d}" for d in PINOCCHIO_DEFINITIONS]
            + [f"-I{d}" for d in include_dirs]
            + [str(BRIDGE_SOURCE), "-o", str(output)]
            + [f"-L{d}" for d in lib_dirs]
            + [f"-l{lib}" for lib in _LIBRARIES]
            + [f"-Wl,-rpath,{d}" for d in lib_dirs])


def build_bridge(output=BRIDGE_EXE):
    """Compile the bridge (about two minutes and 4 GB of memory; done once by ``make setup``).

    Parameters
    ----------
    output : Path
        Where the executable goes; written only when the compiler succeeds.

    Raises
    ------
    BridgeError
        A dependency is missing or the compiler failed (its last lines are in the message).
    """
    output = Path(output)
    output.parent.mkdir(parents=True, exist_ok=True)
    partial = output.with_name(output.name + ".partial")
    result = subprocess.run(compile_command(partial), capture_output=True, text=True)
    if result.returncode != 0:
        partial.unlink(missing_ok=True)
        tail = "\n".join(result.stderr.strip().splitlines()[-20:])
        raise BridgeError(f"compiling {BRIDGE_SOURCE.name} failed:\n{tail}")
    partial.replace(output)


def pinocchio_functions(model, bridge=BRIDGE_EXE, snap_roundoff=True):
    """Run the bridge on a model and load the CasADi functions it derives.

    Parameters
    ----------
    model : RobotModel
        A validated model; the bridge reads its URDF, or the URDF derived from it
        (``model.urdf_text``) written into a temporary folder.
    bridge : Path
        The bridge executable.
    snap_roundoff : bool
        Let the bridge snap the URDF's round-off (exact right angles); ``False`` passes
        ``--no-snap`` (:data:`codegen.derive.options.PLAIN`).

    Returns
    -------
    dict of str to casadi.Function
        ``crba``, ``rnea``, ``aba``, ``com``, ``centroidal``, ``frame_<name>`` for the
        end-effector and the ``J_e`` frames, ``subtree`` (the manipulator's subtree), and
        ``aba_param`` and ``dynamic_parameters`` (ABA on symbolic inertias, and the URDF's).
    """
    bridge = Path(bridge)
    if not bridge.is_file():
        raise BridgeError(f"the bridge {bridge} is not built; run `make setup`")
    frames = sorted({model.ee_frame, model.je_frame})
    with tempfile.TemporaryDirectory() as out:
        urdf = model.urdf
        if model.urdf_text is not None:  # the URDF derived from the vendor's (codegen/urdf.py)
            urdf = Path(out) / f"{model.name}.urdf"
            urdf.write_text(model.urdf_text)
        cmd = [str(bridge), str(urdf), out, "--gravity", *(repr(float(g)) for g in model.gravity)]
        for frame in frames:
            cmd += ["--frame", frame]
        cmd += ["--subtree", model.subtree_joint, "--parametric"]
        if not snap_roundoff:
            cmd.append("--no-snap")
        result = subprocess.run(cmd, capture_output=True, text=True)
        if result.returncode != 0:
            how = (f"exit {result.returncode}" if result.returncode > 0
                   else f"killed by {signal.Signals(-result.returncode).name}")
            raise BridgeError(f"the bridge failed on {model.urdf.name} ({how}): {result.stderr.strip()}")
        functions = {p.stem: ca.Function.load(str(p)) for p in Path(out).glob("*.casadi")}
    functions["subtree"] = functions.pop(f"subtree_{model.subtree_joint}")
    return functions
