"""The report a reader opens first: ``out/report.html``, figures beside it in ``out/figures/``."""

from __future__ import annotations

import html
import json
import os
from pathlib import Path

import casadi as ca
import pinocchio as pin

from .. import __version__
from . import figures
from . import outcomes
from ..emit.atomic import write_text
from ..analysis.along_run import format_growth, growth_factor
from ..logs import load_run
from ..paths import OUT_DIR, relative
from ..scenario import load_scenario

#: The paper's six simulations, grouped as the paper compares them.
COMPARISONS = (
    ("Slow motion: VS kept on (Fig. 5) vs VS off near the singularity (Fig. 6)",
     ("planar3/slow_vs", "planar3/slow_vs_off"), "planar", "fig_planar_slow"),
    ("Fast motion: VS off (Fig. 7) vs momentum conservation (Fig. 8) near the singularity",
     ("planar3/fast_vs_off", "planar3/fast_mc"), "planar", "fig_planar_fast"),
    ("JEMRMS/SFA: Sim. A (VS stopped near the singularity) vs Sim. B (MC from 8 s to 15 s), Fig. 11",
     ("jemrms_sfa/sim_a", "jemrms_sfa/sim_b"), "jemrms", "fig_jemrms"),
    ("JEMRMS/SFA Sim. B: the printed equations, the self-motion damping (ours) and automatic switching (ours)",
     ("jemrms_sfa/sim_b_printed", "jemrms_sfa/sim_b", "jemrms_sfa/sim_b_auto"), "jemrms", "fig_jemrms_sim_b"),
)
#: The switching-free law beside the paper's best mode on each path (ours).
BEYOND_COMPARISONS = (
    ("Beyond the paper, the slow path: VS off near the singularity vs the switching-free law",
     ("planar3/slow_vs_off", "planar3/slow_sr"), "planar", "fig_sr_slow"),
    ("Beyond the paper, the fast path: MC vs the switching-free law, without and with its path-timing slack",
     ("planar3/fast_mc", "planar3/fast_sr", "planar3/fast_sr_retime"), "planar", "fig_sr_fast"),
    ("Beyond the paper, JEMRMS/SFA: Sim. B (MC, self-motion damping) vs the switching-free law",
     ("jemrms_sfa/sim_b", "jemrms_sfa/sim_sr"), "jemrms", "fig_sr_jemrms"),
)
SCENARIOS = tuple(dict.fromkeys([ref for _, refs, _, _ in COMPARISONS + BEYOND_COMPARISONS for ref in refs]
                                + list(outcomes.SCENARIOS)))
SNAPSHOT_TIMES = (0.0, 2.0, 4.0, 6.0, 8.0)

#: Readable from a phone to a wide screen: the text column at most 1100 px, figures scaled down
#: to it, a wide table scrolled inside its own box rather than the page.
_CSS = """body{font-family:sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;color:#222;line-height:1.4}
.scroll{overflow-x:auto}table{border-collapse:collapse;margin:0.5em 0}
td,th{border:1px solid #bbb;padding:3px 8px;font-size:90%}
th{background:#eee}.pass{color:#070;font-weight:bold}.fail{color:#b00;font-weight:bold}
img{max-width:100%;height:auto;display:block}code{background:#f4f4f4;overflow-wrap:anywhere}"""


def _head(title):
    return (f"<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>"
            f"<meta name='viewport' content='width=device-width, initial-scale=1'>"
            f"<title>{html.escape(title)}</title><style>{_CSS}</style></head><body>")


def _figure(kind, runs, title):
    if kind == "planar":
        return figures.planar_comparison(runs, title)
    return figures.jemrms_comparison(runs, load_scenario(runs[0].ref).params["d_max"], title)


def make_figures(runs, out_dir=OUT_DIR):
    """Draw every figure of the report; return {name: PNG path}."""
    folder = Path(out_dir) / "figures"
    made = {}
    for title, refs, kind, name in COMPARISONS + BEYOND_COMPARISONS:
        made[name] = figures.save(_figure(kind, [runs[r] for r in refs], title), folder / name)
    made["fig_singularity_locus"] = figures.save(
        figures.singularity_snapshots(runs["planar3/slow_vs_off"], SNAPSHOT_TIMES), folder / "fig_singularity_locus")
    return made


def _metrics_table(runs):
    head = ("scenario", "status", "end (s)", "max base deflection", "max tip error (m)", "t_in (s)",
            "t_out (s)", "entries", "saturated steps", "wall time (s)")
    rows = []
    for run in runs:
        m = run.metrics
        rows.append((run.ref, f"{m['status']} ({m['reason']})", f"{m['final_time']:.3f}",
                     ", ".join(f"{x:.3g}" for x in m["max_base_deflection"]), f"{m['max_tip_error']:.3g}",
                     "-" if m["t_in"] < 0 else f"{m['t_in']:.3f}", "-" if m["t_out"] < 0 else f"{m['t_out']:.3f}",
                     str(m.get("entries", "-")), str(m["saturations"]), f"{m['wall_time']:.2f}"))
    return _table(head, rows)


def _table(head, rows):
    out = ["<div class='scroll'><table><tr>" + "".join(f"<th>{html.escape(h)}</th>" for h in head) + "</tr>"]
    for row in rows:
        out.append("<tr>" + "".join(f"<td>{cell}</td>" for cell in row) + "</tr>")
    return "\n".join(out + ["</table></div>"])


def _verdict(passed):
    return '<span class="pass">pass</span>' if passed else '<span class="fail">fail</span>'


def _outcome_rows(items):
    return [(html.escape(o.paper), html.escape(o.measured), _verdict(o.passed)) for o in items]


def _side_by_side(items):
    """The outcomes measured on more than one version of a run, one column per version."""
    items = [o for o in items if o.variants]
    if not items:
        return ""
    labels = [label for label, _, _, _ in items[0].variants]
    head = ("paper", f"{items[0].scenarios[0]} (reproduces the paper)",
            *(f"{scenario} ({label})" for label, scenario, _, _ in items[0].variants))
    rows = [(html.escape(o.paper), f"{html.escape(o.measured)} {_verdict(o.passed)}",
             *(f"{html.escape(m)} {_verdict(p)}" for _, _, m, p in o.variants)) for o in items]
    assert all([label for label, _, _, _ in o.variants] == labels for o in items)
    return _table(head, rows)


def _header(results):
    passed = sum(o.passed for o in results)
    return [_head("Reaction control report"),
            "<h1>Hara, Sato, Kanamiya (2012) reproduced: the paper's six simulations</h1>",
            f"<p>Generated C controllers and the fixed-step C runtime (software in the loop, RK4 plant "
            f"at the control step). codegen {__version__}, CasADi {ca.__version__}, Pinocchio "
            f"{pin.__version__}. Outcomes reproduced: <b>{passed} of {len(results)}</b>.</p>"]


def _outcomes_section(results, runs):
    return ["<h2>The paper's outcomes against ours</h2>",
            _table(("paper", "measured here", "result"), _outcome_rows(results)),
            "<h2>Sim. B: the printed equations beside the extended law</h2>",
            _side_by_side(results),
            f"<p>{html.escape(outcomes.sim_b_reason(runs['jemrms_sfa/sim_b_printed'], runs['jemrms_sfa/sim_b'], runs['jemrms_sfa/sim_b_auto']))}</p>",
            "<p>The planar outcomes are reproduced by the printed equations themselves; the planar "
            "scenarios keep them (models/planar3/README.md gives the measured effect of the damping "
            "there).</p>",
            "<p>How each quantity is measured: <code>codegen/paper/outcomes.py</code> (module docstring) and "
            "<code>docs/outcomes.md</code>. Shaded: the neighbourhood of the dynamic singularity (red: first "
            "run of a figure, blue: second, green: third).</p>"]


def _comparison(title, refs, name, runs, items):
    return [f"<h2>{html.escape(title)}</h2>", f"<img src='figures/{name}.png' alt='{name}'>",
            f"<p><a href='figures/{name}.svg'>SVG</a></p>", _metrics_table([runs[r] for r in refs]),
            _table(("claim", "measured here", "result"), _outcome_rows(items))]


def _beyond_section(runs, out_dir):
    """The switching-free law (ours): its claims, its comparisons, and its closed form against
    the reference QP with the torque limits along each of its runs."""
    from ..reference.qp import compare_along_run

    claims = outcomes.beyond_the_paper(runs)
    parts = ["<h2>Beyond the paper: one law through the singularity, no switching</h2>",
             "<p>The switching-free law (<code>ctrl_sr</code>, docs/design.md): the tip with strict priority, the "
             "reaction through a damped inverse whose damping rises as the reaction margin falls, the "
             "self-motion damped throughout, the reaction on top. No neighbourhood, no hand-set time, no re-plan.</p>",
             _table(("claim", "measured here", "result"), _outcome_rows(claims))]
    for title, refs, _, name in BEYOND_COMPARISONS:
        parts += _comparison(title, refs, name, runs, [o for o in claims if set(o.scenarios) <= set(refs)])
    rows = []
    for ref in ("planar3/slow_sr", "planar3/fast_sr", "planar3/fast_sr_retime", "jemrms_sfa/sim_sr"):
        c = compare_along_run(runs[ref], load_scenario(ref), every=100)
        rows.append((ref, str(c["rows"]), f"{c['max_rel_diff']:.2g}", str(c["binding_rows"]),
                     f"{c['max_torque_ratio']:.3g}", f"{c['max_tip_residual']:.2g}"))
    parts += ["<h3>The closed form against the reference QP (Clarabel) with the torque limits</h3>",
              _table(("run", "rows compared", "largest relative difference of qddot", "rows with a binding limit",
                      "largest torque / limit", "QP tip residual"), rows)]
    return parts + _frozen_poles_section(runs, out_dir) + _sweep_section(out_dir)


def _frozen_poles_section(runs, out_dir):
    """Where the frozen linearised loop of each run of the comparisons has a pole with a positive
    real part, and how much it could amplify (the analysis' frozen growth), from ``fbm analyze``."""
    head = "<h3>Frozen poles along the runs, in the mode run (fbm analyze)</h3>"
    rows, largest = [], {True: 0.0, False: 0.0}
    for ref in dict.fromkeys(r for _, refs, _, _ in BEYOND_COMPARISONS for r in refs):
        path = Path(out_dir) / "analysis" / f"{ref}.json"
        result = json.loads(path.read_text()) if path.is_file() else None
        if result is None or result.get("code_digest") != runs[ref].metrics["code_digest"]:
            return [head, f"<p>{ref} is not analysed with the generated code of its log: <code>make analyze</code> "
                    "writes what this table reads.</p>"]
        growth = result["frozen_growth"] or {}
        sr = load_scenario(ref).params["outside_mode"] == "sr"
        largest[sr] = max([largest[sr]] + [g["integral"] for g in growth.values()])
        rows.append((ref, *(f"{g['max_re']:.3g} 1/s, x{format_growth(g)}" if g else "-"
                            for g in (growth.get(k) for k in ("base", "tip", "self")))))
    return [head, "<p>Per group of poles: the largest real part along the run and the frozen growth "
            "exp(integral of max(Re, 0) dt), the factor the worst pole would amplify a perturbation by if the "
            "loop stayed frozen (not a proof either way: docs/analysis.md). Largest growth here: "
            f"x{_growth_of(largest[True])} with the switching-free law, x{_growth_of(largest[False])} with the "
            "paper's laws.</p>",
            _table(("run", "base", "tip", "self-motion"), rows)]


def _growth_of(integral):
    return format_growth({"integral": integral, "factor": growth_factor(integral)})


def _sweep_section(out_dir):
    """The path sweep's summary per model and duration, from ``fbm sweep``."""
    head = "<h3>Other paths: the sweep (fbm sweep, docs/sweep.md)</h3>"
    rows = []
    for path in sorted((Path(out_dir) / "sweep").glob("*.json")):
        result = json.loads(path.read_text())
        for duration, s in result["summary"].items():
            rows.append((html.escape(result["model"]), html.escape(duration),
                         ", ".join(f"{html.escape(law)} {n}/{s['paths']}" for law, n in s["completed"].items()),
                         html.escape("-" if s["switching_free"] is None else str(s["missed"] or "none"))))
    if not rows:
        return [head, "<p>Not run yet: <code>make sweep</code>.</p>"]
    return [head, _table(("model", "duration", "paths completed", "completed by another law, not by the "
                          "switching-free law"), rows)]


def write_report(out_dir=OUT_DIR, analysis=None):
    """Draw the figures and write ``out_dir/report.html`` from the logs of the runs.

    Parameters
    ----------
    out_dir : Path
        Where the logs are (``<model>/<scenario>.csv`` and ``.json``) and where the report goes.
    analysis : Path, optional
        A stability-analysis report to link to, if it exists.

    Returns
    -------
    tuple
        The report's path and the list of :class:`codegen.paper.outcomes.Outcome`.
    """
    out_dir = Path(out_dir)
    runs = {ref: load_run(ref, out_dir) for ref in SCENARIOS}
    make_figures(runs, out_dir)
    results = outcomes.evaluate(runs)
    parts = _header(results) + _outcomes_section(results, runs)
    for title, refs, _, name in COMPARISONS:
        parts += _comparison(title, refs, name, runs, [o for o in results if set(o.scenarios) <= set(refs)])
    parts += ["<h2>The dynamic-singularity locus along the slow path (Fig. 4)</h2>",
              "<img src='figures/fig_singularity_locus.png' alt='locus'>",
              "<p>Computed from the generated <code>planar3_detA</code> and <code>planar3_tip</code>: the tip "
              "positions where det A = 0 with the first joint at its current angle.</p>"]
    parts += _beyond_section(runs, out_dir)
    parts += _analysis_link(analysis, out_dir)
    if (out_dir / "campaigns" / "report.html").is_file():
        parts.append("<h2>Robustness campaigns</h2><p>Model error, sensor noise and delay, Monte Carlo over "
                     "every law (docs/campaigns.md): <a href='campaigns/report.html'>campaigns/report.html</a></p>")
    parts.append(f"<p>Logs: {', '.join(relative(out_dir / (r + '.csv')) for r in SCENARIOS)}.</p></body></html>")
    path = out_dir / "report.html"
    write_text(path, "\n".join(parts) + "\n")
    return path, results


def _analysis_link(analysis, folder):
    """A link to the stability analysis from a page in ``folder``, when it exists."""
    if analysis is None or not Path(analysis).is_file():
        return []
    link = Path(os.path.relpath(Path(analysis).resolve(), Path(folder).resolve())).as_posix()
    return [f"<h2>Stability analysis</h2><p>Linearised closed loop along the runs, switching "
            f"LMI: <a href='{link}'>{html.escape(link)}</a></p>"]


def _model_table(model):
    locked = ", ".join(f"{name} = {value:.4g}" for name, value in model.locked) or "none"
    mount = ", ".join(model.mount.axes) if model.mount else "none"
    rows = [("flexible coordinates (k = %d)" % model.k, ", ".join(model.flexible_joints)),
            ("mount springs", mount),
            ("actuated joints (n = %d)" % model.n, ", ".join(model.actuated_joints)),
            ("locked joints (rad or m)", locked),
            ("tip, task (m = %d)" % model.m, f"{model.ee_frame}: {', '.join(model.task)}"),
            ("base stiffness, damping", f"{model.base_stiffness.tolist()}, {model.base_damping.tolist()}"),
            ("path", f"{model.path_length:.4g} m along {model.path_direction.round(4).tolist()}")]
    return _table(("model", relative(model.model_file)), [(html.escape(a), html.escape(b)) for a, b in rows])


def write_run_report(refs, out_dir=OUT_DIR, log_dir=None, analysis=None):
    """Figures and ``out_dir/<model>/report.html`` for runs of any one model.

    Parameters
    ----------
    refs : sequence of str
        Scenarios of one model (``<model>/<name>`` or paths of scenario files), run before.
    out_dir : Path
        The report goes to ``out_dir/<model>/report.html``, its figures beside it in ``figures/``.
    log_dir : Path, optional
        Where the logs are (``<model>/<name>.csv``); ``out_dir`` by default.
    analysis : Path, optional
        A stability-analysis page to link to, if it exists.

    Returns
    -------
    Path
        The report.
    """
    scenarios = [load_scenario(ref) for ref in refs]
    model = scenarios[0].model
    others = sorted({s.model.name for s in scenarios} - {model.name})
    if others:
        raise ValueError(f"a run report covers one model; got {model.name} and {', '.join(others)}")
    log_root = Path(log_dir) if log_dir else Path(out_dir)
    runs = [load_run(s.ref, log_root) for s in scenarios]
    folder = Path(out_dir) / model.name
    parts = [_head(f"{model.name}: runs"), f"<h1>{html.escape(model.name)}: runs of the generated controller</h1>",
             f"<p>Generated C controller and the fixed-step C runtime (software in the loop, RK4 plant at the "
             f"control step). codegen {__version__}, CasADi {ca.__version__}, Pinocchio {pin.__version__}.</p>",
             _model_table(model)]
    for i in range(0, len(runs), 3):  # up to three runs overlaid per figure
        group, name = runs[i:i + 3], f"fig_runs_{i // 3 + 1}"
        title = ", ".join(run.ref for run in group)
        figures.save(figures.run_overview(group, model, title), folder / "figures" / name)
        parts += [f"<h2>{html.escape(title)}</h2>",
                  "".join(f"<p><code>{html.escape(s.ref)}</code>: {html.escape(s.description)}</p>"
                          for s in scenarios[i:i + 3]),
                  f"<img src='figures/{name}.png' alt='{html.escape(title)}'>",
                  f"<p><a href='figures/{name}.svg'>SVG</a>. Shaded: the neighbourhood of the dynamic singularity "
                  "(red: first run, blue: second, green: third).</p>",
                  _metrics_table(group)]
    parts += _analysis_link(analysis, folder)
    logs = ", ".join(html.escape(relative(log_root / f"{s.ref}.csv")) for s in scenarios)
    parts.append(f"<p>Logs: {logs}.</p></body></html>")
    path = folder / "report.html"
    path.write_text("\n".join(parts) + "\n")
    return path
