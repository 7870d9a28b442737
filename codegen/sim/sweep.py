"""A sweep of straight tip paths through or near the dynamic singularity, each run with the
paper's switching as the shipped scenarios set it and with the switching-free law.

Paths are drawn with a fixed seed: a start posture near the model's (each joint moved by at most
``spread`` rad), a direction (in the plane of the task for a planar task, anywhere in space
otherwise) and a length (0.5 to 1 times the model's path). A path is kept when the
pseudo-inverse follower on a still base (what every law does with the tip) reaches its goal
without a kinematic singularity and when it passes through or near the dynamic singularity:
``det A`` changes sign, or the reaction margin falls below a quarter of its value at the start.
Every kept path is then run, with the paper's durations, by each law of :data:`LAWS` (the
shipped scenarios' settings, only the path changed), metrics only.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..emit.compiled import load_compiled
from ..model import load_model
from ..paths import OUT_DIR
from ..scenario import load_scenario
from .simulate import run_scenario

#: Per model: the durations (label, template scenario) and, per duration, the laws run on every
#: path (label, scenario whose settings are used). The paper's switching is the shipped scenarios'.
LAWS = {
    "planar3": {
        "slow": (("VS", "planar3/slow_vs"), ("VS off inside", "planar3/slow_vs_off"),
                 ("switching-free", "planar3/slow_sr")),
        "fast": (("VS off inside", "planar3/fast_vs_off"), ("MC inside", "planar3/fast_mc"),
                 ("switching-free", "planar3/fast_sr")),
    },
    "jemrms_sfa": {
        "paper": (("VS off inside (Sim. A)", "jemrms_sfa/sim_a"), ("MC 8-15 s, printed", "jemrms_sfa/sim_b_printed"),
                  ("MC 8-15 s, damped (ours)", "jemrms_sfa/sim_b"),
                  ("MC on the margin (ours)", "jemrms_sfa/sim_b_auto"), ("switching-free", "jemrms_sfa/sim_sr")),
    },
}
#: The label of the switching-free law in :data:`LAWS`.
SWITCHING_FREE = "switching-free"


@dataclass(frozen=True)
class TipPath:
    """One straight tip path: the arm's start posture, a unit direction, a length."""

    start: np.ndarray
    direction: np.ndarray
    length: float
    crossings: int
    margin_ratio: float


def follow(model, f, start, direction, length, steps=2000):
    """Follow a straight path from ``start`` with the pseudo-inverse of ``J_e`` on a still base.

    Returns the postures' ``det A``, reaction margin and smallest singular value of ``J_e``
    along it, and the final task error (``None`` where the follower left the path)."""
    from .scan import _pose, _task_error

    q = model.q_rest.copy()
    q[model.k:] = start
    p0, R0 = _pose(f, q)
    dets, margins, sigmas = [], [], []
    for step in range(steps + 1):
        measures = f["measures"](q)
        dets.append(float(measures[0]))
        margins.append(float(measures[4]))
        J = np.array(f["Je"](q))
        sigmas.append(float(np.linalg.svd(J, compute_uv=False)[-1]))
        if step == steps:
            break
        increment = np.linalg.pinv(J) @ _task_error(model, f, q, p0 + (step + 1) / steps * length * direction, R0)
        if not np.all(np.isfinite(increment)) or np.abs(increment).max() > 0.05:
            return None
        q[model.k:] += increment
    error = _task_error(model, f, q, p0 + length * direction, R0)
    return np.array(dets), np.array(margins), np.array(sigmas), float(np.abs(error).max())


def _path_axes(model):
    """The world axes a path may move along: the tip's position rows of the task, less those MC
    keeps when it does not keep them all (the re-parameterised MC needs the path orthogonal to the
    rows it tracks: on planar3 the tip's y, so paths along x, as the paper's)."""
    task = [r for r in model.task_rows if r < 3]
    kept = [i for i, c in enumerate("xyz") if c in model.control.mc_task]
    free = [r for r in task if r not in kept]
    return free or task


def draw_paths(model_name, count, seed=0, spread=0.4, max_tries=400):
    """``count`` paths of :func:`follow` that pass through or near the dynamic singularity."""
    model = load_model(model_name)
    f = load_compiled(model.name)
    rng = np.random.default_rng(seed)
    axes = _path_axes(model)
    nominal = float(f["measures"](model.q_rest)[4])
    paths = []
    for _ in range(max_tries):
        if len(paths) == count:
            break
        start = model.q_rest[model.k:] + rng.uniform(-spread, spread, model.n)
        d = np.zeros(3)
        d[axes] = rng.normal(size=len(axes))
        direction = d / np.linalg.norm(d)
        length = model.path_length * rng.uniform(0.5, 1.0)
        followed = follow(model, f, start, direction, length)
        if followed is None:
            continue
        dets, margins, sigmas, error = followed
        crossings = int(np.count_nonzero(np.sign(dets[:-1]) * np.sign(dets[1:]) < 0))
        ratio = float(margins.min() / margins[0])
        if (error < 1e-4 and sigmas.min() > 0.2 * sigmas[0] and margins[0] > 0.5 * nominal
                and (crossings > 0 or ratio < 0.25)):
            paths.append(TipPath(start, direction, float(length), crossings, ratio))
    if len(paths) < count:
        raise RuntimeError(f"{model_name}: only {len(paths)} of {count} paths found in {max_tries} tries")
    return paths


def _run(template, name, path, out_dir):
    scenario = load_scenario(template).with_params(
        name, path_direction=path.direction, path_length=path.length, initial_arm=path.start, log_every=0)
    m = run_scenario(scenario, out_dir=out_dir, progress=False)
    keep = ("status", "reason", "final_time", "max_base_deflection", "max_tip_error", "final_tip_error",
            "max_torque_ratio", "saturations", "mode_switches")
    return {key: m[key] for key in keep}


def completed(run):
    """A run that ends its motion: completed, final tip error under 1 mm."""
    return run["status"] == "completed" and run["final_tip_error"] < 1e-3


def sweep(model_name, count=20, seed=0, out_dir=OUT_DIR):
    """Draw the paths of a model and run every law of :data:`LAWS` on each.

    Returns
    -------
    dict
        ``model``, ``seed``, ``paths`` (start, direction, length, crossings, margin ratio, and per
        duration and law the run's metrics) and ``summary`` (per duration and law: paths
        completed; and whether the switching-free law completes every path some paper law
        completes). Also written to ``out_dir/sweep/<model>.json``.
    """
    paths = draw_paths(model_name, count, seed)
    folder = Path(out_dir) / "sweep"
    records = []
    for i, path in enumerate(paths):
        runs = {duration: {label: _run(template, f"sweep-{i:02d}-{duration}-{j}", path, folder)
                           for j, (label, template) in enumerate(laws)}
                for duration, laws in LAWS[model_name].items()}
        records.append({"start": path.start.tolist(), "direction": path.direction.tolist(),
                        "length": path.length, "crossings": path.crossings, "margin_ratio": path.margin_ratio,
                        "runs": runs})
    result = {"model": model_name, "seed": seed, "paths": records, "summary": summarise(records)}
    folder.mkdir(parents=True, exist_ok=True)
    (folder / f"{model_name}.json").write_text(json.dumps(result, indent=1) + "\n")
    return result


def summarise(records):
    """Per duration and law, the paths completed; and for the switching-free law, the paths some
    paper law completes that it does not (``missed``) and the ones only it completes."""
    out = {}
    for duration in records[0]["runs"]:
        laws = list(records[0]["runs"][duration])
        done = {law: [i for i, r in enumerate(records) if completed(r["runs"][duration][law])] for law in laws}
        others = set().union(*(set(done[law]) for law in laws if law != SWITCHING_FREE))
        mine = set(done[SWITCHING_FREE])
        out[duration] = {"completed": {law: len(v) for law, v in done.items()},
                         "missed": sorted(others - mine), "only_switching_free": sorted(mine - others),
                         "paths": len(records)}
    return out


def format_markdown(result):
    """The sweep as Markdown: per duration a summary and a table of every path."""
    lines = [f"### {result['model']} ({len(result['paths'])} paths, seed {result['seed']})", ""]
    for duration, s in result["summary"].items():
        laws = list(s["completed"])
        lines += [f"**{duration}**: completed " + ", ".join(f"{law} {s['completed'][law]}/{s['paths']}" for law in laws)
                  + f"; paths a paper law completes and the switching-free law does not: {s['missed'] or 'none'}; "
                  f"completed by the switching-free law only: {s['only_switching_free'] or 'none'}.", "",
                  "| path | crossings | margin min/start | " + " | ".join(laws) + " |",
                  "|---|---|---|" + "---|" * len(laws)]
        for i, r in enumerate(result["paths"]):
            cells = [_cell(r["runs"][duration][law]) for law in laws]
            lines.append(f"| {i} | {r['crossings']} | {r['margin_ratio']:.2f} | " + " | ".join(cells) + " |")
        lines.append("")
    return "\n".join(lines)


def _cell(run):
    if not completed(run):
        return f"{run['status']} {run['final_time']:.2f} s"
    return (f"{max(run['max_base_deflection']):.2g} / {run['max_tip_error'] * 1e3:.2g} mm / "
            f"{run['max_torque_ratio']:.2f}")
