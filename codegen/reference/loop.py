"""The closed loop in Python: the reference controller, the supervisor, the trajectory and an
RK4 plant on numeric Pinocchio's ABA, written to the same contract as the C runtime
(``runtime_c/ctl.c``, ``traj.c``, ``plant.c``, ``sil.c``) for back-to-back tests."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..contract import MODES as MODE_NAMES
from .controller import ReferenceController

MODES = {name: i for i, name in enumerate(MODE_NAMES)}


def rk4_step(fd, q, v, tau, dt):
    """One RK4 step of ``qdot = v, vdot = fd(q, v, tau)`` with ``tau`` held over the step (the
    runtime's ``plant_rk4``). Returns ``q``, ``v`` at the end and ``vdot`` at the start."""
    k1q, k1v = v, fd(q, v, tau)
    k2q, k2v = v + 0.5 * dt * k1v, fd(q + 0.5 * dt * k1q, v + 0.5 * dt * k1v, tau)
    k3q, k3v = v + 0.5 * dt * k2v, fd(q + 0.5 * dt * k2q, v + 0.5 * dt * k2v, tau)
    k4q, k4v = v + dt * k3v, fd(q + dt * k3q, v + dt * k3v, tau)
    return (q + dt / 6 * (k1q + 2 * k2q + 2 * k3q + k4q), v + dt / 6 * (k1v + 2 * k2v + 2 * k3v + k4v),
            k1v)


class Quintic:
    """``s(t0 + tau)`` from (s0, v0, a0) to rest at 1 after T; the nominal law when zero."""

    def __init__(self, t0, T, s0=0.0, v0=0.0, a0=0.0):
        h = 1.0 - s0
        self.t0, self.T = t0, T
        self.c = [s0, v0, a0 / 2,
                  (20 * h - 12 * v0 * T - 3 * a0 * T**2) / (2 * T**3),
                  (-30 * h + 16 * v0 * T + 3 * a0 * T**2) / (2 * T**4),
                  (12 * h - 6 * v0 * T - a0 * T**2) / (2 * T**5)]

    def __call__(self, t):
        tau = max(t - self.t0, 0.0)
        if tau >= self.T:
            return 1.0, 0.0, 0.0
        c = self.c
        s = sum(c[i] * tau**i for i in range(6))
        sd = sum(i * c[i] * tau ** (i - 1) for i in range(1, 6))
        sdd = sum(i * (i - 1) * c[i] * tau ** (i - 2) for i in range(2, 6))
        return s, sd, sdd


class ReferenceLoop:
    """A scenario run in Python.

    Parameters
    ----------
    scenario : Scenario
        From :func:`codegen.scenario.load_scenario`.
    """

    def __init__(self, scenario):
        self.sc, self.model = scenario, scenario.model
        self.p = scenario.params
        self.ctrl = ReferenceController(self.model)
        self.pm = self.model.pin_model
        self.data = self.pm.createData()
        k = self.model.k
        self.q = self.model.q_rest.copy()
        self.q[:k] += self.p["initial_deflection"]
        self.q[k:] = self.p["initial_arm"]
        self.v = np.zeros(self.model.nv)
        self.vdot = np.zeros(self.model.nv)
        p0, self.R0 = self._tip(self.q)
        self.p0 = p0
        self.law = Quintic(0.0, self.p["duration"])
        self.vtime = self.vtime_t = self.rate_dot = 0.0  # the path-timing slack (retime)
        self.rate = 1.0
        self.last_margin = float("nan")
        self.mode = MODES[self.p["outside_mode"]]
        self.start_margin = self._margin_at_rest(self.q)
        self.gains = scenario.law_gains(exited=False, start_margin=self.start_margin)
        self.entered = self.inside = self.armed = False
        self.entries = self.switches = 0  # entries so far; entries and exits (mode_switches)
        self.t_in = self.t_out = -1.0
        self.s = self.s_prev = 0.0
        self.mom_hold = np.zeros(self.model.control.momentum_rows(k))

    def _margin_at_rest(self, q):
        """The reaction margin at ``q`` (the runtime's ctl_init latches it at the start)."""
        m = self.model
        ref = np.concatenate([self.p0, self.R0.ravel(order="F"), np.zeros(12)])
        out = self.ctrl.evaluate(MODE_NAMES[self.mode], q, np.zeros(m.nv), ref,
                                 np.zeros(m.control.momentum_rows(m.k)), self.sc.law_gains(), np.zeros(m.k))
        return float(out["margin"])

    def _tip(self, q):
        pin.framesForwardKinematics(self.pm, self.data, q)
        f = self.data.oMf[self.pm.getFrameId(self.model.ee_frame)]
        return f.translation.copy(), f.rotation.copy()

    def _time_law(self, t):
        """``s, sdot, sddot`` at ``t``: the time law, on a virtual time with a lagging rate that
        falls where the margin is low when retiming (as runtime_c/ctl.c: advance_virtual_time)."""
        p = self.p
        if not p["retime"]:
            return self.law(t)
        h = t - self.vtime_t
        self.vtime += self.rate * h
        self.rate = float(np.clip(self.rate + self.rate_dot * h, p["retime_min_rate"], 1.0))
        self.vtime_t = t
        margin_r = p["retime_margin"] * self.start_margin
        target = 1.0
        if np.isfinite(self.last_margin) and self.last_margin < margin_r:
            target = p["retime_min_rate"] + (1.0 - p["retime_min_rate"]) * self.last_margin / margin_r
        self.rate_dot = (target - self.rate) / p["retime_time"]
        s, ds, dds = self.law(self.vtime)
        return s, ds * self.rate, dds * self.rate ** 2 + ds * self.rate_dot

    def _reference(self, t):
        L, d = self.p["path_length"], self.p["path_direction"]
        if self.mode == MODES["mc"] and self.p["reparameterize"]:
            s = float(np.clip(np.dot(self._tip(self.q)[0] - self.p0, d) / L, 0.0, 1.0))
            sd = sdd = 0.0
        else:
            s, sd, sdd = self._time_law(t)
        self.s = s
        return np.concatenate([self.p0 + s * L * d, self.R0.ravel(order="F"), sd * L * d, np.zeros(3),
                               sdd * L * d, np.zeros(3)])

    def _supervise(self, t, out):
        """Take the law's outputs of the step at ``t``: the mode, the held momentum and K_L of the
        next step, and the margin the path-timing slack reads then."""
        p = self.p
        self.last_margin = float(out["margin"])
        det = abs(out["detA"])
        if not self.entered:
            enter = {"never": False, "base_accel": bool(np.any(np.abs(out["vdot_b"]) >= p["a_max"])),
                     "det_below": det <= p["d_max"], "time": t >= p["t_in"],
                     "margin_below": out["margin"] <= p["margin_in"]}[p["enter"]]
            if enter:
                self.entered = self.inside = True
                self.t_in = t if self.entries == 0 else self.t_in
                self.entries += 1
                self.switches += 1
                self.mode = MODES[p["inside_mode"]]
                self.armed = self._arms_exit(out)
                self.mom_hold = np.array(out["momentum"], float)
        elif self.inside:
            self.armed = self.armed or self._arms_exit(out)
            leave = {"never": False, "det_above": self.armed and det >= p["d_max"],
                     "time": t >= p["t_out"],
                     "margin_above": self.armed and out["margin"] >= p["margin_out"]}[p["exit"]]
            if leave:
                self.inside, self.t_out = False, t
                self.switches += 1
                if p["replan"]:
                    self._replan(t)
                self.mode = MODES[p["outside_mode"]]
                self.gains = self.sc.law_gains(exited=True, start_margin=self.start_margin)
                self.entered = self.entries >= p["max_entries"]
        self.s_prev = self.s

    def _arms_exit(self, out):
        p = self.p
        if p["exit"] == "margin_above":
            return out["margin"] <= p["margin_in"]
        return abs(out["detA"]) <= p["d_max"]

    def _replan(self, t):
        p = self.p
        if p["reparameterize"]:
            s, sd, sdd = self.s, (self.s - self.s_prev) / p["dt"], 0.0
        else:
            s, sd, sdd = self.law(t)
        remaining = max(p["duration"] - t, (1.0 - s) * p["duration"])
        if remaining > 0.0 and s < 1.0:
            self.law = Quintic(t, remaining, s, sd, sdd)

    def _fd(self, q, v, tau):
        m, k = self.model, self.model.k
        force = np.concatenate([-m.base_stiffness * (q[:k] - m.q_rest[:k]) - m.base_damping * v[:k],
                                tau - m.arm_damping * v[k:]])
        return pin.aba(self.pm, self.data, q, v, force)

    def _rk4(self, tau, dt):
        self.q, self.v, self.vdot = rk4_step(self._fd, self.q, self.v, tau, dt)

    def run(self, until):
        """Run from t = 0 to ``until`` (s); return per-step arrays ``t``, ``mode``, ``q``, ``v``, ``tau``."""
        dt, k = self.p["dt"], self.model.k
        limit = self.model.torque_limit
        rows = {"t": [], "mode": [], "q": [], "v": [], "tau": [], "detA": []}
        for step in range(int(round(until / dt)) + 1):
            t = step * dt
            ref = self._reference(t)
            mode = self.mode
            out = self.ctrl.evaluate(MODE_NAMES[mode], self.q, self.v, ref, self.mom_hold,
                                     self.gains, self.vdot[:k])
            tau = np.clip(out["tau"], -limit, limit)
            for key, value in (("t", t), ("mode", mode), ("q", self.q), ("v", self.v), ("tau", tau),
                               ("detA", out["detA"])):
                rows[key].append(np.copy(value))
            self._supervise(t, out)
            self._rk4(tau, dt)
        return {key: np.array(value) for key, value in rows.items()}
