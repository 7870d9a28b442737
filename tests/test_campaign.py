"""Campaigns on the Dask engine: the results equal the same runs done one by one, a worker killed
mid-campaign loses no run, a failing run is recorded as failed, the same seed gives the same
runs, bad campaign files are refused with a message; and the singularity maps equal the
measures evaluated posture by posture."""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

from codegen.paths import BUILD_DIR, REPO_ROOT
from codegen.scenario import load_scenario
from codegen.sim import campaign as cmp
from codegen.sim.engine import dask_client, run_tasks
from codegen.sim.simulate import run_scenario

from helpers import NumericReference, require_built

#: What a run's wall time is: the only metric that may differ between two runs of the same file.
TIMED = ("wall_time",)

SMALL = """
description = "test: two laws on the slow path, short, plants and sensors drawn"
scenarios = ["planar3/slow_vs_off", "planar3/slow_sr"]
seed = 5
runs = {runs}

[parameters]
duration = {{value = 1.0}}
rest = {{value = 0.2}}
t_in = {{value = 0.5}}
plant_mass_scale = {{uniform = [0.9, 1.1]}}
plant_stiffness_scale = {{uniform = [0.8, 1.2]}}
sensor_base_noise = {{value = 1e-6}}
sensor_rate_noise = {{value = 1e-4}}
sensor_base_delay = {{choice = [0, 1, 2]}}
torque_bias = {{uniform = [-1e-3, 1e-3]}}
"""


@pytest.fixture(scope="module")
def built():
    for model in ("planar3",):
        require_built(BUILD_DIR / model / "fbm_sil", "make runtime")


def _write(tmp_path, text, name="small"):
    path = tmp_path / f"{name}.toml"
    path.write_text(textwrap.dedent(text))
    return path


@pytest.fixture(scope="module")
def client(built):
    with dask_client(workers=2) as c:
        yield c


def _one_by_one(campaign, row, out_dir):
    """The run of a results row done alone with run_scenario (Scenario.with_params)."""
    spec = next(s for s in cmp.run_specs(campaign, out_dir) if s["run"] == row["run"])
    scenario = load_scenario(row["scenario"]).with_params(row["run"], log_every=0, **spec["values"])
    return run_scenario(scenario, out_dir=out_dir, progress=False)


def _same_metrics(row, metrics):
    for key in cmp.METRICS:
        if key in TIMED:
            continue
        got = row["outcome" if key == "status" else key]
        assert np.array_equal(np.asarray(got), np.asarray(metrics[key])), f"{row['run']}: {key} {got} != {metrics[key]}"


def test_campaign_equals_the_runs_one_by_one(client, tmp_path):
    campaign = cmp.load_campaign(_write(tmp_path, SMALL.format(runs=5)))
    frame, summary = cmp.run_campaign(campaign, client, out_dir=tmp_path / "out", progress=False)
    assert len(frame) == 10 and frame["run"].is_unique and (frame["status"] == "ok").all()
    alone = {}
    for _, row in frame.iterrows():
        alone[row["run"]] = _one_by_one(campaign, row, tmp_path / "single")
        _same_metrics(row, alone[row["run"]])
    # the summary from the runs done alone: success is completed with a final tip error under 1 mm
    for ref, s in summary["scenarios"].items():
        mine = [alone[r] for r in frame[frame["scenario"] == ref]["run"]]
        ok = [m["status"] == "completed" and m["final_tip_error"] < 1e-3 for m in mine]
        assert s["runs"] == len(mine) == 5 and s["failed"] == 0
        assert s["completed"] == sum(m["status"] == "completed" for m in mine)
        assert s["successes"] == sum(ok) and s["success_rate"] == pytest.approx(sum(ok) / len(mine))
        assert s["p95_peak_deflection"] == pytest.approx(np.percentile([max(m["max_base_deflection"]) for m in mine], 95))
        assert s["p95_max_tip_error"] == pytest.approx(np.percentile([m["max_tip_error"] for m in mine], 95))
    # written whole, and read back as written
    loaded, on_disk = cmp.load_results(tmp_path / "out" / "campaigns" / "small")
    assert on_disk["scenarios"] == summary["scenarios"] and list(loaded["run"]) == list(frame["run"])
    # the report's table says the same, and its figure is written
    from codegen.paper.campaigns import write_campaign_report

    page = write_campaign_report(tmp_path / "out").read_text()
    for ref, s in summary["scenarios"].items():
        assert f"<td>{ref}</td><td>5</td><td>0</td><td>{s['completed']}</td><td>{100 * s['success_rate']:.1f} %</td>" in page
    assert (tmp_path / "out" / "campaigns" / "figures" / "small.png").is_file()
    # the draws within their distributions
    assert all(0.9 <= x <= 1.1 for v in frame["p.plant_mass_scale"] for x in v)
    assert all(0.8 <= x <= 1.2 for v in frame["p.plant_stiffness_scale"] for x in v)
    assert set(frame["p.sensor_base_delay"]) <= {0, 1, 2}
    # the draws are common to the laws: the same plant for both scenarios of a draw
    for draw, rows in frame.groupby("draw"):
        assert len({tuple(r) for r in rows["p.plant_mass_scale"]}) == 1
        assert rows["seed"].nunique() == 1


def test_same_seed_same_runs_other_seed_other_runs(tmp_path, built):
    a = cmp.run_specs(cmp.load_campaign(_write(tmp_path, SMALL.format(runs=4), "a")), tmp_path)
    b = cmp.run_specs(cmp.load_campaign(_write(tmp_path, SMALL.format(runs=4), "b")), tmp_path)
    c = cmp.run_specs(cmp.load_campaign(_write(tmp_path, SMALL.format(runs=4).replace("seed = 5", "seed = 6"), "c")),
                      tmp_path)
    assert [s["params_text"] for s in a] == [s["params_text"] for s in b]
    assert all(x["params_text"] != y["params_text"] for x, y in zip(a, c))


def test_a_killed_worker_loses_no_run(built, tmp_path):
    """SIGKILL a worker while it runs a chunk: its nanny restarts it, the scheduler runs the chunk
    again (one death is within the retry), and every run ends ok with the metrics of the run alone."""
    campaign = cmp.load_campaign(_write(tmp_path, SMALL.format(runs=6)))
    killed = []
    with dask_client(workers=2) as c:
        pids = c.run(os.getpid)

        def kill_one(index, row):
            if killed:
                return
            busy = [address for address, keys in c.processing().items() if keys]
            if busy:
                killed.append(pids[busy[0]])
                os.kill(killed[0], signal.SIGKILL)

        frame, summary = cmp.run_campaign(campaign, c, out_dir=tmp_path / "out", progress=False, on_result=kill_one)
        restarted = c.run(os.getpid)
    assert killed and killed[0] not in restarted.values(), "no worker was killed"
    assert len(frame) == 12 and frame["run"].is_unique and (frame["status"] == "ok").all(), frame["error"].tolist()
    assert all(s["failed"] == 0 and s["runs"] == 6 for s in summary["scenarios"].values())
    for _, row in frame.iterrows():
        _same_metrics(row, _one_by_one(campaign, row, tmp_path / "single"))


def _worker_settings():
    import signal as worker_signal

    import dask

    from codegen.sim.engine import LOCAL_CONFIG

    return {key: dask.config.get(key) for key in LOCAL_CONFIG}, worker_signal.getsignal(worker_signal.SIGINT)


def test_the_local_workers_run_with_the_engine_settings_and_ignore_sigint(client):
    """What the engine sets for its local cluster reaches the worker processes (Dask's nanny hands
    them its configuration), and every worker ignores SIGINT (the preload)."""
    from codegen.sim.engine import LOCAL_CONFIG

    settings = client.run(_worker_settings)
    assert len(settings) == 2
    for config, sigint in settings.values():
        assert config == LOCAL_CONFIG and sigint == signal.SIG_IGN


def test_a_task_whose_worker_dies_every_time_is_recorded_as_failed(built):
    """os._exit(3) kills the worker that runs it: tried twice (allowed_failures = 1), then recorded
    with the reason."""
    with dask_client(workers=2) as c:
        results = run_tasks(c, os._exit, [3], lambda spec, message: ("failed", spec, message), progress=False)
    assert results == [("failed", 3, "its worker died 2 times")]


def test_a_failing_run_is_retried_then_recorded_as_failed(client, tmp_path):
    campaign = cmp.load_campaign(_write(tmp_path, SMALL.format(runs=1)))
    specs = cmp.run_specs(campaign, tmp_path)
    specs[1] = dict(specs[1], params_text=specs[1]["params_text"].replace("dt = 0.001", "dt = 5"))
    rows = [row for chunk in run_tasks(client, cmp.run_chunk, [specs], cmp._chunk_failed, progress=False)
            for row in chunk]
    assert [(r["status"], r["attempts"]) for r in rows] == [("ok", 1), ("failed", 2)]
    assert "dt must be in [1e-6, 0.1] s" in rows[1]["error"] and rows[1]["success"] is False


@pytest.mark.parametrize("runs", [1, 3, 24, 96, 1000])
@pytest.mark.parametrize("workers", [1, 2, 7])
def test_chunks_keep_every_run_once_in_order_and_shrink_to_the_end(runs, workers):
    specs = list(range(runs))
    parts = cmp.chunks(specs, workers)
    assert [x for part in parts for x in part] == specs
    sizes = [len(p) for p in parts]
    assert sizes == sorted(sizes, reverse=True) and max(sizes) <= 16 and min(sizes[:-1], default=2) >= 2
    left = runs
    for size in sizes:  # none takes more than a quarter of a worker's share of what is left, or 2
        assert size <= max(2, left / (2 * workers)), (sizes, left)
        left -= size
    if runs >= 2 * workers * 16:
        assert sizes[0] == 16


BAD_FILES = [
    ("seed = 5", "", "missing key 'seed'"),
    ('scenarios = ["planar3/slow_vs_off", "planar3/slow_sr"]', "", "missing key 'scenarios'"),
    ("runs = 5", "runs = 5\nbogus = 1", "unknown key 'bogus'"),
    ("runs = 5", "runs = 0", "runs must be an integer in [1, 1000000], got 0"),
    ('"planar3/slow_sr"]', '"jemrms_sfa/sim_sr"]', "the scenarios must be of one model"),
    ('"planar3/slow_sr"]', '"planar3/nope"]', "scenario file not found"),
    ("[0.9, 1.1]}\nplant_s", "[1.1, 0.9]}\nplant_s", "uniform needs low <= high"),
    ("plant_mass_scale = {uniform", "plant_mass_scale = {gauss", "must be one of {value = a number or a list}"),
    ("plant_mass_scale =", "plant_mas_scale =", "unknown parameter [parameters].plant_mas_scale"),
    ("[0.9, 1.1]}\nplant_s", "[0.01, 0.05]}\nplant_s", "[plant].mass_scale value 1 must be in [0.1, 10]"),
    ("choice = [0, 1, 2]", "choice = [1000]", "[sensors].base_delay must be in [0, 100] steps"),
    ("[parameters]", "[parameters]\nkvs = {normal = [1.0]}", "normal takes [mean, std]"),
    ("[parameters]", "[grid]\nkl = 3\n[parameters]", "[grid].kl must be a non-empty list"),
]


@pytest.mark.parametrize("old, new, message", BAD_FILES)
def test_bad_campaign_files_say_what_is_wrong(tmp_path, built, old, new, message):
    good = SMALL.format(runs=5)
    text = good.replace(old, new, 1)
    assert text != good
    with pytest.raises(cmp.CampaignError) as e:
        cmp.load_campaign(_write(tmp_path, text))
    assert message in str(e.value) and "\n" not in str(e.value), str(e.value)


def test_the_command_line_prints_one_line_and_no_traceback(tmp_path, built):
    bad = _write(tmp_path, SMALL.format(runs=5).replace("runs = 5", "runs = -1"))
    result = subprocess.run([sys.executable, "-m", "codegen.cli", "campaign", str(bad)], capture_output=True,
                            text=True, cwd=REPO_ROOT, timeout=120)
    assert result.returncode == 1
    assert result.stderr.strip().splitlines() == [result.stderr.strip()], result.stderr
    assert "runs must be an integer in [1, 1000000], got -1" in result.stderr and "Traceback" not in result.stderr
    result = subprocess.run([sys.executable, "-m", "codegen.cli", "campaign", str(tmp_path / "missing.toml")],
                            capture_output=True, text=True, cwd=REPO_ROOT, timeout=120)
    assert result.returncode == 1 and "campaign file not found" in result.stderr and "Traceback" not in result.stderr


#: Full-length runs of the slow path (about 10 ms of SIL each here): enough of them that a signal
#: sent after the first chunk lands while most runs are still to come.
LONG = """
description = "test: two laws on the slow path, plants drawn, stopped part way"
scenarios = ["planar3/slow_vs_off", "planar3/slow_sr"]
seed = 7
runs = 100

[parameters]
plant_mass_scale = {uniform = [0.9, 1.1]}
sensor_base_noise = {value = 1e-6}
"""


def _stderr_until(process, finished, timeout=120):
    """Read the progress bar of ``fbm campaign`` from ``process`` until it counts ``finished``
    runs; what was read."""
    import time

    os.set_blocking(process.stderr.fileno(), False)
    text, deadline = "", time.monotonic() + timeout
    while time.monotonic() < deadline:
        text += (process.stderr.read() or b"").decode()
        counts = re.findall(r"\] (\d+) of \d+", text)
        if counts and int(counts[-1]) >= finished:
            return text
        assert process.poll() is None, f"fbm campaign ended before {finished} runs: {text}"
        time.sleep(0.01)
    raise AssertionError(f"no {finished} runs in {timeout} s: {text}")


@pytest.mark.parametrize("signum, to_group", [(signal.SIGINT, True), (signal.SIGTERM, False)],
                         ids=["ctrl-c to the process group", "sigterm"])
def test_a_stopped_campaign_writes_the_runs_that_finished(built, tmp_path, signum, to_group):
    """Ctrl-C at a terminal (SIGINT to every process of the command: client, workers, SILs) or
    SIGTERM to fbm, sent twice, once a chunk has finished: the results hold every run, those that
    finished equal to the same runs done alone and the others cancelled with no metrics; the
    summary says so; one line, no traceback, 128 + the signal; the cluster's processes gone."""
    import psutil

    path = _write(tmp_path, LONG, "long")
    out = tmp_path / "out"
    process = subprocess.Popen([sys.executable, "-m", "codegen.cli", "campaign", str(path), "--out", str(out)],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, cwd=REPO_ROOT, start_new_session=True)
    try:
        seen = _stderr_until(process, 1)
        cluster = psutil.Process(process.pid).children(recursive=True)
        for _ in range(2):
            os.killpg(process.pid, signum) if to_group else process.send_signal(signum)
        os.set_blocking(process.stderr.fileno(), True)
        _, rest = process.communicate(timeout=120)
    finally:
        process.kill()
    stderr = seen + rest.decode()
    _, alive = psutil.wait_procs(cluster, timeout=30)
    assert not alive, f"left running: {alive}"
    assert process.returncode == 128 + signum, stderr
    assert "Traceback" not in stderr, stderr
    campaign = cmp.load_campaign(path)
    specs = {s["run"]: s for s in cmp.run_specs(campaign, tmp_path)}
    frame, summary = cmp.load_results(out / "campaigns" / "long")
    finished = frame[frame["status"] != "cancelled"]
    counted = int(re.findall(r"\] (\d+) of", stderr)[-1])
    assert sorted(frame["run"]) == sorted(specs) and 1 <= counted <= len(finished) < len(specs)
    message = (f"fbm: {'interrupted' if signum == signal.SIGINT else 'stopped by SIGTERM'}: campaign long: "
               f"{len(finished)} of {len(specs)} runs finished, written to {out / 'campaigns' / 'long'}/ "
               f"(the other {len(specs) - len(finished)} recorded as cancelled)")
    assert stderr.strip().splitlines()[-1] == message, stderr
    assert summary["interrupted"] and summary["runs"] == len(specs) and summary["finished"] == len(finished)
    for ref, s in summary["scenarios"].items():
        mine = frame[frame["scenario"] == ref]
        assert s["runs"] == (mine["status"] != "cancelled").sum() and s["cancelled"] == (mine["status"] == "cancelled").sum()
    assert (finished["status"] == "ok").all(), finished["error"].tolist()
    for _, row in finished.iterrows():
        scenario = load_scenario(row["scenario"]).with_params(row["run"], log_every=0, **specs[row["run"]]["values"])
        _same_metrics(row, run_scenario(scenario, out_dir=tmp_path / "single", progress=False))
    cancelled = frame[frame["status"] == "cancelled"]
    assert cancelled["outcome"].isna().all() and cancelled["wall_time"].isna().all() and not cancelled["success"].any()
    assert (cancelled["error"] == f"cancelled: the campaign was stopped by {signal.Signals(signum).name}").all()
    for _, row in cancelled.iterrows():  # the draws of the runs not run are kept
        assert row["p.plant_mass_scale"].tolist() == list(specs[row["run"]]["values"]["plant_mass_scale"])
    from codegen.paper.campaigns import write_campaign_report

    assert f"Interrupted: {len(finished)} of {len(specs)} runs finished" in write_campaign_report(out).read_text()


#: ``fbm campaign`` with a Ctrl-C sent to its process group as soon as the local cluster's first
#: worker process exists: the worker is then still importing, before it can ignore SIGINT.
_CTRL_C_AT_START = """
import os, signal, sys, threading, time
import psutil
import codegen.sim.engine as engine
from codegen.cli import main

def is_worker(p):
    try:
        return "spawn_main" in " ".join(p.cmdline())
    except psutil.Error:  # ended meanwhile
        return False

def ctrl_c_at_the_first_worker():
    while not any(is_worker(p) for p in psutil.Process().children()):
        time.sleep(0.001)
    os.killpg(0, signal.SIGINT)

start = engine._local_cluster
def local_cluster(n):
    threading.Thread(target=ctrl_c_at_the_first_worker, daemon=True).start()
    return start(n)

engine._local_cluster = local_cluster
sys.exit(main(sys.argv[1:]))
"""


def test_a_ctrl_c_while_the_cluster_starts_stops_it_whole(built, tmp_path):
    """Ctrl-C to the process group while the workers start: the command says it was interrupted
    (130, one line, no traceback of its own or of a worker), writes nothing and leaves no process
    of its group running."""
    import psutil

    path = _write(tmp_path, SMALL.format(runs=2))
    out = tmp_path / "out"
    process = subprocess.Popen([sys.executable, "-c", _CTRL_C_AT_START, "campaign", str(path), "--out", str(out)],
                               stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, cwd=REPO_ROOT,
                               start_new_session=True)
    try:
        _, stderr = process.communicate(timeout=120)
    finally:
        process.kill()
    assert process.returncode == 128 + signal.SIGINT, stderr
    assert "Traceback" not in stderr and stderr.strip().splitlines()[-1] == "fbm: interrupted", stderr
    assert not (out / "campaigns" / "small").exists()
    deadline = time.monotonic() + 30
    while (left := [p for p in psutil.process_iter() if _group(p) == process.pid]) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not left, f"left running: {left}"


def _group(p):
    try:
        return os.getpgid(p.pid)
    except (ProcessLookupError, PermissionError):
        return None


def test_a_campaign_stopped_before_any_run_finished_writes_nothing(built, tmp_path, monkeypatch):
    """Stopped with no result back: the results of an earlier run of the file stay as they were."""
    import pandas as pd

    import codegen.sim.engine as engine

    campaign = cmp.load_campaign(_write(tmp_path, SMALL.format(runs=2)))
    folder = cmp.write_results(campaign, pd.DataFrame({"run": ["earlier"]}), {"campaign": "earlier"}, tmp_path)

    class NoWorkers:
        def scheduler_info(self):
            return {"workers": {"w1": {}, "w2": {}}}

    def stopped(client, function, specs, failed, **options):
        raise engine.TasksInterrupted(signal.SIGINT, [None] * len(specs))

    monkeypatch.setattr(engine, "run_tasks", stopped)
    with pytest.raises(cmp.CampaignInterrupted) as e:
        cmp.run_campaign(campaign, NoWorkers(), out_dir=tmp_path, progress=False)
    assert e.value.signum == signal.SIGINT and e.value.detail == "campaign small: no run had finished; nothing written"
    frame, summary = cmp.load_results(folder)
    assert list(frame["run"]) == ["earlier"] and summary == {"campaign": "earlier"}


def test_a_signal_during_the_write_waits_for_both_files(built, tmp_path, monkeypatch):
    """A Ctrl-C between runs.parquet and summary.json is held back until both are written: the
    pair is never one campaign's table and another's summary."""
    import pandas as pd

    campaign = cmp.load_campaign(_write(tmp_path, SMALL.format(runs=1)))
    cmp.write_results(campaign, pd.DataFrame({"run": ["old"]}), {"campaign": "old"}, tmp_path)
    write_text = cmp.write_text

    def signalled_then_written(path, text):
        os.kill(os.getpid(), signal.SIGINT)
        write_text(path, text)

    monkeypatch.setattr(cmp, "write_text", signalled_then_written)
    with pytest.raises(KeyboardInterrupt):
        cmp.write_results(campaign, pd.DataFrame({"run": ["new"]}), {"campaign": "new"}, tmp_path)
    frame, summary = cmp.load_results(tmp_path / "campaigns" / "small")
    assert list(frame["run"]) == ["new"] and summary == {"campaign": "new"}
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
    assert sorted(p.name for p in (tmp_path / "campaigns" / "small").iterdir()) == ["runs.parquet", "summary.json"]


def _known_frame():
    """Two laws on 90 draws of two bodies of weights 1/4 and 3/4, whose scales ``(1 + e - 3 d,
    1 + e + d)`` make an error of exactly ``e`` whatever ``d``. ``e`` is -4 % and +4 % once each
    (the range: 8 bins of 1 %) and the centre of bin b (-3.5 % + b %) 12 times, 3 times for bin 6.
    Law A succeeds where e < 0; law B everywhere but 4 of the 12 runs of bin 5. Per bin: runs
    [13, 12, 12, 12, 12, 12, 3, 13]; A's successes [13, 12, 12, 12, 0, 0, 0, 0], B's
    [13, 12, 12, 12, 12, 8, 3, 13]."""
    import pandas as pd

    errors = [-0.04, 0.04] + [-0.035 + 0.01 * b for b in range(8) for _ in range(3 if b == 6 else 12)]
    rows = []
    for i, e in enumerate(errors):
        d = 0.01 * ((7 * i) % 5 - 2)  # moves weight between the bodies, not the error
        in_bin = sum(1 for x in errors[:i] if x == e)
        for law, success in (("A", e < 0), ("B", not (abs(e - 0.015) < 1e-12 and in_bin < 4))):
            rows.append({"law": law, "status": "ok", "success": success, "p.plant_mass_scale": [1 + e - 3 * d, 1 + e + d],
                         "p.plant_stiffness_scale": [1.0]})
    return pd.DataFrame(rows), np.array(errors)


def test_success_against_the_plant_error_on_a_frame_known_in_closed_form():
    from codegen.paper.campaigns import MIN_RUNS, family_error, success_against

    frame, errors = _known_frame()
    a = frame[frame["law"] == "A"]
    assert np.allclose(family_error(a["p.plant_mass_scale"], [0.25, 0.75]), errors, rtol=0, atol=1e-15)
    edges, laws = success_against(frame, "plant_mass_scale", [0.25, 0.75])
    assert np.allclose(edges, np.linspace(-0.04, 0.04, 9), rtol=0, atol=1e-15)
    runs = [13, 12, 12, 12, 12, 12, 3, 13]
    assert sorted(laws) == ["A", "B"]
    assert laws["A"][0].tolist() == runs and laws["A"][1].tolist() == [13, 12, 12, 12, 0, 0, 0, 0]
    assert laws["B"][0].tolist() == runs and laws["B"][1].tolist() == [13, 12, 12, 12, 12, 8, 3, 13]
    assert [n >= MIN_RUNS for n in runs] == [True] * 6 + [False, True]
    # a family drawn with one value for every run has no spread: nothing to plot
    assert success_against(frame, "plant_stiffness_scale", [1.0]) is None


def test_wilson_interval_solves_its_quadratic():
    """The Wilson bounds are the p with n (k/n - p)^2 = z^2 p (1 - p); at k = 0 the upper one is
    z^2 / (n + z^2), at k = n the lower one n / (n + z^2)."""
    from codegen.paper.campaigns import Z95, wilson_interval

    z2 = Z95 ** 2
    low, high = wilson_interval(0, 10)
    assert low == pytest.approx(0.0, abs=1e-15) and high == pytest.approx(z2 / (10 + z2), rel=1e-12)
    low, high = wilson_interval(10, 10)
    assert low == pytest.approx(10 / (10 + z2), rel=1e-12) and high == pytest.approx(1.0, rel=1e-12)
    for k, n in ((3, 17), (50, 200), (1, 2)):
        for p in wilson_interval(k, n):
            assert n * (k / n - p) ** 2 == pytest.approx(z2 * p * (1 - p), rel=1e-9)
    from scipy.stats import norm

    assert Z95 == pytest.approx(norm.ppf(0.975), rel=1e-12)


@pytest.mark.parametrize("name", ["planar3", "jemrms_sfa"])
def test_the_mass_and_inertia_errors_are_the_mean_change_of_the_mass_matrix_diagonal(name):
    """The weights' error against the mass matrix of the drawn plant itself: Pinocchio's CRBA on the
    model with each body's mass scaled (centre of mass kept) or its inertia about the centre of
    mass scaled, as fd_param scales them; the mean of M_jj' / M_jj - 1 at the start posture. The
    weights of the two families add up to 1 (every M_jj is the sum of the bodies' shares)."""
    import pinocchio as pin

    from codegen.model import load_model
    from codegen.paper.campaigns import family_error

    model = load_model(name)
    weights = cmp.plant_weights(model)
    assert sum(weights["plant_mass_scale"]) + sum(weights["plant_inertia_scale"]) == pytest.approx(1.0, rel=1e-12)
    nominal = np.diag(pin.crba(model.pin_model, model.pin_model.createData(), model.q_rest))
    rng = np.random.default_rng(3)
    for family in ("plant_mass_scale", "plant_inertia_scale"):
        scales = rng.uniform(0.8, 1.2, model.nv)
        drawn = model.pin_model.copy()
        for j, s in enumerate(scales, start=1):
            body = drawn.inertias[j]
            mass, inertia = (body.mass * s, body.inertia) if family == "plant_mass_scale" else (body.mass, body.inertia * s)
            drawn.inertias[j] = pin.Inertia(mass, body.lever, inertia)
        changed = np.diag(pin.crba(drawn, drawn.createData(), model.q_rest))
        assert family_error([scales], weights[family])[0] == pytest.approx(np.mean(changed / nominal - 1), rel=1e-9, abs=1e-15)
    assert weights["plant_stiffness_scale"] == [1.0 / model.k] * model.k
    assert weights["plant_joint_damping_scale"] == [1.0 / model.n] * model.n


def test_the_success_figure_is_the_same_bytes_every_time(tmp_path):
    from codegen.paper import figures
    from codegen.paper.campaigns import success_figure

    frame, _ = _known_frame()
    weights = {"plant_mass_scale": [0.25, 0.75], "plant_stiffness_scale": [1.0]}
    for name in ("a", "b"):
        figures.save(success_figure("known", frame, weights), tmp_path / name)
    for suffix in (".png", ".svg"):
        assert (tmp_path / f"a{suffix}").read_bytes() == (tmp_path / f"b{suffix}").read_bytes(), suffix


def test_singularity_map_equals_numeric_pinocchio_posture_by_posture(client):
    """The map's batches (the generated measures on the engine) against det A, its row-normalised
    form and the reaction margin computed from A assembled with numeric Pinocchio."""
    from codegen.sim.singmap import postures, singularity_map

    require_built(BUILD_DIR / "planar3" / "libplanar3.so", "make runtime")
    result = singularity_map("planar3", client, samples=12, batch=25, progress=False)
    model = result["model"]
    numeric = NumericReference(model)
    _, q = postures(model, 12)
    assert result["detA"].shape == (12, 12)
    checked = 0
    for i in range(0, len(q), 7):
        A = numeric.A(q[i])
        det = np.linalg.det(A)
        Je, Hbm = A[:model.m], A[model.m:]
        if np.linalg.svd(Je, compute_uv=False)[-1] < 1e-6:  # the arm folded (the grid's corner): the
            continue                                         # projector is rounding on both sides
        checked += 1
        P = np.eye(model.n) - np.linalg.pinv(Je) @ Je
        margin = model.k / (np.linalg.norm(Hbm) * np.linalg.norm(np.linalg.pinv(Hbm @ P)))
        scale = np.abs(result["detA"]).max()
        assert abs(result["detA"].ravel()[i] - det) <= 1e-9 * scale, i
        assert result["hadamard"].ravel()[i] == pytest.approx(det / np.prod(np.linalg.norm(A, axis=1)),
                                                              rel=1e-8, abs=1e-12), i
        assert result["margin"].ravel()[i] == pytest.approx(margin, rel=1e-8), i
    assert checked >= 15
    # the map crosses the singularity: det A takes both signs on the grid
    assert (result["detA"] > 0).any() and (result["detA"] < 0).any()


def test_write_file_replaces_a_file_whole_or_not_at_all(tmp_path):
    from codegen.emit.atomic import write_file

    path = tmp_path / "result.json"
    write_file(path, lambda f: f.write("first\n"))
    assert path.read_text() == "first\n"
    umask = os.umask(0)
    os.umask(umask)
    assert path.stat().st_mode & 0o777 == 0o666 & ~umask

    def half_then_fail(f):
        f.write("half")
        raise RuntimeError("the writer failed")

    with pytest.raises(RuntimeError, match="the writer failed"):
        write_file(path, half_then_fail)
    assert path.read_text() == "first\n" and sorted(p.name for p in path.parent.iterdir()) == ["result.json"]


def test_an_existing_cluster_started_as_docs_campaigns_says_gives_the_same_runs(built, client, tmp_path):
    """`dask scheduler` and `dask worker` (docs/campaigns.md, "On several machines"), reached with
    --scheduler: the same file gives the same runs as on the local cluster."""
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    address = f"tcp://127.0.0.1:{port}"
    dask = str(Path(sys.executable).with_name("dask"))
    env = dict(os.environ, DASK_DISTRIBUTED__SCHEDULER__ALLOWED_FAILURES="1")
    quiet = dict(stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, cwd=REPO_ROOT, env=env)
    scheduler = subprocess.Popen([dask, "scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"], **quiet)
    worker = subprocess.Popen([dask, "worker", address, "--nworkers", "1", "--nthreads", "1", "--no-dashboard"], **quiet)
    try:
        campaign = cmp.load_campaign(_write(tmp_path, SMALL.format(runs=2)))
        with dask_client(scheduler=address) as remote:
            deadline = time.monotonic() + 60
            while not remote.scheduler_info()["workers"] and time.monotonic() < deadline:
                time.sleep(0.2)
            assert remote.run_on_scheduler(lambda dask_scheduler: dask_scheduler.allowed_failures) == 1
            there, _ = cmp.run_campaign(campaign, remote, out_dir=tmp_path / "remote", progress=False)
    finally:
        for process in (worker, scheduler):
            process.terminate()
            process.wait(timeout=30)
    here, _ = cmp.run_campaign(campaign, client, out_dir=tmp_path / "local", progress=False)
    assert (there["status"] == "ok").all() and list(there["run"]) == list(here["run"])
    for (_, a), (_, b) in zip(there.iterrows(), here.iterrows()):
        for key in a.index:
            if key not in TIMED:
                assert np.array_equal(np.asarray(a[key]), np.asarray(b[key])), (a["run"], key)


def test_the_map_joints_are_the_model_folders_choice(tmp_path):
    # Named in the model folder's singularity_map.toml, else the last two actuated joints; a file
    # that names anything else is refused with what was expected.
    import dataclasses

    from codegen.errors import ModelFileError
    from codegen.model import load_model
    from codegen.sim.singmap import MAP_FILE, map_joints

    model = load_model("planar3")
    assert map_joints(model) == (("joint2", "joint3"), [2, 3])
    moved = dataclasses.replace(model, model_file=tmp_path / "model.toml")
    assert map_joints(moved) == (model.actuated_joints[-2:], [model.k + model.n - 2, model.k + model.n - 1])
    for text in ('joints = ["joint1", "joint1"]', 'joints = ["joint1", "base_x"]', 'joints = ["joint1"]',
                 'joint = ["joint1", "joint2"]', "joints = ["):
        (tmp_path / MAP_FILE).write_text(text + "\n")
        with pytest.raises(ModelFileError, match=MAP_FILE):
            map_joints(moved)
    (tmp_path / MAP_FILE).write_text('joints = ["joint3", "joint1"]\n')
    assert map_joints(moved) == (("joint3", "joint1"), [3, 1])
