"""Compiler and linker flags of the benchmark harness, from the installed wheels.

usage: python bench/flags.py {pinocchio-cflags|pinocchio-header-only-cflags|casadi-cflags|mujoco-cflags|
                              libs|mujoco-status}

The include paths, compile definitions and libraries are those of the Pinocchio-CasADi bridge
(``codegen/derive/bridge.py``), so the harness compiles against exactly the same pin, casadi and cmeel
wheels; ``pinocchio-header-only-cflags`` leaves out ``PINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION``
(the expert baseline instantiates Pinocchio's templates itself, with its build's flags, instead of
calling the wheel's precompiled ``libpinocchio_default``). MuJoCo is optional: its flags are empty
when the ``mujoco-core`` wheel is not installed.
"""

from __future__ import annotations

import sys
import sysconfig
from pathlib import Path

from codegen.derive.bridge import PINOCCHIO_DEFINITIONS, _prefixes


def mujoco_paths():
    """(include dir, library file) of the mujoco-core wheel, or None."""
    root = Path(sysconfig.get_paths()["purelib"]) / "mujoco"
    include = root / "include"
    libs = sorted(root.glob("libmujoco.so*"))
    if (include / "mujoco" / "mujoco.h").is_file() and libs:
        return include, libs[0]
    return None


def main(what):
    prefixes = _prefixes()
    cmeel, casadi_dir = prefixes["cmeel"], prefixes["casadi"]
    if what in ("pinocchio-cflags", "pinocchio-header-only-cflags"):
        flags = [f"-D{d}" for d in PINOCCHIO_DEFINITIONS
                 if what == "pinocchio-cflags" or d != "PINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION"]
        flags += [f"-I{cmeel / 'include'}", f"-I{cmeel / 'include/eigen3'}",
                  f"-I{cmeel / 'include/urdfdom_headers'}"]
    elif what == "casadi-cflags":
        flags = [f"-I{casadi_dir / 'include'}"]
    elif what == "mujoco-cflags":
        found = mujoco_paths()
        flags = [f"-I{found[0]}", "-DBENCH_WITH_MUJOCO"] if found else []
    elif what == "libs":
        lib_dirs = [cmeel / "lib", casadi_dir]
        flags = [f"-L{d}" for d in lib_dirs]
        flags += ["-lpinocchio_parsers", "-lpinocchio_default", "-lurdfdom_model", "-lcasadi"]
        found = mujoco_paths()
        if found:
            flags += [f"-L{found[1].parent}", f"-l:{found[1].name}"]
            lib_dirs.append(found[1].parent)
        flags += [f"-Wl,-rpath,{d}" for d in lib_dirs] + ["-lm"]
    elif what == "mujoco-status":
        found = mujoco_paths()
        flags = [str(found[1]) if found else "unavailable"]
    else:
        raise SystemExit(__doc__)
    print(" ".join(flags))


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "")
