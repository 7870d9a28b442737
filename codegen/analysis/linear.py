"""The closed loop of each control mode, and its exact linearisation.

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

What this proves and does not prove is in ``docs/analysis.md``.
"""
from __future__ import annotations

import casadi as ca
import control
import numpy as np
import scipy.linalg as sla

from ..contract import MODES, REF, REF_SIZE, input_layout, output_layout
from ..derive.linalg import vee_skew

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
        from ..emit.derived import derived_functions

        self.model = model
        pf = pin_functions if pin_functions is not None else pinocchio_functions(model)
        functions = derived_functions(model)
        self.terms = functions
        self.laws = functions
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
            S[REF["Vdot_d"].start + row, i] = 1.0
        ref_u = ref + ca.mtimes(S, u)
        self._law = {}
        out_index = {name: i for i, (name, _) in enumerate(output_layout(model))}
        for mode in MODES:
            outs = self.laws[f"ctrl_{mode}"](q, v, ref_u, mom, gains, z)
            tau_law, vdot_b, detA, momentum = (outs[out_index[name]]
                                               for name in ("tau", "vdot_b", "detA", "momentum"))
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
        R_d = ca.reshape(ref[REF["R_d"]], 3, 3)
        error = ca.vertcat(ref[REF["p_d"]] - p, vee_skew(ca.mtimes(R_d, R.T)))[list(model.task_rows)]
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
            The laws' gains (:func:`codegen.contract.gain_layout`).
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



_LOOPS = {}


def closed_loop(model):
    """The :class:`ClosedLoop` of a model, built once per process (about 10 s for jemrms_sfa)."""
    if model.name not in _LOOPS:
        _LOOPS[model.name] = ClosedLoop(model)
    return _LOOPS[model.name]
