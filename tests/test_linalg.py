"""The O(n^3) signed determinant against numpy, including degenerate and sign-changing cases."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from codegen.derive.linalg import damped_least_squares, gram_det, signed_det


def _det_function(n):
    A = ca.SX.sym("A", n, n)
    return ca.Function("det", [A], [signed_det(A)])


@pytest.mark.parametrize("n", [1, 2, 3, 5, 9])
def test_signed_det_matches_numpy(n):
    f = _det_function(n)
    rng = np.random.default_rng(n)
    for _ in range(50):
        A = rng.normal(size=(n, n))
        expected = np.linalg.det(A)
        assert abs(float(f(A)) - expected) <= 1e-12 * max(1.0, abs(expected)) * n


def test_signed_det_follows_the_sign_through_zero():
    f = _det_function(3)
    base = np.array([[1.0, 2.0, 0.5], [0.3, -1.0, 2.0], [0.0, 0.0, 0.0]])
    row = np.array([0.2, 0.1, 0.7])
    for t in np.linspace(-1.0, 1.0, 21):
        A = base.copy()
        A[2] = t * row
        expected = np.linalg.det(A)
        value = float(f(A))
        assert np.sign(value) == np.sign(expected) or abs(expected) < 1e-15
        assert abs(value - expected) <= 1e-13


@pytest.mark.parametrize("A", [
    np.zeros((3, 3)),
    np.array([[0.0, 1.0, 2.0], [0.0, 3.0, 4.0], [0.0, 5.0, 6.0]]),
    np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]),
    np.diag([2.0, -3.0, 0.5]),
])
def test_signed_det_is_finite_on_structured_matrices(A):
    value = float(_det_function(3)(A))
    assert np.isfinite(value)
    assert value == pytest.approx(np.linalg.det(A), abs=1e-14)


def test_signed_det_is_cubic_not_cofactor():
    # Cofactor expansion of a 9 x 9 matrix takes about a million operations.
    ops = _det_function(9).n_instructions()
    assert ops < 5000, ops


def test_gram_det_of_a_wide_matrix():
    A = np.random.default_rng(1).normal(size=(2, 4))
    S = ca.SX.sym("A", 2, 4)
    f = ca.Function("g", [S], [gram_det(S)])
    assert float(f(A)) == pytest.approx(np.linalg.det(A @ A.T), rel=1e-12)


def test_signed_det_rejects_a_non_square_matrix():
    with pytest.raises(ValueError, match="square"):
        signed_det(ca.SX.sym("A", 2, 3))


@pytest.mark.parametrize("k,r", [(1, 1), (3, 3), (3, 2), (1, 3), (2, 4), (3, 6)])
@pytest.mark.parametrize("lam2", [0.0, 1e-3, 0.5])
def test_damped_least_squares_is_the_damped_inverse_for_any_shape(k, r, lam2):
    """``B^T (B B^T + lam2 I)^-1 b`` (= ``(B^T B + lam2 I)^-1 B^T b``) against numpy, for square,
    tall and wide ``B``; undamped, the least-squares or the minimum-norm solution ``B^+ b``."""
    B, b, lam = ca.SX.sym("B", k, r), ca.SX.sym("b", k), ca.SX.sym("lam2")
    f = ca.Function("dls", [B, b, lam], damped_least_squares(B, lam, [b]))
    rng = np.random.default_rng(10 * k + r)
    for _ in range(20):
        Bn, bn = rng.normal(size=(k, r)), rng.normal(size=k)
        expected = (np.linalg.pinv(Bn) @ bn if lam2 == 0.0
                    else np.linalg.solve(Bn.T @ Bn + lam2 * np.eye(r), Bn.T @ bn))
        np.testing.assert_allclose(np.array(f(Bn, bn, lam2)).ravel(), expected, rtol=1e-9, atol=1e-11)
