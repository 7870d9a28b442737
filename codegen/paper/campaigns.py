"""The campaigns' report: ``out/campaigns/report.html`` from every campaign's results under
``out/campaigns/<name>/`` (``fbm campaign``), figures in ``out/campaigns/figures/``.

Per campaign: per scenario the runs, the failed runs (the engine's), the success rate (completed,
final tip error under 1 mm), the breakdowns, the 95th percentiles of the peak base deflection and
of the largest tip error; and, per drawn plant family (masses, inertias, base stiffness and
damping, joint damping), the success rate of each law against the family's error as one signed
number per run: for the masses and the inertias the mean relative change of the mass matrix's
diagonal at the start posture they make, for the springs and dampers the mean scale error
(:func:`codegen.sim.campaign.plant_weights`). The runs are binned in :data:`BINS` equal-width
bins over the error's range, each bin's rate drawn with its 95 % Wilson interval, the runs per
bin as bars, a bin with fewer than :data:`MIN_RUNS` runs of a law hollow and without interval.
"""

from __future__ import annotations

import html
from pathlib import Path

import numpy as np

from ..emit.atomic import write_text
from ..paths import OUT_DIR
from . import figures

_CSS = """body{font-family:sans-serif;max-width:1100px;margin:2em auto;color:#222}
table{border-collapse:collapse;margin:0.5em 0}td,th{border:1px solid #bbb;padding:3px 8px;font-size:90%}
th{background:#eee}img{max-width:100%}code{background:#f4f4f4}"""
#: What a family's error is, for the axis (M_jj: the mass matrix's diagonal at the start posture).
FAMILY_ERRORS = {"plant_mass_scale": "masses: mean change of M_jj", "plant_inertia_scale": "inertias: mean change of M_jj",
                 "plant_stiffness_scale": "base stiffness: mean change", "plant_damping_scale": "base damping: mean change",
                 "plant_joint_damping_scale": "joint damping: mean change"}
#: Equal-width bins over a family's error, and the runs of a law a bin needs for its rate to be
#: drawn with an interval (with 10 runs a 95 % interval is still about 0.5 wide).
BINS, MIN_RUNS = 8, 10
#: The normal quantile of a two-sided 95 % interval.
Z95 = 1.959963984540054


def family_error(values, weights):
    """Per run, the family's signed error ``sum_i w_i (s_i - 1)`` for the run's drawn scales ``s``
    (a row of ``values``: a list per run, or one number for every entry)."""
    weights = np.asarray(weights, float)
    scales = np.array([np.broadcast_to(np.asarray(v, float), weights.shape) for v in values])
    return (scales - 1.0) @ weights


def bin_edges(errors, bins=BINS):
    """``bins`` equal-width bins from the smallest error to the largest; ``None`` if they are equal
    (the family was not drawn: nothing to bin)."""
    low, high = float(np.min(errors)), float(np.max(errors))
    return np.linspace(low, high, bins + 1) if high > low else None


def binned_success(errors, success, edges):
    """Per bin the runs in it and their successes (a bin holds its lower edge, the last also its
    upper)."""
    which = np.clip(np.searchsorted(edges, errors, side="right") - 1, 0, len(edges) - 2)
    runs = np.bincount(which, minlength=len(edges) - 1)
    wins = np.bincount(which, weights=np.asarray(success, float), minlength=len(edges) - 1)
    return runs, wins.round().astype(int)


def wilson_interval(successes, runs, z=Z95):
    """The Wilson score interval of a success rate (``runs`` > 0; arrays or numbers)."""
    successes, runs = np.asarray(successes, float), np.asarray(runs, float)
    rate, shrink = successes / runs, 1.0 + z * z / runs
    centre = (rate + z * z / (2 * runs)) / shrink
    half = z * np.sqrt(rate * (1 - rate) / runs + z * z / (4 * runs * runs)) / shrink
    return centre - half, centre + half


def success_against(frame, family, weights):
    """For one drawn family over the rows of ``frame`` (runs that ran): the bins' edges and per law
    its runs and successes per bin; ``None`` if the family's error does not vary."""
    errors = family_error(frame[f"p.{family}"], weights)
    edges = bin_edges(errors)
    if edges is None:
        return None
    success = frame["success"].to_numpy()
    laws = {}
    for law in sorted(frame["law"].unique()):
        mine = (frame["law"] == law).to_numpy()
        laws[law] = binned_success(errors[mine], success[mine], edges)
    return edges, laws


def success_figure(name, frame, weights):
    """Success rate against each drawn plant family's error, one line per law; ``None`` if no family
    was drawn (``weights``: the campaign's :func:`codegen.sim.campaign.plant_weights`)."""
    ran = frame[frame["status"] == "ok"]
    if ran.empty:
        return None
    panels = [(f, success_against(ran, f, weights[f])) for f in weights if f"p.{f}" in ran]
    panels = [(f, binned) for f, binned in panels if binned is not None]
    if not panels:
        return None
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(panels), figsize=(4.6 * len(panels), 3.8), squeeze=False, constrained_layout=True)
    for ax, (family, (edges, laws)) in zip(axes[0], panels):
        _success_panel(ax, family, edges, laws)
    handles, labels = axes[0][0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncols=len(labels), fontsize=8)
    fig.suptitle(f"{name}: success against the plant's error (M_jj: the mass matrix's diagonal at the start; "
                 f"{BINS} bins, 95 % intervals; hollow: fewer than {MIN_RUNS} runs; bars: runs per bin)", fontsize=9)
    return fig


def _success_panel(ax, family, edges, laws):
    centres, width = 100 * (edges[:-1] + edges[1:]) / 2, 100 * (edges[1] - edges[0])
    bars = ax.twinx()
    bars.bar(centres, np.min([runs for runs, _ in laws.values()], axis=0), width=0.9 * width, color="0.88", zorder=0)
    bars.set_ylabel("runs per bin and law", fontsize=8, color="0.5")
    ax.set_zorder(bars.get_zorder() + 1)
    ax.patch.set_visible(False)
    for i, (law, (runs, wins)) in enumerate(laws.items()):
        x = centres + width * 0.5 * ((i + 0.5) / len(laws) - 0.5)  # the laws side by side in a bin
        enough, few = runs >= MIN_RUNS, (runs > 0) & (runs < MIN_RUNS)
        rate = np.divide(wins, runs, out=np.zeros(len(runs)), where=runs > 0)
        low, high = wilson_interval(wins[enough], runs[enough])
        spread = np.clip([rate[enough] - low, high - rate[enough]], 0.0, None)  # rounding at a rate of 0 or 1
        line = ax.errorbar(x[enough], 100 * rate[enough], yerr=100 * spread, fmt="o-", ms=4, lw=1, capsize=2, label=law)
        ax.plot(x[few], 100 * rate[few], "o", mfc="none", color=line[0].get_color(), ms=4)
    ax.set(xlabel=f"{FAMILY_ERRORS[family]} (%)", ylabel="success (%)", ylim=(-5, 105))
    ax.grid(alpha=0.3)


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


def _plant_weights(summary):
    """The campaign's plant weights, or, in a summary written before they were kept, its model's."""
    from ..model import load_model
    from ..sim.campaign import plant_weights

    return summary.get("plant_weights") or plant_weights(load_model(summary["model"]))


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
        fig = success_figure(summary["campaign"], frame, _plant_weights(summary))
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

