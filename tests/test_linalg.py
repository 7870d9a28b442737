"""The O(n^3) signed determinant against numpy, including degenerate and sign-changing cases."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from codegen.derive.linalg import gram_det, signed_det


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
