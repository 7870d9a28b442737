"""The benchmark's plain code generation: the same Pinocchio algorithms on SX through the bridge,
the laws' equations as written, CasADi's CSE only (:data:`codegen.derive.options.PLAIN`), and
CasADi's C as it writes it (no edit).

usage: python bench/plain.py MODEL OUTDIR

Writes ``OUTDIR/<model>_plain.c`` and ``.h`` with ``<model>_plain_fd`` and
``<model>_plain_ctrl_<mode>`` (the same inputs and outputs as the generated ones) and
``OUTDIR/<model>_plain.json``, their operation counts.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import casadi as ca

from codegen.derive.bridge import pinocchio_functions
from codegen.derive.control import derive_control
from codegen.derive.options import PLAIN
from codegen.derive.symbolic import derive
from codegen.emit.generate import CODEGEN_OPTIONS
from codegen.model import load_model

#: What the plain column times: the dynamics and the law of every mode.
TERMS = ("fd",)


def plain_functions(model):
    """``fd`` and the law of every mode of ``model``, derived with :data:`PLAIN`."""
    pf = pinocchio_functions(model, snap_roundoff=PLAIN.snap_roundoff)
    terms = derive(model, pf, PLAIN)
    return {**{t: terms[t] for t in TERMS}, **derive_control(model, pf, PLAIN)}


def write_plain(model_name, folder):
    """Write the plain C of a model into ``folder``; return the path of the C file."""
    model = load_model(model_name)
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    functions = plain_functions(model)
    name = f"{model.name}_plain"
    gen = ca.CodeGenerator(f"{name}.c", CODEGEN_OPTIONS)
    for f in functions.values():
        gen.add(f)
    gen.generate(str(folder) + "/")
    counts = {term: int(f.n_instructions()) for term, f in functions.items()}
    (folder / f"{name}.json").write_text(json.dumps({"n_instructions": counts}, indent=1) + "\n")
    return folder / f"{name}.c"


if __name__ == "__main__":
    if len(sys.argv) != 3:
        raise SystemExit(__doc__)
    print(write_plain(sys.argv[1], sys.argv[2]))
