"""The analysis figures: pole migration, base damping, self-motion, frequency responses."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..contract import MODES
from ..emit.atomic import save_figure

_COLOURS = ("tab:blue", "tab:orange", "tab:green", "tab:purple", "tab:brown", "tab:pink")
_MODE_STYLE = {mode: {"color": _COLOURS[i % len(_COLOURS)]} for i, mode in enumerate(MODES)}
_GROUP_MARKER = {"base": "o", "tip": "^", "self": "s"}


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, stem):
    plt = _plt()
    stem = Path(stem)
    stem.parent.mkdir(parents=True, exist_ok=True)
    save_figure(fig, stem.with_suffix(".png"), dpi=110)
    save_figure(fig, stem.with_suffix(".svg"))
    plt.close(fig)
    return stem.with_suffix(".png")


def _shade_windows(ax, result):
    for a, b in result["run"]["neighbourhood"]:
        ax.axvspan(a, b, color="tab:red", alpha=0.12, lw=0)


def pole_migration(result, stem):
    """Poles of every mode's frozen closed loop along the run, coloured by time (symlog axes)."""
    plt = _plt()
    points = result["points"]
    times = np.array([p["t"] for p in points])
    fig, axes = plt.subplots(1, len(MODES), figsize=(5 * len(MODES), 5.5), sharey=True)
    base_re = [abs(b["re"]) for p in points for m in MODES for b in p["modes"][m]["base"] if b["re"] != 0]
    linthresh = float(10.0 ** np.clip(np.floor(np.log10(np.median(base_re))), -3, 1)) if base_re else 1.0
    norm = plt.Normalize(times.min(), times.max() if times.max() > times.min() else times.min() + 1)
    scatter = None
    for ax, mode in zip(axes, MODES):
        for group, marker in _GROUP_MARKER.items():
            xs, ys, cs = [], [], []
            for p in points:
                rec = p["modes"][mode]
                for (re, im), g in zip(rec["poles"], rec["group"]):
                    if g == group:
                        xs.append(re)
                        ys.append(im)
                        cs.append(p["t"])
            if xs:
                scatter = ax.scatter(xs, ys, c=cs, cmap="viridis", norm=norm, marker=marker,
                                     s=14 if group == "base" else 7,
                                     alpha=0.8, linewidths=0, label=f"{group} modes")
        ax.axvline(0.0, color="k", lw=0.8)
        ax.set_xscale("symlog", linthresh=linthresh)
        ax.set_yscale("symlog", linthresh=1.0)
        ax.tick_params(axis="x", labelsize=7, labelrotation=45)
        ax.set_xlabel(f"Re (1/s), linear within +-{linthresh:g}")
        ax.set_title(f"{mode}" + (" (inside the neighbourhood)" if mode == result["run"]["inside_mode"] else ""))
        ax.grid(alpha=0.3)
        ax.legend(loc="lower left", fontsize=8)
    axes[0].set_ylabel("Im (rad/s)")
    if scatter is not None:
        fig.colorbar(scatter, ax=axes, label="t (s)", shrink=0.9)
    fig.suptitle(f"{result['ref']}: poles of the frozen closed loop along the run "
                 "(marker: base / tip / self-motion participation)")
    return _save(fig, stem)


def damping(result, stem):
    """Base-mode damping ratio, spectral abscissa and |det A| against time, neighbourhood shaded."""
    plt = _plt()
    points = result["points"]
    t = np.array([p["t"] for p in points])
    fig, axes = plt.subplots(3, 1, figsize=(11, 10), sharex=True)
    for mode in MODES:
        axes[0].plot(t, [p["modes"][mode]["base_zeta_min"] for p in points], lw=1.0,
                     label=f"{mode}: least damped base mode", **_MODE_STYLE[mode])
        tz = [(p["t"], b["zeta"]) for p in points for b in p["modes"][mode]["base"]]
        axes[0].scatter([a for a, _ in tz], [b for _, b in tz], s=4, alpha=0.5, linewidths=0,
                        label=f"{mode}: every base mode", **_MODE_STYLE[mode])
        axes[1].plot(t, [p["modes"][mode]["abscissa"] for p in points], lw=1.0, label=f"{mode}: all poles",
                     **_MODE_STYLE[mode])
        axes[1].plot(t, [p["modes"][mode]["base_abscissa"] for p in points], lw=1.0, ls="--",
                     label=f"{mode}: base poles", **_MODE_STYLE[mode])
        tip = [p["modes"][mode]["abscissa_by_group"]["tip"] for p in points]
        axes[1].plot(t, [np.nan if x is None else x for x in tip], lw=1.0, ls=":", label=f"{mode}: tip poles",
                     **_MODE_STYLE[mode])
    active = [p["modes"][p["mode"]]["base_zeta_min"] for p in points]
    axes[0].plot(t, active, color="k", lw=2.5, alpha=0.25, label="logged mode (least damped base mode)")
    axes[0].axhline(result["linearisation"]["zeta_min"], color="tab:red", lw=0.8, ls="--", label="zeta_min")
    axes[0].axhline(0.0, color="k", lw=0.6)
    axes[0].set_ylabel("base-mode damping ratio")
    axes[0].set_yscale("symlog", linthresh=0.01)
    axes[1].axhline(0.0, color="k", lw=0.6)
    axes[1].set_yscale("symlog", linthresh=0.01)
    axes[1].set_ylabel("largest Re(pole) (1/s)")
    axes[2].semilogy(t, [abs(p["detA"]) for p in points], color="k", lw=1.0, label="|det A|")
    axes[2].axhline(result["run"]["d_max"], color="tab:red", lw=0.8, ls="--", label="d_max")
    axes[2].set_ylabel("|det A|")
    axes[2].set_xlabel("t (s)")
    for ax in axes:
        _shade_windows(ax, result)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, ncol=3, loc="best")
    fig.suptitle(f"{result['ref']}: frozen closed loop per mode (shaded: the neighbourhood of the log)")
    fig.tight_layout()
    return _save(fig, stem)


def self_motion(result, stem):
    """The rightmost self-motion pole of the VS loop along the run, with and without ``K_L``."""
    plt = _plt()
    data = result["self_motion"]
    points = data["points"]
    t = [p["t"] for p in points]
    fig, ax = plt.subplots(figsize=(11, 4.5))
    ax.plot(t, [np.nan if p["without"] is None else p["without"] for p in points], color="tab:red", lw=1.2,
            label="VS without self-motion damping (the printed law)")
    if data["summary"]["kl"] is not None:
        ax.plot(t, [np.nan if p["with"] is None else p["with"] for p in points], color="tab:blue", lw=1.2,
                label=f"VS with K_L = {data['summary']['kl']:g} 1/s")
    if result["run"]["t_out"] is not None and result["run"]["t_out"] >= 0:
        ax.axvline(result["run"]["t_out"], color="k", lw=0.8, ls="--", label="t_out")
    ax.axhline(0.0, color="k", lw=0.6)
    ax.set_yscale("symlog", linthresh=0.01)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("largest Re of a self-motion pole (1/s)")
    _shade_windows(ax, result)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.suptitle(f"{result['ref']}: the VS law's self-motion, frozen closed loop (shaded: the neighbourhood)")
    fig.tight_layout()
    return _save(fig, stem)


def bode(result, stem):
    """Frequency responses from the base force disturbance to the base deflection."""
    plt = _plt()
    entries = result["bode"]
    cols = max(len(entries), 1)
    fig, axes = plt.subplots(2, cols, figsize=(4.2 * cols, 7), squeeze=False, sharex="col")
    channels = [o[len("defl_"):] for o in result["linearisation"]["outputs"] if o.startswith("defl_")]
    k = len(channels)
    for c, entry in enumerate(entries):
        ax_m, ax_p = axes[0, c], axes[1, c]
        for mode in MODES:
            b = entry["modes"][mode]
            om = np.array(b["omega"])
            lw = 2.0 if mode == entry["active"] else 0.9
            label = mode + (" (logged)" if mode == entry["active"] else "") + (" unstable" if b["unstable"] else "")
            ax_m.loglog(om, b["sigma_max"], lw=lw, label=label, **_MODE_STYLE[mode])
            if k == 1:
                ax_p.semilogx(om, b["phase_deg"][0], lw=lw, **_MODE_STYLE[mode])
            elif mode == entry["active"]:
                for j, ph in enumerate(b["phase_deg"]):
                    ax_p.semilogx(om, ph, lw=1.0, ls=("-", "--", ":")[j % 3], label=f"{mode}: {channels[j]}",
                                  **_MODE_STYLE[mode])
        ax_m.set_title(f"t = {entry['t']:.3f} s, det A = {entry['detA']:.3g}", fontsize=9)
        ax_m.grid(alpha=0.3, which="both")
        ax_p.grid(alpha=0.3, which="both")
        ax_p.set_xlabel("omega (rad/s)")
        ax_m.legend(fontsize=7)
        if k > 1:
            ax_p.legend(fontsize=7)
    axes[0, 0].set_ylabel("deflection / force" + (" (largest singular value)" if k > 1 else ""))
    axes[1, 0].set_ylabel("phase (deg)" + (" (each joint, logged mode)" if k > 1 else ""))
    fig.suptitle(f"{result['ref']}: base force disturbance to base deflection, frozen closed loop")
    fig.tight_layout()
    return _save(fig, stem)
