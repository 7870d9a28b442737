"""Campaigns: a grid or a Monte Carlo over scenarios (each a law on a path) and the distributions
of their parameters, every run the C SIL, on the Dask engine (:mod:`codegen.sim.engine`).

A campaign file (docs/campaigns.md has the format)::

    description = "..."
    scenarios = ["planar3/slow_vs", "planar3/slow_sr"]   # one model
    seed = 1
    runs = 200                 # draws (per grid point); every draw is run with every scenario
    log_every = 0              # optional: 0 keeps metrics only (the default)

    [parameters]               # drawn per draw, the same draw for every scenario
    plant_mass_scale = {uniform = [0.9, 1.1]}      # each entry of a list independently
    sensor_base_noise = {value = 1e-5}

    [grid]                     # optional: every combination, `runs` draws at each
    kvs = [[5.0], [10.0]]

Draw ``i`` takes its numbers from ``numpy.random.default_rng([seed, i])`` in a fixed order (the
sensor seed, then the parameters by name), so the same file gives the same runs on any cluster
and in any order. Results: ``<out>/campaigns/<name>/runs.parquet`` (one row per run: its
parameters, seed, status and metrics) and ``summary.json``, both written whole (temporary file,
then rename); a campaign stopped by Ctrl-C writes the runs that finished and records the others
as ``cancelled`` (docs/campaigns.md, "Stopping a campaign").
"""

from __future__ import annotations

import itertools
import json
import math
import signal
import tempfile
import time
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..emit.atomic import write_file, write_text
from ..errors import Interrupted, ModelError
from ..interrupts import deferred_interrupts
from ..paths import OUT_DIR, relative, shown
from ..scenario import load_scenario, render_params
from .sweep import completed

#: Keys of a campaign file, and those it may leave out.
_TOP = {"description", "scenarios", "seed", "runs", "log_every", "parameters", "grid"}
_TOP_OPTIONAL = {"log_every", "parameters", "grid", "runs"}
#: The distributions of ``[parameters]`` and what each takes.
_DISTRIBUTIONS = {"value": "a number or a list", "uniform": "[low, high]", "normal": "[mean, std]",
                  "choice": "a list of values"}
#: Times a run is tried on its worker before it is recorded as failed.
RUN_ATTEMPTS = 2
#: Metrics kept per run (the SIL's JSON), and the metric columns added from them.
METRICS = ("status", "reason", "final_time", "max_base_deflection", "max_tip_error", "final_tip_error",
           "max_torque_ratio", "saturations", "input_faults", "output_faults", "mode_switches", "wall_time")


class CampaignError(ModelError):
    """A campaign file is missing, malformed or asks for something that cannot run."""


@dataclass(frozen=True)
class Campaign:
    """A validated campaign: its scenarios (loaded), distributions, grid, seed and draws."""

    name: str
    path: Path
    description: str
    scenarios: tuple
    seed: int
    runs: int
    log_every: int
    parameters: dict
    grid: dict
    text: str

    @property
    def model(self):
        return self.scenarios[0].model


def _fail(path, message):
    raise CampaignError(f"campaign {relative(path)}: {message}")


def load_campaign(path):
    """Read and validate a campaign file; every problem is a :class:`CampaignError` that says what
    was wrong and what was expected."""
    path = Path(path)
    if not path.is_file():
        raise CampaignError(f"campaign file not found: {path}")
    text = path.read_text()
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        _fail(path, f"malformed TOML: {e}")
    unknown = sorted(set(doc) - _TOP)
    if unknown:
        _fail(path, f"unknown key {unknown[0]!r}; expected {sorted(_TOP)}")
    missing = sorted(_TOP - _TOP_OPTIONAL - set(doc))
    if missing:
        _fail(path, f"missing key {missing[0]!r}")
    if not isinstance(doc["description"], str):
        _fail(path, "description must be a string")
    refs = doc["scenarios"]
    if not isinstance(refs, list) or not refs or not all(isinstance(r, str) for r in refs):
        _fail(path, f"scenarios must be a non-empty list of '<model>/<name>', got {refs!r}")
    if len(set(refs)) != len(refs):
        _fail(path, "scenarios lists a scenario twice")
    try:
        scenarios = tuple(load_scenario(r) for r in refs)
    except ModelError as e:
        _fail(path, str(e))
    if len({s.model.name for s in scenarios}) != 1:
        _fail(path, f"the scenarios must be of one model, got {sorted({s.model.name for s in scenarios})}")
    seed = _int(path, doc, "seed", 0, 2**32 - 1)
    runs = _int(path, doc, "runs", 1, 1_000_000) if "runs" in doc else 1
    log_every = _int(path, doc, "log_every", 0, 1_000_000) if "log_every" in doc else 0
    parameters = _table(path, doc, "parameters")
    grid = _table(path, doc, "grid")
    campaign = Campaign(name=path.stem, path=path, description=doc["description"], scenarios=scenarios, seed=seed,
                        runs=runs, log_every=log_every, parameters=parameters, grid=grid, text=text)
    for key, spec in parameters.items():
        _check_distribution(campaign, key, spec)
    for key, values in grid.items():
        if key in parameters:
            _fail(path, f"{key} is in both [parameters] and [grid]")
        if not isinstance(values, list) or not values:
            _fail(path, f"[grid].{key} must be a non-empty list of values, got {values!r}")
        _check_key(campaign, "grid", key)
    for draw in _draws(campaign, limit=1):  # every scenario takes a draw: ranges checked before any run
        for scenario in scenarios:
            _with_draw(campaign, scenario, draw)
    return campaign


def _int(path, doc, key, low, high):
    value = doc[key]
    if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
        _fail(path, f"{key} must be an integer in [{low}, {high}], got {value!r}")
    return value


def _table(path, doc, key):
    value = doc.get(key, {})
    if not isinstance(value, dict):
        _fail(path, f"[{key}] must be a table")
    return value


def _check_key(campaign, section, key):
    params = campaign.scenarios[0].params
    if key not in params or key == "model":
        _fail(campaign.path, f"unknown parameter [{section}].{key}; expected one of "
                             f"{sorted(k for k in params if k != 'model')}")


def _check_distribution(campaign, key, spec):
    _check_key(campaign, "parameters", key)
    if not isinstance(spec, dict) or len(spec) != 1 or next(iter(spec)) not in _DISTRIBUTIONS:
        forms = ", ".join(f"{{{k} = {v}}}" for k, v in _DISTRIBUTIONS.items())
        _fail(campaign.path, f"[parameters].{key} must be one of {forms}; got {spec!r}")
    kind, arg = next(iter(spec.items()))
    if kind in ("uniform", "normal"):
        if (not isinstance(arg, list) or len(arg) != 2
                or not all(isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) for x in arg)):
            _fail(campaign.path, f"[parameters].{key}: {kind} takes {_DISTRIBUTIONS[kind]}, got {arg!r}")
        if (kind == "uniform" and arg[0] > arg[1]) or (kind == "normal" and arg[1] < 0):
            _fail(campaign.path, f"[parameters].{key}: {kind} needs {'low <= high' if kind == 'uniform' else 'std >= 0'}, "
                                 f"got {arg!r}")
    if kind == "choice" and (not isinstance(arg, list) or not arg):
        _fail(campaign.path, f"[parameters].{key}: choice takes a non-empty list, got {arg!r}")


def _sample(rng, kind, arg, template):
    """One value of a distribution, shaped like the scenario's value ``template``."""
    shape = np.shape(template)
    if kind == "value":
        return np.broadcast_to(np.asarray(arg, float), shape).copy() if shape else arg
    if kind == "choice":
        return arg[int(rng.integers(len(arg)))]
    if kind == "uniform":
        x = rng.uniform(arg[0], arg[1], size=shape or None)
    else:  # normal, cut at three standard deviations
        x = np.clip(rng.normal(arg[0], arg[1], size=shape or None), arg[0] - 3 * arg[1], arg[0] + 3 * arg[1])
    return np.asarray(x, float) if shape else float(x)


def _grid_points(campaign):
    keys = sorted(campaign.grid)
    return [dict(zip(keys, values)) for values in itertools.product(*(campaign.grid[k] for k in keys))]


def _draws(campaign, limit=None):
    """Every draw: ``(grid point index, draw index, seed, {parameter: value})``."""
    template = campaign.scenarios[0].params
    out = []
    for g, point in enumerate(_grid_points(campaign)):
        for i in range(campaign.runs if limit is None else min(limit, campaign.runs)):
            rng = np.random.default_rng([campaign.seed, g, i])
            seed = int(rng.integers(0, 1_000_000_000))
            values = {"sensor_seed": seed}
            for key in sorted(campaign.parameters):
                kind, arg = next(iter(campaign.parameters[key].items()))
                values[key] = _sample(rng, kind, arg, template[key])
            values.update(point)
            out.append((g, i, int(values["sensor_seed"]), values))
    return out


def _with_draw(campaign, scenario, draw):
    g, i, _, values = draw
    name = f"{scenario.name}-g{g:03d}-{i:05d}"
    try:
        return scenario.with_params(name, log_every=campaign.log_every, **values)
    except ModelError as e:
        _fail(campaign.path, f"draw {i} of grid point {g} for {scenario.ref}: {e}")


def run_specs(campaign, out_dir=OUT_DIR):
    """The tasks of a campaign: per scenario and draw, the run's id, parameters and the rendered
    parameter file the worker runs."""
    from ..emit.compiled import load_manifest

    check_build_once(campaign.model)
    digest = load_manifest(campaign.model.name)["code_digest"]
    logs = results_dir(campaign, out_dir) / "logs" if campaign.log_every else None
    specs = []
    for draw in _draws(campaign):
        for scenario in campaign.scenarios:
            s = _with_draw(campaign, scenario, draw)
            specs.append({"run": s.name, "scenario": scenario.ref, "law": scenario.name, "grid_point": draw[0],
                          "draw": draw[1], "seed": draw[2], "model": s.model.name, "code_digest": digest,
                          "params_text": render_params(s), "log_prefix": str(logs / s.name) if logs else None,
                          "values": {k: draw[3][k] for k in sorted(draw[3])}})
    return specs


#: The models whose SIL build this process has checked (:func:`check_build_once`).
_CHECKED = set()


def check_build_once(model):
    """Refuse a SIL executable that is missing or stale (:func:`codegen.sim.simulate.check_build`),
    once per process and model: on the client before any run, and on each worker before its first."""
    from .simulate import check_build, sil_executable

    if model.name not in _CHECKED:
        check_build(sil_executable(model.name), model)
        _CHECKED.add(model.name)


def execute_run(spec):
    """Run one campaign run with the SIL (on a worker); its metrics. Raises on a failure, which
    :func:`run_chunk` tries once more and then records as failed."""
    from ..errors import BuildError
    from ..model import load_model
    from .simulate import run_sil

    if spec["model"] not in _CHECKED:
        check_build_once(load_model(spec["model"]))
    with tempfile.TemporaryDirectory(prefix="fbm-run-") as tmp:
        params_file = Path(tmp) / "run.params"
        params_file.write_text(spec["params_text"])
        prefix = Path(spec["log_prefix"]) if spec["log_prefix"] else Path(tmp) / "run"
        prefix.parent.mkdir(parents=True, exist_ok=True)
        metrics = run_sil(spec["model"], params_file, prefix, label=spec["run"])
    if metrics["code_digest"] != spec["code_digest"]:
        raise BuildError(f"this worker's build of {spec['model']} has code digest {metrics['code_digest']}, "
                          f"the campaign's {spec['code_digest']}: rebuild it (`make runtime`)")
    return {key: metrics[key] for key in METRICS}


def _record(spec, metrics, status, error=""):
    """One row of the results: the run, its parameters, its status (``ok``; ``failed`` with the
    error; ``cancelled``, not run, with the reason) and its metrics (the SIL's ``status`` is the
    row's ``outcome``; none but a run's that ran)."""
    m = metrics or {}
    row = {key: spec[key] for key in ("run", "scenario", "law", "grid_point", "draw", "seed")}
    row.update(status=status, error=error)
    for key in METRICS:
        row["outcome" if key == "status" else key] = m.get(key)
    deflection = m.get("max_base_deflection")
    row["peak_deflection"] = float(max(deflection)) if deflection else None
    row["success"] = bool(metrics is not None and completed(m))
    for key, value in spec["values"].items():
        row[f"p.{key}"] = np.asarray(value, float).ravel().tolist() if np.ndim(value) else value
    return row


def run_chunk(specs):
    """The engine's task (on a worker): the runs of a chunk one after the other, each run again once
    if it fails and then recorded as failed with its error (``attempts``: 1 or 2); a chunk whose
    worker dies is the engine's to retry."""
    rows = []
    for spec in specs:
        for attempt in range(1, RUN_ATTEMPTS + 1):
            try:
                row = _record(spec, execute_run(spec), "ok")
                break
            except Exception as e:  # the run's own error (the SIL refused it or failed): recorded
                error = f"{type(e).__name__}: {e}"
        else:
            row = _failed(spec, error)
        row["attempts"] = attempt
        rows.append(row)
    return rows


def _failed(spec, message):
    return _record(spec, None, "failed", message)


def _chunk_not_run(chunk, status, message):
    """The rows of a chunk that has no result of its own (``attempts`` unknown): ``failed`` (its
    workers died) or ``cancelled`` (the campaign was stopped before it ended)."""
    return [dict(_record(spec, None, status, message), attempts=None) for spec in chunk]


def _chunk_failed(chunk, message):
    return _chunk_not_run(chunk, "failed", message)


def chunks(specs, workers, largest=16, smallest=2):
    """The specs in chunks of consecutive runs that shrink towards the end (guided self-scheduling):
    each takes a quarter of a worker's share of the runs not yet chunked, ``left // (2 *
    workers)``, at most ``largest`` and at least ``smallest`` runs (the last chunk may have fewer).
    A task costs the engine a few milliseconds of CPU (about 6 ms measured on 2 cores, half a run
    of the planar3 campaigns), so the chunks are large while many runs are left; the last ones are
    small, so the workers end close together instead of one waiting for the other's last chunk
    (docs/campaigns.md, "Throughput"). At most ``largest``: a killed worker's chunk is run again
    whole, and an interrupted campaign loses the chunks that were running."""
    out, start = [], 0
    while start < len(specs):
        left = len(specs) - start
        size = min(left, max(smallest, min(largest, left // (2 * max(workers, 1)))))
        out.append(specs[start:start + size])
        start += size
    return out


def results_dir(campaign, out_dir=OUT_DIR):
    return Path(out_dir) / "campaigns" / campaign.name


class CampaignInterrupted(Interrupted):
    """A campaign stopped by Ctrl-C or a stop signal: its finished runs written (if any finished),
    the others recorded as cancelled; ``detail`` says how many and where."""


def run_campaign(campaign, client, out_dir=OUT_DIR, progress=True, on_result=None):
    """Run every run of a campaign on a Dask client and write its results.

    Returns
    -------
    (pandas.DataFrame, dict)
        One row per run (sorted by run id) and the summary (:func:`summarise`).

    Raises
    ------
    CampaignInterrupted
        Ctrl-C or a stop signal came during the runs: the runs that finished (their results had
        reached this process) are written with the others as ``cancelled`` rows, the summary
        marked ``interrupted``; nothing is written if no run finished. The writing is not cut
        short by a further signal (:func:`codegen.interrupts.deferred_interrupts`).
    """
    from .engine import TasksInterrupted, run_tasks

    specs = run_specs(campaign, out_dir)
    workers = len(client.scheduler_info()["workers"])
    parts = chunks(specs, workers)
    start = time.perf_counter()
    try:
        done, stop = run_tasks(client, run_chunk, parts, _chunk_failed, progress=progress, on_result=on_result,
                               weight=len), None
    except TasksInterrupted as e:
        done, stop = e.results, e
    with deferred_interrupts(redeliver=stop is None):
        if stop is not None:
            why = f"cancelled: the campaign was stopped by {signal.Signals(stop.signum).name}"
            done = [rows if rows is not None else _chunk_not_run(part, "cancelled", why) for rows, part in zip(done, parts)]
        frame, summary = _results(campaign, done, stop is not None, time.perf_counter() - start, workers)
        if stop is None or summary["finished"]:
            write_results(campaign, frame, summary, out_dir)
    if stop is not None:
        raise CampaignInterrupted(stop.signum, _interrupted_detail(campaign, summary, out_dir))
    return frame, summary


def _results(campaign, done, interrupted, elapsed, workers):
    """The frame of every run and the summary, with the timing."""
    import pandas as pd

    frame = pd.DataFrame([row for rows in done for row in rows]).sort_values("run", ignore_index=True)
    summary = summarise(campaign, frame, interrupted)
    summary["timing"] = {"wall_time": elapsed, "workers": workers, "sil_time": float(frame["wall_time"].fillna(0).sum())}
    return frame, summary


def _interrupted_detail(campaign, summary, out_dir):
    if not summary["finished"]:
        return f"campaign {campaign.name}: no run had finished; nothing written"
    return (f"campaign {campaign.name}: {summary['finished']} of {summary['runs']} runs finished, written to "
            f"{shown(results_dir(campaign, out_dir))}/ (the other {summary['runs'] - summary['finished']} "
            "recorded as cancelled)")


def plant_weights(model):
    """Per drawn plant scale the report plots success against (a family), the weight of each of
    its entries in the family's error ``sum_i w_i (s_i - 1)`` (:func:`codegen.paper.campaigns.
    family_error`).

    Masses and inertias: the bodies' shares of the mass matrix's diagonal at the start posture
    (``q_rest``), through the body's mass (``m_b |J_c,b e_j|^2``, its centre of mass's Jacobian)
    and through its rotational inertia (``(J_w,b e_j)^T I_b J_w,b e_j``), each over ``M_jj`` and
    averaged over the coordinates ``j``. The error is then the mean relative change of ``M_jj``,
    the inertia each coordinate sees, that the family's scales make (exactly: ``M`` is linear in a
    body's mass and inertia about its fixed centre of mass), unit-free with prismatic and revolute
    coordinates together; a body that does not rotate (planar3's base) weighs nothing through its
    inertia, a massless one nothing through its mass. The bodies in the order of the plant vector,
    one per joint, as ``fd_param`` reads them. Stiffness and damping of the base, damping of the
    joints: ``1 / count`` each (the mean scale error: each a spring or damper of its own)."""
    import pinocchio as pin

    pm, data = model.pin_model, model.pin_model.createData()
    diagonal = np.diag(pin.crba(pm, data, model.q_rest))
    pin.computeJointJacobians(pm, data, model.q_rest)
    through_mass, through_inertia = [], []
    for joint in range(1, model.nv + 1):
        body, jacobian = pm.inertias[joint], pin.getJointJacobian(pm, data, joint, pin.ReferenceFrame.LOCAL)
        linear, angular = jacobian[:3] - pin.skew(body.lever) @ jacobian[3:], jacobian[3:]
        through_mass.append(float(np.mean(body.mass * (linear ** 2).sum(axis=0) / diagonal)))
        through_inertia.append(float(np.mean(np.einsum("ij,ik,kj->j", angular, body.inertia, angular) / diagonal)))
    return {"plant_mass_scale": through_mass, "plant_inertia_scale": through_inertia,
            "plant_stiffness_scale": [1.0 / model.k] * model.k, "plant_damping_scale": [1.0 / model.k] * model.k,
            "plant_joint_damping_scale": [1.0 / model.n] * model.n}


def _p95(values):
    values = [v for v in values if v is not None and math.isfinite(v)]
    return float(np.percentile(values, 95)) if values else None


def summarise(campaign, frame, interrupted=False):
    """Per scenario: the runs that finished (ran, or failed in the engine) and those cancelled by an
    interruption, the failed runs, the runs that completed their motion, successes (completed,
    final tip error under 1 mm) and their rate, breakdowns, the 95th percentiles of the peak base
    deflection and of the largest tip error over the runs that ran. Over the campaign: its runs
    (every row), those that finished, whether it was interrupted, and the model's
    :func:`plant_weights` (the report's plots read the drawn plants with them)."""
    per = {}
    for scenario in campaign.scenarios:
        rows = frame[frame["scenario"] == scenario.ref]
        ran = rows[rows["status"] == "ok"]
        cancelled = int((rows["status"] == "cancelled").sum())
        per[scenario.ref] = {"runs": int(len(rows)) - cancelled, "cancelled": cancelled,
                             "failed": int((rows["status"] == "failed").sum()),
                             "completed": int((ran["outcome"] == "completed").sum()),
                             "successes": int(ran["success"].sum()),
                             "success_rate": float(ran["success"].mean()) if len(ran) else None,
                             "breakdowns": int((ran["outcome"] == "breakdown").sum()),
                             "p95_peak_deflection": _p95(ran["peak_deflection"].tolist()),
                             "p95_max_tip_error": _p95(ran["max_tip_error"].tolist())}
    return {"campaign": campaign.name, "file": relative(campaign.path), "description": campaign.description,
            "model": campaign.model.name, "seed": campaign.seed, "draws": campaign.runs,
            "grid_points": len(_grid_points(campaign)), "runs": int(len(frame)),
            "finished": sum(s["runs"] for s in per.values()), "interrupted": bool(interrupted), "scenarios": per,
            "plant_weights": plant_weights(campaign.model)}


def write_results(campaign, frame, summary, out_dir=OUT_DIR):
    """``runs.parquet`` and ``summary.json`` under ``<out>/campaigns/<name>/``, each whole, the two
    with the stop signals held back (a Ctrl-C between them would leave a pair of two campaigns)."""
    folder = results_dir(campaign, out_dir)
    folder.mkdir(parents=True, exist_ok=True)
    with deferred_interrupts():
        write_file(folder / "runs.parquet", lambda f: frame.to_parquet(f, index=False), mode="wb")
        write_text(folder / "summary.json", json.dumps(summary, indent=1) + "\n")
    return folder


def load_results(folder):
    """The rows and the summary of a campaign written by :func:`write_results`."""
    import pandas as pd

    folder = Path(folder)
    return pd.read_parquet(folder / "runs.parquet"), json.loads((folder / "summary.json").read_text())


def format_summary(summary):
    """The summary as a plain-text table."""
    lines = [f"campaign {summary['campaign']} ({summary['model']}, {summary['runs']} runs, seed {summary['seed']})"
             + (f", interrupted: {summary['finished']} finished" if summary["interrupted"] else ""),
             f"  {'scenario':28s} {'runs':>5s} {'failed':>6s} {'completed':>9s} {'success':>8s} {'p95 defl.':>10s} "
             f"{'p95 tip err':>11s}"]
    for ref, s in summary["scenarios"].items():
        rate = "-" if s["success_rate"] is None else f"{100 * s['success_rate']:.1f} %"
        lines.append(f"  {ref:28s} {s['runs']:5d} {s['failed']:6d} {s['completed']:9d} {rate:>8s} "
                     f"{_g(s['p95_peak_deflection']):>10s} {_g(s['p95_max_tip_error']):>11s}")
    return "\n".join(lines)


def _g(x):
    return "-" if x is None else f"{x:.3g}"
