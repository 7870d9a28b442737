"""Run a scenario with the C software-in-the-loop executable and summarise its logs."""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

from ..errors import BridgeError
from ..paths import BUILD_DIR, OUT_DIR, relative
from ..scenario import load_scenario, render_params


def sil_executable(model_name):
    """The SIL executable built for a model (``make runtime``)."""
    return BUILD_DIR / model_name / "fbm_sil"


class Progress:
    """The progress of one run, fitted to where it goes.

    On a terminal, a bar redrawn in place (only when what it shows changes); in a log or CI
    (the stream is not a terminal) one line when the run ends, so a log holds one line per run.
    """

    def __init__(self, label, stream=None, width=40):
        self.label, self.width = label, width
        self.stream = stream if stream is not None else sys.stderr
        self.live = self.stream.isatty()
        self.shown = None
        self.start = time.monotonic()

    def update(self, fraction):
        if not self.live:
            return
        filled = int(round(fraction * self.width))
        text = f"\r  [{'#' * filled}{'.' * (self.width - filled)}] {100 * fraction:5.1f} %"
        if text != self.shown:
            self.stream.write(text)
            self.stream.flush()
            self.shown = text

    def done(self, outcome):
        elapsed = time.monotonic() - self.start
        if self.live:
            self.stream.write("\n")
        self.stream.write(f"  {self.label}: {outcome} ({elapsed:.1f} s)\n")
        self.stream.flush()


class _Silent:
    def update(self, fraction):
        pass

    def done(self, outcome):
        pass


def run_scenario(ref, out_dir=OUT_DIR, progress=True, executable=None):
    """Render a scenario's parameter file, run it, and return its metrics.

    Parameters
    ----------
    ref : str or Path
        ``<model>/<name>``, or the path of a scenario file (:func:`codegen.scenario.load_scenario`).
    out_dir : Path
        Logs go to ``out_dir/<model>/<name>.csv`` and ``.json``.
    progress : bool
        Show the progress on standard error (:class:`Progress`: a bar on a terminal, one line
        per run elsewhere).
    executable : Path, optional
        The SIL executable; ``build/<model>/fbm_sil`` by default.

    Returns
    -------
    dict
        The run's metrics (the JSON file), plus ``log``, ``metrics_file`` and ``params_file``.

    Raises
    ------
    BridgeError
        The executable is not built, or it refused the parameters or failed.
    """
    scenario = load_scenario(ref)
    exe = Path(executable) if executable else sil_executable(scenario.model.name)
    if not exe.is_file():
        raise BridgeError(f"{exe} is not built; run `make runtime`")
    folder = Path(out_dir) / scenario.model.name
    folder.mkdir(parents=True, exist_ok=True)
    params_file = folder / f"{scenario.name}.params"
    params_file.write_text(render_params(scenario))
    prefix = folder / scenario.name
    shown = Progress(scenario.ref) if progress else _Silent()
    proc = subprocess.Popen([str(exe), str(params_file), str(prefix)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    for line in proc.stdout:
        if line.startswith("progress "):
            shown.update(float(line.split()[1]))
    stderr = proc.stderr.read()
    proc.wait()
    if proc.returncode != 0:
        shown.done(f"failed (exit {proc.returncode})")
        raise BridgeError(f"{exe.name} failed on {ref} (exit {proc.returncode}): {stderr.strip()}")
    metrics = json.loads(prefix.with_suffix(".json").read_text())
    shown.done(f"{metrics['status']} at t = {metrics['final_time']:.3f} s")
    metrics.update(log=str(prefix.with_suffix(".csv")), metrics_file=str(prefix.with_suffix(".json")),
                   params_file=str(params_file))
    return metrics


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
