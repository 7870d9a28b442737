"""Run a scenario with the C software-in-the-loop executable and summarise its logs."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

from ..errors import BridgeError
from ..paths import BUILD_DIR, OUT_DIR, relative
from ..scenario import load_scenario, render_params


def sil_executable(model_name):
    """The SIL executable built for a model (``make runtime``)."""
    return BUILD_DIR / model_name / "fbm_sil"


def _progress_bar(fraction, width=40):
    filled = int(round(fraction * width))
    return f"\r  [{'#' * filled}{'.' * (width - filled)}] {100 * fraction:5.1f} %"


def run_scenario(ref, out_dir=OUT_DIR, progress=True):
    """Render a scenario's parameter file, run it, and return its metrics.

    Parameters
    ----------
    ref : str or Scenario
        ``<model>/<name>``, or a scenario (:meth:`codegen.scenario.Scenario.with_params`).
    out_dir : Path
        Logs go to ``out_dir/<model>/<name>.csv`` and ``.json``.
    progress : bool
        Draw a progress bar on standard error.

    Returns
    -------
    dict
        The run's metrics (the JSON file), plus ``log``, ``metrics_file`` and ``params_file``.

    Raises
    ------
    BridgeError
        The executable is not built, or it refused the parameters or failed.
    """
    scenario = load_scenario(ref) if isinstance(ref, str) else ref
    folder = Path(out_dir) / scenario.model.name
    folder.mkdir(parents=True, exist_ok=True)
    params_file = folder / f"{scenario.name}.params"
    params_file.write_text(render_params(scenario))
    prefix = folder / scenario.name
    metrics = run_sil(scenario.model.name, params_file, prefix, progress=progress, label=scenario.ref)
    metrics.update(log=str(prefix.with_suffix(".csv")), metrics_file=str(prefix.with_suffix(".json")),
                   params_file=str(params_file))
    return metrics


def run_sil(model_name, params_file, prefix, progress=False, label=None):
    """Run the SIL executable of a model on a parameter file; logs at ``prefix.csv`` and ``.json``.

    Returns
    -------
    dict
        The run's metrics (the JSON file).

    Raises
    ------
    BridgeError
        The executable is not built, or it refused the parameters or failed.
    """
    exe = sil_executable(model_name)
    if not exe.is_file():
        raise BridgeError(f"{exe} is not built; run `make runtime`")
    proc = subprocess.Popen([str(exe), str(params_file), str(prefix)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    for line in proc.stdout:
        if line.startswith("progress ") and progress:
            sys.stderr.write(_progress_bar(float(line.split()[1])))
            sys.stderr.flush()
    stderr = proc.stderr.read()
    proc.wait()
    if progress:
        sys.stderr.write("\n")
    if proc.returncode != 0:
        raise BridgeError(f"{exe.name} failed on {label or params_file} (exit {proc.returncode}): {stderr.strip()}")
    return json.loads(Path(f"{prefix}.json").read_text())


def summary_table(ref, metrics):
    """A plain-text summary of one run's metrics."""
    rows = [
        ("scenario", ref),
        ("status", f"{metrics['status']} at t = {metrics['final_time']:.3f} s ({metrics['reason']})"),
        ("steps", f"{metrics['steps']} of dt = {metrics['dt']} s, wall time {metrics['wall_time']:.2f} s"),
        ("max base deflection", ", ".join(f"{x:.4g}" for x in metrics["max_base_deflection"])),
        ("max tip error", f"{metrics['max_tip_error']:.4g} m (axes "
                          + ", ".join(f"{x:.3g}" for x in metrics["max_tip_error_axis"]) + ")"),
        ("final tip error", f"{metrics['final_tip_error']:.4g} m"),
        ("neighbourhood", "never entered" if metrics["t_in"] < 0 else
         f"t_in = {metrics['t_in']:.3f} s, t_out = "
         + ("none" if metrics["t_out"] < 0 else f"{metrics['t_out']:.3f} s")),
        ("saturations / faults", f"{metrics['saturations']} / {metrics['input_faults'] + metrics['output_faults']}"),
        ("log", relative(metrics["log"])),
    ]
    width = max(len(k) for k, _ in rows)
    return "\n".join(f"  {k.ljust(width)}  {v}" for k, v in rows)
