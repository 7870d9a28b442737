#!/usr/bin/env python3
"""A configuration where the end-effector Jacobian J_e loses rank, for the fault tests.

usage: kinematic_singularity.py MODEL LIBRARY OUT_HEADER

Writes OUT_HEADER with `#define FAULT_Q_KIN_SINGULAR {...}` (q_all, dim FBM_NV): the base at
its rest position and the arm where the smallest singular value of J_e (from the generated
`<model>_Je` in LIBRARY, loaded with casadi.external) vanishes. The stretched arm (q_m = 0)
is tried first (the singularity of a planar arm stretched straight); otherwise a derivative-
free minimisation of sigma_min / sigma_max over the arm joints from fixed starting points
(deterministic). The C test (runtime_c/tests/test_faults.c) checks the rank loss itself with
the generated function, so this file only proposes the configuration.
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

import casadi as ca
import numpy as np
from scipy.optimize import minimize

TOL = 1e-10          # sigma_min / sigma_max accepted as a rank loss


def rest_and_nb(header: Path) -> tuple[np.ndarray, int]:
    text = header.read_text()
    rest = re.search(r"#define FBM_Q_REST \{([^}]*)\}", text)
    nb = re.search(r"#define FBM_NB (\w+)", text)
    if rest is None or nb is None:
        raise SystemExit(f"kinematic_singularity: FBM_Q_REST or FBM_NB not found in {header}")
    nb_value = re.search(rf"#define {nb.group(1)} (\d+)", text) if not nb.group(1).isdigit() else nb
    return np.array([float(x) for x in rest.group(1).split(",")]), int(nb_value.group(1))


def main(argv: list[str]) -> int:
    if len(argv) != 4:
        print(__doc__.splitlines()[2], file=sys.stderr)
        return 2
    model, library, out = argv[1], argv[2], Path(argv[3])
    q_rest, nb = rest_and_nb(Path("generated") / model / f"{model}_model.h")
    je = ca.external(f"{model}_Je", library)

    def ratio(arm: np.ndarray) -> float:
        q = np.concatenate([q_rest[:nb], arm])
        s = np.linalg.svd(np.array(je(q)), compute_uv=False)
        return float(s[-1] / s[0])

    n = q_rest.size - nb
    best = np.zeros(n)
    how = "stretched arm, q_m = 0"
    if ratio(best) > TOL:
        rng = np.random.default_rng(0)
        best_val = np.inf
        for _ in range(8):
            x0 = rng.uniform(-np.pi, np.pi, n)
            r = minimize(ratio, x0, method="Nelder-Mead",
                         options={"maxiter": 20000, "xatol": 1e-12, "fatol": 1e-16})
            if r.fun < best_val:
                best, best_val = r.x, r.fun
            if best_val < TOL:
                break
        how = "minimum of sigma_min / sigma_max of J_e"
        if best_val > TOL:
            print(f"kinematic_singularity: {model}: no rank loss of J_e found "
                  f"(best sigma_min / sigma_max = {best_val:.3g})", file=sys.stderr)
            return 1
    q = np.concatenate([q_rest[:nb], best])
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(
        f"/* {model}: a kinematic singularity ({how}; sigma_min / sigma_max = "
        f"{ratio(best):.3g}). Written by tools/kinematic_singularity.py; not committed. */\n"
        "#define FAULT_Q_KIN_SINGULAR {" + ", ".join(repr(float(x)) for x in q) + "}\n")
    print(f"kinematic_singularity: {model}: {how}, sigma_min / sigma_max = {ratio(best):.3g}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
