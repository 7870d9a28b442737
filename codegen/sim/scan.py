"""The dynamic-singularity measure along a model's straight tip path, on a still base, and
along a logged closed-loop run.

The arm follows the path with the pseudo-inverse of ``J_e`` (what the paper's VS controller does
while the base is at rest: the null-space term vanishes with ``V_b = 0``): in small steps, each a
minimum-norm joint increment ``J_e^+ e`` towards the next point of the path, so the posture
along the path is the one the controller would reach.  The measure is evaluated with the
generated C.
"""

from __future__ import annotations

import numpy as np

from ..emit.compiled import load_compiled
from ..contract import MODES
from ..errors import ParameterError
from ..logs import OUT_DIR, load_run
from ..model import load_model

_STEPS = 4000
#: The most rows of a run's table.
MAX_ROWS = 100000


def _rotation_log(R):
    angle = np.arccos(np.clip((np.trace(R) - 1.0) / 2.0, -1.0, 1.0))
    w = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    return w * (0.5 if angle < 1e-9 else angle / (2.0 * np.sin(angle)))


def _pose(f, q):
    p, R = f["tip"](q)
    return np.array(p).ravel(), np.array(R)


def _task_error(model, f, q, p_goal, R_goal):
    p, R = _pose(f, q)
    R_b = np.array(f["base"](q)[1])
    twist_error = np.concatenate([R_b.T @ (p_goal - p), R_b.T @ _rotation_log(R_goal @ R.T)])
    return twist_error[list(model.task_rows)]


def scan_path(model_ref, samples=11):
    """Follow the tip path and sample ``det A`` along it.

    Parameters
    ----------
    model_ref : str
        Model name (its library must be built).
    samples : int
        Number of evenly spaced points of the path parameter ``s`` in [0, 1] to report.

    Returns
    -------
    list of dict
        One row per sample: ``s``, ``tip`` (world position, m), ``q_arm`` (rad or m), ``detA``.
    """
    model = load_model(model_ref)
    f = load_compiled(model.name)
    q = model.q_rest.copy()
    p0, R0 = _pose(f, q)
    direction = model.path_direction * model.path_length
    record = set(np.round(np.linspace(0, _STEPS, samples)).astype(int))
    rows = []
    ds = 1.0 / _STEPS
    for step in range(_STEPS + 1):
        if step in record:
            rows.append({"s": step * ds, "tip": _pose(f, q)[0], "q_arm": q[model.k:].copy(),
                         "detA": float(f["detA"](q))})
        if step == _STEPS:
            break
        error = _task_error(model, f, q, p0 + (step + 1) * ds * direction, R0)
        q[model.k:] += np.linalg.pinv(np.array(f["Je"](q))) @ error
    return rows


def format_table(rows):
    """A Markdown table of :func:`scan_path`'s rows."""
    lines = ["| s | tip x (m) | tip y (m) | tip z (m) | det A | sign |", "|---|---|---|---|---|---|"]
    for r in rows:
        x, y, z = r["tip"]
        d = r["detA"]
        lines.append(f"| {r['s']:.2f} | {x:+.4f} | {y:+.4f} | {z:+.4f} | {d:+.4e} | {'+' if d > 0 else '-'} |")
    return "\n".join(lines)


_MODE_LABELS = {"vs": "VS", "vs_off": "VS off", "mc": "MC"}


def scan_run(ref, every=1.0, out_dir=OUT_DIR):
    """The singularity measures and the self-motion along the logged run of ``<model>/<name>``.

    Parameters
    ----------
    ref : str
        Scenario, ``<model>/<name>``; its log must exist (``fbm simulate <ref>``).
    every : float
        Seconds between rows; the log's last row is always included.

    Returns
    -------
    list of dict
        ``t``, ``mode`` (name), ``detA``, ``hadamard``, ``authority``, ``mc_authority``,
        ``margin``, ``mc_margin`` (see codegen/derive/symbolic.py), ``self_speed`` (``|P_Je qdot|``, the
        joint rate that moves neither the tip nor, at that instant, anything ``J_e`` sees) and
        ``self_share`` (its share of ``|qdot|``).
    """
    if not every > 0.0:
        raise ParameterError(f"every must be a positive number of seconds, got {every}")
    run = load_run(ref, out_dir)
    if run.t[-1] / every > MAX_ROWS:
        raise ParameterError(f"rows every {every} s over the {run.t[-1]} s of {ref} would be more than "
                             f"{MAX_ROWS}; give a longer --every")
    model = load_model(ref.split("/")[0])
    f = load_compiled(model.name)
    t, q, v, mode = run["t"], run.stack("q"), run.stack("v"), run["mode"]
    picks = sorted(set(np.searchsorted(t, np.arange(0.0, t[-1], every) - 1e-9)) | {len(t) - 1})
    rows = []
    for i in picks:
        d, h, a, a_mc, margin, mc_margin = (float(np.asarray(x).ravel()[0]) for x in f["measures"](q[i]))
        J = np.array(f["Je"](q[i]))
        qdot = v[i, model.k:]
        self_speed = float(np.linalg.norm(qdot - np.linalg.pinv(J) @ (J @ qdot)))
        speed = float(np.linalg.norm(qdot))
        rows.append({"t": float(t[i]), "mode": _MODE_LABELS[MODES[int(mode[i])]], "detA": d, "hadamard": h,
                     "authority": a, "mc_authority": a_mc, "margin": margin, "mc_margin": mc_margin,
                     "self_speed": self_speed, "self_share": self_speed / speed if speed > 0 else 0.0})
    return rows


def format_run_table(rows):
    """A Markdown table of :func:`scan_run`'s rows."""
    lines = ["| t (s) | mode | det A | hadamard | authority | MC authority | margin | MC margin | "
             "self-motion (rad/s) | share |", "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['t']:.3f} | {r['mode']} | {r['detA']:+.3e} | {r['hadamard']:+.2e} | "
                     f"{r['authority']:.3g} | {r['mc_authority']:.3g} | {r['margin']:.3g} | "
                     f"{r['mc_margin']:.3g} | {r['self_speed']:.3g} | {r['self_share']:.2f} |")
    return "\n".join(lines)
