"""Progress that fits where it goes: a bar redrawn in place on a terminal, one line per run in a
log or CI."""

from __future__ import annotations

import io

from codegen.sim.simulate import Progress, run_scenario


class _Terminal(io.StringIO):
    def isatty(self):
        return True


def test_a_log_gets_one_line_per_run():
    log = io.StringIO()
    progress = Progress("planar3/slow_vs", stream=log)
    for i in range(101):
        progress.update(i / 100)
    progress.done("completed at t = 10.000 s")
    lines = log.getvalue().splitlines()
    assert len(lines) == 1 and "\r" not in log.getvalue()
    assert lines[0].startswith("  planar3/slow_vs: completed at t = 10.000 s (")


def test_a_terminal_gets_a_bar_redrawn_only_when_it_changes():
    term = _Terminal()
    progress = Progress("planar3/slow_vs", stream=term)
    for i in range(1000):
        progress.update(0.5 * (i // 500))  # two distinct values, a thousand updates
    progress.done("completed")
    text = term.getvalue()
    assert text.count("\r") == 2
    assert "[" + "#" * 20 + "." * 20 + "]  50.0 %" in text
    assert text.endswith("\n") and text.splitlines()[-1].startswith("  planar3/slow_vs: completed (")


def test_a_run_written_to_a_log_has_one_progress_line(capfd, tmp_path):
    run_scenario("planar3/fast_mc", out_dir=tmp_path, progress=True)
    err = capfd.readouterr().err  # a file, not a terminal
    assert err.count("\n") == 1 and "\r" not in err and "planar3/fast_mc: completed" in err
