"""``sin`` and ``cos`` as SX arithmetic, for the forward dynamics of the simulated plant.

Each libm ``sin``/``cos`` in the generated C is a call (about 8 ns for a ``sincos`` here) that
clobbers every vector register; ``fd`` has 11 of them, four ``fd`` per RK4 step.  Here they
become arithmetic: ``x = n pi/2 + r`` (``n = floor(2x/pi + 1/2)``, ``r`` by a two-term
Cody-Waite reduction, ``n pi/2``'s first 33 bits exact for ``|n| < 2^20``), fdlibm's minimax
kernels on ``[-pi/4, pi/4]`` (``k_sin.c``, ``k_cos.c``, without their compensation terms) and
the quadrant by arithmetic on ``n mod 4``: about 50 operations for both values of one angle,
and CasADi's evaluation of the SX function and the generated C compute exactly the same thing.
Within 2 ulp of libm's ``sin`` and ``cos`` on the joint range (absolute error below 2e-16 for
``|x| < 1e5``; NaN and infinities give NaN).  Measured with the bench's clang build
(jemrms_sfa): ``fd`` 469 -> 444 ns, ``plant_rk4`` 1,900 -> 1,770 ns, for 3,742 -> 4,342
operations.  The control laws keep libm's: their derivatives (``jtimes``) would differentiate
the polynomials, and applied after differentiation their code grows and the closed loop, which
streams the law's code from L2, gains nothing.
"""

from __future__ import annotations

import casadi as ca

_TWO_OVER_PI = 0.63661977236758134308
_PIO2_1 = 1.57079632673412561417e+00   # first 33 bits of pi/2: n * _PIO2_1 is exact for |n| < 2^20
_PIO2_1T = 6.07710050650619224932e-11  # pi/2 - _PIO2_1
_S = (-1.66666666666666324348e-01, 8.33333333332248946124e-03, -1.98412698298579493134e-04,
      2.75573137070700676789e-06, -2.50507602534068634195e-08, 1.58969099521155010221e-10)
_C = (4.16666666666666019037e-02, -1.38888888888741095749e-03, 2.48015872894767294178e-05,
      -2.75573143513906633035e-07, 2.08757232129817482790e-09, -1.13596475577881948265e-11)


def _horner(z, coeffs):
    acc = ca.SX(coeffs[-1])
    for c in reversed(coeffs[:-1]):
        acc = c + z * acc
    return acc


def sincos(x):
    """``(sin x, cos x)`` of an SX scalar, as arithmetic (see the module)."""
    n = ca.floor(x * _TWO_OVER_PI + 0.5)
    r = (x - n * _PIO2_1) - n * _PIO2_1T
    z = r * r
    s = r + (r * z) * _horner(z, _S)
    c = (1 - 0.5 * z) + (z * z) * _horner(z, _C)
    q = n - 4 * ca.floor(n * 0.25)       # n mod 4, in {0, 1, 2, 3}
    odd = q - 2 * ca.floor(q * 0.5)      # n mod 2
    sign = 1 - (q - odd)                 # +1 for n mod 4 in {0, 1}, -1 for {2, 3}
    a, b = (1 - odd) * sign, odd * sign  # sin x = a s + b c, cos x = a c - b s
    return a * s + b * c, a * c - b * s


def with_arithmetic_trig(f):
    """The SX function ``f`` with every ``sin`` and ``cos`` replaced by :func:`sincos` (one
    expansion per distinct argument), rebuilt from its instruction list."""
    ins = f.sx_in()
    out_nz = [[ca.SX(0)] * f.nnz_out(i) for i in range(f.n_out())]
    work, pairs = {}, {}
    for k in range(f.n_instructions()):
        op, i, o = f.instruction_id(k), f.instruction_input(k), f.instruction_output(k)
        if op == ca.OP_INPUT:
            work[o[0]] = ins[i[0]].nz[i[1]]
        elif op == ca.OP_OUTPUT:
            out_nz[o[0]][o[1]] = work[i[0]]
        elif op == ca.OP_CONST:
            work[o[0]] = ca.SX(f.instruction_constant(k))
        elif op in (ca.OP_SIN, ca.OP_COS):
            x = work[i[0]]
            key = x.element_hash()  # the node's identity: one expansion per argument
            if key not in pairs:
                pairs[key] = sincos(x)
            work[o[0]] = pairs[key][0 if op == ca.OP_SIN else 1]
        elif len(i) == 1:
            work[o[0]] = ca.SX.unary(op, work[i[0]])
        else:
            work[o[0]] = ca.SX.binary(op, work[i[0]], work[i[1]])
    outs = []
    for j in range(f.n_out()):
        out = ca.SX(f.sparsity_out(j))
        for n, value in enumerate(out_nz[j]):
            out.nz[n] = value
        outs.append(out)
    return ca.Function(f.name(), ins, outs, f.name_in(), f.name_out(), {"cse": True})
