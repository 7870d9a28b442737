"""Linearised stability analysis along a logged run: every frozen point in every mode, the
self-motion of VS with and without ``K_L``, the switching points; the JSON and the figures."""

from __future__ import annotations

import json
import math
import time
from pathlib import Path

import control
import numpy as np

from . import lmi, plots
from ..contract import MODES, gain_slices
from ..emit.atomic import write_text
from ..paths import OUT_DIR
from .linear import closed_loop
from .modal import GROUPS, MARGINAL_REL, modal_analysis
from .points import DEFAULT_POINTS, Points, first_exit_row, select_rows, switching_rows, valid_rows

#: A base mode is "poorly damped" below this damping ratio.
DEFAULT_ZETA_MIN = 0.01


def _finite(sys):
    """Whether a linearisation is finite (gains such as ``kp = 1e308`` overflow it)."""
    return bool(np.isfinite(sys.A).all() and np.isfinite(sys.B).all())


def _linearize(loop, *args, **kwargs):
    """:meth:`ClosedLoop.linearize`, quietly: an overflow shows as a loop that is not finite."""
    with np.errstate(over="ignore", invalid="ignore"):
        return loop.linearize(*args, **kwargs)


def _point_record(loop, op, gains, zeta_min):
    """The frozen loops of every mode at a point; ``None`` where one is not finite."""
    rec = {"t": op.t, "row": op.row, "mode": op.mode, "detA": op.detA,
           "beta": (1.0 / op.detA) if op.detA != 0 else None, "modes": {}}
    for mode in MODES:
        sys, info = _linearize(loop, mode, op.q, op.v, op.ref, op.mom_hold, gains, op.vdot_b, details=True)
        if not _finite(sys):
            return None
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
        sys, info = _linearize(loop, "vs", op.q, op.v, op.ref, op.mom_hold, g, op.vdot_b, details=True)
        if not _finite(sys):
            rec[key] = None
            continue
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


def _frozen_growth(points):
    """Per group of poles, along the run in the logged mode: the largest real part and
    ``G = exp(integral of max(Re, 0) dt)``, what the frozen loop's worst pole would amplify a
    perturbation by if it held its frozen value at every instant (a marginal pole counts as 0).
    Not a proof of instability or of stability: a measure of how much and how long the frozen
    loop is unstable (docs/analysis.md)."""
    if len(points) < 2:
        return None
    t = np.array([p["t"] for p in points])
    out = {}
    for g in GROUPS:
        re = np.array([_active(p)["abscissa_by_group"][g] or 0.0 for p in points])
        tol = np.array([_active(p)["marginal_tol"] for p in points])
        integral = float(np.trapezoid(np.where(re > tol, re, 0.0), t))
        out[g] = {"max_re": float(re.max()), "integral": integral, "factor": growth_factor(integral)}
    return out


def growth_factor(integral):
    """``exp(integral)``, or ``None`` beyond a double's range (JSON has no infinity)."""
    return math.exp(integral) if integral < 700.0 else None


def format_growth(x):
    """The frozen growth factor as text; past a double's range (stored as null) as e^integral."""
    return f"{x['factor']:.3g}" if x["factor"] is not None else f"e^{x['integral']:.4g}"


def _active(point):
    return point["modes"][point["mode"]]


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
    (``after``), each with its own reference and held momentum; ``None`` where a loop is not
    finite."""
    started = time.perf_counter()
    A, per_mode = {}, {}
    for mode, op in ((from_mode, before), (to_mode, after)):
        sys, info = _linearize(loop, mode, op.q, op.v, op.ref, op.mom_hold, gains, op.vdot_b, details=True)
        if not _finite(sys):
            return None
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


def _logged_run(ref, log_dir, simulate):
    """The scenario and its log (run first with ``simulate``); a log that the current generated
    code did not write is refused (:class:`codegen.errors.LogError`)."""
    from ..emit.compiled import load_manifest
    from ..errors import LogError
    from ..logs import load_run, stale_reason
    from ..scenario import load_scenario

    scenario = load_scenario(ref)
    if simulate:
        from ..sim.simulate import run_scenario

        run_scenario(scenario.ref, out_dir=log_dir, progress=False)
    run = load_run(scenario.ref, log_dir)
    reason = stale_reason(run, load_manifest(scenario.model.name))
    if reason:
        raise LogError(reason)
    return scenario, run


def _run_summary(scenario, run):
    m, p = run.metrics, scenario.params
    return {"status": m.get("status"), "reason": m.get("reason"), "final_time": m.get("final_time"),
            "t_in": m.get("t_in"), "t_out": m.get("t_out"),
            "neighbourhood": [[float(a), float(b)] for a, b in run.windows()],
            "inside_mode": p["inside_mode"], "d_max": p["d_max"], "enter": p["enter"], "exit": p["exit"]}


def _frequency_responses(recs, run, bode_times, k):
    """Frequency responses at chosen points, every mode."""
    out = []
    for i in _bode_points(recs, run, bode_times) if recs else []:
        rec = recs[i]
        wn = [p["wn"] for m in MODES for p in rec["modes"][m]["base"] if p["wn"] > 0]
        lo, hi = (min(wn) / 30.0, max(wn) * 30.0) if wn else (1e-2, 1e3)
        omega = np.logspace(np.log10(lo), np.log10(hi), 300)
        out.append({"t": rec["t"], "row": rec["row"], "active": rec["mode"], "detA": rec["detA"],
                    "modes": {m: dict(_bode(rec["modes"][m]["_sys"], k, omega),
                                      unstable=rec["modes"][m]["unstable"]) for m in MODES}})
    return out


def _switching_points(loop, pts, run, gains, rates):
    """The two modes frozen where the supervisor switched (both rows valid)."""
    out = []
    valid = set(valid_rows(run).tolist())
    for row, from_mode, to_mode in switching_rows(run):
        if row - 1 not in valid or row not in valid:
            continue
        rec = _switching_record(loop, pts[row - 1], pts[row], gains(row), from_mode, to_mode, rates)
        if rec is None:
            continue
        rec["kind"] = "entry" if from_mode == "vs" else "exit"
        out.append(rec)
    return out


def _figures(result, folder, root):
    stem = folder / result["scenario"]
    made = {"poles": plots.pole_migration(result, f"{stem}_poles"),
            "damping": plots.damping(result, f"{stem}_damping"),
            "bode": plots.bode(result, f"{stem}_bode"),
            "self": plots.self_motion(result, f"{stem}_self")}
    return {key: Path(path).relative_to(root).as_posix() for key, path in made.items()}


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
    started = time.perf_counter()
    out_dir = Path(out_dir)
    scenario, run = _logged_run(ref, Path(log_dir) if log_dir is not None else out_dir, simulate)
    model = scenario.model
    loop = closed_loop(model)
    pts = Points(run)
    k_l = gain_slices(model)["kl"]

    start = scenario.law_gains(start_margin=float(run["margin"][0]))  # the margin ctl_init latched

    def gains(row):  # the scenario's gains with the K_L the runtime gave the law at that row
        g = start.copy()
        g[k_l] = pts.kl[row]
        return g

    selected = select_rows(run, points)
    recs = [rec for rec in (_point_record(loop, pts[r], gains(r), zeta_min) for r in selected) if rec is not None]
    rows = [rec["row"] for rec in recs]
    kl = scenario.params["kl"] if scenario.params["kl"] > 0 else None
    exit_row = first_exit_row(run)
    self_motion = [_self_motion_record(loop, pts[r], gains(r), kl, r, exit_row) for r in rows]
    result = {
        "ref": scenario.ref, "model": model.name, "scenario": scenario.name,
        "description": scenario.description, "code_digest": run.metrics["code_digest"],
        "run": _run_summary(scenario, run),
        "linearisation": {
            "states": loop.state_names, "inputs": loop.input_names, "outputs": loop.output_names,
            "base_acceleration": model.control.base_acceleration,
            "frozen": "reference (p_d, R_d, V_d, Vdot_d) and held momentum at the operating point",
            "marginal_rel": MARGINAL_REL, "zeta_min": zeta_min,
        },
        "summary": {m: _summary(recs, m) for m in MODES} if recs else None,
        "frozen_growth": _frozen_growth(recs),
        "self_motion": {"summary": _self_motion_summary(self_motion, kl), "points": self_motion},
        "points": recs,
        "bode": _frequency_responses(recs, run, bode_times, model.k),
        "switching": _switching_points(loop, pts, run, gains, rates),
    }
    if not len(selected):
        result["note"] = ("no step of the log has the law's own outputs (the run failed at its start): "
                          "nothing to linearise")
    elif len(recs) < len(selected):
        result["note"] = (f"{len(selected) - len(recs)} of {len(selected)} points left out: the linearised loop "
                          "is not finite there (gains or states beyond the range of a double)")
    folder = out_dir / "analysis" / model.name
    folder.mkdir(parents=True, exist_ok=True)
    if figures and recs:
        result["figures"] = _figures(result, folder, out_dir / "analysis")
    result["seconds"] = time.perf_counter() - started
    result = _jsonable(result)
    path = folder / f"{scenario.name}.json"
    write_text(path, json.dumps(result, separators=(",", ":")) + "\n")
    result["json_file"] = str(path)
    return result
