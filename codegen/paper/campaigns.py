"""The campaigns' report: ``out/campaigns/report.html`` from every campaign's results under
``out/campaigns/<name>/`` (``fbm campaign``), figures in ``out/campaigns/figures/``.

Per campaign: per scenario the runs, the failed runs (the engine's), the success rate (completed,
final tip error under 1 mm), the breakdowns, the 95th percentiles of the peak base deflection and
of the largest tip error; and the success rate of each law against the size of each drawn
plant error (the largest ``|scale - 1|`` over a parameter's entries, the runs binned by it).
"""

from __future__ import annotations

import html
from pathlib import Path

import numpy as np

from ..contract import PLANT_NOMINAL
from ..emit.atomic import write_text
from ..paths import OUT_DIR
from . import figures

_CSS = """body{font-family:sans-serif;max-width:1100px;margin:2em auto;color:#222}
table{border-collapse:collapse;margin:0.5em 0}td,th{border:1px solid #bbb;padding:3px 8px;font-size:90%}
th{background:#eee}img{max-width:100%}code{background:#f4f4f4}"""
#: The drawn plant errors the figures bin by, if the campaign drew them.
ERRORS = ("plant_mass_scale", "plant_inertia_scale", "plant_stiffness_scale")
BINS = 5


def parameter_error(frame, parameter):
    """Per run, the largest ``|value - nominal|`` over the entries of a drawn plant parameter."""
    nominal = PLANT_NOMINAL[parameter[len("plant_"):]]
    return np.array([float(np.max(np.abs(np.asarray(v, float) - nominal))) for v in frame[f"p.{parameter}"]])


def _success_against(frame, parameter):
    """Per law: the bins' centres and success rates (runs binned by the parameter's error into
    quantiles)."""
    error = parameter_error(frame, parameter)
    edges = np.unique(np.quantile(error, np.linspace(0, 1, BINS + 1)))
    which = np.clip(np.searchsorted(edges, error, side="right") - 1, 0, len(edges) - 2)
    out = {}
    for law in sorted(frame["law"].unique()):
        mine = (frame["law"] == law).to_numpy()
        centres, rates = [], []
        for b in range(len(edges) - 1):
            sel = mine & (which == b)
            if sel.any():
                centres.append(float(error[sel].mean()))
                rates.append(float(frame["success"].to_numpy()[sel].mean()))
        out[law] = (centres, rates)
    return out


def success_figure(name, frame):
    """Success rate against each drawn plant error, one line per law; ``None`` if none was drawn."""
    drawn = [p for p in ERRORS if f"p.{p}" in frame]
    if not drawn:
        return None
    import matplotlib.pyplot as plt

    ran = frame[frame["status"] == "ok"]
    fig, axes = plt.subplots(1, len(drawn), figsize=(4.2 * len(drawn), 3.4), squeeze=False, constrained_layout=True)
    for ax, parameter in zip(axes[0], drawn):
        for law, (x, y) in _success_against(ran, parameter).items():
            ax.plot(100 * np.asarray(x), 100 * np.asarray(y), "o-", label=law)
        ax.set(xlabel=f"largest |{parameter[len('plant_'):]} - 1| (%)", ylabel="success (%)", ylim=(-5, 105))
        ax.grid(alpha=0.3)
    axes[0][0].legend(fontsize=8)
    fig.suptitle(f"{name}: success against the plant's error (runs in {BINS} bins)")
    return fig


def _row(ref, s):
    rate = "-" if s["success_rate"] is None else f"{100 * s['success_rate']:.1f} %"
    return (html.escape(ref), str(s["runs"]), str(s["failed"]), str(s["completed"]), rate, str(s["breakdowns"]),
            "-" if s["p95_peak_deflection"] is None else f"{s['p95_peak_deflection']:.3g}",
            "-" if s["p95_max_tip_error"] is None else f"{s['p95_max_tip_error']:.3g}")


def _interrupted(summary):
    if not summary.get("interrupted"):
        return ""
    return (f" <b>Interrupted: {summary['finished']} of {summary['runs']} runs finished</b>; the others were "
            "cancelled (not run), and the table counts the runs that finished.")


def _table(head, rows):
    out = ["<table><tr>" + "".join(f"<th>{html.escape(h)}</th>" for h in head) + "</tr>"]
    out += ["<tr>" + "".join(f"<td>{c}</td>" for c in row) + "</tr>" for row in rows]
    return "\n".join(out + ["</table>"])


def campaign_folders(out_dir=OUT_DIR):
    """The folders of the campaigns that have results, sorted by name."""
    root = Path(out_dir) / "campaigns"
    return sorted(p for p in root.glob("*") if (p / "summary.json").is_file() and (p / "runs.parquet").is_file())


def write_campaign_report(out_dir=OUT_DIR):
    """Write ``<out>/campaigns/report.html`` (and its figures); return its path."""
    from ..sim.campaign import load_results

    root = Path(out_dir) / "campaigns"
    folders = campaign_folders(out_dir)
    if not folders:
        raise FileNotFoundError(f"no campaign results under {root}; run `make campaigns` (or `fbm campaign FILE`)")
    parts = [f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>Campaigns</title><style>{_CSS}</style>"
             "</head><body><h1>Robustness campaigns: model error, sensor noise and delay</h1>",
             "<p>Every run is the C SIL with a plant drawn around the model the controller was generated from "
             "and the sensor and actuator models on (docs/campaigns.md: the file format, the levels and where "
             "they come from, what the campaigns show). Success: the run completes and its final tip error is "
             "under 1 mm. Deflection in m (planar3) or rad (jemrms_sfa), tip error in m.</p>"]
    head = ("scenario", "runs", "failed", "completed", "success", "breakdowns", "p95 peak base deflection", "p95 largest tip error")
    for folder in folders:
        frame, summary = load_results(folder)
        parts += [f"<h2>{html.escape(summary['campaign'])} ({html.escape(summary['model'])})</h2>",
                  f"<p>{html.escape(summary['description'])} <code>{html.escape(summary['file'])}</code>, seed "
                  f"{summary['seed']}, {summary['runs']} runs.{_interrupted(summary)}</p>",
                  _table(head, [_row(ref, s) for ref, s in summary["scenarios"].items()])]
        fig = success_figure(summary["campaign"], frame)
        if fig is not None:
            figures.save(fig, root / "figures" / summary["campaign"])
            parts += [f"<img src='figures/{summary['campaign']}.png' alt='{summary['campaign']}'>",
                      f"<p><a href='figures/{summary['campaign']}.svg'>SVG</a></p>"]
    maps = sorted((Path(out_dir) / "maps").glob("*.png"))
    if maps:
        parts.append("<h2>Singularity maps</h2><p><code>fbm singularity-map</code>: det A (normalised by the "
                     "rows of A) and the reaction margin over two joints, the others at the start posture.</p>")
        parts += [f"<img src='../maps/{m.name}' alt='{m.stem}'><p><a href='../maps/{m.stem}.svg'>SVG</a></p>"
                  for m in maps]
    parts.append("</body></html>")
    path = root / "report.html"
    write_text(path, "\n".join(parts) + "\n")
    return path

