"""Symbolic linear algebra that CasADi's SX does not do well enough for the singularity measure.

CasADi's SX ``det`` expands cofactors (about a million operations for a 9 x 9 matrix); the
functions here are O(n^3) and branch-free, so they code-generate into straight-line C.
"""

from __future__ import annotations

import casadi as ca


def vee_skew(R):
    """``vee((R - R^T) / 2)`` of a 3 x 3 SX matrix: ``sin(angle) axis`` of a rotation, the
    orientation error of resolved-acceleration control (exact to first order, smooth at zero)."""
    return 0.5 * ca.vertcat(R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1])


def blockdiag_rotation(R):
    """``[[R, 0], [0, R]]``: a rotation applied to both halves of a twist ``[v; w]``."""
    Z = ca.SX.zeros(3, 3)
    return ca.vertcat(ca.horzcat(R, Z), ca.horzcat(Z, R))


def _givens_qr(A):
    """Givens QR of a tall SX matrix (rows >= cols): upper-triangular ``R`` and the rotations.

    Returns ``R`` as a row-major list (cols x cols) and the rotations ``(i, c, s)`` in the order
    applied; each acts on rows ``i-1`` and ``i`` as ``[c s; -s c]`` (determinant +1).  Where the
    two entries are both zero the rotation is the identity: no division by zero.
    """
    rows, cols = A.size1(), A.size2()
    if rows < cols:
        raise ValueError(f"Givens QR needs rows >= cols, got {rows} x {cols}")
    R = [[A[i, j] for j in range(cols)] for i in range(rows)]
    rotations = []
    for j in range(cols):
        for i in range(rows - 1, j, -1):
            a, b = R[i - 1][j], R[i][j]
            r = ca.sqrt(a * a + b * b)
            nonzero = r > 0
            r_safe = ca.if_else(nonzero, r, 1)
            c = ca.if_else(nonzero, a / r_safe, 1)
            s = b / r_safe
            for col in range(j + 1, cols):
                x, y = R[i - 1][col], R[i][col]
                R[i - 1][col] = c * x + s * y
                R[i][col] = c * y - s * x
            R[i - 1][j] = r
            R[i][j] = ca.SX(0)
            rotations.append((i, c, s))
    return [row[:cols] for row in R[:cols]], rotations


def givens_triangularize(A):
    """Reduce a square matrix to upper-triangular form with Givens rotations.

    Every rotation has determinant +1, so ``det(A) == prod(diag(R))`` with its sign.

    Parameters
    ----------
    A : casadi.SX (n x n)

    Returns
    -------
    list of list of casadi.SX
        The upper-triangular ``R`` (n x n), row-major.
    """
    if A.size2() != A.size1():
        raise ValueError(f"givens_triangularize needs a square matrix, got {A.size1()} x {A.size2()}")
    return _givens_qr(A)[0]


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


def gram_det_of_rows(J):
    """``det(J J^T)`` of a full-row-rank wide matrix, from the Givens QR of ``J^T``."""
    R = _givens_qr(J.T)[0]
    out = ca.SX(1)
    for i in range(len(R)):
        out = out * R[i][i] * R[i][i]
    return out


def _sum(terms):
    """Sum of SX terms as a balanced tree: a dependency chain of log2(n) additions, not n - 1."""
    terms = list(terms)
    while len(terms) > 1:
        terms = [terms[i] + terms[i + 1] if i + 1 < len(terms) else terms[i]
                 for i in range(0, len(terms), 2)]
    return terms[0]


def _householder_qr(A):
    """Householder QR of a tall SX matrix (rows >= cols): ``A = H_0 H_1 ... H_{c-1} [R; 0]``.

    Returns ``R`` (row-major, cols x cols) and the reflections ``(j, v, tau)`` in the order
    applied: ``H_j = I - tau v v^T`` acts on rows ``j`` to ``rows - 1``, with
    ``v = x + sign(x_0) |x| e_0`` for the part ``x`` of column ``j`` it reduces and
    ``tau = 2 / (v^T v) = 1 / (|x| (|x| + |x_0|))`` (no cancellation), so
    ``R[j][j] = -sign(x_0) |x|``.  One square root and one division per column, where Givens
    rotations take one square root and two divisions per eliminated entry.  Every reflection
    has determinant -1; where ``x`` is zero, ``v`` is zero and the reflection is the identity
    (``tau`` is then 1, no division by zero) and ``R`` has a zero on its diagonal.
    """
    rows, cols = A.size1(), A.size2()
    if rows < cols:
        raise ValueError(f"Householder QR needs rows >= cols, got {rows} x {cols}")
    R = [[A[i, j] for j in range(cols)] for i in range(rows)]
    reflections = []
    for j in range(cols):
        x = [R[i][j] for i in range(j, rows)]
        norm = ca.sqrt(_sum(xi * xi for xi in x))
        signed = ca.copysign(norm, x[0])
        v = [x[0] + signed] + x[1:]
        d = norm * (norm + ca.fabs(x[0]))
        tau = 1 / ca.if_else(d > 0, d, 1)
        for col in range(j + 1, cols):
            y = [R[i][col] for i in range(j, rows)]
            f = tau * _sum(vi * yi for vi, yi in zip(v, y))
            for i in range(j, rows):
                R[i][col] = R[i][col] - f * v[i - j]
        R[j][j] = -signed
        for i in range(j + 1, rows):
            R[i][j] = ca.SX(0)
        reflections.append((j, v, tau))
    return [row[:cols] for row in R[:cols]], reflections


def _reflect(reflection, z):
    """``z <- H z`` for one reflection ``(j, v, tau)`` of :func:`_householder_qr` (in place)."""
    j, v, tau = reflection
    f = tau * _sum(vi * z[j + i] for i, vi in enumerate(v))
    for i, vi in enumerate(v):
        z[j + i] = z[j + i] - f * vi


class MinNormSolver:
    """Minimum-norm solutions ``x = J^+ b`` of a full-row-rank ``J`` (m x n, m <= n), in SX.

    ``J^T = Q [R; 0]`` is factored once with Householder reflections
    (``Q = H_0 ... H_{m-1}``, :func:`_householder_qr`); each solve is then
    ``x = Q [R^{-T} b; 0]`` (a forward substitution and the reflections applied in reverse): no
    normal equations, so the conditioning is that of ``J``, not its square.  At a rank loss the
    substitution divides by zero and the result is not finite: callers guard it.

    Parameters
    ----------
    J : casadi.SX (m x n)
    """

    def __init__(self, J):
        m, n = J.size1(), J.size2()
        if m > n:
            raise ValueError(f"MinNormSolver needs m <= n, got a {m} x {n} matrix")
        self.m, self.n = m, n
        self.R, self.reflections = _householder_qr(J.T)

    def det_r(self):
        """``det R det Q`` (``R`` m x m, the product of its diagonal; ``det Q = (-1)^m``), so
        that ``det [J; H] = det_r() * det(complement(H))`` for a square ``[J; H]``:
        ``[J; H] Q = [[R^T, 0], [H Q_1, H Q_2]]``."""
        out = ca.SX(1)
        for i in range(self.m):
            out = out * (-self.R[i][i])
        return out

    def complement(self, H):
        """``H Q_2`` (rows of ``H`` x ``n - m``): ``H`` in the null space of ``J``.

        With ``J^T = Q [R; 0]`` and ``Q_2`` the last ``n - m`` columns of ``Q``, an orthonormal
        basis of the null space of ``J``; the reflections are applied to ``H^T``, no product
        with ``J`` and no substitution.
        """
        if H.size2() != self.n:
            raise ValueError(f"complement needs {self.n} columns, got {H.size2()}")
        rows = self.rotated(H)
        return ca.SX(ca.horzcat(*[ca.vertcat(*[rows[r][self.m + a] for r in range(H.size1())])
                                  for a in range(self.n - self.m)]))

    def rotated(self, H):
        """``H Q`` (rows of ``H`` x ``n``), row-major lists: the first ``m`` columns are
        ``H Q_1``, the last ``n - m`` are :meth:`complement` (``H J^+ = H Q_1 R^{-T}``)."""
        if H.size2() != self.n:
            raise ValueError(f"rotated needs {self.n} columns, got {H.size2()}")
        rows = []
        for r in range(H.size1()):
            z = [H[r, i] for i in range(self.n)]
            for reflection in self.reflections:  # z <- Q^T z = H_{m-1} ... H_0 z
                _reflect(reflection, z)
            rows.append(z)
        return rows

    def forward(self, b):
        """``R^{-T} b`` for a column ``b`` (m), as a list: ``J^+ b = Q [R^{-T} b; 0]``."""
        y = [None] * self.m
        for i in range(self.m):  # R^T y = b, R^T lower triangular
            acc = b[i]
            for j in range(i):
                acc = acc - self.R[j][i] * y[j]
            y[i] = acc / self.R[i][i]
        return y

    def apply_q(self, z):
        """``Q z`` for a list ``z`` of ``n`` entries (the first ``m`` are coordinates along
        ``Q_1``, the last ``n - m`` along ``Q_2``), as a column."""
        z = list(z)
        for reflection in reversed(self.reflections):  # z <- Q z = H_0 (... (H_{m-1} z))
            _reflect(reflection, z)
        return ca.vertcat(*z)

    def solve(self, b):
        """``J^+ b`` for a column ``b`` (m) or a matrix of columns (m x p)."""
        cols = [b[:, j] for j in range(b.size2())]
        return ca.horzcat(*[self._solve_column(c) for c in cols])

    def _solve_column(self, b):
        return self.apply_q(self.forward(b) + [ca.SX(0)] * (self.n - self.m))


def solve_square(A, b):
    """``A^{-1} b`` for a square SX matrix by Givens QR and back substitution."""
    n = A.size1()
    R, rotations = _givens_qr(A)
    z = [b[i] for i in range(n)]
    for (i, c, s) in rotations:  # z <- G z, in the order the rotations were applied
        x0, x1 = z[i - 1], z[i]
        z[i - 1], z[i] = c * x0 + s * x1, c * x1 - s * x0
    x = [None] * n
    for i in reversed(range(n)):
        acc = z[i]
        for j in range(i + 1, n):
            acc = acc - R[i][j] * x[j]
        x[i] = acc / R[i][i]
    return ca.vertcat(*x)


def cofactor_null_vector(J):
    """Null vector of a ``(n-1) x n`` matrix from its signed maximal minors.

    With ``nvec_j = (-1)^(m+j) det(J without column j)`` (``m = n - 1``), the Laplace expansion
    along the last row gives ``det([J; h]) = h . nvec`` for any row ``h``; ``J nvec = 0``.
    """
    m, n = J.size1(), J.size2()
    if n != m + 1:
        raise ValueError(f"cofactor_null_vector needs an (n-1) x n matrix, got {m} x {n}")
    entries = []
    for j in range(n):
        minor = ca.horzcat(*[J[:, c] for c in range(n) if c != j])
        entries.append((-1) ** (m + j) * signed_det(minor))
    return ca.vertcat(*entries)


def frobenius_margin(H, B):
    """``k / (|H|_F |B^+|_F)`` for ``B`` (k x p, k <= p): how far ``B`` is from losing rank,
    relative to the size of ``H``; dimensionless when ``B`` and ``H`` share their units.

    For ``B = H P`` with ``P`` an orthogonal projector it lies in ``[0, 1]`` (``|B|_F <= |H|_F``
    and ``|B|_F |B^+|_F >= k``), is 1 only when ``P`` leaves ``H`` whole and the ``k`` singular
    values of ``B`` are equal, and goes to 0 with the smallest singular value of ``B``
    (``sigma_min / sqrt(k) <= 1 / |B^+|_F <= sigma_min``).  Computed as
    ``k sqrt(det S / tr adj S) / |H|_F`` with ``S = B B^T`` (``|B^+|_F^2 = tr S^-1``): no
    inverse, finite everywhere, exactly 0 where ``B`` loses rank.
    """
    k = B.size1()
    if B.size2() < k:
        raise ValueError(f"frobenius_margin needs k <= p, got a {k} x {B.size2()} matrix")
    S = ca.mtimes(B, B.T)
    if k == 1:
        trace_adj = ca.SX(1)
    else:
        trace_adj = _sum(signed_det(S[[r for r in range(k) if r != i], [c for c in range(k) if c != i]])
                         for i in range(k))
    det_s = signed_det(S)
    norm_h = ca.sqrt(_sum(H[i, j] * H[i, j] for i in range(H.size1()) for j in range(H.size2())))
    return k * ca.sqrt(ca.fmax(det_s, 0) / trace_adj) / norm_h


def _damped_minimum_norm(B, lam2, rhs):
    """``B^T (B B^T + lam2 I)^-1 b`` for a wide ``B`` (k < r: an arm with more null-space
    directions than flexible coordinates), where the QR of ``[B; sqrt(lam2) I]`` has a zero pivot
    when ``lam2 = 0``. ``[B^T; sqrt(lam2) I] = Q [R; 0]`` (Householder, (r + k) x k) gives
    ``B B^T + lam2 I = R^T R`` and ``B^T = Q_1 R`` (``Q_1`` the first r rows of Q's first k
    columns), so the solution is ``Q_1 R^-T b``: one triangular solve and the reflections, the
    conditioning that of ``B^T``. Undamped, with ``B`` of full row rank, the minimum-norm ``B^+ b``."""
    k, r = B.size1(), B.size2()
    R, reflections = _householder_qr(ca.vertcat(B.T, ca.sqrt(lam2) * ca.SX.eye(k)))
    out = []
    for b in rhs:
        y = [None] * k
        for i in range(k):  # R^T y = b
            acc = b[i]
            for j in range(i):
                acc = acc - R[j][i] * y[j]
            y[i] = acc / R[i][i]
        z = y + [ca.SX(0)] * r
        for reflection in reversed(reflections):  # z <- Q [y; 0]
            _reflect(reflection, z)
        out.append(ca.vertcat(*z[:r]))
    return out


def damped_least_squares(B, lam2, rhs):
    """``(B^T B + lam2 I)^-1 B^T b`` for each column ``b`` of ``rhs``: the minimiser of
    ``|B z - b|^2 + lam2 |z|^2``, by a Householder QR of ``[B; sqrt(lam2) I]`` (rows >= cols).

    No normal equations: the conditioning is that of ``[B; sqrt(lam2) I]``, not its square, which
    is what keeps the undamped case (``lam2 = 0``, ``B`` square or tall with full column rank,
    then ``B^+ b``) as accurate as a solve with ``B`` itself. Equal to ``B^T (B B^T + lam2 I)^-1 b``
    (the same damped inverse written from the other side), which is how a wide ``B`` is solved
    (:func:`_damped_minimum_norm`: undamped, the minimum-norm solution).

    Parameters
    ----------
    B : casadi.SX (k x r)
    lam2 : casadi.SX (1 x 1), >= 0
    rhs : list of casadi.SX columns (k)

    Returns
    -------
    list of casadi.SX columns (r)
    """
    k, r = B.size1(), B.size2()
    if k < r:
        return _damped_minimum_norm(B, lam2, rhs)
    M = ca.vertcat(B, ca.sqrt(lam2) * ca.SX.eye(r))
    R, reflections = _householder_qr(M)
    out = []
    for b in rhs:
        z = [b[i] for i in range(k)] + [ca.SX(0)] * r
        for reflection in reflections:  # z <- Q^T z
            _reflect(reflection, z)
        x = [None] * r
        for i in reversed(range(r)):  # R x = (Q^T z)[:r]
            acc = z[i]
            for j in range(i + 1, r):
                acc = acc - R[i][j] * x[j]
            x[i] = acc / R[i][i]
        out.append(ca.vertcat(*x))
    return out
