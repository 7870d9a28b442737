"""Run a scenario with the C software-in-the-loop executable and summarise its logs."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

from ..emit.atomic import write_text
from ..errors import BuildError
from ..paths import BUILD_DIR, OUT_DIR, relative
from ..scenario import Scenario, load_scenario, render_params

#: Seconds the SIL is given to remove its partial logs after being asked to stop.
STOP_TIMEOUT = 10.0


def sil_executable(model_name):
    """The SIL executable built for a model (``make runtime``)."""
    return BUILD_DIR / model_name / "fbm_sil"


def describe(exe):
    """What a SIL executable was built from (``fbm_sil --describe``): ``model``, ``input_hash``
    and ``code_digest``, as a dict."""
    try:
        result = subprocess.run([str(exe), "--describe"], capture_output=True, text=True, timeout=60)
    except OSError as e:
        raise BuildError(f"{relative(exe)} cannot be run ({e.strerror}): run `make runtime`") from e
    pairs = [line.split(" ", 1) for line in result.stdout.splitlines() if " " in line]
    info = dict(pairs)
    if result.returncode != 0 or not {"model", "input_hash", "code_digest"} <= set(info):
        raise BuildError(f"{relative(exe)} does not describe its build (an older runtime): run `make runtime`")
    return info


def check_build(exe, model, generated=None):
    """Refuse an executable that is missing or was built from other inputs than ``model`` has now
    (its generated code in ``generated``, by default ``generated/<model>/``).

    Raises
    ------
    BuildError
        Not built; built for another model; built from another model file, URDF or tool versions
        (the input hash); or from other generated code than ``generated/<model>/`` holds (the
        code digest). Each message ends with the command that fixes it.
    """
    from ..emit.compiled import load_manifest
    from ..emit.generate import input_hash

    if not exe.is_file():
        raise BuildError(f"{relative(exe)} is not built: run `make runtime`")
    info = describe(exe)
    if info["model"] != model.name:
        raise BuildError(f"{relative(exe)} is built for model {info['model']!r}, not {model.name!r}: run `make runtime`")
    if info["input_hash"] != input_hash(model):
        raise BuildError(f"{relative(exe)} was built before the last change of {relative(model.model_file)}, "
                         f"{model.urdf.name} or the tools (its input hash differs): run `make runtime`")
    try:
        code = load_manifest(model.name, generated)["code_digest"]
    except (FileNotFoundError, KeyError, ValueError):
        code = None
    if info["code_digest"] != code:
        where = relative(generated) if generated else f"generated/{model.name}"
        raise BuildError(f"{relative(exe)} was built from other generated code than {where}/ "
                         "holds now: run `make runtime`")


def _log_files(prefix):
    return [prefix.with_name(prefix.name + suffix) for suffix in (".csv", ".json")]


def _stop(proc, prefix):
    """Stop the SIL (it removes its partial logs on SIGTERM) and remove whatever it left."""
    if proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(timeout=STOP_TIMEOUT)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
    for log in _log_files(prefix):
        log.with_name(log.name + ".partial").unlink(missing_ok=True)


def _run_sil(argv, prefix, shown):
    """Run the SIL, showing its progress on ``shown`` (a :class:`Progress`); (exit status,
    standard error). Interrupted (Ctrl-C, SIGTERM), it stops the SIL and leaves no partial log.

    The SIL's standard output is a pipe either way: if this process dies, the SIL's next progress
    line gets SIGPIPE and stops it. With no bar to draw, the lines are not read as they come (a
    wake-up of this process each: measured, about a third of a campaign worker's own CPU per
    short planar3 run) but once the SIL has ended: a run prints at most 101 (about 1.5 kB),
    which the pipe holds."""
    proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        if shown.live:
            for line in proc.stdout:
                if line.startswith("progress "):
                    shown.update(float(line.split()[1]))
        else:
            proc.wait()
        stderr = proc.stderr.read()
        proc.wait()
    except BaseException:
        _stop(proc, prefix)
        shown.stop()
        raise
    return proc.returncode, stderr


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
        self.stop()
        self.stream.write(f"  {self.label}: {outcome} ({elapsed:.1f} s)\n")
        self.stream.flush()

    def stop(self):
        """End the bar's line without a result (the error that follows says what happened)."""
        if self.live and self.shown is not None:
            self.stream.write("\n")
            self.stream.flush()
            self.shown = None


class _Silent:
    live = False

    def update(self, fraction):
        pass

    def done(self, outcome):
        pass

    def stop(self):
        pass


def run_scenario(ref, out_dir=OUT_DIR, progress=True, allow_large_log=False, executable=None,
                 generated=None):
    """Render a scenario's parameter file, run it, and return its metrics.

    Parameters
    ----------
    ref : str, Path or Scenario
        ``<model>/<name>``, the path of a scenario file (:func:`codegen.scenario.load_scenario`),
        or a scenario (:meth:`codegen.scenario.Scenario.with_params`).
    out_dir : Path
        Logs go to ``out_dir/<model>/<name>.csv`` and ``.json``.
    progress : bool
        Show the progress on standard error (:class:`Progress`: a bar on a terminal, one line
        per run elsewhere).
    allow_large_log : bool
        Run even when the log would be larger than the SIL's limit (``fbm_sil --help``).
    executable, generated : Path, optional
        The SIL executable and the generated folder it was built from (a model built elsewhere);
        ``build/<model>/fbm_sil`` and ``generated/<model>/`` by default.

    Returns
    -------
    dict
        The run's metrics (the JSON file), plus ``log``, ``metrics_file`` and ``params_file``.

    Raises
    ------
    BuildError
        The executable is not built or stale (:func:`check_build`), or it refused the
        parameters or failed; the previous logs are then left as they were.
    OSError
        The parameter file cannot be written (its partial file is removed).
    """
    scenario = ref if isinstance(ref, Scenario) else load_scenario(ref)
    exe = Path(executable) if executable else sil_executable(scenario.model.name)
    check_build(exe, scenario.model, generated)
    folder = Path(out_dir) / scenario.model.name
    folder.mkdir(parents=True, exist_ok=True)
    params_file = folder / f"{scenario.name}.params"
    write_text(params_file, render_params(scenario))
    prefix = folder / scenario.name
    metrics = run_sil(scenario.model.name, params_file, prefix, progress=progress, label=scenario.ref,
                      allow_large_log=allow_large_log, executable=exe)
    metrics.update(params_file=str(params_file))
    return metrics


def run_sil(model_name, params_file, prefix, progress=False, label=None, allow_large_log=False, executable=None):
    """Run the SIL executable of a model on a parameter file, its logs at ``prefix.csv`` and
    ``.json`` (the build is not checked here: :func:`check_build`).

    Returns
    -------
    dict
        The run's metrics (the JSON file), plus ``log`` and ``metrics_file``.

    Raises
    ------
    BuildError
        The executable is not built, or it refused the parameters or failed; the previous logs
        are then left as they were.
    """
    exe = Path(executable) if executable else sil_executable(model_name)
    if not exe.is_file():
        raise BuildError(f"{relative(exe)} is not built: run `make runtime`")
    prefix = Path(prefix)
    label = label or str(params_file)
    argv = [str(exe)] + (["--allow-large-log"] if allow_large_log else []) + [str(params_file), str(prefix)]
    shown = Progress(label) if progress else _Silent()
    status, stderr = _run_sil(argv, prefix, shown)
    if status != 0:
        how = f"exit {status}" if status > 0 else f"killed by {signal.Signals(-status).name}"
        shown.stop()
        raise BuildError(f"{exe.name} failed on {label} ({how}): {stderr.strip()}")
    csv, meta = _log_files(prefix)
    metrics = json.loads(meta.read_text())
    shown.done(f"{metrics['status']} at t = {metrics['final_time']:.3f} s")
    metrics.update(log=str(csv), metrics_file=str(meta))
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
