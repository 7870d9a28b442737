"""A reference implementation of the controller, written from the paper with numpy and Pinocchio.

It shares no code with the symbolic derivation (``codegen/derive/control.py``): matrices come from
numeric Pinocchio, pseudo-inverses from ``numpy.linalg.pinv`` (SVD), the null-space projector is
formed explicitly, ``Hdot_bm qdot`` comes from Pinocchio's Coriolis matrix
(``Mdot = C + C^T``), and the model-consistent base acceleration is found by evaluating the
affine law at unit base accelerations.  It is the independent side of the back-to-back tests.
The conventions of its inputs and outputs are those of ``codegen/derive/control.py``.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..contract import REF, gain_slices


def _skew(w):
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def _blockdiag(R):
    out = np.zeros((6, 6))
    out[:3, :3] = out[3:, 3:] = R
    return out


def orientation_error(R_d, R):
    """``vee(skew(R_d R^T))``: the orientation error of resolved-acceleration control."""
    E = R_d @ R.T
    return 0.5 * np.array([E[2, 1] - E[1, 2], E[0, 2] - E[2, 0], E[1, 0] - E[0, 1]])


class ReferenceController:
    """The paper's control laws, evaluated numerically.

    Parameters
    ----------
    model : RobotModel
        A validated model.
    """

    def __init__(self, model):
        self.model = model
        self.pm = model.pin_model
        self.data = self.pm.createData()
        self.ee = self.pm.getFrameId(model.ee_frame)
        self.base = self.pm.getFrameId(model.je_frame)
        self.subtree = self.pm.getJointId(model.subtree_joint)
        self.rows = list(model.task_rows)

    # -- model quantities -------------------------------------------------------------------
    def _kinematics(self, q, v):
        pm, d = self.pm, self.data
        pin.forwardKinematics(pm, d, q, v, np.zeros(pm.nv))
        pin.computeJointJacobians(pm, d, q)
        pin.updateFramePlacements(pm, d)
        J_w = pin.getFrameJacobian(pm, d, self.ee, pin.LOCAL_WORLD_ALIGNED)
        drift = pin.getFrameClassicalAcceleration(pm, d, self.ee, pin.LOCAL_WORLD_ALIGNED).vector
        R_b = d.oMf[self.base].rotation.copy()
        tip = d.oMf[self.ee]
        return J_w, drift, R_b, tip.translation.copy(), tip.rotation.copy()

    def _drift_still_base(self, q, v):
        v_still = v.copy()
        v_still[: self.model.k] = 0.0
        pin.forwardKinematics(self.pm, self.data, q, v_still, np.zeros(self.pm.nv))
        return pin.getFrameClassicalAcceleration(self.pm, self.data, self.ee, pin.LOCAL_WORLD_ALIGNED).vector

    def _mass(self, q):
        M = pin.crba(self.pm, self.data, q)
        return np.triu(M) + np.triu(M, 1).T

    def _Mdot(self, q, v):
        C = pin.computeCoriolisMatrix(self.pm, self.data, q, v)
        return C + C.T

    def _Je_dot_qdot(self, q, v, R_b):
        """``(d/dt J_e) qdot`` with ``J_e = S blockdiag(R_b^T) J_w,m``."""
        pm, d, k = self.pm, self.data, self.model.k
        pin.computeJointJacobiansTimeVariation(pm, d, q, v)
        pin.updateFramePlacements(pm, d)
        J_w = pin.getFrameJacobian(pm, d, self.ee, pin.LOCAL_WORLD_ALIGNED)
        dJ_w = pin.getFrameJacobianTimeVariation(pm, d, self.ee, pin.LOCAL_WORLD_ALIGNED)
        J_base = pin.getFrameJacobian(pm, d, self.base, pin.LOCAL_WORLD_ALIGNED)
        omega_b = J_base[3:] @ v
        dRt = -R_b.T @ _skew(omega_b)
        qdot = v[k:]
        return (_blockdiag(dRt) @ J_w[:, k:] @ qdot + _blockdiag(R_b.T) @ dJ_w[:, k:] @ qdot)[self.rows]

    def momentum_map(self, q):
        """``H_mom``: the momentum the MC law holds is ``H_mom qdot`` (numeric Pinocchio)."""
        model, k = self.model, self.model.k
        if model.control.mc_momentum == "coupling":
            return self._mass(q)[:k, k:]
        Jsub = pin.jacobianSubtreeCenterOfMass(self.pm, self.data, q, self.subtree)
        mass = self.data.mass[self.subtree]
        pin.framesForwardKinematics(self.pm, self.data, q)
        R_b = self.data.oMf[self.base].rotation
        return (mass * R_b.T @ Jsub[:, k:])[model.mc_momentum_rows]

    def momentum_map_dot_qdot(self, q, v):
        if self.model.control.mc_momentum == "coupling":
            return self._Mdot(q, v)[: self.model.k, self.model.k:] @ v[self.model.k:]
        # No Pinocchio algorithm gives the rate of a subtree's momentum map: fourth-order
        # Richardson central difference along v (truncation h^4 ~ 1e-12, rounding eps/h ~ 1e-13).
        h, qdot = 1e-3, v[self.model.k:]

        def central(step):
            return (self.momentum_map(q + step * v) - self.momentum_map(q - step * v)) / (2 * step)
        return ((4 * central(h / 2) - central(h)) / 3) @ qdot

    # -- the law ----------------------------------------------------------------------------
    def evaluate(self, mode, q, v, ref, mom_hold, gains, vdot_b_meas):
        """Evaluate one control law.

        Parameters
        ----------
        mode : str
            One of codegen.contract.MODES.
        q, v : ndarray (nv,)
        ref : ndarray (24,)
            ``p_d``, ``R_d`` (column-major), ``V_d``, ``Vdot_d``, world frame.
        mom_hold : ndarray (k_mom,)
        gains : ndarray
            :func:`codegen.contract.gain_layout`: ``K_p``, ``K_d``, ``K_vs``, ``K_mc``, ``K_L``.
        vdot_b_meas : ndarray (k,)

        Returns
        -------
        dict
            ``tau``, ``qddot_r``, ``vdot_b``, ``detA``, ``margin``, ``momentum``.
        """
        model, k = self.model, self.model.k
        c = self.quantities(q, v, ref, gains)
        c.update(mom_hold=np.atleast_1d(mom_hold), L_mom=self.momentum_map(c["q"]) @ c["v"][k:])

        def qddot_of(vdot_b):
            if model.control.base_acceleration == "neglect":
                rhs = c["Vdot_r"] - c["drift_still"]
            else:
                rhs = c["Vdot_r"] - c["drift"] - c["J_eb"] @ vdot_b
            return self._qddot(mode, rhs, c)

        if model.control.base_acceleration == "model":
            g0 = qddot_of(np.zeros(k))
            G = np.column_stack([qddot_of(e) - g0 for e in np.eye(k)])
            vdot_b = np.linalg.solve(c["H_b"] + c["H_bm"] @ G, -(c["H_bm"] @ g0 + c["c_b"] + c["spring"]))
        elif model.control.base_acceleration == "delayed":
            vdot_b = np.atleast_1d(np.asarray(vdot_b_meas, float))
        else:
            vdot_b = np.zeros(k)
        qddot_r = qddot_of(vdot_b)
        return {"tau": self.torque(c, qddot_r, vdot_b), "qddot_r": qddot_r, "vdot_b": vdot_b,
                "detA": c["detA"], "margin": c["margin"], "momentum": c["L_mom"]}

    def torque(self, c, qddot, vdot_b):
        """Computed torque, eq. 17, from the :meth:`quantities` ``c``."""
        return c["H_m"] @ qddot + c["c_m"] + self.model.arm_damping * c["v"][self.model.k:] + c["H_bm"].T @ vdot_b

    def quantities(self, q, v, ref, gains):
        """What every law needs at a state, numerically: the blocks of ``M``, the bias, ``J_e``
        and the base columns ``J_eb`` (task rows, ``je_frame``), the resolved acceleration, the
        tip's drift, ``Hdot_bm qdot``, ``P_Je``, ``det A``, the reaction margin, the spring."""
        model, k = self.model, self.model.k
        q, v = np.asarray(q, float), np.asarray(v, float)
        M = self._mass(q)
        H_bm = M[:k, k:]
        b = pin.rnea(self.pm, self.data, q, v, np.zeros(self.pm.nv))
        J_w, drift, R_b, p, R = self._kinematics(q, v)
        to_base = _blockdiag(R_b.T)
        J_e = (to_base @ J_w[:, k:])[self.rows]
        A = np.vstack([J_e, H_bm])
        P = np.eye(model.n) - np.linalg.pinv(J_e) @ J_e
        c = dict(q=q, v=v, H_b=M[:k, :k], H_bm=H_bm, H_m=M[k:, k:], c_b=b[:k], c_m=b[k:], J_e=J_e,
                 J_eb=(to_base @ J_w[:, :k])[self.rows], drift=(to_base @ drift)[self.rows],
                 Vdot_r=(to_base @ self._resolved_acceleration(ref, gains, p, R, J_w @ v))[self.rows],
                 Hbmdot_qdot=self._Mdot(q, v)[:k, k:] @ v[k:], P=P, gains=gains, R_b=R_b,
                 detA=np.linalg.det(A) if A.shape[0] == A.shape[1] else np.linalg.det(A @ A.T),
                 margin=k / (np.linalg.norm(H_bm) * np.linalg.norm(np.linalg.pinv(H_bm @ P, rcond=1e-15))),
                 spring=model.base_damping * v[:k] + model.base_stiffness * (q[:k] - model.q_rest[:k]))
        if model.control.base_acceleration == "neglect":
            c["drift_still"] = (to_base @ self._drift_still_base(q, v))[self.rows]
        return c

    def _resolved_acceleration(self, ref, gains, p, R, V_e):
        ref = np.asarray(ref, float)
        p_d, R_d = ref[REF["p_d"]], ref[REF["R_d"]].reshape(3, 3, order="F")
        V_d, A_d = ref[REF["V_d"]], ref[REF["Vdot_d"]]
        error = np.concatenate([p_d - p, orientation_error(R_d, R)])
        g = gain_slices(self.model)
        return A_d + gains[g["kd"]] * (V_d - V_e) + gains[g["kp"]] * error

    def _qddot(self, mode, rhs, c):
        model, k = self.model, self.model.k
        g = gain_slices(model)
        J_pinv = np.linalg.pinv(c["J_e"])
        if mode == "mc":
            keep = model.mc_task_rows
            H_mom = self.momentum_map(c["q"])
            F_r = c["gains"][g["kmc"]] * (c["mom_hold"] - c["L_mom"])
            A_mc = np.vstack([c["J_e"][keep], H_mom])
            return np.linalg.pinv(A_mc) @ np.concatenate(
                [rhs[keep], F_r - self.momentum_map_dot_qdot(c["q"], c["v"])])
        qddot = J_pinv @ rhs
        if mode == "sr":
            return qddot + self._sr_null_space(c)
        if mode == "vs":
            w = c["gains"][g["kvs"]] * c["v"][:k] - c["Hbmdot_qdot"]
            if model.control.zeta == "eq37":
                w = w + c["H_bm"] @ J_pinv @ self._Je_dot_qdot(c["q"], c["v"], c["R_b"])
            P = c["P"]
            if model.control.nullspace == "beta_n":
                qddot = qddot + self._cofactor_null_vector(c["J_e"]) * (w / c["detA"])
            else:
                qddot = qddot + P @ np.linalg.pinv(c["H_bm"] @ P) @ w
            qddot = qddot - c["gains"][g["kl"]] * (P @ c["v"][k:])  # self-motion damping (ours)
        return qddot

    def sr_objective(self, c):
        """The switching-free law's reaction problem at a state: ``(B, w, lam2, target)``, whose
        null-space acceleration ``x = P_Je qddot`` minimises
        ``|B x - w|^2 + lam2 |x - target|^2`` with ``B = H_bm P_Je``, ``w = K_vs v_b - h Hdot_bm qdot``,
        ``target = -K_L P_Je qdot`` (the self-motion damping) and ``lam2`` the damping of the margin
        rule, written from its definition (the margin from numpy's SVD of ``B``)."""
        model, k = self.model, self.model.k
        g = gain_slices(model)
        H, P = c["H_bm"], c["P"]
        eps, lam = c["gains"][g["sr_eps"]][0], c["gains"][g["sr_lambda"]][0]
        x = c["margin"] / eps if eps > 0 else np.inf
        lam2 = (lam * np.linalg.norm(H)) ** 2 * ((1 - x * x) ** 2 if x < 1 else 0.0)
        w = c["gains"][g["kvs"]] * c["v"][:k] - c["gains"][g["sr_h"]] * c["Hbmdot_qdot"]
        return H @ P, w, lam2, -c["gains"][g["kl"]][0] * (P @ c["v"][k:])

    def _sr_null_space(self, c):
        """The switching-free law's null-space term: the minimiser of :meth:`sr_objective` in
        the range of ``P_Je``, ``B^# w - K_L (P - B^# B) qdot`` with ``B^# = B^T (B B^T + lam2)^-1``."""
        B, w, lam2, target = self.sr_objective(c)
        B_sharp = B.T @ np.linalg.inv(B @ B.T + lam2 * np.eye(self.model.k))
        return B_sharp @ w + (c["P"] - B_sharp @ B) @ target

    @staticmethod
    def _cofactor_null_vector(J):
        m, n = J.shape
        return np.array([(-1) ** (m + j) * np.linalg.det(np.delete(J, j, axis=1)) for j in range(n)])
