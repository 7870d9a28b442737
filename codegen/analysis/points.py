"""Operating points of a logged run: the state, the reference and the held momentum of a row, as
the runtime logged them, and the rows worth freezing."""

from __future__ import annotations

import dataclasses

import numpy as np

from ..contract import MODES, STATUS_ERROR_FIRST

#: Default number of points frozen along a run (more are added near the switchings and |det A|'s
#: minimum).
DEFAULT_POINTS = 120

@dataclasses.dataclass
class OperatingPoint:
    """One row of a logged run: the state, and what the law was given there."""

    row: int
    t: float
    mode: str
    q: np.ndarray
    v: np.ndarray
    ref: np.ndarray
    mom_hold: np.ndarray
    kl: float
    vdot_b: np.ndarray
    detA: float
    status: int


def held_momentum(run):
    """Per row, the momentum the MC law holds: inside MC the one the runtime gave it (logged
    ``mom_hold``); elsewhere the current momentum, as if MC were entered there."""
    held = run.stack("momentum").copy()
    inside = run["mode"].astype(int) == MODES.index("mc")
    held[inside] = run.stack("mom_hold")[inside]
    return held


def switching_rows(run):
    """Rows where the logged mode changes: ``(row, from_mode, to_mode)``, ``row`` the first row
    of the new mode (the supervisor decided at ``row - 1``)."""
    modes = run["mode"].astype(int)
    rows = np.flatnonzero(np.diff(modes)) + 1
    return [(int(r), MODES[int(modes[r - 1])], MODES[int(modes[r])]) for r in rows]


def first_exit_row(run):
    """The first row in VS after a stretch inside the neighbourhood, or ``None``."""
    for row, _, to_mode in switching_rows(run):
        if to_mode == "vs":
            return row
    return None


def valid_rows(run):
    """Rows with the law's own outputs (status below the runtime's error codes) up to the end of
    the log (the log stops at a breakdown); the last row of a breakdown is left out."""
    status = run["status"].astype(int)
    ok = status < STATUS_ERROR_FIRST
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


class Points:
    """The operating points of a run, row by row (``points[row]``), read from its log: the
    reference and the self-motion damping the runtime gave the law, the held momentum of
    :func:`held_momentum`."""

    def __init__(self, run):
        self.run = run
        self.refs, self.held, self.kl = run.reference, held_momentum(run), run["kl"]
        self.Q, self.V, self.vdb = run.stack("q"), run.stack("v"), run.stack("vdot_b")

    def __getitem__(self, r):
        run = self.run
        return OperatingPoint(row=int(r), t=float(run.t[r]), mode=MODES[int(run["mode"][r])],
                              q=self.Q[r], v=self.V[r], ref=self.refs[r], mom_hold=self.held[r],
                              kl=float(self.kl[r]), vdot_b=self.vdb[r], detA=float(run["detA"][r]),
                              status=int(run["status"][r]))
