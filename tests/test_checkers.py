"""The self-test of the flight checkers (tools/selftest_checkers.py, run by ``make check``):
it passes on the real checkers, and a checker that crashes fails it (a crash is not a refusal)."""

from __future__ import annotations

import shutil
import subprocess
import sys

import pytest

from codegen.paths import REPO_ROOT

TOOLS = REPO_ROOT / "tools"
CHECKERS = ("selftest_checkers.py", "stack_depth.py", "check_symbols.py")


def _selftest(tools, work):
    cc = shutil.which("cc") or pytest.skip("no C compiler")
    return subprocess.run([sys.executable, str(tools / "selftest_checkers.py"), cc, str(work)],
                          capture_output=True, text=True, timeout=300)


def test_the_checkers_refuse_what_they_claim_to(tmp_path):
    result = _selftest(TOOLS, tmp_path / "work")
    assert result.returncode == 0 and result.stdout.strip().endswith(" 0 failed"), result.stdout


@pytest.mark.parametrize("broken", ["stack_depth.py", "check_symbols.py"])
def test_a_crashing_checker_fails_the_self_test(tmp_path, broken):
    tools = tmp_path / "tools"
    tools.mkdir()
    for name in CHECKERS:
        shutil.copy(TOOLS / name, tools / name)
    text = (tools / broken).read_text()
    (tools / broken).write_text(text.replace("def main(", "def main(*_, **__):\n    raise RuntimeError('broken')\n\n\ndef _main(", 1))
    result = _selftest(tools, tmp_path / "work")
    lines = result.stdout.splitlines()
    assert result.returncode == 1
    assert all(line.startswith("FAIL") for line in lines[:-1]), result.stdout  # every case, clean included
