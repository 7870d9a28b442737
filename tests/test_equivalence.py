"""The node-merging pass (codegen/derive/equivalence.py): what it merges, what it must not, and that the
rebuilt model functions compute what the unmerged ones do."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from codegen.derive import equivalence
from codegen.derive.bridge import pinocchio_functions
from codegen.derive.control import derive_control
from codegen.derive.equivalence import merge_equivalent
from codegen.derive.symbolic import derive

from helpers import random_control_inputs


def _function(outputs):
    """``f(x, y)``: the scalars ``outputs(x, y)`` stacked."""
    x, y = ca.SX.sym("x"), ca.SX.sym("y")
    return ca.Function("f", [x, y], [ca.vertcat(*outputs(x, y))], {"cse": True})


def _arithmetic(f):
    """Instructions other than inputs, outputs and constants."""
    skip = {ca.OP_INPUT, ca.OP_OUTPUT, ca.OP_CONST}
    return sum(f.instruction_id(k) not in skip for k in range(f.n_instructions()))


def test_exact_identities_share_one_node_and_give_identical_bits():
    # commutativity and negation: a*b = b*a, b - a = -(a - b), (-a)*b = -(a*b)
    f = _function(lambda x, y: [x * y, y * x, x - y, y - x, (-x) * y + 2.0])
    g = merge_equivalent(f)
    assert _arithmetic(g) < _arithmetic(f)
    rng = np.random.default_rng(0)
    for _ in range(50):
        args = list(rng.normal(size=2) * 10.0)
        assert np.array_equal(np.array(g(*args)), np.array(f(*args)))


def test_symmetric_products_and_trig_identities_are_merged():
    x, y = ca.SX.sym("x"), ca.SX.sym("y")
    c, s = ca.cos(x), ca.sin(x)
    R = ca.vertcat(ca.horzcat(c, -s), ca.horzcat(s, c))
    I = ca.vertcat(ca.horzcat(2.0 + y, 0.3 * y), ca.horzcat(0.3 * y, 1.5))
    RIRt = ca.mtimes(ca.mtimes(R, I), R.T)               # symmetric: [0, 1] and [1, 0] agree
    unit = c * c + s * s                                  # equal to the constant 1 ...
    f = ca.Function("f", [x, y], [ca.vertcat(RIRt[0, 1], RIRt[1, 0], unit * y, y)], {"cse": True})
    g = merge_equivalent(f)
    assert _arithmetic(g) <= _arithmetic(f) - 4
    for args in ([0.3, 1.2], [-2.0, 0.7], [4.0, -3.0]):
        a, b = np.array(f(*args)).ravel(), np.array(g(*args)).ravel()
        assert b[0] == b[1]                               # one node now
        assert np.allclose(a, b, rtol=1e-14, atol=1e-15)
    # ... times y is y: merged with the input itself
    assert np.array(g(0.3, 1.2)).ravel()[2] == 1.2


@pytest.mark.parametrize("pair", [
    lambda x, y: [ca.sqrt(x * x), x],                     # equal for x > 0 only
    lambda x, y: [ca.fabs(x) * y, x * y],
    lambda x, y: [ca.if_else(x < 0, -x, x), x],
    lambda x, y: [ca.fmax(x, y), x],
])
def test_branches_and_roots_are_not_merged_on_their_samples(pair, monkeypatch):
    # samples with x > 0 and x > y everywhere: each pair agrees at every sample
    def positive(f, count, rng):
        return [rng.uniform(2.0, 3.0, (1, count)), rng.uniform(0.1, 1.0, (1, count))]
    monkeypatch.setattr(equivalence, "_random_inputs", positive)
    f = _function(pair)
    g = merge_equivalent(f)
    for args in ([-2.0, 0.5], [2.5, 0.5], [-0.5, 3.0]):
        assert np.array_equal(np.array(g(*args)), np.array(f(*args)))


def test_a_rebuild_that_changes_an_output_is_refused(monkeypatch):
    f = _function(lambda x, y: [x * y + ca.sin(x), y * x])

    class Wrong(equivalence._Rebuild):
        def function(self):
            g = super().function()
            x, y = g.sx_in()
            return ca.Function(g.name(), [x, y], [g(x, y) * (1.0 + 1e-6)])

    monkeypatch.setattr(equivalence, "_Rebuild", Wrong)
    with pytest.warns(equivalence.MergeRejectedWarning, match="kept unmerged"):
        assert merge_equivalent(f) is f


def _instructions(f):
    return [(f.instruction_id(k), f.instruction_input(k), f.instruction_output(k),
             f.instruction_constant(k) if f.instruction_id(k) == ca.OP_CONST else None)
            for k in range(f.n_instructions())]


def test_the_pass_is_deterministic():
    f = _function(lambda x, y: [x * y - y * x + ca.cos(y) * x, ca.sin(y) * ca.sin(y) + ca.cos(y) ** 2])
    assert _instructions(merge_equivalent(f)) == _instructions(merge_equivalent(f))


def test_model_functions_match_their_unmerged_form(model, symbolic, monkeypatch):
    """Every generated function against the same terms derived without the pass: the same
    values to rounding, never more operations, and fewer for the dynamics and the laws."""
    monkeypatch.setattr(equivalence, "merge_equivalent", lambda f: f)
    pf = pinocchio_functions(model)
    unmerged = {**derive(model, pf), **derive_control(model, pf)}
    rng = np.random.default_rng(3)
    for term, g in symbolic.items():
        f = unmerged[term]
        assert g.n_instructions() <= f.n_instructions(), term
        for inputs in random_control_inputs(model, 20):
            inputs["tau"] = rng.normal(0.0, 1.0, model.n)
            args = [inputs[g.name_in(i)] for i in range(g.n_in())]
            for i, (a, b) in enumerate(zip(f.call(args), g.call(args))):
                a, b = np.asarray(a).ravel(), np.asarray(b).ravel()
                assert np.linalg.norm(b - a) <= 1e-11 * max(np.linalg.norm(a), 1.0), f"{term} {i}"
    for term in ("fd", "ctrl_vs", "ctrl_vs_off", "ctrl_mc"):
        assert symbolic[term].n_instructions() < unmerged[term].n_instructions(), term
