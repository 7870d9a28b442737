"""Symbolic linear algebra that CasADi's SX does not do well enough for the singularity measure.

CasADi's SX ``det`` expands cofactors (about a million operations for a 9 x 9 matrix); the
functions here are O(n^3) and branch-free, so they code-generate into straight-line C.
"""

from __future__ import annotations

import casadi as ca


def givens_triangularize(A):
    """Reduce a square matrix to upper-triangular form with Givens rotations.

    Every rotation has determinant +1, so ``det(A) == prod(diag(R))`` with its sign.  Where the
    two entries of a rotation are both zero the rotation is the identity (no division by zero).

    Parameters
    ----------
    A : casadi.SX (n x n)
        The matrix.

    Returns
    -------
    list of list of casadi.SX
        The upper-triangular ``R`` (n x n), row-major.
    """
    n = A.size1()
    if A.size2() != n:
        raise ValueError(f"givens_triangularize needs a square matrix, got {A.size1()} x {A.size2()}")
    R = [[A[i, j] for j in range(n)] for i in range(n)]
    for j in range(n):
        for i in range(n - 1, j, -1):
            a, b = R[i - 1][j], R[i][j]
            r = ca.sqrt(a * a + b * b)
            nonzero = r > 0
            r_safe = ca.if_else(nonzero, r, 1)
            c = ca.if_else(nonzero, a / r_safe, 1)
            s = b / r_safe
            for col in range(j + 1, n):
                x, y = R[i - 1][col], R[i][col]
                R[i - 1][col] = c * x + s * y
                R[i][col] = c * y - s * x
            R[i - 1][j] = r
            R[i][j] = ca.SX(0)
    return R


def signed_det(A):
    """Signed determinant of a square SX matrix in O(n^3) operations (Givens QR).

    Parameters
    ----------
    A : casadi.SX (n x n)

    Returns
    -------
    casadi.SX (1 x 1)
        ``det(A)``, sign included.

    Examples
    --------
    >>> import casadi as ca, numpy as np
    >>> M = np.array([[0.0, 2.0], [3.0, 1.0]])
    >>> float(ca.evalf(signed_det(ca.SX(M))))
    -6.0
    """
    R = givens_triangularize(A)
    det = ca.SX(1)
    for j in range(len(R)):
        det = det * R[j][j]
    return det


def gram_det(A):
    """``det(A A^T)`` for a wide matrix (the singularity measure when ``m + k < n``, eq. 8)."""
    return signed_det(ca.mtimes(A, A.T))
