"""A sweep of straight tip paths through or near the dynamic singularity, each run with the
paper's switching as the shipped scenarios set it and with the switching-free law.

Paths are drawn with a fixed seed: a start posture near the model's (each joint moved by at most
``spread`` rad), a direction (in the plane of the task for a planar task, anywhere in space
otherwise) and a length (0.5 to 1 times the model's path). A path is kept when the
pseudo-inverse follower on a still base (what every law does with the tip) reaches its goal
without a kinematic singularity and when it passes through or near the dynamic singularity:
``det A`` changes sign, or the reaction margin falls below a quarter of its value at the start.
Every kept path is then run by each law of the model's ``sweep.toml`` (:func:`sweep_laws`: the
settings and durations of shipped scenarios, only the path changed), metrics only.
"""

from __future__ import annotations

import json
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..emit.compiled import load_compiled
from ..errors import ModelFileError
from ..model import load_model
from ..paths import OUT_DIR, model_dir
from ..scenario import load_scenario
from .simulate import run_scenario

class SweepError(ModelFileError):
    """A model's ``sweep.toml`` is missing or does not name its laws as expected, or the model
    has too few paths that pass near its singularity."""


def sweep_laws(model_name):
    """The laws of a model's sweep, from ``models/<model>/sweep.toml``: per duration (a table) the
    ``(label, scenario)`` pairs in the file's order, and the label of the switching-free law (the
    scenario that runs ``sr`` everywhere; ``None`` if there is none)."""
    path = model_dir(model_name) / "sweep.toml"
    if not path.is_file():
        raise SweepError(f"{path} not found: a sweep needs, per duration, a table of labels and "
                             "scenarios (label = \"<scenario name>\")")
    try:
        table = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as e:
        raise SweepError(f"{path}: not TOML ({e})") from None
    laws, switching_free = {}, {}
    for duration, entries in table.items():
        if not isinstance(entries, dict) or not entries or not all(isinstance(v, str) for v in entries.values()):
            raise SweepError(f"{path}: [{duration}] must be a table of label = \"<scenario name>\"")
        laws[duration] = tuple((label, f"{model_name}/{name}") for label, name in entries.items())
        sr = [label for label, ref in laws[duration] if load_scenario(ref).params["outside_mode"] == "sr"]
        if len(sr) > 1:
            raise SweepError(f"{path}: [{duration}] has {len(sr)} switching-free laws ({sr}); expected at most one")
        switching_free[duration] = sr[0] if sr else None
    if not laws:
        raise SweepError(f"{path}: no duration (expected at least one table)")
    return laws, switching_free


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
        raise SweepError(f"{model_name}: only {len(paths)} of {count} paths through or near the dynamic "
                         f"singularity found in {max_tries} draws (expected {count}: ask for fewer paths)")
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
    """Draw the paths of a model and run every law of its ``sweep.toml`` on each.

    Returns
    -------
    dict
        ``model``, ``seed``, ``paths`` (start, direction, length, crossings, margin ratio, and per
        duration and law the run's metrics) and ``summary`` (:func:`summarise`). Also written to
        ``out_dir/sweep/<model>.json``.
    """
    laws_by_duration, switching_free = sweep_laws(model_name)
    paths = draw_paths(model_name, count, seed)
    folder = Path(out_dir) / "sweep"
    records = []
    for i, path in enumerate(paths):
        runs = {duration: {label: _run(template, f"sweep-{i:02d}-{duration}-{j}", path, folder)
                           for j, (label, template) in enumerate(laws)}
                for duration, laws in laws_by_duration.items()}
        records.append({"start": path.start.tolist(), "direction": path.direction.tolist(),
                        "length": path.length, "crossings": path.crossings, "margin_ratio": path.margin_ratio,
                        "runs": runs})
    result = {"model": model_name, "seed": seed, "paths": records, "summary": summarise(records, switching_free)}
    folder.mkdir(parents=True, exist_ok=True)
    (folder / f"{model_name}.json").write_text(json.dumps(result, indent=1) + "\n")
    return result


def summarise(records, switching_free):
    """Per duration and law, the paths completed; and for the switching-free law
    (``switching_free``: its label per duration, or ``None``), the paths some other law completes
    that it does not (``missed``) and the ones only it completes."""
    out = {}
    for duration in records[0]["runs"]:
        laws = list(records[0]["runs"][duration])
        done = {law: [i for i, r in enumerate(records) if completed(r["runs"][duration][law])] for law in laws}
        out[duration] = {"completed": {law: len(v) for law, v in done.items()}, "paths": len(records),
                         "switching_free": switching_free[duration]}
        if switching_free[duration] is not None:
            others = set().union(*(set(done[law]) for law in laws if law != switching_free[duration]))
            mine = set(done[switching_free[duration]])
            out[duration].update(missed=sorted(others - mine), only_switching_free=sorted(mine - others))
    return out


def format_markdown(result):
    """The sweep as Markdown: per duration a summary and a table of every path."""
    lines = [f"### {result['model']} ({len(result['paths'])} paths, seed {result['seed']})", ""]
    for duration, s in result["summary"].items():
        laws = list(s["completed"])
        compared = "" if s["switching_free"] is None else (
            f"; paths another law completes and the switching-free law does not: {s['missed'] or 'none'}; "
            f"completed by the switching-free law only: {s['only_switching_free'] or 'none'}")
        lines += [f"**{duration}**: completed " + ", ".join(f"{law} {s['completed'][law]}/{s['paths']}" for law in laws)
                  + compared + ".", "",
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
