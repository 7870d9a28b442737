#!/usr/bin/env python3
"""Bad parameter files, bad arguments and an interrupted run, at the level of the SIL executable.

usage: check_sil_params.py SIL GOOD_PARAMS WORK_DIR

SIL is build/<model>/flight/san/fbm_sil (the SIL under ASan and UBSan), GOOD_PARAMS a rendered
scenario of that model (a short one: it is also run once, as the positive control). Every bad
case runs in an empty folder of WORK_DIR and must

  - exit with the documented status (2: usage or parameter error, 3: I/O error), not by a
    signal, not with a sanitizer's report (the sanitizers exit with 99 here);
  - print one line on stderr, starting with "fbm_sil: " or "usage: ", that says what is wrong
    (for a parameter file: the file's name and the parser's message, e.g. "line 3: ...");
  - leave no log: no OUT.csv, OUT.json, OUT.csv.partial or OUT.json.partial (the folder stays
    empty).

The good file must exit 0 and leave exactly OUT.csv and OUT.json; `--check` accepts it and
`--describe` names the model. A run killed by SIGKILL halfway must leave neither OUT.csv nor
OUT.json (only .partial files, which a killed process cannot remove); a run stopped by SIGINT,
SIGTERM, SIGHUP or SIGPIPE (its reader gone) halfway must end by that signal and leave nothing,
not even a .partial file. Prints one line per case and "N passed, M failed".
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

ENV = dict(os.environ, ASAN_OPTIONS="exitcode=99:detect_leaks=1",
           UBSAN_OPTIONS="exitcode=99:print_stacktrace=1")
TIMEOUT = 120
EXIT_USAGE, EXIT_IO = 2, 3


class Runner:
    def __init__(self, sil: Path, work: Path):
        self.sil, self.work = sil, work
        self.passed = self.failed = 0
        self.index = 0

    def report(self, ok: bool, name: str, detail: str = "") -> None:
        print(f"{'ok  ' if ok else 'FAIL'}: {name}{'' if ok else ': ' + detail}")
        if ok:
            self.passed += 1
        else:
            self.failed += 1

    def folder(self) -> Path:
        self.index += 1
        d = self.work / f"case{self.index:03d}"
        shutil.rmtree(d, ignore_errors=True)
        d.mkdir(parents=True)
        return d

    def bad(self, name: str, content: bytes | None = None, args: list[str] | None = None,
            expect: int = EXIT_USAGE, needle: str = "", prefix: str | None = None,
            params_path: str | None = None) -> None:
        """One failing case: `content` written as the parameter file, or `args` as given."""
        d = self.folder()
        params = d / "in.params"
        if content is not None:
            params.write_bytes(content)
        out = str(d / "OUT") if prefix is None else prefix
        argv = [str(self.sil)] + (args if args is not None else
                                  [params_path if params_path is not None else str(params), out])
        r = subprocess.run(argv, capture_output=True, timeout=TIMEOUT, env=ENV, cwd=d)
        err = r.stderr.decode(errors="replace")
        lines = err.splitlines()
        left = sorted(p.name for p in d.iterdir() if p.name != "in.params")
        problems = []
        if r.returncode != expect:
            problems.append(f"exit {r.returncode}, expected {expect}")
        if "Sanitizer" in err or "runtime error" in err:
            problems.append("sanitizer report")
        if len(lines) != 1 or not (lines[0].startswith("fbm_sil: ") or lines[0].startswith("usage: ")):
            problems.append(f"stderr is not one 'fbm_sil: ...' line: {err[:300]!r}")
        elif needle and needle not in lines[0]:
            problems.append(f"message lacks {needle!r}: {lines[0]!r}")
        if left:
            problems.append(f"files left: {left}")
        self.report(not problems, f"{name} -> exit {r.returncode}: {lines[0][:110] if lines else ''}",
                    "; ".join(problems))


def stopped_halfway(run: Runner, sil: Path, params: bytes, sig: signal.Signals) -> None:
    """Start a long run, wait for its first progress line, then signal it (SIGPIPE: close the
    pipe of its progress lines, so that the next one raises it)."""
    d = run.folder()
    (d / "long.params").write_bytes(params)
    proc = subprocess.Popen([str(sil), "--allow-large-log", str(d / "long.params"), str(d / "OUT")],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=ENV)
    assert proc.stdout is not None and proc.stderr is not None
    line = proc.stdout.readline()           # "progress 0.000": the run has started
    time.sleep(0.2)
    if sig == signal.SIGPIPE:
        proc.stdout.close()
    else:
        proc.send_signal(sig)
    proc.wait(timeout=TIMEOUT)
    err = proc.stderr.read().decode(errors="replace").strip()
    names = sorted(p.name for p in d.iterdir() if p.name != "long.params")
    if sig == signal.SIGKILL:
        ok = "OUT.csv" not in names and "OUT.json" not in names
        expected = "no OUT.csv, no OUT.json"
    else:
        ok = not names and err == f"fbm_sil: stopped by signal {int(sig)}; no log written"
        expected = "nothing, one line on stderr"
    ok = ok and proc.returncode == -sig
    run.report(ok, f"a run stopped by {sig.name} halfway ({line.decode().strip()!r}, exit {proc.returncode}) "
                   f"leaves {names or 'nothing'}: {expected}", f"left {names}, stderr {err!r}")


def entries(text: str) -> list[tuple[str, str]]:
    """(key, value) of the good file, in order."""
    out = []
    for line in text.splitlines():
        if line.strip() and not line.lstrip().startswith("#"):
            key, _, value = line.partition("=")
            out.append((key.strip(), value.strip()))
    return out


def render(items: list[tuple[str, str]]) -> bytes:
    return ("".join(f"{k} = {v}\n" for k, v in items)).encode()


def replaced(items, key, value):
    return [(k, value if k == key else v) for k, v in items]


def main(argv: list[str]) -> int:
    if len(argv) != 4:
        print(__doc__.splitlines()[2], file=sys.stderr)
        return 2
    sil, good_path, work = Path(argv[1]).resolve(), Path(argv[2]).resolve(), Path(argv[3]).resolve()
    shutil.rmtree(work, ignore_errors=True)
    work.mkdir(parents=True)
    run = Runner(sil, work)
    good_text = good_path.read_text()
    good = entries(good_text)
    keys = [k for k, _ in good]
    values = dict(good)
    nb = len(values["kvs"].split())
    model = values["model"]

    # The positive control: the good file runs and leaves exactly the two logs.
    d = run.folder()
    r = subprocess.run([str(sil), str(good_path), str(d / "OUT")], capture_output=True,
                       timeout=TIMEOUT * 5, env=ENV)
    left = sorted(p.name for p in d.iterdir())
    run.report(r.returncode == 0 and left == ["OUT.csv", "OUT.json"],
               f"the good file runs: exit {r.returncode}, leaves {left}", r.stderr.decode()[-300:])

    # Arguments and files.
    run.bad("no arguments", args=[], needle="usage")
    run.bad("one argument", args=["x.params"], needle="usage")
    run.bad("three arguments", args=["a", "b", "c"], needle="usage")
    run.bad("a missing file", params_path="does-not-exist.params", needle="cannot open")
    run.bad("a folder as the file", params_path=".", needle="cannot read")
    run.bad("an empty file", b"", needle="no entries")
    run.bad("comments and blank lines only", b"# nothing\n\n   \n# still nothing\n", needle="no entries")
    run.bad("a file larger than 65536 bytes", (b"# " + b"x" * 1000 + b"\n") * 70 + render(good),
            needle="larger than")
    rng = random.Random(8)
    run.bad("random bytes", bytes(rng.randrange(256) for _ in range(3000)))
    run.bad("a file for another model", render(replaced(good, "model", "not_" + model)),
            needle="built for model")
    # Missing, unknown, duplicated entries.
    for k in keys:
        run.bad(f"missing key {k}", render([(a, b) for a, b in good if a != k]), needle=k)
    run.bad("an unknown key", render(good + [("foo", "1")]), needle="unknown key")
    run.bad("a key in the wrong case", render(good + [("DT", "0.001")]), needle="unknown key")
    for k in ("model", "dt", "kp", "initial_deflection", keys[-1]):
        run.bad(f"duplicated key {k}", render(good + [(k, values[k])]), needle="duplicated")
    # Malformed lines.
    run.bad("a line without '='", render(good) + b"dt 0.001\n", needle="expected 'key = value'")
    run.bad("a line without a key", render(good) + b"= 1\n", needle="expected a key")
    run.bad("a malformed key", render(good) + b"d-t = 1\n", needle="malformed key")
    run.bad("a NUL byte", render(good).replace(b"dt =", b"dt\x00 ="), needle="control character")
    run.bad("a lone CR", render(good).replace(b"\n", b"\r", 1), needle="control character")
    run.bad("a UTF-8 byte-order mark", b"\xef\xbb\xbf" + render(good), needle="byte-order mark")
    run.bad("a line of 2000 bytes", render(good) + b"# " + b"y" * 2000 + b"\n", needle="longer than")
    # Wrong types and counts.
    wrong = [
        ("dt", "abc", "decimal number"), ("dt", "1,5", "decimal number"), ("dt", "nan", "decimal number"),
        ("dt", "inf", "decimal number"), ("dt", "0x1p-3", "decimal number"), ("dt", "1e999", "normal double"),
        ("dt", "1e-310", "normal double"), ("dt", "", "expects 1 value"), ("dt", "0.001 0.002", "expects 1 value"),
        ("kp", " ".join(["1"] * 5), "expects 6 values"), ("kp", " ".join(["1"] * 7), "expects 6 values"),
        ("kp", "1 2 3 x 5 6", "kp value 4"), ("kvs", " ".join(["1"] * (nb + 1)), f"expects {nb}"),
        ("max_hold_steps", "1.5", "integer"), ("max_hold_steps", "ten", "integer"),
        ("max_hold_steps", "12345678901", "too many digits"), ("reparameterize", "yes", "integer"),
        ("inside_mode", "2", "inside_mode must be"), ("inside_mode", "MC", "inside_mode must be"),
        ("enter", "sometimes", "enter must be"), ("exit", "", "expects 1 value"),
        ("model", model + " extra", "expects 1 value"),
    ]
    for k, v, needle in wrong:
        run.bad(f"{k} = {v!r}", render(replaced(good, k, v)), needle=needle)
    # Out of range.
    out_of_range = [
        ("dt", "0"), ("dt", "-0.001"), ("dt", "0.2"), ("dt", "1e-19"), ("dt", "9e-7"), ("duration", "0"), ("duration", "1e5"),
        ("rest", "-1"), ("kp", " ".join(["-1"] + ["1"] * 5)), ("kd", " ".join(["1"] * 5 + ["-0.5"])),
        ("a_max", "0"), ("d_max", "-1"), ("t_in", "-1"), ("max_deflection", "0"), ("max_rate", "-5"),
        ("max_hold_steps", "-1"), ("max_hold_steps", "1000001"), ("max_entries", "0"),
        ("replan", "2"), ("plant_max_rate", "0"),
    ]
    for k, v in out_of_range:
        run.bad(f"{k} = {v} (out of range)", render(replaced(good, k, v)), needle=k)
    t_in = float(values["t_in"])
    run.bad("t_out = t_in", render(replaced(good, "t_out", repr(t_in))), needle="t_out must be > t_in")
    run.bad("initial_deflection at the plant's bound",
            render(replaced(good, "initial_deflection", " ".join([values["plant_max_deflection"]] * nb))),
            needle="plant_max_deflection")
    run.bad("reparameterize = 1 with inside_mode = vs",
            render(replaced(replaced(good, "reparameterize", "1"), "inside_mode", "vs")),
            needle="reparameterize needs inside_mode = mc")
    # Truncated files: every line boundary, and cuts inside lines.
    full = render(good)
    cuts = sorted({i + 1 for i, c in enumerate(full) if c == ord("\n")} - {len(full)} |
                  set(range(1, len(full) - 1, 23)))
    for cut in cuts:
        if cut == len(full) - 1:
            continue  # only the final newline gone: still a complete, valid file
        run.bad(f"truncated at byte {cut} of {len(full)}", full[:cut])
    # Output errors.
    run.bad("an output folder that does not exist", render(good), prefix="no/such/folder/OUT",
            expect=EXIT_IO, needle="cannot open")
    run.bad("an output prefix of 5000 characters", render(good), prefix="p" * 5000, needle="too long")
    run.bad("an empty output prefix", render(good), prefix="", needle="no file name")
    run.bad("an output prefix that names a folder", render(good), prefix="./", needle="no file name")
    long_run = render(replaced(replaced(good, "duration", "10000"), "rest", "10000"))
    run.bad("a log above the limit without --allow-large-log", long_run, needle="--allow-large-log")
    run.bad("--check of a bad file", render(replaced(good, "dt", "1e-19")),
            args=["--check", "in.params"], needle="dt must be in [1e-6, 0.1] s")
    run.bad("an unknown option", render(good), args=["--fast", "in.params", "OUT"], needle="usage")

    # What the executable says about itself and a file it only checks.
    r = subprocess.run([str(sil), "--describe"], capture_output=True, timeout=TIMEOUT, env=ENV)
    lines = r.stdout.decode().splitlines()
    run.report(r.returncode == 0 and lines[:1] == [f"model {model}"] and len(lines) == 3
               and lines[1].startswith("input_hash sha256:") and lines[2].startswith("code_digest sha256:"),
               f"--describe: {lines}")
    r = subprocess.run([str(sil), "--check", str(good_path)], capture_output=True, timeout=TIMEOUT, env=ENV)
    run.report(r.returncode == 0 and r.stdout.decode().startswith("ok: "), f"--check of the good file: "
               f"{r.stdout.decode().strip()}", r.stderr.decode()[-300:])

    # A run stopped halfway: a slow motion (1000 s, then 1000 s at rest: minutes of computing),
    # stopped after its first progress line. SIGKILL leaves no log under the final names (its
    # .partial files stay: nothing can remove them); the other signals leave nothing at all.
    slow = render(replaced(replaced(good, "duration", "1000"), "rest", "1000"))
    for sig in (signal.SIGKILL, signal.SIGTERM, signal.SIGINT, signal.SIGHUP, signal.SIGPIPE):
        stopped_halfway(run, sil, slow, sig)

    print(f"{run.passed} passed, {run.failed} failed")
    return 0 if run.failed == 0 else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv))
