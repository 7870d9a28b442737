"""Evidence for a generator change (docs/performance.md): det A from the Givens QR of J_e^T that
the control laws already compute, instead of a Givens QR of the whole square A = [J_e; H_bm].

With J_e^T = Q [R; 0] (every rotation has determinant +1) and Q_2 the last k columns of Q,
A Q = [[R^T, 0], [H_bm Q_1, H_bm Q_2]], so det A = det(R) det(H_bm Q_2): the rotations applied to
H_bm^T and a k x k determinant. The Givens QR works column by column, so the MC law's QR of
[J_e; H_mom]^T starts with the same rotations and shares them too.

usage: python bench/det_via_qr.py   (derives the laws twice, prints instruction counts and det A)
Nothing in codegen/ is changed: signed_det is replaced for the second derivation only.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

import codegen.control as control
from codegen.bridge import pinocchio_functions
from codegen.linalg import _givens_qr
from codegen.model import load_model


def det_via_qr_of_je(m, k):
    """A replacement of ``signed_det`` for the square ``A = [J_e (m rows); H_bm (k rows)]``."""

    def det(A):
        J, H = A[:m, :], A[m:, :]
        R, rotations = _givens_qr(J.T)
        Z = [[H.T[i, j] for j in range(k)] for i in range(A.size2())]
        for (i, c, s) in rotations:
            for j in range(k):
                x, y = Z[i - 1][j], Z[i][j]
                Z[i - 1][j], Z[i][j] = c * x + s * y, c * y - s * x
        B = ca.SX(k, k)
        for a in range(k):
            for b in range(k):
                B[a, b] = Z[m + a][b]
        d = ca.SX(1)
        for i in range(m):
            d = d * R[i][i]
        return d * ca.det(B)  # k <= 3 here: cofactors are cheap

    return det


def main():
    for name in ("planar3", "jemrms_sfa"):
        model = load_model(name)
        pf = pinocchio_functions(model)
        if model.m + model.k != model.n:
            print(f"{name}: A is not square, det(A A^T) is another story")
            continue
        before = control.derive_control(model, pf)
        original = control.signed_det
        control.signed_det = det_via_qr_of_je(model.m, model.k)
        try:
            after = control.derive_control(model, pf)
        finally:
            control.signed_det = original
        rng = np.random.default_rng(0)
        for law in before:
            args = [rng.normal(size=before[law].sparsity_in(i).shape) for i in range(before[law].n_in())]
            args[0] = model.q_rest + rng.normal(0, 0.3, model.nv)
            d0, d1 = float(before[law](*args)[3]), float(after[law](*args)[3])
            print(f"{name} {law}: {before[law].n_instructions()} -> {after[law].n_instructions()} "
                  f"instructions; det A {d0:.15g} vs {d1:.15g} (relative {abs(d0 - d1) / abs(d0):.1e})")


if __name__ == "__main__":
    main()
