"""Merge the nodes of an SX function that compute the same function of its inputs.

CasADi's common-subexpression elimination merges only structurally identical nodes: ``a*b`` and
``b*a`` stay two nodes, and so do the two halves of every symmetric product Pinocchio forms
(``R I R^T``, ``U D^-1 U^T``, the articulated inertias of ABA), which are the same function of
``q`` computed in two orders.  :func:`merge_equivalent` rebuilds a function in two passes over
its instructions:

1. **Exact value numbering.** Commutative operands in a fixed order, negations carried as a
   sign (``a - b`` and ``b - a``, ``(-a) * b`` and ``-(a * b)`` are one node and a sign).  These
   identities are exact in IEEE arithmetic (round to nearest is symmetric), so this pass alone
   changes no result.
2. **Equivalence by evaluation.** Every node of the analytic fragment (``+ - * /``, negation,
   square, ``sin``, ``cos`` of the inputs and constants) is evaluated at a few random points,
   with a first-order bound of its rounding error; a node whose values differ from an earlier
   node's (up to sign) at every point by no more than :data:`ROUNDING_FACTOR` times the sum of
   the two bounds is replaced by that node.  Two different rational functions of ``sin``,
   ``cos`` and the inputs agree at random points with probability zero, so what is merged are
   identities (``R_ij`` and ``R_ji`` of a symmetric product, ``(x + a) - x`` and ``a``); the
   merged node differs from the one it replaces by rounding only.  The bound, not a number of
   digits, is what keeps a term with a tiny coefficient (a URDF angle of ``1.5707963`` leaves
   ``cos = 2.7e-8`` in a placement) from being taken for rounding: such a pair agrees to 10
   digits at some points and not at others.  Anything that depends on a branch, an absolute
   value, a square root or a comparison is left to pass 1: identities there can hold on the
   sampled points only (``sqrt(x^2)`` and ``x`` agree for ``x > 0``).

The rebuilt function is then checked against the original at fresh random points; if any
output differs by more than :data:`CHECK_TOLERANCE` (relative, norm-wise), the original is
returned unchanged with a warning.  Everything is deterministic (fixed seeds, IEEE arithmetic,
``math.sin``/``math.cos``), so the same function always gives the same rebuilt function.
"""

from __future__ import annotations

import math
import warnings

import casadi as ca
import numpy as np

#: Random points at which nodes are compared, and at which the result is checked.
SAMPLES, CHECKS = 4, 8
#: Two nodes are merged when they differ at every sample by at most this many times the sum
#: of their rounding-error bounds.
ROUNDING_FACTOR = 4.0
#: Largest norm-wise relative difference between the rebuilt and the original outputs.
CHECK_TOLERANCE = 1e-9

_U = 2.0 ** -53   # unit roundoff of double


class MergeRejectedWarning(RuntimeWarning):
    """A rebuilt function failed the check against the original, which is kept (the test suite
    turns this warning into an error)."""


def _sin(x):
    # libm, element by element: numpy's vectorised sin and cos may take a CPU-specific path
    return np.array([math.sin(e) for e in x])


def _cos(x):
    return np.array([math.cos(e) for e in x])


# Each analytic operation: its value at the samples and a first-order bound of its rounding
# error, from those of its operands ((value, error) pairs).
_EVAL = {
    ca.OP_ADD: lambda a, b: (a[0] + b[0], a[1] + b[1]),
    ca.OP_SUB: lambda a, b: (a[0] - b[0], a[1] + b[1]),
    ca.OP_MUL: lambda a, b: (a[0] * b[0], a[1] * abs(b[0]) + b[1] * abs(a[0]) + a[1] * b[1]),
    ca.OP_DIV: lambda a, b: (a[0] / b[0], (a[1] + abs(a[0] / b[0]) * b[1]) / abs(b[0])),
    ca.OP_NEG: lambda a: (-a[0], a[1]),
    ca.OP_SQ: lambda a: (a[0] * a[0], 2.0 * abs(a[0]) * a[1] + a[1] * a[1]),
    ca.OP_TWICE: lambda a: (2.0 * a[0], 2.0 * a[1]),
    ca.OP_SIN: lambda a: (_sin(a[0]), a[1] + _U),
    ca.OP_COS: lambda a: (_cos(a[0]), a[1] + _U),
}
_ANALYTIC = set(_EVAL)
_COMMUTATIVE = {ca.OP_ADD, ca.OP_MUL}


def sx_function(name, inputs, outputs, names_in, names_out, merge=True):
    """An SX function with dense outputs, CasADi's CSE and (``merge``) :func:`merge_equivalent`."""
    f = ca.Function(name, list(inputs), [ca.densify(e) for e in outputs], list(names_in),
                    list(names_out), {"cse": True})
    return merge_equivalent(f) if merge else f


def merge_equivalent(f):
    """``f`` with the nodes that compute the same function merged (module docstring).

    Parameters
    ----------
    f : casadi.Function
        An SX function.

    Returns
    -------
    casadi.Function
        The rebuilt function (same name, inputs and outputs), or ``f`` itself when it has
        instructions the passes do not handle or the rebuilt function fails the check.
    """
    rng = np.random.default_rng(20120101)
    samples = _random_inputs(f, SAMPLES, rng)
    try:
        g = _Rebuild(f, samples).function()
    except _Unsupported:
        return f
    worst = _worst_difference(f, g, _random_inputs(f, CHECKS, rng))
    if not worst <= CHECK_TOLERANCE:
        warnings.warn(f"{f.name()}: merged nodes changed an output by {worst:.1e} (relative); "
                      "the function is kept unmerged", MergeRejectedWarning, stacklevel=2)
        return f
    return g


def _random_inputs(f, count, rng):
    """``count`` points per input nonzero: magnitudes in [0.3, 1.5], random signs."""
    out = []
    for i in range(f.n_in()):
        shape = (f.sparsity_in(i).nnz(), count)
        out.append(rng.uniform(0.3, 1.5, shape) * rng.choice([-1.0, 1.0], shape))
    return out


def _worst_difference(f, g, points):
    worst = 0.0
    for j in range(points[0].shape[1] if points else 0):
        args = [p[:, j] for p in points]
        for a, b in zip(f.call(args), g.call(args)):
            a, b = np.asarray(a).ravel(), np.asarray(b).ravel()
            scale = max(np.linalg.norm(a), np.finfo(float).tiny)
            worst = max(worst, np.linalg.norm(b - a) / scale)
    return worst


class _Unsupported(Exception):
    """An instruction the rebuild does not handle (a call node, for instance)."""


class _Sampled:
    """A signed value of the rebuilt graph and, for the analytic fragment, its values at the
    samples and a bound of their rounding errors."""

    __slots__ = ("value", "at", "error")

    def __init__(self, value, at=None, error=None):
        self.value, self.at, self.error = value, at, error

    @property
    def analytic(self):
        return self.at is not None


class _Rebuild:
    """One walk over ``f``'s instructions: value numbering, then the equivalence classes."""

    def __init__(self, f, samples):
        self.f, self.samples = f, samples
        self.nodes = []          # value number -> SX node
        self.exact = {}          # (op, operands) -> value number
        self.classes = {}        # coarse key -> [(_Sampled, sign of its key)]
        self.negated = {}        # value number -> value number of its negation

    def function(self):
        f = self.f
        inputs = f.sx_in()
        outputs = [[ca.SX(0)] * f.sparsity_out(i).nnz() for i in range(f.n_out())]
        work = {}                # work slot -> _Sampled
        for k in range(f.n_instructions()):
            op, ins, outs = f.instruction_id(k), f.instruction_input(k), f.instruction_output(k)
            if op == ca.OP_OUTPUT:
                outputs[outs[0]][outs[1]] = self._node(work[ins[0]].value)
            elif op == ca.OP_INPUT:
                value = (self._number(("in",) + tuple(ins), lambda: inputs[ins[0]].nz[ins[1]]), False)
                at = self.samples[ins[0]][ins[1]]
                work[outs[0]] = self._classify(_Sampled(value, at, np.zeros_like(at)), leaf=True)
            elif op == ca.OP_CONST:
                c = f.instruction_constant(k)
                at = np.full(self.samples[0].shape[1], c)
                work[outs[0]] = self._classify(_Sampled(self._constant(c), at, np.zeros_like(at)),
                                               leaf=True)
            elif len(outs) != 1 or len(ins) not in (1, 2):
                raise _Unsupported(op)
            else:
                args = [work[i] for i in ins]
                node = _Sampled(self._apply(op, [a.value for a in args]))
                if op in _ANALYTIC and all(a.analytic for a in args):
                    with np.errstate(all="ignore"):
                        node.at, error = _EVAL[op](*[(a.at, a.error) for a in args])
                    node.error = error + _U * np.abs(node.at)
                work[outs[0]] = self._classify(node, leaf=False)
        sx_out = [ca.SX(f.sparsity_out(i), ca.vertcat(*o)) if o else ca.SX(f.sparsity_out(i))
                  for i, o in enumerate(outputs)]
        return ca.Function(f.name(), inputs, sx_out, f.name_in(), f.name_out(), {"cse": True})

    # -- pass 1: exact value numbering ---------------------------------------------------------
    def _number(self, key, make):
        if key not in self.exact:
            self.exact[key] = len(self.nodes)
            self.nodes.append(make())
        return self.exact[key]

    def _node(self, value):
        """The SX node of a signed value (a negation node when the sign is set)."""
        n, negative = value
        return self.nodes[self._negation(n) if negative else n]

    def _negation(self, n):
        if n not in self.negated:
            self.negated[n] = self._number((ca.OP_NEG, n), lambda: -self.nodes[n])
        return self.negated[n]

    def _constant(self, c):
        magnitude = abs(c)
        n = self._number(("const", magnitude), lambda: ca.SX(magnitude))
        return (n, math.copysign(1.0, c) < 0)

    def _binary(self, op, a, b):
        if op in _COMMUTATIVE and b < a:
            a, b = b, a
        return self._number((op, a, b), lambda: ca.SX.binary(op, self.nodes[a], self.nodes[b]))

    def _apply(self, op, args):
        """The signed value of ``op(args)``, negations moved out where that is exact."""
        if op == ca.OP_NEG:
            return (args[0][0], not args[0][1])
        if op in (ca.OP_ADD, ca.OP_SUB):
            (a, sa), (b, sb) = args
            if op == ca.OP_SUB:
                sb = not sb
            if sa == sb:                                  # a + b or -(a + b)
                return (self._binary(ca.OP_ADD, a, b), sa)
            minuend, subtrahend = (a, b) if not sa else (b, a)
            if (ca.OP_SUB, subtrahend, minuend) in self.exact and \
                    (ca.OP_SUB, minuend, subtrahend) not in self.exact:
                return (self.exact[(ca.OP_SUB, subtrahend, minuend)], True)
            return (self._binary(ca.OP_SUB, minuend, subtrahend), False)
        if op in (ca.OP_MUL, ca.OP_DIV):
            (a, sa), (b, sb) = args
            return (self._binary(op, a, b), sa != sb)
        if op in (ca.OP_SQ, ca.OP_TWICE):
            a, sa = args[0]
            n = self._number((op, a), lambda: ca.SX.unary(op, self.nodes[a]))
            return (n, sa and op == ca.OP_TWICE)
        # any other operation: on the operands as signed values, materialised
        ns = [self._negation(n) if negative else n for n, negative in args]
        if len(ns) == 1:
            return (self._number((op, ns[0]), lambda: ca.SX.unary(op, self.nodes[ns[0]])), False)
        return (self._number((op, ns[0], ns[1]),
                             lambda: ca.SX.binary(op, self.nodes[ns[0]], self.nodes[ns[1]])), False)

    # -- pass 2: equivalence by evaluation -----------------------------------------------------
    def _classify(self, node, leaf):
        """Put ``node`` in its equivalence class, or replace it by the class's first member:
        values that differ at every sample by no more than their rounding errors allow."""
        if not node.analytic or not np.all(np.isfinite(node.at) & np.isfinite(node.error)):
            return node
        if not leaf and not np.any(node.at) and not np.any(node.error):
            node.value = self._constant(0.0)              # exactly zero: an exact cancellation
            return node
        sign = node.at[np.argmax(np.abs(node.at))] < 0
        at = -node.at if sign else node.at
        key = tuple(float(f"{x:.5e}") for x in at)        # coarse: candidates only
        members = self.classes.setdefault(key, [])
        for member, member_sign in members:
            other = -member.at if member_sign else member.at
            if np.all(np.abs(at - other) <= ROUNDING_FACTOR * (node.error + member.error)):
                if not leaf:
                    n, negative = member.value
                    node.value = (n, negative != (sign != member_sign))
                return node
        members.append((node, sign))
        return node
