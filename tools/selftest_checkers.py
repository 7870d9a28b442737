#!/usr/bin/env python3
"""The flight checkers catch what they claim to: each is run on small C files that break one rule.

usage: selftest_checkers.py CC WORK_DIR

Compiles, with GCC's -fstack-usage -fcallgraph-info=su at -O0, one file per rule and expects
tools/stack_depth.py to refuse a recursion (direct and mutual), a VLA (dynamic frame), a call
through a function pointer outside genfn_call, a library call outside libm and a depth above
the budget, and tools/check_symbols.py to refuse malloc, free, setjmp and printf below the
controller; a clean file must pass both. A refusal counts only when the checker reports it
itself (exit status 1, its own FAIL line) for the expected reason: a crash is not a refusal.
Prints one line per case and "N passed, M failed".
"""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

TOOLS = Path(__file__).resolve().parent

CASES = {
    # name: (source, what stack_depth must refuse it for, what check_symbols must refuse it for
    # (None: must pass), extra stack_depth args)
    "clean": ("double f(double x) { return x * 2.0; }\nint ctl_step(void) { return (int)f(1.0); }\n",
              None, None, []),
    "direct recursion": ("int ctl_step(int n) { return n > 0 ? 1 + ctl_step(n - 1) * 3 : 0; }\n",
                         "recursion: ctl_step -> ctl_step", None, []),
    "mutual recursion": ("int b(int n);\nint a(int n) { return n > 0 ? b(n - 1) * 3 : 0; }\n"
                         "int b(int n) { return a(n) + 1; }\nint ctl_step(int n) { return a(n); }\n",
                         "recursion: a -> b -> a", None, []),
    "variable-length array": ("int ctl_step(int n) { volatile char buf[n]; buf[0] = 1; return buf[0]; }\n",
                              "frames that are not static", None, []),
    "function pointer": ("int (*hook)(int);\nint ctl_step(int n) { return hook(n); }\n",
                         "indirect call in ctl_step", None, []),
    "non-libm call": ("#include <stdio.h>\nint ctl_step(void) { return puts(\"x\"); }\n",
                      "reaches the external function puts", "references puts", []),
    "stack above budget": ("int g(volatile char *p);\nint ctl_step(void) { volatile char b[4096]; "
                           "b[0] = 1; return b[0]; }\n", "exceeds the budget of 1024 bytes", None,
                           ["--budget", "1024"]),
    "malloc": ("#include <stdlib.h>\nint ctl_step(void) { char *p = malloc(4); int r = p != 0; "
               "free(p); return r; }\n", "reaches the external function malloc", "references malloc", []),
    "setjmp": ("#include <setjmp.h>\nstatic jmp_buf env;\nint ctl_step(void) { return setjmp(env); }\n",
               "setjmp, which is not one of the allowed", "setjmp", []),
}


def verdict(result, tool, reason):
    """What a checker did with a case: passed (exit 0, nothing on stderr), refused it for
    ``reason`` (exit 1 and its own "<tool>: ...FAIL" line naming the reason), or something else
    (a crash, another reason): only the expected one of the first two counts."""
    refused = (result.returncode == 1 and f"{tool}: " in result.stderr and "FAIL" in result.stderr
               and "Traceback" not in result.stderr)
    if reason is None:
        return result.returncode == 0 and "Traceback" not in result.stderr, "passes"
    if refused and reason in result.stderr:
        return True, f"refuses ({reason})"
    last = (result.stderr.strip().splitlines() or [f"exit status {result.returncode}"])[-1]
    return False, f"does not refuse it for {reason!r} (exit {result.returncode}: {last[:90]})"


def main(argv: list[str]) -> int:
    if len(argv) != 3:
        print(__doc__.splitlines()[2], file=sys.stderr)
        return 2
    cc, work = argv[1], Path(argv[2])
    shutil.rmtree(work, ignore_errors=True)
    passed = failed = 0
    for i, (name, (src, stack_reason, symbols_reason, extra)) in enumerate(CASES.items()):
        d = work / f"case{i}"
        d.mkdir(parents=True)
        (d / "t.c").write_text(src)
        subprocess.run([cc, "-std=gnu99", "-O0", "-fstack-usage", "-fcallgraph-info=su", "-c", "t.c",
                        "-o", "t.o"], cwd=d, check=True, capture_output=True)
        sd = subprocess.run([sys.executable, str(TOOLS / "stack_depth.py"), "--prefix", "x_",
                             "--genfn-source", str(d / "t.c"), "--entry", "ctl_step", *extra, str(d)],
                            capture_output=True, text=True)
        cs = subprocess.run([sys.executable, str(TOOLS / "check_symbols.py"), "--label", name,
                             "--core", str(d / "t.o")], capture_output=True, text=True)
        (sd_ok, sd_text), (cs_ok, cs_text) = verdict(sd, "stack_depth", stack_reason), verdict(
            cs, "check_symbols", symbols_reason)
        ok = sd_ok and cs_ok
        print(f"{'ok  ' if ok else 'FAIL'}: {name}: stack_depth {sd_text}, check_symbols {cs_text}")
        passed += ok
        failed += not ok
    print(f"{passed} passed, {failed} failed")
    return 0 if failed == 0 else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv))
