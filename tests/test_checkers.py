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


_REPORT = """\
{m} x86-64: worst stack depth of ctl_step: {a} bytes (with the 128-byte red zone)
  path: ctl_step (400) -> genfn_call (8)
{m} cortex-m7: the controller's share:     text {f} B (flash, code and constants, with libm), data 4 B, bss {s} B (RAM)
{m} cortex-m7: ctl_step itself: 1852 B of code; the runtime's functions 5100 B; the generated functions 12360 B
{m} cortex-m7: controller state g_ctl: {s} B (bss)
{m} cortex-m7: worst stack depth of ctl_step: {b} bytes
{m} cortex-m7: worst stack depth of plant_rk4: 768 bytes
"""


def test_flight_numbers_writes_the_reports_numbers_between_the_markers_only(tmp_path):
    # Two made-up reports: every number of the tables is one of theirs, the stack a target
    # needs is the check's depth plus the frames it does not count, and the text around the
    # markers is kept byte for byte; a document without the markers is refused and left alone.
    sys.path.insert(0, str(TOOLS))
    try:
        import flight_numbers as fn
    finally:
        sys.path.remove(str(TOOLS))
    reports = []
    for m, a, b, f, s in (("arm_a", 1048, 792, 26968, 1192), ("arm_b", 4560, 4288, 229720, 1424)):
        reports.append(tmp_path / f"{m}.txt")
        reports[-1].write_text(_REPORT.format(m=m, a=a, b=b, f=f, s=s))
    doc = tmp_path / "flight.md"
    before, after = "# Flight\n\nprose before\n", "\nprose after\n"
    doc.write_text(before + fn.BEGIN + "\nold numbers\n" + fn.END + after)
    assert fn.main([str(doc), *map(str, reports)]) == 0
    text = doc.read_text()
    assert text.startswith(before + fn.BEGIN + "\n") and text.endswith("\n" + fn.END + after)
    assert "old numbers" not in text
    assert "| `ctl_step` | 1048 B | 792 B | 4560 B | 4288 B |" in text
    assert "| `plant_rk4` (simulation only) |  | 768 B |  | 768 B |" in text
    assert f"{(792 + 730 + 104) / 1024:.1f} KiB (`arm_a`: 792 + 730 + 104 B)" in text
    assert "| the controller's share, RAM (data + bss) | 4 + 1192 B | 4 + 1424 B |" in text
    assert fn.main([str(doc), *map(str, reports)]) == 0 and doc.read_text() == text  # the same again
    bare = tmp_path / "bare.md"
    bare.write_text("no markers\n")
    assert fn.main([str(bare), *map(str, reports)]) == 1 and bare.read_text() == "no markers\n"
    (tmp_path / "empty.txt").write_text("nothing\n")
    assert fn.main([str(doc), str(tmp_path / "empty.txt")]) == 1 and doc.read_text() == text
