"""The ``fbm`` command line: --help is true; bad input, a stale build, a signal or a full disk
give one line on standard error, a non-zero status and no Python traceback, and leave nothing
half-written."""

from __future__ import annotations

import json
import os
import resource
import shutil
import signal
import subprocess
import time
from pathlib import Path

import pytest

from codegen.cli import build_parser, main
from codegen.errors import BridgeError
from codegen.logs import load_run
from codegen.paths import GENERATED_DIR, MODELS_DIR
from codegen.sim.simulate import sil_executable

from helpers import fbm_command, linked_model, require_built


def test_help_lists_every_command(capsys):
    with pytest.raises(SystemExit) as info:
        main(["--help"])
    assert info.value.code == 0
    out = capsys.readouterr().out
    for command in ("build-bridge", "generate", "new-model", "path-scan", "run-scan", "simulate", "analyze", "report"):
        assert command in out


def test_every_command_has_a_handler():
    parser = build_parser()
    for command in ("build-bridge", "path-scan planar3", "generate planar3"):
        args = parser.parse_args(command.split())
        assert callable(args.run)


def _one_line_error(capsys, status, argv, needle):
    assert main(argv) == status
    err = capsys.readouterr().err
    assert err.startswith("fbm: ") and err.count("\n") == 1 and needle in err, err


def test_unknown_model_gives_a_clear_error(capsys):
    _one_line_error(capsys, 1, ["generate", "no_such_model"], "model file not found")


def test_new_model_needs_a_urdf(capsys):
    with pytest.raises(SystemExit):
        main(["new-model", "arm"])
    assert "--urdf" in capsys.readouterr().err


def test_new_model_reports_a_missing_urdf(tmp_path, capsys):
    assert main(["new-model", "arm", "--urdf", str(tmp_path / "none.urdf"), "--into", str(tmp_path)]) == 1
    assert "URDF not found" in capsys.readouterr().err
    assert not (tmp_path / "arm").exists()


@pytest.mark.parametrize("command", ["simulate", "analyze"])
def test_a_model_that_does_not_exist_is_an_error_not_nothing_done(capsys, command):
    _one_line_error(capsys, 1, [command, "nomodel"], "no model 'nomodel'")


@pytest.mark.parametrize("argv,needle", [
    (["path-scan", "planar3", "--samples", "-3"], "expected an integer in [2, 4001], got '-3'"),
    (["path-scan", "planar3", "--samples", "x"], "expected an integer"),
    (["analyze", "planar3/slow_vs", "--points", "0"], "expected an integer in [2, 100000], got '0'"),
    (["analyze", "planar3/slow_vs", "--bode-times", "nan"], "expected a finite number"),
    (["analyze", "planar3/slow_vs", "--zeta-min", "inf"], "expected a finite number"),
    (["run-scan", "planar3/slow_vs", "--every", "-1"], "expected a positive number of seconds"),
])
def test_bad_options_are_refused_by_the_parser(capsys, argv, needle):
    with pytest.raises(SystemExit) as info:
        main(argv)
    assert info.value.code == 2 and needle in capsys.readouterr().err


@pytest.mark.parametrize("exception,status,needle", [
    (OSError(28, "No space left on device", "out/planar3/x.params"), 1,
     "fbm: error: No space left on device: out/planar3/x.params"),
    (BridgeError("the bridge failed on x.urdf (exit 1): Error: a\n  at line 3\n"), 1,
     "fbm: error: the bridge failed on x.urdf (exit 1): Error: a; at line 3"),
    (KeyboardInterrupt(), 130, "fbm: interrupted"),
    (TypeError("a bug"), 70, "fbm: internal error: TypeError: a bug (set FBM_TRACEBACK=1 to see where)"),
])
def test_what_a_command_raises_is_one_line_and_a_status(capsys, monkeypatch, exception, status, needle):
    import codegen.cli

    def fail(args):
        raise exception

    monkeypatch.setattr(codegen.cli, "_cmd_report", fail)
    monkeypatch.delenv("FBM_TRACEBACK", raising=False)
    _one_line_error(capsys, status, ["report"], needle)


# ---- As a user runs it: a fresh process, on copies of the models and of generated/ ---------

def _fbm(args, timeout=300, **folders):
    return subprocess.run(fbm_command(args, **folders), capture_output=True, text=True, timeout=timeout)


def _assert_one_line(result, status, needle):
    assert result.returncode == status, result.stderr
    assert "Traceback" not in result.stderr and result.stderr.count("\n") == 1, result.stderr
    assert needle in result.stderr, result.stderr


@pytest.fixture
def copies(tmp_path):
    """A copy of models/ with planar3 and of generated/planar3 (what `fbm generate` may touch)."""
    models, generated = tmp_path / "models", tmp_path / "generated"
    shutil.copytree(MODELS_DIR / "planar3", models / "planar3")
    shutil.copytree(GENERATED_DIR / "planar3", generated / "planar3")
    return models, generated


def _tree(folder):
    return {p.name: p.read_bytes() for p in folder.iterdir()}


def test_a_copied_model_that_keeps_its_name_overwrites_nothing(copies):
    # `cp -r models/planar3 models/bad1`: generate and simulate of bad1 used planar3's code and
    # output folders
    models, generated = copies
    shutil.copytree(models / "planar3", models / "bad1")
    before = _tree(generated / "planar3")
    for args in (["generate", "bad1"], ["simulate", "bad1/slow_vs", "--out", models.parent / "out"]):
        result = _fbm(args, MODELS_DIR=models, GENERATED_DIR=generated)
        _assert_one_line(result, 1, "name = 'planar3' but the model's folder is 'bad1'")
    assert _tree(generated / "planar3") == before and not (models.parent / "out").exists()


def test_generate_does_not_replace_the_code_of_another_model_file(copies):
    # a copy of planar3 kept elsewhere has planar3's name: its default destination is the
    # shipped model's generated/planar3/
    models, generated = copies
    before = _tree(generated / "planar3")
    result = _fbm(["generate", "planar3"], MODELS_DIR=models, GENERATED_DIR=generated)
    _assert_one_line(result, 1, "holds the code generated from models/planar3/model.toml, not from planar3/model.toml")
    assert _tree(generated / "planar3") == before


@pytest.mark.parametrize("old,new,needle", [
    ('angle_unit = "deg"', 'angle_unit = ["deg"]', "angle_unit must be one of"),
    ('mc_task = ["y"]', 'mc_task = [["y"]]', "[control].mc_task must list"),
    ("# planar3:", "# planar3 \udcff:", "not UTF-8 text"),
])
def test_a_bad_model_file_through_the_cli(copies, tmp_path, old, new, needle):
    models, generated = copies
    toml = models / "planar3" / "model.toml"
    toml.write_bytes(toml.read_text().replace(old, new, 1).encode("utf-8", "surrogateescape"))
    result = _fbm(["simulate", "planar3/slow_vs", "--out", tmp_path / "out"], MODELS_DIR=models)
    _assert_one_line(result, 1, needle)


def test_simulate_refuses_an_executable_built_before_the_model_changed(tmp_path):
    sil = require_built(sil_executable("planar3"), "make runtime")
    models = tmp_path / "models"
    linked_model(models)                                   # the shipped files: accepted
    result = _fbm(["simulate", "planar3/fast_mc", "--out", tmp_path / "out", "--quiet"], MODELS_DIR=models)
    assert result.returncode == 0, result.stderr
    assert load_run("planar3/fast_mc", tmp_path / "out").metrics["input_hash"] == \
        subprocess.run([str(sil), "--describe"], capture_output=True, text=True).stdout.split()[3]
    toml = models / "planar3" / "model.toml"              # an edited model file: refused
    text = toml.read_text()
    toml.unlink()
    toml.write_text(text.replace("stiffness = [300.0]", "stiffness = [600.0]", 1))
    before = (tmp_path / "out" / "planar3" / "fast_mc.csv").read_bytes()
    result = _fbm(["simulate", "planar3/fast_mc", "--out", tmp_path / "out"], MODELS_DIR=models)
    _assert_one_line(result, 1, "was built before the last change of")
    assert "run `make runtime`" in result.stderr
    assert (tmp_path / "out" / "planar3" / "fast_mc.csv").read_bytes() == before


def _scenario(models, name, **changes):
    """A scenario of the linked planar3, fast_mc with some entries replaced (TOML text)."""
    text = (models / "planar3" / "scenarios" / "fast_mc.toml").read_text()
    lines = []
    for line in text.splitlines():
        key = line.split("=")[0].strip()
        lines.append(f"{key} = {changes[key]}" if key in changes and "=" in line else line)
    (models / "planar3" / "scenarios" / f"{name}.toml").write_text("\n".join(lines) + "\n")
    return f"planar3/{name}"


@pytest.mark.parametrize("changes,needle", [
    ({"dt": "1e-19"}, "[motion].dt must be in [1e-6, 0.1] s"),
    ({"duration": "0.05", "dt": "0.06", "t_in": "0.0", "t_out": "0.5"}, "is longer than the motion"),
    ({"t_in": "5.0", "t_out": "6.0"}, "is not before the end of the run"),
    ({"deflection": "[0.2]"}, "[initial].deflection must be smaller than"),
    ({"plant_max_deflection": "0.2"}, "max_deflection = 0.1 (the controller's input guard) is below"),
])
def test_a_bad_scenario_through_the_cli(tmp_path, changes, needle):
    models = tmp_path / "models"
    linked_model(models)
    ref = _scenario(models, "bad", **changes)
    result = _fbm(["simulate", ref, "--out", tmp_path / "out"], MODELS_DIR=models)
    _assert_one_line(result, 1, needle)
    assert not (tmp_path / "out").exists()


def test_a_log_above_the_limit_needs_to_be_asked_for(tmp_path):
    require_built(sil_executable("planar3"), "make runtime")
    models = tmp_path / "models"
    linked_model(models)
    ref = _scenario(models, "long", duration="1e4", rest="1e4")
    result = _fbm(["simulate", ref, "--out", tmp_path / "out"], MODELS_DIR=models)
    _assert_one_line(result, 1, "more than the 1000 MB allowed; shorten the run, raise dt or log_every, or pass "
                                "--allow-large-log")
    assert sorted(p.name for p in (tmp_path / "out" / "planar3").iterdir()) == ["long.params"]


# ---- Signals -------------------------------------------------------------------------------

def _start_long_run(tmp_path):
    """`fbm simulate` of a run of hours (--allow-large-log), in its own process group, once its
    SIL writes the log."""
    require_built(sil_executable("planar3"), "make runtime")
    models = tmp_path / "models"
    linked_model(models)
    ref = _scenario(models, "long", duration="1e4", rest="1e4")
    out = tmp_path / "out"
    proc = subprocess.Popen(fbm_command(["simulate", ref, "--out", out, "--quiet", "--allow-large-log"],
                                        MODELS_DIR=models), stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, start_new_session=True)
    partial = out / "planar3" / "long.csv.partial"
    deadline = time.monotonic() + 60
    while not (partial.is_file() and partial.stat().st_size > 100_000):
        assert time.monotonic() < deadline and proc.poll() is None, proc.stderr.read() if proc.poll() else ""
        time.sleep(0.05)
    return proc, out


def _processes_naming(text):
    """PIDs whose command line mentions ``text`` (the SIL of a test's own run)."""
    pids = []
    for entry in Path("/proc").iterdir():
        try:
            if entry.name.isdigit() and text.encode() in (entry / "cmdline").read_bytes():
                pids.append(int(entry.name))
        except OSError:
            pass
    return pids


def _left(out):
    return sorted(p.name for p in (out / "planar3").iterdir())


@pytest.mark.parametrize("sig,group,status,needle", [
    (signal.SIGINT, True, 130, "fbm: interrupted"),         # Ctrl-C: the terminal signals the group
    (signal.SIGTERM, False, 143, "fbm: stopped by SIGTERM"),  # `kill PID` of fbm alone
    (signal.SIGHUP, False, 129, "fbm: stopped by SIGHUP"),
])
def test_a_signal_stops_simulate_and_leaves_no_partial_log(tmp_path, sig, group, status, needle):
    proc, out = _start_long_run(tmp_path)
    (os.killpg if group else os.kill)(proc.pid, sig)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == status and err.strip() == needle and "Traceback" not in err, err
    assert _left(out) == ["long.params"]
    assert _processes_naming(str(out)) == []


def test_simulate_killed_leaves_a_sil_that_stops_itself(tmp_path):
    # SIGKILL gives fbm no chance; its SIL notices at its next progress line (its reader gone:
    # SIGPIPE) and removes its partial log
    proc, out = _start_long_run(tmp_path)
    proc.kill()
    proc.wait()
    deadline = time.monotonic() + 60
    while _processes_naming(str(out)) or _left(out) != ["long.params"]:
        assert time.monotonic() < deadline, (_processes_naming(str(out)), _left(out))
        time.sleep(0.05)


# ---- A full disk ---------------------------------------------------------------------------

@pytest.fixture(params=["tmpfs", "rlimit"])
def small_disk(request, tmp_path):
    """``make(free_bytes)`` -> (folder, preexec_fn): a folder where a file of more than
    ``free_bytes`` cannot be written, and the function to run a child with.

    'tmpfs': a small tmpfs mounted there (root only) and filled to ``free_bytes``: writes fail
    with ENOSPC, the real thing. 'rlimit': RLIMIT_FSIZE at ``free_bytes`` with SIGXFSZ ignored:
    a write beyond it fails with EFBIG, through the same path as ENOSPC in both the SIL (a
    write error, then fclose) and Python (OSError), without privileges or an LD_PRELOAD."""
    folder = tmp_path / "disk"
    folder.mkdir()
    mounted = []

    def make(free_bytes, content=None):
        if request.param == "tmpfs":
            if os.geteuid() != 0:
                pytest.skip("mounting a tmpfs needs root")
            size = (sum(len(b) for b in (content or {}).values()) + free_bytes) // 4096 * 4096 + 64 * 4096
            if subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(folder)]).returncode:
                pytest.skip("cannot mount a tmpfs here")
            mounted.append(folder)
        for name, data in (content or {}).items():
            (folder / name).parent.mkdir(parents=True, exist_ok=True)
            (folder / name).write_bytes(data)
        if request.param == "tmpfs":
            stat = os.statvfs(folder)
            with open(folder / "filler", "wb") as f:
                f.write(b"\0" * max(stat.f_bavail * stat.f_frsize - free_bytes, 0))
            return folder, None

        def limit():
            signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
            resource.setrlimit(resource.RLIMIT_FSIZE, (free_bytes, free_bytes))
        return folder, limit

    yield make
    for m in mounted:
        subprocess.run(["umount", "-l", str(m)])


def _fbm_on_disk(args, preexec, **folders):
    return subprocess.run(fbm_command(args, **folders), capture_output=True, text=True, timeout=300,
                          preexec_fn=preexec)


@pytest.fixture
def good_log(tmp_path):
    """A complete log of planar3/fast_mc (the previous good run a failed one must leave)."""
    require_built(sil_executable("planar3"), "make runtime")
    models = tmp_path / "models"
    linked_model(models)
    out = tmp_path / "good"
    assert _fbm(["simulate", "planar3/fast_mc", "--out", out, "--quiet"], MODELS_DIR=models).returncode == 0
    return models, {f"planar3/{p.name}": p.read_bytes() for p in (out / "planar3").iterdir()}


def test_a_full_disk_fails_the_run_and_keeps_the_previous_log(small_disk, good_log):
    models, files = good_log
    disk, preexec = small_disk(64 * 1024, files)         # room for the parameters, not the log
    result = _fbm_on_disk(["simulate", "planar3/fast_mc", "--out", disk, "--quiet"], preexec, MODELS_DIR=models)
    _assert_one_line(result, 1, "fbm_sil failed on planar3/fast_mc (exit 3): fbm_sil: cannot write")
    assert sorted(p.name for p in (disk / "planar3").iterdir()) == sorted(Path(n).name for n in files)
    assert load_run("planar3/fast_mc", disk).metrics["csv_bytes"] == len(files["planar3/fast_mc.csv"])


def test_a_full_disk_leaves_no_empty_parameter_file(small_disk, good_log):
    models, files = good_log
    disk, preexec = small_disk(0, files)
    result = _fbm_on_disk(["simulate", "planar3/fast_mc", "--out", disk], preexec, MODELS_DIR=models)
    _assert_one_line(result, 1, "planar3/fast_mc.params")
    assert (disk / "planar3" / "fast_mc.params").read_bytes() == files["planar3/fast_mc.params"]
    assert not (disk / "planar3" / "fast_mc.params.partial").exists()


def _tmpfs_only(request):
    # under RLIMIT_FSIZE the bridge, which writes its own files, fails first: the write of the
    # output would not be reached
    if request.node.callspec.params["small_disk"] == "rlimit":
        pytest.skip("the bridge's own files exceed the file-size limit before the output is written")


def test_a_full_disk_leaves_the_generated_tree_whole(small_disk, copies, request):
    _tmpfs_only(request)
    models, generated = copies
    linked = models.parent / "linked"
    linked_model(linked)
    tree = _tree(generated / "planar3")
    disk, preexec = small_disk(16 * 1024, {f"planar3/{n}": b for n, b in tree.items()})
    # regenerating the same inputs writes the same files: a changed model makes it replace them
    toml = linked / "planar3" / "model.toml"
    text = toml.read_text()
    toml.unlink()
    toml.write_text(text.replace("stiffness = [300.0]", "stiffness = [301.0]", 1))
    manifest = json.loads(tree["manifest.json"])
    manifest["model_file"] = "planar3/model.toml"      # the copy owns the copied tree
    (disk / "planar3" / "manifest.json").write_text(json.dumps(manifest, indent=2) + "\n")
    before = _tree(disk / "planar3")
    result = _fbm_on_disk(["generate", "planar3"], preexec, MODELS_DIR=linked, GENERATED_DIR=disk)
    _assert_one_line(result, 1, f"(is the disk full?): {disk}/.tmp-planar3-")
    assert _tree(disk / "planar3") == before
    assert sorted(p.name for p in disk.iterdir() if not p.name.startswith(".lock-")) in (["planar3"],
                                                                                          ["filler", "planar3"])


def test_a_full_disk_leaves_no_partial_analysis(small_disk, good_log, tmp_path, request):
    _tmpfs_only(request)
    models, files = good_log
    logs = tmp_path / "good"
    disk, preexec = small_disk(4 * 1024)
    result = _fbm_on_disk(["analyze", "planar3/fast_mc", "--points", "4", "--rates", "never", "--logs", logs,
                           "--out", disk], preexec, MODELS_DIR=models)
    _assert_one_line(result, 1, f"fbm: error: No space left on device: {disk}/analysis/planar3/")
    written = [p for p in disk.rglob("*") if p.is_file() and p.name != "filler"]
    assert all(not p.name.endswith(".partial") for p in written), written
    for p in written:  # whatever was written is whole
        if p.suffix == ".json":
            json.loads(p.read_text())


# ---- The analysis of a breakdown -----------------------------------------------------------

@pytest.fixture
def huge_gain_log(tmp_path):
    """A run with kp = 1e308: the torques saturate at once and the plant breaks down within
    0.1 s (a valid result); its log."""
    require_built(sil_executable("planar3"), "make runtime")
    models = tmp_path / "models"
    linked_model(models)
    ref = _scenario(models, "huge_kp", kp="[1e308, 1e308]")
    out = tmp_path / "out"
    result = _fbm(["simulate", ref, "--out", out, "--quiet"], MODELS_DIR=models)
    assert result.returncode == 0, result.stderr
    assert load_run(ref, out).metrics["status"] == "breakdown"
    return models, out, ref


def test_analyze_of_a_breakdown_with_an_overflowing_gain_is_a_result(huge_gain_log):
    models, out, ref = huge_gain_log
    result = _fbm(["analyze", ref, "--points", "6", "--rates", "never", "--out", out], MODELS_DIR=models)
    assert result.returncode == 0 and result.stderr == "", result.stderr
    assert "left out: the linearised loop is not finite there" in result.stdout
    data = json.loads((out / "analysis" / "planar3" / "huge_kp.json").read_text())
    assert data["run"]["status"] == "breakdown" and "note" in data


@pytest.mark.parametrize("cut", ["half", "header"])
def test_analyze_of_a_cut_log_is_refused_in_one_line(huge_gain_log, cut):
    models, out, ref = huge_gain_log
    csv = out / "planar3" / "huge_kp.csv"
    data = csv.read_bytes()
    csv.write_bytes(data[: len(data) // 2] if cut == "half" else data[: data.index(b"\n") + 1])
    result = _fbm(["analyze", ref, "--points", "6", "--out", out], MODELS_DIR=models)
    _assert_one_line(result, 1, "is not the CSV its JSON describes")
    assert "run `fbm simulate planar3/huge_kp` again" in result.stderr
