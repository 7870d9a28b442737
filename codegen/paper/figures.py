"""Figures in the paper's style, drawn from the runtime's logs (PNG to look at, SVG for papers)."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
matplotlib.rcParams["svg.hashsalt"] = "fbm"  # the SVG's element ids from the figure, not at random
import matplotlib.pyplot as plt  # noqa: E402  (the backend must be chosen first)
import numpy as np  # noqa: E402

from ..emit.atomic import save_figure  # noqa: E402
from ..emit.compiled import load_compiled  # noqa: E402
from ..model import load_model  # noqa: E402

_STYLES = ({"color": "tab:red", "ls": "-"}, {"color": "tab:blue", "ls": "--"},
           {"color": "tab:green", "ls": ":"})
_SHADES = ("tab:red", "tab:blue", "tab:green")


def _label(run):
    return run.ref.split("/")[1]


def _shade(ax, runs):
    for run, colour in zip(runs, _SHADES):
        for a, b in run.windows():
            ax.axvspan(a, b, color=colour, alpha=0.12, lw=0)


def _plot(ax, runs, values, ylabel, scale=1.0, robust=False):
    """One panel: a quantity of every run; ``robust`` keeps a blow-up from hiding the rest."""
    shown = []
    for run, style in zip(runs, _STYLES):
        y = values(run)
        y = y if y.ndim == 2 else y[:, None]
        for j in range(y.shape[1]):
            ax.plot(run.t[: len(y)], scale * y[:, j], lw=0.9, label=_label(run) if j == 0 else None,
                    alpha=1.0 if y.shape[1] == 1 else 0.8, **style)
        shown.append(scale * y[np.isfinite(y)])
    if robust:
        lo, hi = np.percentile(np.concatenate(shown), [0.5, 99.5])
        pad = 0.15 * (hi - lo) if hi > lo else 1.0
        ax.set_ylim(lo - pad, hi + pad)
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3)
    _shade(ax, runs)


def _tip_velocity(run, axis):
    return np.gradient(run[f"tip_{axis}"], run.t)


def _finish(fig, axes, title):
    """Time axis on the bottom row, the runs' legend in the first panel, the title."""
    for ax in axes[-1]:
        ax.set_xlabel("time (s)")
    axes[0, 0].legend(loc="best", fontsize=8)
    fig.suptitle(title)
    fig.tight_layout()
    return fig


def planar_comparison(runs, title):
    """Figs. 5-8: planar runs overlaid, neighbourhoods shaded (red: first run, blue: second, green: third).

    Panels: manipulator momentum and base displacement; det A and beta = 1/det A; tip y error and
    tip x velocity; joint rates and torques.
    """
    model = load_model("planar3")
    fig, axes = plt.subplots(4, 2, figsize=(11, 11), sharex=True)
    with np.errstate(divide="ignore"):
        panels = [  # rows: (a) momentum, base; (b) det A, beta; (c) tip; (d) joints
            (lambda r: r["momentum_0"], "momentum $l_{bm}$ (N s)", 1.0, False),
            (lambda r: r["q_0"] - model.q_rest[0], "base displacement (mm)", 1e3, False),
            (lambda r: r["detA"], "det A (kg m$^3$)", 1.0, False),
            (lambda r: 1.0 / r["detA"], r"$\beta = 1/\det A$", 1.0, True),
            (lambda r: r["tip_1"] - r["tip_ref_1"], "tip error y (mm)", 1e3, True),
            (lambda r: _tip_velocity(r, 0), "tip velocity x (m/s)", 1.0, True),
            (lambda r: r.stack("v")[:, model.k:], "joint rates (rad/s)", 1.0, True),
            (lambda r: r.stack("tau"), "torques (N m)", 1.0, False),
        ]
        for ax, (values, ylabel, scale, robust) in zip(axes.ravel(), panels):
            _plot(ax, runs, values, ylabel, scale, robust)
    return _finish(fig, axes, title)


def jemrms_comparison(runs, d_max, title):
    """Fig. 11: JEMRMS runs overlaid (up to three): macro deflections, det A, tip, mini momentum."""
    model = load_model("jemrms_sfa")
    rest = model.q_rest
    fig, axes = plt.subplots(3, 2, figsize=(11, 9), sharex=True)
    panels = [
        (lambda r: r["q_1"] - rest[1], "macro joint 2 deflection (deg)", np.degrees(1.0)),
        (lambda r: r["q_2"] - rest[2], "macro joint 3 deflection (deg)", np.degrees(1.0)),
        (lambda r: r["detA"], "det A", 1.0),
        (lambda r: r.stack("tip") - r.stack("tip_ref")[:, :3], "tip error x, y, z (mm)", 1e3),
        (lambda r: r["tip_2"], "tip position z (m)", 1.0),
        (lambda r: r.stack("momentum"), "mini momentum y, z (N s)", 1.0),
    ]
    for ax, (values, ylabel, scale) in zip(axes.ravel(), panels):
        _plot(ax, runs, values, ylabel, scale)
    det_ax = axes[1, 0]
    for sign in (1, -1):
        det_ax.axhline(sign * d_max, color="k", ls=":", lw=0.8)
    det_ax.set_ylim(-8 * d_max, 12 * d_max)
    return _finish(fig, axes, title)


def _deflection_units(model):
    """Scale and unit of the base deflections: mm, deg, or SI when the base mixes both."""
    kinds = set(model.joint_kinds[: model.k])
    if kinds == {"prismatic"}:
        return 1e3, "mm"
    if kinds == {"revolute"}:
        return np.degrees(1.0), "deg"
    return 1.0, "m or rad"


def run_overview(runs, model, title):
    """Any model's runs overlaid (up to three), neighbourhoods shaded: the base deflections, the
    tip error, the singularity measure, the reaction margin, the joint rates and the torques."""
    scale, unit = _deflection_units(model)
    rest, k = model.q_rest, model.k
    fig, axes = plt.subplots(3, 2, figsize=(11, 8.5), sharex=True)
    panels = [
        (lambda r: r.stack("q")[:, :k] - rest[:k], f"base deflection ({unit})", scale, False),
        (lambda r: r.stack("tip") - r.stack("tip_ref")[:, :3], "tip error x, y, z (mm)", 1e3, True),
        (lambda r: r["detA"], "det A" if model.m + k == model.n else "det(A A^T)", 1.0, False),
        (lambda r: r["margin"], "reaction margin", 1.0, False),
        (lambda r: r.stack("v")[:, k:], "joint rates (rad/s or m/s)", 1.0, True),
        (lambda r: r.stack("tau"), "torques (N m or N)", 1.0, False),
    ]
    for ax, (values, ylabel, factor, robust) in zip(axes.ravel(), panels):
        _plot(ax, runs, values, ylabel, factor, robust)
    return _finish(fig, axes, title)


def _planar_kinematics(model):
    """Link lengths and the second joint's offset, read from the URDF (joint origins)."""
    pm = model.pin_model
    lengths = [pm.jointPlacements[pm.getJointId(j)].translation[0] for j in model.actuated_joints[1:]]
    tip = pm.frames[pm.getFrameId(model.ee_frame)].placement.translation[0]
    return np.array(lengths + [tip])


def singularity_snapshots(run, times, grid=241):
    """Fig. 4: the arm, the path and the dynamic-singularity locus at a few times of a planar run.

    The locus is the set of tip positions where ``det A = 0`` with the first joint fixed at its
    current angle (so it is centred at the second joint), from the generated ``detA`` and ``tip``.
    """
    model = load_model("planar3")
    f = load_compiled("planar3")
    det_map = f["detA"].map(grid * grid)
    lengths = _planar_kinematics(model)
    q_all = run.stack("q")
    fig, axes = plt.subplots(1, len(times), figsize=(3.2 * len(times), 3.4), sharey=True)
    angles = np.linspace(-np.pi, np.pi, grid)
    Q2, Q3 = np.meshgrid(angles, angles, indexing="ij")
    for ax, t in zip(np.atleast_1d(axes), times):
        i = min(np.searchsorted(run.t, t), len(run.t) - 1)
        q = q_all[i]
        batch = np.tile(q[:, None], (1, grid * grid))
        batch[2], batch[3] = Q2.ravel(), Q3.ravel()
        det = np.array(det_map(batch)).reshape(grid, grid)
        locus = plt.figure().add_subplot().contour(Q2, Q3, det, levels=[0.0]).allsegs[0]
        plt.close(plt.gcf())
        for seg in locus:
            pts = np.tile(q[:, None], (1, len(seg)))
            pts[2], pts[3] = seg[:, 0], seg[:, 1]
            xy = np.array(f["tip"].map(len(seg))(pts)[0])
            ax.plot(xy[0], xy[1], color="k", lw=1.6)
        _draw_arm(ax, q, lengths, model)
        reach = lengths.sum()
        th = np.linspace(0, np.pi, 200)
        ax.plot(q[0] + reach * np.cos(th), reach * np.sin(th), color="0.6", lw=0.8)
        x0 = run["tip_ref_0"][0]
        ax.plot([x0, x0 - model.path_length], [run["tip_ref_1"][0]] * 2, "k--", lw=0.8)
        ax.set_title(f"t = {run.t[i]:.2f} s", fontsize=9)
        ax.set_aspect("equal")
        ax.set_xlim(q[0] - 1.05 * reach, q[0] + 1.05 * reach)
        ax.set_ylim(-0.05, 1.05 * reach)
        ax.set_xlabel("x (m)")
    np.atleast_1d(axes)[0].set_ylabel("y (m)")
    fig.suptitle(f"{run.ref}: dynamic-singularity locus (bold), desired path (broken), workspace (grey)",
                 fontsize=9)
    fig.tight_layout()
    return fig


def _draw_arm(ax, q, lengths, model):
    angle, x, y = 0.0, q[0], 0.0
    xs, ys = [x], [y]
    for length, qi in zip(lengths, q[model.k:]):
        angle += qi
        x, y = x + length * np.cos(angle), y + length * np.sin(angle)
        xs.append(x)
        ys.append(y)
    ax.plot(xs, ys, "-o", color="tab:green", lw=1.5, ms=3)


def save(fig, path_stem):
    """Write ``<stem>.png`` and ``<stem>.svg``, the same bytes for the same figure (no date in the
    SVG, its ids fixed); return the PNG path."""
    path_stem.parent.mkdir(parents=True, exist_ok=True)
    png = path_stem.with_suffix(".png")
    save_figure(fig, png, dpi=110)
    save_figure(fig, path_stem.with_suffix(".svg"), metadata={"Date": None})
    plt.close(fig)
    return png
