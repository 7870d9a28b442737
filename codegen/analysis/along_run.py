"""Linearised stability analysis of the closed loop along a scenario's trajectory (issue 6).

The closed loop of a mode is the plant of eq. 1 (the generated forward dynamics ``fd``: ABA with
the base springs and dampers and ``D_m``) driven by that mode's control law
(``codegen/derive/control.py``). With the state ``x = [q_all; v_all]``:

    xdot = [v; fd(q, v, tau(q, v, ref + S u, mom_hold, gains, vdot_b)) + M(q)^-1 [w; 0]]

inputs
    ``u`` (m): the tip acceleration command, added to the reference acceleration ``Vdot_d`` of
    the task rows (world-frame components, named ``vdot_d_<row>``);
    ``w`` (k): a base force disturbance, a generalised force on the flexible coordinates added in
    the plant only (the controller does not see it), named ``f_<flexible joint>``;
outputs
    the base deflection ``q_b - q_rest`` (``defl_<flexible joint>``) and the tip error of the task
    rows, ``[p_d - p; vee(skew(R_d R^T))]`` in the world frame (``e_<row>``).

:class:`ClosedLoop` builds these from the symbolic functions (CasADi SX) and returns exact
Jacobians (CasADi's algorithmic differentiation; no finite differences) as
``control.StateSpace`` objects with named states, inputs and outputs. The reference
``(p_d, R_d, V_d, Vdot_d)`` and the held momentum are frozen at their values at the operating
point. ``base_acceleration = model`` (the default of the shipped models) makes ``tau`` a function
of the state only; with ``delayed`` the law reads the plant's base acceleration of the previous
step, which is linearised here as the current one (the algebraic loop is solved exactly).

:func:`analyze` freezes the linearisation at points along a logged run and writes
``out/analysis/<model>/<scenario>.json`` and figures; :func:`write_index` writes
``out/analysis/analysis.html``; :func:`add_parser` adds the ``analyze`` subcommand. What this
proves and does not prove is in ``docs/analysis.md``.
"""

from __future__ import annotations

import dataclasses
import html
import json
import math
import time
from pathlib import Path

import casadi as ca
import control
import numpy as np
import scipy.linalg as sla

from . import lmi
from ..contract import MODES, REF_SIZE, gain_slices, input_layout
from ..derive.control import derive_control
from ..paths import OUT_DIR

#: Default number of points frozen along a run (more are added near the switchings and |det A|'s
#: minimum).
DEFAULT_POINTS = 120
#: A base mode is "poorly damped" below this damping ratio.
DEFAULT_ZETA_MIN = 0.01
#: Eigenvalues closer than this (times the 2-norm of the balanced A) to the imaginary axis are
#: "marginal", not unstable: at rest the self-motion of the redundancy is a double zero eigenvalue,
#: which rounding splits into +-sqrt(eps ||A||)-sized reals (about 1e-8 to 1e-5 on the shipped
#: models, against a tolerance of 3e-5 to 5e-4).
MARGINAL_REL = 1e-6
GROUPS = ("base", "tip", "self")
_MODE_INDEX = {name: i for i, name in enumerate(MODES)}


def _vee_skew(R):
    return 0.5 * ca.vertcat(R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1])


class ClosedLoop:
    """The closed loop of a model in each control mode, ready to linearise.

    Parameters
    ----------
    model : RobotModel
    pin_functions : dict, optional
        The bridge's functions (:func:`codegen.derive.bridge.pinocchio_functions`); run when omitted.
    """

    def __init__(self, model, pin_functions=None):
        from ..derive.bridge import pinocchio_functions
        from ..derive.symbolic import derive

        self.model = model
        pf = pin_functions if pin_functions is not None else pinocchio_functions(model)
        self.terms = derive(model, pf)
        self.laws = derive_control(model, pf)
        k, n, m, nv = model.k, model.n, model.m, model.nv
        self.k, self.n, self.m, self.nv = k, n, m, nv
        sizes = dict(input_layout(model))
        self.k_mom = sizes["mom_hold"]
        q, v = ca.SX.sym("q_all", nv), ca.SX.sym("v_all", nv)
        ref, mom = ca.SX.sym("ref", REF_SIZE), ca.SX.sym("mom_hold", self.k_mom)
        gains, z = ca.SX.sym("gains", sizes["gains"]), ca.SX.sym("vdot_b_meas", k)
        u, w, tau = ca.SX.sym("u", m), ca.SX.sym("w", k), ca.SX.sym("tau", n)
        x = ca.vertcat(q, v)
        # the tip acceleration command: an additive term on Vdot_d of the task rows
        S = np.zeros((REF_SIZE, m))
        for i, row in enumerate(model.task_rows):
            S[18 + row, i] = 1.0
        ref_u = ref + ca.mtimes(S, u)
        self._law = {}
        for mode in MODES:
            outs = self.laws[f"ctrl_{mode}"](q, v, ref_u, mom, gains, z)
            tau_law, vdot_b, detA, momentum = outs[0], outs[2], outs[3], outs[4]
            self._law[mode] = ca.Function(
                f"{model.name}_lin_{mode}", [q, v, ref, mom, gains, z, u],
                [tau_law, ca.jacobian(tau_law, x), ca.jacobian(tau_law, z), ca.jacobian(tau_law, u),
                 detA, vdot_b, momentum],
                ["q_all", "v_all", "ref", "mom_hold", "gains", "vdot_b_meas", "u"],
                ["tau", "tau_x", "tau_z", "tau_u", "detA", "vdot_b", "momentum"])
        # the plant: fd, plus the base force disturbance through ABA (linear in the force)
        aba = pf["aba"]
        force = ca.vertcat(w, ca.SX.zeros(n))
        vdot = self.terms["fd"](q, v, tau) + aba(q, v, force) - aba(q, v, ca.SX.zeros(nv))
        self._plant = ca.Function(
            f"{model.name}_lin_plant", [q, v, tau, w],
            [vdot, ca.jacobian(vdot, x), ca.jacobian(vdot, tau), ca.jacobian(vdot, w)],
            ["q_all", "v_all", "tau", "w"], ["vdot", "vdot_x", "vdot_tau", "vdot_w"])
        # outputs: base deflection (linear) and the tip error of the task rows (world frame)
        p, R = self.terms["tip"](q)
        R_d = ca.reshape(ref[3:12], 3, 3)
        error = ca.vertcat(ref[0:3] - p, _vee_skew(ca.mtimes(R_d, R.T)))[list(model.task_rows)]
        self._error = ca.Function(f"{model.name}_lin_error", [q, ref], [error, ca.jacobian(error, q)])
        self.state_names = ([f"q_{j}" for j in model.flexible_joints + model.actuated_joints]
                            + [f"v_{j}" for j in model.flexible_joints + model.actuated_joints])
        self.input_names = [f"vdot_d_{c}" for c in model.task] + [f"f_{j}" for j in model.flexible_joints]
        self.output_names = [f"defl_{j}" for j in model.flexible_joints] + [f"e_{c}" for c in model.task]

    # -- numeric evaluation -------------------------------------------------------------------
    def law(self, mode, q, v, ref, mom_hold, gains, vdot_b_meas=None):
        """The law's ``tau``, ``detA``, ``vdot_b``, ``momentum`` at a state (numeric)."""
        z = np.zeros(self.k) if vdot_b_meas is None else vdot_b_meas
        out = self._law[mode](q, v, ref, mom_hold, gains, z, np.zeros(self.m))
        return {"tau": np.array(out[0]).ravel(), "detA": float(out[4]),
                "vdot_b": np.array(out[5]).ravel(), "momentum": np.array(out[6]).ravel()}

    def xdot(self, mode, q, v, ref, mom_hold, gains, u=None, w=None, vdot_b_meas=None):
        """The nonlinear closed loop's ``[v; vdot]`` (numeric)."""
        u = np.zeros(self.m) if u is None else np.asarray(u, float)
        w = np.zeros(self.k) if w is None else np.asarray(w, float)
        z = np.zeros(self.k) if vdot_b_meas is None else vdot_b_meas
        tau = np.array(self._law[mode](q, v, ref, mom_hold, gains, z, u)[0]).ravel()
        vdot = np.array(self._plant(q, v, tau, w)[0]).ravel()
        return np.concatenate([v, vdot])

    def linearize(self, mode, q, v, ref, mom_hold, gains, vdot_b_meas=None, clamp=False, details=False):
        """The exact linearisation of the closed loop of ``mode`` at an operating point.

        Parameters
        ----------
        mode : str
            'vs', 'vs_off' or 'mc'.
        q, v : array (nv,)
            The operating state.
        ref : array (24,)
            The reference, frozen (``p_d``, ``R_d`` column-major, ``V_d``, ``Vdot_d``).
        mom_hold : array (k_mom,)
            The held momentum (read by 'mc' only), frozen.
        gains : array
            ``K_p`` (6), ``K_d`` (6), ``K_vs`` (k), ``K_mc`` (k_mom).
        vdot_b_meas : array (k,), optional
            The measured base acceleration at the point (``base_acceleration = delayed`` only).
        clamp : bool
            Apply the runtime's torque saturation: a clamped torque does not respond to the state.
        details : bool
            Also return a dict with ``tau``, ``saturated``, ``detA``, ``xdot`` (the drift of the
            frozen point, ignored by the linear model), ``vdot_b``, ``momentum`` and the coordinate
            map used by :func:`modal_analysis`.

        Returns
        -------
        control.StateSpace
            States ``q_<joint>``, ``v_<joint>``; inputs ``vdot_d_<row>``, ``f_<flexible joint>``;
            outputs ``defl_<flexible joint>``, ``e_<row>``; ``D = 0``.
        """
        k, m, nv = self.k, self.m, self.nv
        q, v = np.asarray(q, float), np.asarray(v, float)
        z0 = np.zeros(k) if vdot_b_meas is None else np.asarray(vdot_b_meas, float)
        out = self._law[mode](q, v, ref, mom_hold, gains, z0, np.zeros(m))
        tau, T_x, T_z, T_u = (np.array(o) for o in out[:4])
        tau = tau.ravel()
        limit = self.model.torque_limit
        saturated = np.abs(tau) > limit
        tau_applied = np.clip(tau, -limit, limit) if clamp else tau
        active = np.diag((~saturated).astype(float)) if clamp else np.eye(self.n)
        vdot, F_x, F_tau, F_w = (np.array(o) for o in self._plant(q, v, tau_applied, np.zeros(k)))
        FS = F_tau @ active
        G_x, G_z, G_u, G_w = F_x + FS @ T_x, FS @ T_z, FS @ T_u, F_w
        if self.model.control.base_acceleration == "delayed":
            # vdot_b_meas is the plant's base acceleration: solve the algebraic loop
            K = np.linalg.inv(np.eye(k) - G_z[:k])
            G_x, G_u, G_w = (G + G_z @ K @ G[:k] for G in (G_x, G_u, G_w))
        A = np.block([[np.zeros((nv, nv)), np.eye(nv)], [G_x]])
        B = np.block([[np.zeros((nv, m + k))], [G_u, G_w]])
        e, E_q = (np.array(o) for o in self._error(q, ref))
        C = np.zeros((k + m, 2 * nv))
        C[:k, :k] = np.eye(k)
        C[k:, :nv] = E_q
        sys = control.ss(A, B, C, np.zeros((k + m, m + k)), states=self.state_names,
                         inputs=self.input_names, outputs=self.output_names,
                         name=f"{self.model.name}_{mode}")
        if not details:
            return sys
        info = {"tau": tau, "saturated": saturated, "detA": float(out[4]),
                "vdot_b": np.array(out[5]).ravel(), "momentum": np.array(out[6]).ravel(),
                "xdot": np.concatenate([v, np.array(vdot).ravel()]), "tip_error": e.ravel(),
                "coordinates": self.coordinates(E_q)}
        return sys, info

    def coordinates(self, E_q):
        """The map ``xi = T x`` to base, tip-error and self-motion coordinates.

        ``T = blockdiag(T_q, T_q)`` with ``T_q = [E_b; dE/dq; N^T]``: the flexible coordinates,
        the tip error's Jacobian (task rows) and an orthonormal basis of what both leave free
        (the self-motion of the redundancy, ``n - m`` directions). Returns ``(T, groups)``,
        ``groups`` mapping 'base', 'tip', 'self' to indices of ``xi``.
        """
        k, m, nv = self.k, self.m, self.nv
        E_b = np.eye(k, nv)
        top = np.vstack([E_b, E_q])
        N = sla.null_space(top)
        T_q = np.vstack([top, N.T]) if N.size else top
        if T_q.shape[0] != nv:  # the task Jacobian lost rank: no meaningful split
            T_q = np.eye(nv)
        T = sla.block_diag(T_q, T_q)
        r = nv - k - m
        idx = {"base": list(range(k)) + list(range(nv, nv + k)),
               "tip": list(range(k, k + m)) + list(range(nv + k, nv + k + m)),
               "self": list(range(k + m, k + m + r)) + list(range(nv + k + m, nv + k + m + r))}
        return T, idx


# -- modal analysis ------------------------------------------------------------------------------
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


# -- operating points from a logged run ----------------------------------------------------------
@dataclasses.dataclass
class OperatingPoint:
    """One row of a logged run, with the frozen reference and held momentum."""

    row: int
    t: float
    mode: str
    q: np.ndarray
    v: np.ndarray
    ref: np.ndarray
    mom_hold: np.ndarray
    vdot_b: np.ndarray
    detA: float
    status: int


def _quintic(t0, T, s0=0.0, v0=0.0, a0=0.0):
    from ..reference.loop import Quintic

    return Quintic(t0, T, s0, v0, a0)


def references(scenario, run, tip_rotation):
    """The full 24-vector reference of every row of a run, rebuilt as the runtime builds it.

    The time law is the nominal quintic; inside a re-parameterised MC the path parameter is the
    logged ``s`` with ``sdot = sddot = 0``; after an exit with ``replan`` the time law is the new
    quintic from the exit (``runtime_c/ctl.c``). ``p_d`` is taken from the log (``tip_ref_*``);
    ``R_d`` is the initial tip rotation.

    Returns
    -------
    tuple
        ``refs`` (rows x 24) and the largest difference between the rebuilt ``p_d`` and the
        logged one (a consistency check of the rebuild).
    """
    p, model = scenario.params, scenario.model
    L, d = model.path_length, model.path_direction
    t, s_log, modes = run.t, run["s"], run["mode"].astype(int)
    p_log = run.stack("tip_ref")
    law = _quintic(0.0, p["duration"])
    p0 = p_log[0] - s_log[0] * L * d
    refs = np.zeros((len(t), REF_SIZE))
    mismatch = 0.0
    for i in range(len(t)):
        if modes[i] == _MODE_INDEX["mc"] and p["reparameterize"]:
            s, sd, sdd = s_log[i], 0.0, 0.0
        else:
            s, sd, sdd = law(t[i])
        mismatch = max(mismatch, float(np.abs(p0 + s * L * d - p_log[i]).max()))
        refs[i] = np.concatenate([p_log[i], tip_rotation.ravel(order="F"), sd * L * d, np.zeros(3),
                                  sdd * L * d, np.zeros(3)])
        exiting = modes[i] != 0 and i + 1 < len(t) and modes[i + 1] == 0
        if exiting and p["replan"]:
            if p["reparameterize"]:
                s_now, sd_now, sdd_now = s_log[i], (s_log[i] - s_log[i - 1]) / p["dt"], 0.0
            else:
                s_now, sd_now, sdd_now = law(t[i])
            remaining = max(p["duration"] - t[i], (1.0 - s_now) * p["duration"])
            if remaining > 0.0 and s_now < 1.0:
                law = _quintic(t[i], remaining, s_now, sd_now, sdd_now)
    return refs, mismatch


def held_momentum(run):
    """Per row, the momentum the MC law holds: inside MC the value sampled at the entry step
    (the row before the first MC row); elsewhere the current momentum (MC as if entered there)."""
    mom = run.stack("momentum")
    modes = run["mode"].astype(int)
    held = mom.copy()
    current = None
    for i in range(len(modes)):
        if modes[i] == _MODE_INDEX["mc"]:
            if current is None:
                current = mom[max(i - 1, 0)]
            held[i] = current
        else:
            current = None
    return held


def switching_rows(run):
    """Rows where the logged mode changes: ``(row, from_mode, to_mode)``, ``row`` the first row
    of the new mode (the supervisor decided at ``row - 1``)."""
    modes = run["mode"].astype(int)
    rows = np.flatnonzero(np.diff(modes)) + 1
    return [(int(r), MODES[int(modes[r - 1])], MODES[int(modes[r])]) for r in rows]


def first_exit_row(run):
    """The first row in VS after a stretch inside the neighbourhood (from there on the runtime
    applies the ``after_exit`` self-motion damping), or ``None``."""
    for row, _, to_mode in switching_rows(run):
        if to_mode == "vs":
            return row
    return None


def valid_rows(run):
    """Rows with the law's own outputs (status below the runtime's error codes) up to the end of
    the log (the log stops at a breakdown); the last row of a breakdown is left out."""
    status = run["status"].astype(int)
    ok = status < 16
    last = len(status) - (1 if run.metrics.get("status") == "breakdown" else 0)
    ok[last:] = False
    return np.flatnonzero(ok)


def select_rows(run, points=DEFAULT_POINTS):
    """About ``points`` rows evenly spread over the valid part of a run, plus a denser set around
    every mode switch and around the minimum of ``|det A|``."""
    rows = valid_rows(run)
    if len(rows) == 0:
        return rows
    picked = set(rows[np.unique(np.linspace(0, len(rows) - 1, points).round().astype(int))].tolist())
    t = run.t
    span = t[rows[-1]] - t[rows[0]]
    centres = [r for r, _, _ in switching_rows(run)] + [r - 1 for r, _, _ in switching_rows(run)]
    centres.append(int(rows[np.argmin(np.abs(run["detA"][rows]))]))
    valid = set(rows.tolist())
    for c in centres:
        near = rows[np.abs(t[rows] - t[c]) <= 0.03 * span]
        if len(near):
            picked.update(near[np.unique(np.linspace(0, len(near) - 1, 9).round().astype(int))].tolist())
        if c in valid:
            picked.add(int(c))
    return np.array(sorted(picked))


class _Points:
    """Operating points of a run, with the rebuilt references and held momenta of every row."""

    def __init__(self, scenario, run, tip_rotation):
        self.refs, self.mismatch = references(scenario, run, tip_rotation)
        self.held = held_momentum(run)
        self.run = run
        self.Q, self.V, self.vdb = run.stack("q"), run.stack("v"), run.stack("vdot_b")

    def __getitem__(self, r):
        run = self.run
        return OperatingPoint(row=int(r), t=float(run.t[r]), mode=MODES[int(run["mode"][r])],
                              q=self.Q[r], v=self.V[r], ref=self.refs[r], mom_hold=self.held[r],
                              vdot_b=self.vdb[r], detA=float(run["detA"][r]), status=int(run["status"][r]))


def operating_points(scenario, run, rows, tip_rotation):
    """:class:`OperatingPoint` objects for rows of a run, and the reference rebuild's error."""
    pts = _Points(scenario, run, tip_rotation)
    return [pts[r] for r in rows], pts.mismatch


# -- analysis along a run ------------------------------------------------------------------------
def _point_record(loop, op, gains, zeta_min):
    rec = {"t": op.t, "row": op.row, "mode": op.mode, "detA": op.detA,
           "beta": (1.0 / op.detA) if op.detA != 0 else None, "modes": {}}
    for mode in MODES:
        sys, info = loop.linearize(mode, op.q, op.v, op.ref, op.mom_hold, gains, op.vdot_b, details=True)
        modal = modal_analysis(sys, info["coordinates"], loop.k)
        w, tol = modal["poles"], modal["marginal_tol"]
        by_group = {g: max((float(w[i].real) for i in range(len(w)) if modal["group"][i] == g),
                           default=None) for g in GROUPS}
        base_abscissa = max(float(w[i].real) for i in modal["base"])
        rec["modes"][mode] = {
            "poles": [[float(z.real), float(z.imag)] for z in w],
            "group": modal["group"],
            "abscissa": modal["abscissa"],
            "abscissa_by_group": by_group,
            "marginal_tol": tol,
            "unstable": bool(modal["abscissa"] > tol),
            "base": modal["base_poles"],
            "base_abscissa": base_abscissa,
            "base_unstable": bool(base_abscissa > tol),
            "base_zeta_min": modal["base_zeta_min"],
            "poorly_damped": bool(modal["base_zeta_min"] < zeta_min),
            "saturated": bool(info["saturated"].any()),
            "tau": info["tau"].tolist(),
        }
        rec["modes"][mode]["_sys"] = sys
    return rec


def _self_motion_record(loop, op, gains, kl, row, exit_row):
    """The rightmost self-motion pole of the VS loop at a point, without the self-motion damping
    and with ``K_L = kl`` (``None`` when the scenario sets no ``kl``), whichever the run used."""
    k_l = gain_slices(loop.model)["kl"]
    rec = {"t": op.t, "after_exit": exit_row is not None and row >= exit_row}
    for key, value in (("without", 0.0), ("with", kl)):
        if value is None:
            rec[key] = None
            continue
        g = np.array(gains, float)
        g[k_l] = value
        sys, info = loop.linearize("vs", op.q, op.v, op.ref, op.mom_hold, g, op.vdot_b, details=True)
        modal = modal_analysis(sys, info["coordinates"], loop.k)
        w = modal["poles"]
        rec[key] = max((float(w[i].real) for i in range(len(w)) if modal["group"][i] == "self"), default=None)
    return rec


def _self_motion_summary(records, kl):
    """Largest rightmost self-motion pole of VS before and after the first exit, with and
    without the damping (the run's own setting aside)."""
    out = {"kl": kl}
    for phase, after in (("before_exit", False), ("after_exit", True)):
        recs = [r for r in records if r["after_exit"] == after]
        out[phase] = {}
        for key in ("without", "with"):
            vals = [(r[key], r["t"]) for r in recs if r[key] is not None]
            out[phase][key] = None if not vals else dict(zip(("value", "t"), max(vals)))
    return out


def _intervals(times, flags):
    """Maximal runs of consecutive flagged samples, as (first time, last time)."""
    out, start, prev = [], None, None
    for t, f in zip(times, flags):
        if f and start is None:
            start = t
        if not f and start is not None:
            out.append([start, prev])
            start = None
        prev = t
    if start is not None:
        out.append([start, prev])
    return out


def _summary(points, mode):
    """Per mode: where the frozen loop is unstable (any pole, and per group of poles), where the
    base is poorly damped, the least base damping and the largest real part."""
    times = [p["t"] for p in points]
    recs = [p["modes"][mode] for p in points]

    def first(flags):
        for p, f in zip(points, flags):
            if f:
                return {"t": p["t"], "detA": p["detA"]}
        return None

    def worst(values):
        vals = [-math.inf if v is None else v for v in values]
        i = int(np.argmax(vals))
        return {"value": None if vals[i] == -math.inf else vals[i], "t": times[i], "detA": points[i]["detA"]}

    unstable = {"any": [r["unstable"] for r in recs]}
    for g in GROUPS:
        unstable[g] = [r["abscissa_by_group"][g] is not None and r["abscissa_by_group"][g] > r["marginal_tol"]
                       for r in recs]
    zetas = np.array([r["base_zeta_min"] for r in recs], float)
    i_min = int(np.nanargmin(zetas)) if np.isfinite(zetas).any() else 0
    poor = [r["poorly_damped"] for r in recs]
    i_max = int(np.argmax([r["abscissa"] for r in recs]))
    by_group = {g: worst([r["abscissa_by_group"][g] for r in recs]) for g in GROUPS}
    return {
        "unstable": {g: {"first": first(f), "intervals": _intervals(times, f)} for g, f in unstable.items()},
        "poorly_damped": {"first": first(poor), "intervals": _intervals(times, poor)},
        "min_base_zeta": {"zeta": float(zetas[i_min]), "t": times[i_min], "detA": points[i_min]["detA"]},
        "max_abscissa": {"abscissa": recs[i_max]["abscissa"], "t": times[i_max], "detA": points[i_max]["detA"],
                         "group": max(GROUPS, key=lambda g: -math.inf if recs[i_max]["abscissa_by_group"][g] is None
                                      else recs[i_max]["abscissa_by_group"][g])},
        "max_abscissa_by_group": by_group,
        "saturated_points": int(sum(r["saturated"] for r in recs)),
    }


def _bode(sys, k, omega):
    """Frequency response from the base force disturbance to the base deflection."""
    sub = sys[[f for f in range(k)], [sys.ninputs - k + j for j in range(k)]]
    resp = control.frequency_response(sub, omega, squeeze=False)
    G = resp.complex  # outputs x inputs x omega
    diag = np.stack([G[i, i] for i in range(k)])
    sigma = np.array([np.linalg.svd(G[:, :, f], compute_uv=False)[0] for f in range(len(omega))])
    return {"omega": omega.tolist(),
            "magnitude": np.abs(diag).tolist(),
            "phase_deg": np.degrees(np.unwrap(np.angle(diag), axis=1)).tolist(),
            "sigma_max": sigma.tolist(),
            "peak": {"gain": float(sigma.max()), "omega": float(omega[int(np.argmax(sigma))])}}


def _bode_points(points, run, bode_times):
    """Indices into ``points`` for the frequency responses: requested times, or by default the
    start, the point before each switch and the minimum of |det A|."""
    times = np.array([p["t"] for p in points])
    if bode_times:
        wanted = list(bode_times)
    else:
        wanted = [times[0]] + [run.t[r - 1] for r, _, _ in switching_rows(run)]
        wanted.append(points[int(np.argmin([abs(p["detA"]) for p in points]))]["t"])
    out = []
    for t in wanted:
        i = int(np.argmin(np.abs(times - t)))
        if i not in out:
            out.append(i)
    return sorted(out)[:6]


def _switching_record(loop, before, after, gains, from_mode, to_mode, rates):
    """The LMI of the two modes at a switch: the mode left frozen at the last row it ran
    (``before``, where the supervisor decided), the mode entered at the first row it runs
    (``after``), each with its own reference and held momentum."""
    started = time.perf_counter()
    A, per_mode = {}, {}
    for mode, op in ((from_mode, before), (to_mode, after)):
        sys, info = loop.linearize(mode, op.q, op.v, op.ref, op.mom_hold, gains, op.vdot_b, details=True)
        modal = modal_analysis(sys, info["coordinates"], loop.k)
        w = modal["poles"]
        i = int(np.argmax(w.real))
        A[mode] = sys.A
        per_mode[mode] = {"abscissa": float(w[i].real), "rightmost_group": modal["group"][i],
                          "hurwitz": bool(w[i].real < -modal["marginal_tol"]), "marginal_tol": modal["marginal_tol"],
                          "base": modal["base_poles"]}
    As = [A[from_mode], A[to_mode]]
    hurwitz = all(r["hurwitz"] for r in per_mode.values())
    cert = lmi.common_lyapunov(As)
    if rates == "always" or (rates == "auto" and (hurwitz or As[0].shape[0] <= 12)):
        rate = lmi.common_decay_rate(As)
        rate["per_mode"] = [lmi.common_decay_rate([M])["alpha"] for M in As]
    else:
        rate = None
    if cert.feasible:
        dwell = {"tau_d": 0.0, "reason": "a common quadratic Lyapunov function exists"}
        verdict = "common quadratic Lyapunov function: stable under arbitrary switching (frozen pair)"
    elif not hurwitz:
        dwell = {"tau_d": None, "reason": "a mode is not asymptotically stable"}
        bad = [f"{m} (rightmost pole {r['abscissa']:.3g} 1/s, {r['rightmost_group']})"
               for m, r in per_mode.items() if not r["hurwitz"]]
        verdict = "no common function, no dwell time: not asymptotically stable: " + "; ".join(bad)
    else:
        dwell = lmi.dwell_time(As)
        verdict = f"no common function; dwell time >= {dwell['tau_d']:.3g} s guarantees stability (frozen pair)"
    return {"t": before.t, "row": after.row, "from": from_mode, "to": to_mode, "detA": before.detA,
            "per_mode": per_mode, "lmi": cert.to_dict(with_matrix=True), "common_decay_rate": rate,
            "dwell_time": dwell, "verdict": verdict, "seconds": time.perf_counter() - started}


def _jsonable(obj):
    if isinstance(obj, dict):
        return {k: _jsonable(v) for k, v in obj.items() if not k.startswith("_")}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _jsonable(obj.tolist())
    if isinstance(obj, (np.floating, float)):
        return float(obj) if math.isfinite(obj) else None
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, np.bool_):
        return bool(obj)
    return obj


_LOOPS = {}


def closed_loop(model):
    """A cached :class:`ClosedLoop` per model name."""
    if model.name not in _LOOPS:
        _LOOPS[model.name] = ClosedLoop(model)
    return _LOOPS[model.name]


def analyze(ref, out_dir=OUT_DIR, *, log_dir=None, points=DEFAULT_POINTS, bode_times=None,
            zeta_min=DEFAULT_ZETA_MIN, simulate=False, figures=True, rates="auto"):
    """Analyse scenario ``<model>/<name>`` along its logged run.

    Parameters
    ----------
    ref : str
        ``<model>/<name>``.
    out_dir : Path
        The output folder: results go to ``out_dir/analysis/<model>/<name>.json`` and figures
        next to it.
    log_dir : Path, optional
        Where the run's log is (``<model>/<name>.csv``); ``out_dir`` when omitted.
    points : int
        Points frozen evenly along the run (more are added near the switches and |det A|'s
        minimum).
    bode_times : sequence of float, optional
        Times of the frequency responses (default: the start, before each switch, |det A|'s
        minimum).
    zeta_min : float
        Damping ratio below which a base mode is reported as poorly damped.
    simulate : bool
        Run the scenario first (:func:`codegen.sim.simulate.run_scenario`, logs into ``log_dir``).
    figures : bool
        Draw the figures (PNG and SVG).
    rates : str
        At the switches, also bisect for the best common decay rate (:func:`lmi.common_decay_rate`,
        about ten SDPs per switch): 'auto' (when both modes are stable or the state is small),
        'always' or 'never'.

    Returns
    -------
    dict
        The JSON written (also ``json_file``).
    """
    from ..logs import load_run
    from ..scenario import load_scenario

    started = time.perf_counter()
    out_dir = Path(out_dir)
    log_dir = Path(log_dir) if log_dir is not None else out_dir
    scenario = load_scenario(ref)
    if simulate:
        from ..sim.simulate import run_scenario

        run_scenario(scenario.ref, out_dir=log_dir, progress=False)
    run = load_run(scenario.ref, log_dir)
    model = scenario.model
    loop = closed_loop(model)
    exit_row = first_exit_row(run)

    def gains(row):  # K_L as the runtime set it at that row
        return scenario.law_gains(exited=exit_row is not None and row >= exit_row)

    R0 = np.array(loop.terms["tip"](run.stack("q")[0])[1])
    pts = _Points(scenario, run, R0)
    rows = select_rows(run, points)
    recs = [_point_record(loop, pts[r], gains(r), zeta_min) for r in rows]
    kl = scenario.params["kl"] if scenario.params["kl"] > 0 else None
    self_motion = [_self_motion_record(loop, pts[r], gains(r), kl, r, exit_row) for r in rows]

    # frequency responses at chosen points, every mode
    bode = []
    for i in _bode_points(recs, run, bode_times):
        rec = recs[i]
        wn = [p["wn"] for m in MODES for p in rec["modes"][m]["base"] if p["wn"] > 0]
        lo, hi = (min(wn) / 30.0, max(wn) * 30.0) if wn else (1e-2, 1e3)
        omega = np.logspace(np.log10(lo), np.log10(hi), 300)
        bode.append({"t": rec["t"], "row": rec["row"], "active": rec["mode"], "detA": rec["detA"],
                     "modes": {m: dict(_bode(rec["modes"][m]["_sys"], model.k, omega),
                                       unstable=rec["modes"][m]["unstable"]) for m in MODES}})

    # the switching points: the two modes frozen where the supervisor switched
    switching = []
    valid = set(valid_rows(run).tolist())
    for row, from_mode, to_mode in switching_rows(run):
        if row - 1 not in valid or row not in valid:
            continue
        rec = _switching_record(loop, pts[row - 1], pts[row], gains(row), from_mode, to_mode, rates)
        rec["kind"] = "entry" if from_mode == "vs" else "exit"
        switching.append(rec)

    windows = [[float(a), float(b)] for a, b in run.windows()]
    result = {
        "ref": scenario.ref, "model": model.name, "scenario": scenario.name,
        "description": scenario.description,
        "run": {"status": run.metrics.get("status"), "reason": run.metrics.get("reason"),
                "final_time": run.metrics.get("final_time"), "t_in": run.metrics.get("t_in"),
                "t_out": run.metrics.get("t_out"), "neighbourhood": windows,
                "inside_mode": scenario.params["inside_mode"], "d_max": scenario.params["d_max"],
                "enter": scenario.params["enter"], "exit": scenario.params["exit"]},
        "linearisation": {
            "states": loop.state_names, "inputs": loop.input_names, "outputs": loop.output_names,
            "base_acceleration": model.control.base_acceleration,
            "frozen": "reference (p_d, R_d, V_d, Vdot_d) and held momentum at the operating point",
            "reference_rebuild_error": pts.mismatch,
            "marginal_rel": MARGINAL_REL, "zeta_min": zeta_min,
        },
        "summary": {m: _summary(recs, m) for m in MODES},
        "self_motion": {"summary": _self_motion_summary(self_motion, kl), "points": self_motion},
        "points": recs,
        "bode": bode,
        "switching": switching,
    }
    folder = out_dir / "analysis" / model.name
    folder.mkdir(parents=True, exist_ok=True)
    if figures:
        result["figures"] = {
            "poles": plot_pole_migration(result, folder / f"{scenario.name}_poles"),
            "damping": plot_damping(result, folder / f"{scenario.name}_damping"),
            "bode": plot_bode(result, folder / f"{scenario.name}_bode"),
            "self": plot_self_motion(result, folder / f"{scenario.name}_self"),
        }
        result["figures"] = {k: Path(v).relative_to(out_dir / "analysis").as_posix()
                             for k, v in result["figures"].items()}
    result["seconds"] = time.perf_counter() - started
    result = _jsonable(result)
    path = folder / f"{scenario.name}.json"
    path.write_text(json.dumps(result, separators=(",", ":")) + "\n")
    result["json_file"] = str(path)
    return result


# -- figures -------------------------------------------------------------------------------------
_MODE_STYLE = {"vs": {"color": "tab:blue"}, "vs_off": {"color": "tab:orange"}, "mc": {"color": "tab:green"}}
_GROUP_MARKER = {"base": "o", "tip": "^", "self": "s"}


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, stem):
    plt = _plt()
    stem = Path(stem)
    stem.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(stem.with_suffix(".png"), dpi=110)
    fig.savefig(stem.with_suffix(".svg"))
    plt.close(fig)
    return stem.with_suffix(".png")


def _shade_windows(ax, result):
    for a, b in result["run"]["neighbourhood"]:
        ax.axvspan(a, b, color="tab:red", alpha=0.12, lw=0)


def plot_pole_migration(result, stem):
    """Poles of every mode's frozen closed loop along the run, coloured by time (symlog axes)."""
    plt = _plt()
    points = result["points"]
    times = np.array([p["t"] for p in points])
    fig, axes = plt.subplots(1, 3, figsize=(15, 5.5), sharey=True)
    base_re = [abs(b["re"]) for p in points for m in MODES for b in p["modes"][m]["base"] if b["re"] != 0]
    linthresh = float(10.0 ** np.clip(np.floor(np.log10(np.median(base_re))), -3, 1)) if base_re else 1.0
    norm = plt.Normalize(times.min(), times.max() if times.max() > times.min() else times.min() + 1)
    scatter = None
    for ax, mode in zip(axes, MODES):
        for group, marker in _GROUP_MARKER.items():
            xs, ys, cs = [], [], []
            for p in points:
                rec = p["modes"][mode]
                for (re, im), g in zip(rec["poles"], rec["group"]):
                    if g == group:
                        xs.append(re)
                        ys.append(im)
                        cs.append(p["t"])
            if xs:
                scatter = ax.scatter(xs, ys, c=cs, cmap="viridis", norm=norm, marker=marker,
                                     s=14 if group == "base" else 7,
                                     alpha=0.8, linewidths=0, label=f"{group} modes")
        ax.axvline(0.0, color="k", lw=0.8)
        ax.set_xscale("symlog", linthresh=linthresh)
        ax.set_yscale("symlog", linthresh=1.0)
        ax.tick_params(axis="x", labelsize=7, labelrotation=45)
        ax.set_xlabel(f"Re (1/s), linear within +-{linthresh:g}")
        ax.set_title(f"{mode}" + (" (inside the neighbourhood)" if mode == result["run"]["inside_mode"] else ""))
        ax.grid(alpha=0.3)
        ax.legend(loc="lower left", fontsize=8)
    axes[0].set_ylabel("Im (rad/s)")
    if scatter is not None:
        fig.colorbar(scatter, ax=axes, label="t (s)", shrink=0.9)
    fig.suptitle(f"{result['ref']}: poles of the frozen closed loop along the run "
                 "(marker: base / tip / self-motion participation)")
    return _save(fig, stem)


def plot_damping(result, stem):
    """Base-mode damping ratio, spectral abscissa and |det A| against time, neighbourhood shaded."""
    plt = _plt()
    points = result["points"]
    t = np.array([p["t"] for p in points])
    fig, axes = plt.subplots(3, 1, figsize=(11, 10), sharex=True)
    for mode in MODES:
        axes[0].plot(t, [p["modes"][mode]["base_zeta_min"] for p in points], lw=1.0,
                     label=f"{mode}: least damped base mode", **_MODE_STYLE[mode])
        tz = [(p["t"], b["zeta"]) for p in points for b in p["modes"][mode]["base"]]
        axes[0].scatter([a for a, _ in tz], [b for _, b in tz], s=4, alpha=0.5, linewidths=0,
                        label=f"{mode}: every base mode", **_MODE_STYLE[mode])
        axes[1].plot(t, [p["modes"][mode]["abscissa"] for p in points], lw=1.0, label=f"{mode}: all poles",
                     **_MODE_STYLE[mode])
        axes[1].plot(t, [p["modes"][mode]["base_abscissa"] for p in points], lw=1.0, ls="--",
                     label=f"{mode}: base poles", **_MODE_STYLE[mode])
        tip = [p["modes"][mode]["abscissa_by_group"]["tip"] for p in points]
        axes[1].plot(t, [np.nan if x is None else x for x in tip], lw=1.0, ls=":", label=f"{mode}: tip poles",
                     **_MODE_STYLE[mode])
    active = [p["modes"][p["mode"]]["base_zeta_min"] for p in points]
    axes[0].plot(t, active, color="k", lw=2.5, alpha=0.25, label="logged mode (least damped base mode)")
    axes[0].axhline(result["linearisation"]["zeta_min"], color="tab:red", lw=0.8, ls="--", label="zeta_min")
    axes[0].axhline(0.0, color="k", lw=0.6)
    axes[0].set_ylabel("base-mode damping ratio")
    axes[0].set_yscale("symlog", linthresh=0.01)
    axes[1].axhline(0.0, color="k", lw=0.6)
    axes[1].set_yscale("symlog", linthresh=0.01)
    axes[1].set_ylabel("largest Re(pole) (1/s)")
    axes[2].semilogy(t, [abs(p["detA"]) for p in points], color="k", lw=1.0, label="|det A|")
    axes[2].axhline(result["run"]["d_max"], color="tab:red", lw=0.8, ls="--", label="d_max")
    axes[2].set_ylabel("|det A|")
    axes[2].set_xlabel("t (s)")
    for ax in axes:
        _shade_windows(ax, result)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, ncol=3, loc="best")
    fig.suptitle(f"{result['ref']}: frozen closed loop per mode (shaded: the neighbourhood of the log)")
    fig.tight_layout()
    return _save(fig, stem)


def plot_self_motion(result, stem):
    """The rightmost self-motion pole of the VS loop along the run, with and without ``K_L``."""
    plt = _plt()
    data = result["self_motion"]
    points = data["points"]
    t = [p["t"] for p in points]
    fig, ax = plt.subplots(figsize=(11, 4.5))
    ax.plot(t, [np.nan if p["without"] is None else p["without"] for p in points], color="tab:red", lw=1.2,
            label="VS without self-motion damping (the printed law)")
    if data["summary"]["kl"] is not None:
        ax.plot(t, [np.nan if p["with"] is None else p["with"] for p in points], color="tab:blue", lw=1.2,
                label=f"VS with K_L = {data['summary']['kl']:g} 1/s")
    if result["run"]["t_out"] is not None and result["run"]["t_out"] >= 0:
        ax.axvline(result["run"]["t_out"], color="k", lw=0.8, ls="--", label="t_out (first exit)")
    ax.axhline(0.0, color="k", lw=0.6)
    ax.set_yscale("symlog", linthresh=0.01)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("largest Re of a self-motion pole (1/s)")
    _shade_windows(ax, result)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.suptitle(f"{result['ref']}: the VS law's self-motion, frozen closed loop (shaded: the neighbourhood)")
    fig.tight_layout()
    return _save(fig, stem)


def plot_bode(result, stem):
    """Frequency responses from the base force disturbance to the base deflection."""
    plt = _plt()
    entries = result["bode"]
    cols = max(len(entries), 1)
    fig, axes = plt.subplots(2, cols, figsize=(4.2 * cols, 7), squeeze=False, sharex="col")
    channels = [o[len("defl_"):] for o in result["linearisation"]["outputs"] if o.startswith("defl_")]
    k = len(channels)
    for c, entry in enumerate(entries):
        ax_m, ax_p = axes[0, c], axes[1, c]
        for mode in MODES:
            b = entry["modes"][mode]
            om = np.array(b["omega"])
            lw = 2.0 if mode == entry["active"] else 0.9
            label = mode + (" (logged)" if mode == entry["active"] else "") + (" unstable" if b["unstable"] else "")
            ax_m.loglog(om, b["sigma_max"], lw=lw, label=label, **_MODE_STYLE[mode])
            if k == 1:
                ax_p.semilogx(om, b["phase_deg"][0], lw=lw, **_MODE_STYLE[mode])
            elif mode == entry["active"]:
                for j, ph in enumerate(b["phase_deg"]):
                    ax_p.semilogx(om, ph, lw=1.0, ls=("-", "--", ":")[j % 3], label=f"{mode}: {channels[j]}",
                                  **_MODE_STYLE[mode])
        ax_m.set_title(f"t = {entry['t']:.3f} s, det A = {entry['detA']:.3g}", fontsize=9)
        ax_m.grid(alpha=0.3, which="both")
        ax_p.grid(alpha=0.3, which="both")
        ax_p.set_xlabel("omega (rad/s)")
        ax_m.legend(fontsize=7)
        if k > 1:
            ax_p.legend(fontsize=7)
    axes[0, 0].set_ylabel("deflection / force" + (" (largest singular value)" if k > 1 else ""))
    axes[1, 0].set_ylabel("phase (deg)" + (" (each joint, logged mode)" if k > 1 else ""))
    fig.suptitle(f"{result['ref']}: base force disturbance to base deflection, frozen closed loop")
    fig.tight_layout()
    return _save(fig, stem)


# -- the index page ------------------------------------------------------------------------------
def _fmt(x, spec=".3g"):
    if x is None:
        return "-"
    if isinstance(x, dict):
        return f"t = {x['t']:.3f} s (det A = {x['detA']:.3g})"
    return format(x, spec)


def _scenario_html(r):
    parts = [f"<h2 id='{html.escape(r['ref'])}'>{html.escape(r['ref'])}</h2>",
             f"<p>{html.escape(r.get('description', ''))}. Run: {html.escape(str(r['run']['status']))} at "
             f"t = {r['run']['final_time']} s ({html.escape(str(r['run']['reason']))}); inside the neighbourhood: "
             f"{html.escape(r['run']['inside_mode'])}; windows (s): "
             f"{', '.join(f'{a:.3f}-{b:.3f}' for a, b in r['run']['neighbourhood']) or 'none'}. "
             f"{len(r['points'])} frozen points; {r.get('seconds', 0):.1f} s.</p>",
             "<table><tr><th>mode</th><th>least base damping</th><th>base first unstable</th>"
             "<th>base first poorly damped</th><th>tip first unstable</th><th>largest Re, self-motion</th>"
             "<th>largest Re, any pole</th></tr>"]
    for mode in MODES:
        s = r["summary"][mode]
        mx, mz, un, g = s["max_abscissa"], s["min_base_zeta"], s["unstable"], s["max_abscissa_by_group"]
        selfmax, self_t = g["self"]["value"], g["self"]["t"]
        self_cell = "-" if selfmax is None else f"{selfmax:.3g} 1/s at t = {self_t:.3f} s"
        parts.append(f"<tr><td>{mode}</td><td>{_fmt(mz['zeta'])} at t = {mz['t']:.3f} s</td>"
                     f"<td>{_fmt(un['base']['first'])}</td><td>{_fmt(s['poorly_damped']['first'])}</td>"
                     f"<td>{_fmt(un['tip']['first'])}</td>"
                     f"<td>{self_cell}</td>"
                     f"<td>{mx['abscissa']:.3g} 1/s at t = {mx['t']:.3f} s ({mx['group']})</td></tr>")
    parts.append("</table>")
    if r["switching"]:
        parts.append("<table><tr><th>switch</th><th>t (s)</th><th>det A</th><th>common Lyapunov LMI</th>"
                     "<th>best common rate (1/s)</th><th>dwell time</th><th>verdict</th></tr>")
        for sw in r["switching"]:
            dw = sw["dwell_time"].get("tau_d")
            rate = sw["common_decay_rate"]
            rate_cell = "-" if rate is None else format(rate["alpha"], ".3g")
            dwell_cell = "-" if dw is None else f"{dw:.3g} s"
            parts.append(f"<tr><td>{sw['from']} &rarr; {sw['to']}</td><td>{sw['t']:.3f}</td>"
                         f"<td>{sw['detA']:.3g}</td><td>{html.escape(sw['lmi']['status'])}</td>"
                         f"<td>{rate_cell}</td><td>{dwell_cell}</td><td>{html.escape(sw['verdict'])}</td></tr>")
        parts.append("</table>")
    else:
        parts.append("<p>No mode switch in this run.</p>")
    sm = r.get("self_motion", {}).get("summary")
    if sm:
        def cell(x):
            return "-" if x is None else f"{x['value']:.3g} 1/s at t = {x['t']:.3f} s"
        parts.append("<table><tr><th>VS law, rightmost self-motion pole</th><th>without K_L</th>"
                     f"<th>with K_L = {_fmt(sm['kl'])} 1/s</th></tr>")
        for phase in ("before_exit", "after_exit"):
            parts.append(f"<tr><td>{phase.replace('_', ' ')}</td><td>{cell(sm[phase]['without'])}</td>"
                         f"<td>{cell(sm[phase]['with'])}</td></tr>")
        parts.append("</table>")
    for key in ("damping", "poles", "bode", "self"):
        fig = r.get("figures", {}).get(key)
        if fig:
            parts.append(f"<p><img src='{fig}' alt='{key}'><br><a href='{Path(fig).with_suffix('.svg').as_posix()}'>"
                         f"SVG</a></p>")
    parts.append(f"<p>Data: <a href='{r['model']}/{r['scenario']}.json'>{r['model']}/{r['scenario']}.json</a></p>")
    return "\n".join(parts)


def write_index(results, out_dir=OUT_DIR):
    """Write ``out_dir/analysis/analysis.html`` linking every analysed scenario's figures.

    ``results`` (dicts returned by :func:`analyze`) come first; scenarios analysed earlier whose
    JSON is still in ``out_dir/analysis/`` are listed too.

    Returns
    -------
    Path
    """
    folder = Path(out_dir) / "analysis"
    folder.mkdir(parents=True, exist_ok=True)
    seen = {r["ref"]: r for r in results}
    for path in sorted(folder.glob("*/*.json")):
        ref = f"{path.parent.name}/{path.stem}"
        if ref not in seen:
            try:
                seen[ref] = json.loads(path.read_text())
            except (OSError, ValueError):
                continue
    css = ("body{font-family:sans-serif;max-width:1400px;margin:auto;padding:1em}"
           "table{border-collapse:collapse;margin:0.5em 0}td,th{border:1px solid #bbb;padding:3px 6px;font-size:90%}"
           "img{max-width:100%}")
    body = ["<!DOCTYPE html><html><head><meta charset='utf-8'><title>Stability analysis</title>"
            f"<style>{css}</style></head><body>",
            "<h1>Linearised stability of the closed loop along the runs</h1>",
            "<p>Each point freezes the exact linearisation of the plant (eq. 1) with the control law of a "
            "mode, the reference and the held momentum at their values there (<code>codegen/analysis/</code>). "
            "Base modes are the poles where the flexible coordinates take part most; 'self' poles belong to "
            "the self-motion of the redundancy. The switching table is the common quadratic Lyapunov LMI "
            "of the two modes at the switch (Clarabel). What this proves and what it does not: "
            "<code>docs/analysis.md</code>.</p>",
            "<ul>" + "".join(f"<li><a href='#{html.escape(ref)}'>{html.escape(ref)}</a></li>" for ref in seen)
            + "</ul>"]
    body += [_scenario_html(r) for r in seen.values()]
    body.append("</body></html>")
    path = folder / "analysis.html"
    path.write_text("\n".join(body) + "\n")
    return path


# -- the command line ----------------------------------------------------------------------------
def _print_summary(result):
    print(f"  {len(result['points'])} points, {result['seconds']:.1f} s; run {result['run']['status']} "
          f"at t = {result['run']['final_time']} s")

    def when(x):
        return "never" if x is None else f"{x['t']:.3f} s"

    for mode in MODES:
        s = result["summary"][mode]
        mz, g = s["min_base_zeta"], s["max_abscissa_by_group"]
        un = s["unstable"]
        self_max = g["self"]["value"] if g["self"]["value"] is not None else float("nan")
        print(f"  {mode:7s} base: least damping {mz['zeta']:.3g} at {mz['t']:.3f} s, first unstable "
              f"{when(un['base']['first'])}; tip: first unstable {when(un['tip']['first'])}; "
              f"self-motion: largest Re {self_max:.3g} 1/s "
              f"at {g['self']['t']:.3f} s")
    sm = result["self_motion"]["summary"]
    for phase in ("before_exit", "after_exit"):
        cells = []
        for key, label in (("without", "without K_L"), ("with", f"with K_L = {sm['kl']}")):
            x = sm[phase][key]
            if x is not None:
                cells.append(f"{label} {x['value']:.3g} 1/s at {x['t']:.3f} s")
        if cells:
            print(f"  VS self-motion, rightmost pole {phase.replace('_', ' ')}: " + "; ".join(cells))
    for sw in result["switching"]:
        rate = sw["common_decay_rate"]
        extra = "" if rate is None else f"; best common rate {rate['alpha']:.4g} 1/s"
        print(f"  switch {sw['from']} -> {sw['to']} at t = {sw['t']:.3f} s: {sw['verdict']}{extra}")


def _cmd_analyze(args):
    import sys

    from ..paths import REPO_ROOT, relative
    from ..scenario import list_scenarios

    def show(path):
        path = Path(path).resolve()
        return relative(path) if path.is_relative_to(REPO_ROOT) else str(path)

    refs = []
    for ref in args.scenarios:
        refs += list_scenarios(ref) if "/" not in ref else [ref]
    results = []
    for ref in refs:
        print(f"== analyze {ref}", flush=True)
        try:
            result = analyze(ref, args.out, log_dir=args.logs, points=args.points, bode_times=args.bode_times,
                             zeta_min=args.zeta_min, simulate=args.simulate, rates=args.rates)
        except FileNotFoundError as e:
            print(f"fbm: error: {e}", file=sys.stderr)
            raise SystemExit(1) from e
        _print_summary(result)
        print(f"  {show(result['json_file'])}", flush=True)
        results.append(result)
    print(f"report: {show(write_index(results, args.out))}")


def add_parser(subparsers):
    """Add the ``analyze`` subcommand to ``fbm``'s subparsers; returns the parser."""
    p = subparsers.add_parser(
        "analyze", help="linearised stability analysis along logged runs (poles, damping, Bode, switching LMI); "
                        "out/analysis/")
    p.add_argument("scenarios", nargs="+", metavar="SCENARIO",
                   help="<model>/<name> (a scenario with a log in out/), or <model> for all its scenarios")
    p.add_argument("--points", type=int, default=DEFAULT_POINTS,
                   help=f"points frozen evenly along the run, more near switches (default: {DEFAULT_POINTS})")
    p.add_argument("--bode-times", type=float, nargs="+", metavar="T",
                   help="times of the frequency responses (default: start, before each switch, min |det A|)")
    p.add_argument("--zeta-min", type=float, default=DEFAULT_ZETA_MIN,
                   help=f"damping ratio below which a base mode is poorly damped (default: {DEFAULT_ZETA_MIN})")
    p.add_argument("--rates", choices=("auto", "always", "never"), default="auto",
                   help="bisect for the best common decay rate at the switches (default: auto)")
    p.add_argument("--simulate", action="store_true", help="run the scenarios first (fbm simulate)")
    p.add_argument("--out", type=Path, default=OUT_DIR,
                   help="output folder (default: out/); results in <out>/analysis/")
    p.add_argument("--logs", type=Path, default=None, help="folder of the logs (default: the output folder)")
    p.set_defaults(run=_cmd_analyze)
    return p
