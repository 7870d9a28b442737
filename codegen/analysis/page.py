"""``out/analysis/analysis.html``: every analysed scenario, its tables and figures."""

from __future__ import annotations

import html
import json
from pathlib import Path

from ..contract import MODES
from ..emit.atomic import write_text
from ..paths import OUT_DIR
from .along_run import format_growth

def _fmt(x, spec=".3g"):
    if x is None:
        return "-"
    if isinstance(x, dict):
        return f"t = {x['t']:.3f} s (det A = {x['detA']:.3g})"
    return format(x, spec)


def _scenario_html(r):
    parts = [f"<h2 id='{html.escape(r['ref'])}'>{html.escape(r['ref'])}</h2>",
             f"<p>{html.escape(r.get('description', ''))}. Run: {html.escape(str(r['run']['status']))} at "
             f"t = {r['run']['final_time']} s ({html.escape(str(r['run']['reason']))}); inside the neighbourhood: "
             f"{html.escape(r['run']['inside_mode'])}; windows (s): "
             f"{', '.join(f'{a:.3f}-{b:.3f}' for a, b in r['run']['neighbourhood']) or 'none'}. "
             f"{len(r['points'])} frozen points; {r.get('seconds', 0):.1f} s.</p>",
             "<table><tr><th>mode</th><th>least base damping</th><th>base first unstable</th>"
             "<th>base first poorly damped</th><th>tip first unstable</th><th>largest Re, self-motion</th>"
             "<th>largest Re, any pole</th></tr>"]
    if r.get("note"):
        parts.append(f"<p>{html.escape(r['note'])}</p>")
    for mode in MODES if r.get("summary") else ():
        s = r["summary"][mode]
        mx, mz, un, g = s["max_abscissa"], s["min_base_zeta"], s["unstable"], s["max_abscissa_by_group"]
        selfmax, self_t = g["self"]["value"], g["self"]["t"]
        self_cell = "-" if selfmax is None else f"{selfmax:.3g} 1/s at t = {self_t:.3f} s"
        parts.append(f"<tr><td>{mode}</td><td>{_fmt(mz['zeta'])} at t = {mz['t']:.3f} s</td>"
                     f"<td>{_fmt(un['base']['first'])}</td><td>{_fmt(s['poorly_damped']['first'])}</td>"
                     f"<td>{_fmt(un['tip']['first'])}</td>"
                     f"<td>{self_cell}</td>"
                     f"<td>{mx['abscissa']:.3g} 1/s at t = {mx['t']:.3f} s ({mx['group']})</td></tr>")
    parts.append("</table>")
    if r["switching"]:
        parts.append("<table><tr><th>switch</th><th>t (s)</th><th>det A</th><th>common Lyapunov LMI</th>"
                     "<th>best common rate (1/s)</th><th>dwell time</th><th>verdict</th></tr>")
        for sw in r["switching"]:
            dw = sw["dwell_time"].get("tau_d")
            rate = sw["common_decay_rate"]
            rate_cell = "-" if rate is None else format(rate["alpha"], ".3g")
            dwell_cell = "-" if dw is None else f"{dw:.3g} s"
            parts.append(f"<tr><td>{sw['from']} &rarr; {sw['to']}</td><td>{sw['t']:.3f}</td>"
                         f"<td>{sw['detA']:.3g}</td><td>{html.escape(sw['lmi']['status'])}</td>"
                         f"<td>{rate_cell}</td><td>{dwell_cell}</td><td>{html.escape(sw['verdict'])}</td></tr>")
        parts.append("</table>")
    else:
        parts.append("<p>No mode switch in this run.</p>")
    growth = r.get("frozen_growth")
    if growth:
        parts.append("<table><tr><th>in the logged mode, per group of poles</th><th>largest Re (1/s)</th>"
                     "<th>frozen growth exp(&int; max(Re, 0) dt)</th></tr>")
        for g, x in growth.items():
            parts.append(f"<tr><td>{g}</td><td>{x['max_re']:.3g}</td><td>{format_growth(x)}</td></tr>")
        parts.append("</table>")
    sm = r.get("self_motion", {}).get("summary")
    if sm:
        def cell(x):
            return "-" if x is None else f"{x['value']:.3g} 1/s at t = {x['t']:.3f} s"
        parts.append("<table><tr><th>VS law, rightmost self-motion pole</th><th>without K_L</th>"
                     f"<th>with K_L = {_fmt(sm['kl'])} 1/s</th></tr>")
        for phase in ("before_exit", "after_exit"):
            parts.append(f"<tr><td>{phase.replace('_', ' ')}</td><td>{cell(sm[phase]['without'])}</td>"
                         f"<td>{cell(sm[phase]['with'])}</td></tr>")
        parts.append("</table>")
    for key in ("damping", "poles", "bode", "self"):
        fig = r.get("figures", {}).get(key)
        if fig:
            parts.append(f"<p><img src='{fig}' alt='{key}'><br><a href='{Path(fig).with_suffix('.svg').as_posix()}'>"
                         f"SVG</a></p>")
    parts.append(f"<p>Data: <a href='{r['model']}/{r['scenario']}.json'>{r['model']}/{r['scenario']}.json</a></p>")
    return "\n".join(parts)


def write_index(results, out_dir=OUT_DIR):
    """Write ``out_dir/analysis/analysis.html`` linking every analysed scenario's figures.

    ``results`` (dicts returned by :func:`analyze`) come first; scenarios analysed earlier whose
    JSON is still in ``out_dir/analysis/`` are listed too.

    Returns
    -------
    Path
    """
    folder = Path(out_dir) / "analysis"
    folder.mkdir(parents=True, exist_ok=True)
    seen = {r["ref"]: r for r in results}
    for path in sorted(folder.glob("*/*.json")):
        ref = f"{path.parent.name}/{path.stem}"
        if ref not in seen:
            try:
                seen[ref] = json.loads(path.read_text())
            except (OSError, ValueError):
                continue
    css = ("body{font-family:sans-serif;max-width:1400px;margin:auto;padding:1em}"
           "table{border-collapse:collapse;margin:0.5em 0}td,th{border:1px solid #bbb;padding:3px 6px;font-size:90%}"
           "img{max-width:100%}")
    body = ["<!DOCTYPE html><html><head><meta charset='utf-8'><title>Stability analysis</title>"
            f"<style>{css}</style></head><body>",
            "<h1>Linearised stability of the closed loop along the runs</h1>",
            "<p>Each point freezes the exact linearisation of the plant (eq. 1) with the control law of a "
            "mode, the reference and the held momentum at their values there (<code>codegen/analysis/</code>). "
            "Base modes are the poles where the flexible coordinates take part most; 'self' poles belong to "
            "the self-motion of the redundancy. The switching table is the common quadratic Lyapunov LMI "
            "of the two modes at the switch (Clarabel). What this proves and what it does not: "
            "<code>docs/analysis.md</code>.</p>",
            "<ul>" + "".join(f"<li><a href='#{html.escape(ref)}'>{html.escape(ref)}</a></li>" for ref in seen)
            + "</ul>"]
    body += [_scenario_html(r) for r in seen.values()]
    body.append("</body></html>")
    path = folder / "analysis.html"
    write_text(path, "\n".join(body) + "\n")
    return path
