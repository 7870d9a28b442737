"""Poles of a frozen closed loop, labelled by the coordinates they live in (base, tip, self)."""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

#: Eigenvalues closer than this (times the 2-norm of the balanced A) to the imaginary axis are
#: "marginal", not unstable: at rest the self-motion of the redundancy is a double zero eigenvalue,
#: which rounding splits into +-sqrt(eps ||A||)-sized reals (about 1e-8 to 1e-5 on the shipped
#: models, against a tolerance of 3e-5 to 5e-4).
MARGINAL_REL = 1e-6
GROUPS = ("base", "tip", "self")

def modal_analysis(sys, coordinates, k, marginal_rel=MARGINAL_REL):
    """Poles of a linearisation, each labelled by the coordinates that take part in it.

    Participation factors (Perez-Arriaga, Verghese, Schweppe 1982): for a pole with right
    eigenvector ``phi`` and left eigenvector ``psi`` (``psi^H phi = 1``), the share of coordinate
    ``j`` is ``|psi_j^* phi_j|`` normalised over ``j``; insensitive to the units of the states.
    They are taken in the coordinates of :meth:`ClosedLoop.coordinates` and summed over the
    groups 'base' (flexible coordinates and rates), 'tip' (tip error and rate) and 'self'
    (self-motion). The base modes are the ``2 k`` poles with the largest base share.

    Returns
    -------
    dict
        ``poles`` (complex array), ``shares`` (poles x 3, in :data:`GROUPS` order), ``group``
        (label per pole), ``base`` (indices of the base poles), ``abscissa``, ``marginal_tol``,
        ``base_poles`` (list of dicts with ``re``, ``im``, ``wn``, ``zeta``, ``share``, one per
        conjugate pair), ``base_zeta_min``.
    """
    A = sys.A
    T, groups = coordinates
    w, vl, vr = sla.eig(A, left=True, right=True)
    phi = T @ vr
    psi = np.linalg.solve(T.T, vl)  # left eigenvectors in xi: psi_xi^H = psi^H T^-1
    scale = np.sum(psi.conj() * phi, axis=0)
    scale[np.abs(scale) < 1e-300] = 1e-300
    part = np.abs(psi.conj() * phi / scale)
    total = part.sum(axis=0)
    total[total == 0] = 1.0
    shares = np.stack([part[groups[g]].sum(axis=0) / total if groups[g] else np.zeros(len(w))
                       for g in GROUPS], axis=1)
    label = [GROUPS[int(np.argmax(s))] for s in shares]
    order = np.argsort(-shares[:, 0], kind="stable")
    base = _pick_pairs(w, order, 2 * k)
    tol = marginal_tolerance(A, marginal_rel)
    base_poles = []
    for i in base:
        if w[i].imag < -1e-12 * max(1.0, abs(w[i])):
            continue  # one entry per conjugate pair
        wn = abs(w[i])
        base_poles.append({"re": float(w[i].real), "im": float(abs(w[i].imag)), "wn": float(wn),
                           "zeta": float(-w[i].real / wn) if wn > 0 else 1.0,
                           "share": float(shares[i, 0])})
    base_poles.sort(key=lambda p: p["wn"])
    return {"poles": w, "shares": shares, "group": label, "base": base, "abscissa": float(w.real.max()),
            "marginal_tol": float(tol), "base_poles": base_poles,
            "base_zeta_min": min((p["zeta"] for p in base_poles), default=float("nan"))}


def marginal_tolerance(A, rel=MARGINAL_REL):
    """Real parts below this count as zero: ``rel`` times the 2-norm of the balanced ``A``."""
    balanced = sla.matrix_balance(np.asarray(A, float), permute=False)[0]
    return float(rel * np.linalg.norm(balanced, 2))


def _pick_pairs(w, order, count):
    """The first ``count`` poles in ``order``, keeping conjugate pairs together."""
    chosen = []
    for i in order:
        if len(chosen) >= count or i in chosen:
            continue
        chosen.append(int(i))
        if abs(w[i].imag) > 1e-12 * max(1.0, abs(w[i])):
            j = int(np.argmin(np.abs(w - np.conj(w[i])) + (np.arange(len(w)) == i) * 1e300))
            if j not in chosen:
                chosen.append(j)
    return chosen[:count] if len(chosen) > count else chosen
