"""Killed and concurrent writers: ``fbm generate``'s tree and the SIL's logs are whole at every
moment, the old ones or the new ones, never a mix.

Two ways of looking at "every moment": processes killed by SIGKILL at random times (what a
crash leaves), and a process group frozen by SIGSTOP at random times and inspected before it
goes on (what a kill at that instant would leave, sampled hundreds of times in a few seconds:
a frozen process writes nothing more, as a killed one; the test waits until the kernel reports
it stopped before it looks). Each loop is bounded in time.
"""

from __future__ import annotations

import os
import random
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path
from unittest import mock

import pytest

from codegen.errors import LogError
from codegen.logs import load_run
from codegen.paths import MODELS_DIR
from codegen.scenario import load_scenario, render_params
from codegen.sim.simulate import sil_executable

from helpers import require_built

GENERATED_FILES = {"planar3.c", "planar3.h", "planar3_model.h", "manifest.json"}

#: A process that generates into DEST from each model file in turn, as fast as it can: the
#: functions are derived once per file by the fixture and loaded here (the derivation is not
#: what is tested), then every round is the whole of `generate` (lock, clean-up, staging,
#: writing, swap). The derived-functions cache goes to ROOT/cache (not build/). Prints "ready"
#: when the rounds begin.
_GENERATE_LOOP = """
import sys
from pathlib import Path
import codegen.emit.derived as derived
import codegen.emit.generate as g
from codegen.model import load_model

dest, root, rounds, files = Path(sys.argv[1]), Path(sys.argv[2]), int(sys.argv[3]), sys.argv[4:]
derived.CACHE_DIR = root / "cache"
functions = {str(load_model(f).model_file): derived.load_functions(root / "fn" / str(i))
             for i, f in enumerate(files)}
g.derive_model = lambda model: functions[str(model.model_file)]
print("ready", flush=True)
sys.stdout.close()
for i in range(rounds):
    g.generate(files[i % len(files)], destination=dest)
"""


@pytest.fixture(scope="module")
def variants(tmp_path_factory):
    """Two versions of planar3 (folders named planar3: the folder names the model): the shipped
    one and one with another base stiffness; their generated trees (the references)."""
    import codegen.emit.derived as derived
    import codegen.emit.generate as g
    from codegen.derive import derive_model
    from codegen.model import load_model

    root = tmp_path_factory.mktemp("variants")
    files, trees = [], []
    for i, stiffness in enumerate(("300.0", "301.0")):
        folder = root / "ab"[i] / "planar3"
        shutil.copytree(MODELS_DIR / "planar3", folder)
        toml = folder / "model.toml"
        toml.write_text(toml.read_text().replace("stiffness = [300.0]", f"stiffness = [{stiffness}]", 1))
        derived.save_functions(derive_model(load_model(toml)), root / "fn" / str(i))
        functions = derived.load_functions(root / "fn" / str(i))  # as the loop has them (their order)
        with mock.patch.object(derived, "CACHE_DIR", root / "cache"), \
                mock.patch.object(g, "derive_model", lambda model: functions):
            trees.append(_read_tree(g.generate(toml, destination=root / "ref" / "ab"[i])))
        files.append(toml)
    assert trees[0] != trees[1] and set(trees[0]) == GENERATED_FILES
    return root, files, trees


def _read_tree(folder):
    return {p.name: p.read_bytes() for p in Path(folder).iterdir()}


def _whole(folder, trees, existed=True):
    """The generated folder is one of the reference trees, byte for byte (or, when no
    generation has finished yet, absent)."""
    if not folder.exists():
        return not existed
    return _read_tree(folder) in trees


def _frozen(proc):
    """SIGSTOP ``proc`` and return once it is stopped (``waitpid`` with ``WUNTRACED``)."""
    proc.send_signal(signal.SIGSTOP)
    pid, status = os.waitpid(proc.pid, os.WUNTRACED)
    assert pid == proc.pid and os.WIFSTOPPED(status), status


def _start_loop(variants, dest, rounds):
    root, files, _ = variants
    proc = subprocess.Popen([sys.executable, "-c", _GENERATE_LOOP, str(dest), str(root), str(rounds),
                             *map(str, files)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)
    assert proc.stdout.readline().strip() == "ready", proc.stderr.read()
    proc.stdout.close()  # the rounds' lines are not read: the process must never wait on the pipe
    return proc


def test_generate_frozen_at_random_moments_leaves_a_whole_tree(variants, tmp_path):
    dest = tmp_path / "generated" / "planar3"
    proc = _start_loop(variants, dest, rounds=10**6)
    rng = random.Random(1)
    samples, deadline = 0, time.monotonic() + 4.0
    try:
        while not dest.exists():  # the first round's tree
            time.sleep(0.001)
        while time.monotonic() < deadline:
            time.sleep(rng.uniform(0.0, 0.02))
            _frozen(proc)
            try:
                assert _whole(dest, variants[2]), f"generated/planar3 is neither tree: {sorted(os.listdir(dest))}"
                samples += 1
            finally:
                proc.send_signal(signal.SIGCONT)
    finally:
        proc.kill()
        proc.wait()
    assert samples > 20 and dest.exists()


def test_generate_killed_at_random_moments_leaves_a_whole_tree_and_the_next_run_cleans_up(variants, tmp_path):
    dest = tmp_path / "generated" / "planar3"
    rng = random.Random(2)
    existed = False
    for _ in range(2):
        proc = _start_loop(variants, dest, rounds=10**6)
        time.sleep(rng.uniform(0.05, 0.5))
        proc.kill()
        proc.wait()
        assert _whole(dest, variants[2], existed)
        existed = dest.exists()
    # the next generation leaves no temporary folder of a killed one, and the tree is whole
    proc = _start_loop(variants, dest, rounds=2)
    assert proc.wait(timeout=120) == 0, proc.stderr.read()
    assert _read_tree(dest) == variants[2][1]
    left = sorted(p.name for p in dest.parent.iterdir() if p.name != "planar3" and not p.name.startswith(".lock-"))
    assert left == [], left


def test_concurrent_generations_all_succeed_and_leave_a_whole_tree(variants, tmp_path):
    # two `fbm generate planar3` at once failed 2 times in 15 ("No such file or directory")
    dest = tmp_path / "generated" / "planar3"
    procs = [_start_loop(variants, dest, rounds=10) for _ in range(2)]
    for proc in procs:
        assert proc.wait(timeout=300) == 0, proc.stderr.read()
    assert _whole(dest, variants[2]) and dest.exists()


# ---- The SIL's logs -------------------------------------------------------------------------

@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """Two parameter files of planar3/fast_mc (4100 rows) that differ in one gain, and their
    logs run to completion (the references)."""
    sil = require_built(sil_executable("planar3"), "make runtime")
    root = tmp_path_factory.mktemp("runs")
    text = render_params(load_scenario("planar3/fast_mc"))
    params = []
    for label, new in (("a", None), ("b", "kvs = 12.5")):
        lines = [new if new and line.startswith("kvs =") else line for line in text.splitlines()]
        path = root / f"{label}.params"
        path.write_text("\n".join(lines) + "\n")
        params.append(path)
    refs = []
    for label, path in zip("ab", params):
        (root / label / "planar3").mkdir(parents=True)
        prefix = root / label / "planar3" / "fast_mc"
        subprocess.run([str(sil), str(path), str(prefix)], check=True, capture_output=True)
        refs.append(prefix.with_suffix(".csv").read_bytes())
    assert refs[0] != refs[1]
    return sil, root, params, refs


def _log_state(out, refs):
    """'none' (no log), 'refused' (a whole CSV of one run beside the JSON of the other: what a
    kill between the two renames leaves, refused by load_run) or the label of the reference
    the log is, byte for byte; anything else fails (a cut CSV, a CSV without its JSON)."""
    csv = out / "planar3" / "fast_mc.csv"
    try:
        run = load_run("planar3/fast_mc", out)
    except FileNotFoundError:
        assert not csv.exists() and not csv.with_suffix(".json").exists(), "a CSV or a JSON alone"
        return "none"
    except LogError:
        assert csv.read_bytes() in refs, "a refused log that is not a whole CSV beside the other JSON"
        return "refused"
    data = csv.read_bytes()
    assert data in refs, "load_run accepted a CSV that is neither run's"
    assert len(run.t) == data.count(b"\n") - 1
    return "ab"[refs.index(data)]


def _first_log(sil, params, out):
    """A complete log under ``out`` (the old one of the loops); the prefix and the run's time."""
    prefix = out / "planar3" / "fast_mc"
    prefix.parent.mkdir(parents=True)
    start = time.monotonic()
    subprocess.run([str(sil), str(params), str(prefix)], check=True, capture_output=True)
    return prefix, time.monotonic() - start


def test_sil_killed_at_random_moments_leaves_the_old_log_or_the_new_one(runs, tmp_path):
    sil, _, params, refs = runs
    out = tmp_path / "out"
    prefix, full = _first_log(sil, params[0], out)
    rng = random.Random(3)
    seen, deadline = set(), time.monotonic() + 8.0
    for i in range(40):  # 40 kills, or as many as 8 s allow on a loaded machine
        proc = subprocess.Popen([str(sil), str(params[i % 2]), str(prefix)], stdout=subprocess.DEVNULL,
                                stderr=subprocess.DEVNULL)
        time.sleep(rng.uniform(0.0, 1.2 * full))
        proc.kill()
        proc.wait()
        state = _log_state(out, refs)
        assert state in ("a", "b", "refused"), state  # a log was there before every run
        seen.add(proc.returncode)
        if time.monotonic() > deadline:
            break
    assert i >= 9 and -signal.SIGKILL in seen  # some kills landed before the run's end


def test_sil_frozen_at_random_moments_leaves_the_old_log_or_the_new_one(runs, tmp_path):
    sil, _, params, refs = runs
    out = tmp_path / "out"
    prefix, full = _first_log(sil, params[1], out)
    rng = random.Random(4)
    states, i, deadline = [], 0, time.monotonic() + 4.0
    while time.monotonic() < deadline:
        proc = subprocess.Popen([str(sil), str(params[i % 2]), str(prefix)], stdout=subprocess.DEVNULL,
                                stderr=subprocess.DEVNULL)
        time.sleep(rng.uniform(0.0, 1.2 * full))
        if proc.poll() is None:
            _frozen(proc)
            try:
                states.append(_log_state(out, refs))
            finally:
                proc.send_signal(signal.SIGCONT)
        assert proc.wait() == 0
        states.append(_log_state(out, refs))
        i += 1
    assert set(states) <= {"a", "b", "refused"} and {"a", "b"} <= set(states), set(states)


def _pair(root, label):
    folder = root / label / "planar3"
    return folder / "fast_mc.csv", folder / "fast_mc.json"


@pytest.mark.parametrize("new,old", [("b", "a"), ("a", "b")])
def test_a_kill_between_the_two_renames_is_detected(runs, tmp_path, new, old):
    # the SIL renames the CSV, then the JSON: killed between the two, the new CSV sits beside
    # the old JSON (the state made here exactly); the reader must refuse the pair
    _, root, _, _ = runs
    (tmp_path / "planar3").mkdir()
    csv, meta = _pair(root, new)[0], _pair(root, old)[1]
    shutil.copy(csv, tmp_path / "planar3" / "fast_mc.csv")
    shutil.copy(meta, tmp_path / "planar3" / "fast_mc.json")
    with pytest.raises(LogError, match="is not the CSV its JSON describes"):
        load_run("planar3/fast_mc", tmp_path)


def test_a_csv_of_the_same_size_but_other_bytes_is_refused(runs, tmp_path):
    _, root, _, _ = runs
    (tmp_path / "planar3").mkdir()
    csv, meta = _pair(root, "a")
    data = bytearray(csv.read_bytes())
    last = data.rstrip(b"\n").rfind(b"\n") + 1 + 2   # a digit of the last row's time
    data[last] = ord("7") if data[last] != ord("7") else ord("8")
    (tmp_path / "planar3" / "fast_mc.csv").write_bytes(bytes(data))
    shutil.copy(meta, tmp_path / "planar3" / "fast_mc.json")
    with pytest.raises(LogError, match="CRC-32"):
        load_run("planar3/fast_mc", tmp_path)
