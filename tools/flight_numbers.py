#!/usr/bin/env python3
"""The tables of docs/flight.md's "Numbers" from the reports of `make check`.

usage: flight_numbers.py DOC REPORT [REPORT ...]

Each REPORT is a build/<model>/flight/report.txt. The text of DOC between the line
"<!-- flight numbers: ... -->" and the line "<!-- end of flight numbers -->" is replaced by the
worst stack depths of every entry (x86-64 and Cortex-M7), the stack a Cortex-M7 target needs for
`ctl_step`, and the controller's code and data on the Cortex-M7, per model in the order given;
the rest of DOC is left as it is, and DOC is replaced whole (codegen.emit.atomic.write_text).
`make flight-numbers` runs it after `make check`.
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

from codegen.emit.atomic import write_text

BEGIN = "<!-- flight numbers: written by `make flight-numbers` from build/<model>/flight/report.txt; do not edit -->"
END = "<!-- end of flight numbers -->"
#: What the stack check does not count on a Cortex-M7 (docs/flight.md, below the table): newlib's
#: sin/cos for large arguments (read from the prologues) and an exception frame with the FPU context.
LIBM_FRAMES, EXCEPTION_FRAME = 730, 104
ENTRIES = (("ctl_step", "`ctl_step`"), ("ctl_init", "`ctl_init`"),
           ("plant_rk4", "`plant_rk4` (simulation only)"), ("sil_params_parse", "`sil_params_parse` (host only)"))
TARGETS = ("x86-64", "cortex-m7")

_DEPTH = re.compile(r"^(\S+) (x86-64|cortex-m7): worst stack depth of (\w+): (\d+) bytes", re.M)
_SHARE = re.compile(r"^(\S+) cortex-m7: the controller's share: +text (\d+) B .*?, data (\d+) B, bss (\d+) B", re.M)
_CODE = re.compile(r"^(\S+) cortex-m7: ctl_step itself: (\d+) B of code; the runtime's functions (\d+) B; "
                   r"the generated functions (\d+) B", re.M)
_STATE = re.compile(r"^(\S+) cortex-m7: controller state g_ctl: (\d+) B", re.M)


class NumbersError(Exception):
    """A report lacks a number, or the document lacks its markers."""


def read_report(path):
    """``(model, {"depth": {(target, entry): bytes}, "flash", "data", "bss", "ctl_step", "runtime",
    "generated", "state"})`` from one report."""
    text = Path(path).read_text()
    depth = {(t, e): int(n) for _, t, e, n in _DEPTH.findall(text)}
    found = [m.groups() if m else None for m in (_SHARE.search(text), _CODE.search(text), _STATE.search(text))]
    if not depth or None in found:
        raise NumbersError(f"{path}: not a report of `make check` (no stack depths, or no Cortex-M7 sizes)")
    models = {g[0] for g in found} | {m for m, *_ in _DEPTH.findall(text)}
    if len(models) != 1:
        raise NumbersError(f"{path}: the report names more than one model: {sorted(models)}")
    (model, flash, data, bss), (_, ctl_step, runtime, generated), (_, state) = found
    return model, {"depth": depth, "flash": int(flash), "data": int(data), "bss": int(bss),
                   "ctl_step": int(ctl_step), "runtime": int(runtime), "generated": int(generated),
                   "state": int(state)}


def _cell(numbers, target, entry):
    value = numbers["depth"].get((target, entry))
    return "" if value is None else f"{value} B"


def tables(reports):
    """The Markdown of the generated block for ``[(model, numbers)]``."""
    head = "| entry | " + " | ".join(f"{m} {'x86-64' if t == 'x86-64' else 'Cortex-M7'}"
                                     for m, _ in reports for t in TARGETS) + " |"
    lines = ["### Worst stack depth", "",
             "Sum of the frames along the deepest path of the call graph; x86-64 includes the 128-byte red",
             "zone that the deepest leaf may use below its frame.", "",
             head, "|---|" + "---|" * (len(TARGETS) * len(reports))]
    for entry, label in ENTRIES:
        lines.append(f"| {label} | " + " | ".join(_cell(n, t, entry) for _, n in reports for t in TARGETS) + " |")
    needs = []
    for model, n in reports:
        step = n["depth"].get(("cortex-m7", "ctl_step"))
        if step is None:
            raise NumbersError(f"{model}: the report has no Cortex-M7 stack depth of ctl_step")
        total = step + LIBM_FRAMES + EXCEPTION_FRAME
        needs.append(f"{total / 1024:.1f} KiB (`{model}`: {step} + {LIBM_FRAMES} + {EXCEPTION_FRAME} B)")
    lines += ["", f"With what the check does not count (below), `ctl_step` needs about {' and '.join(needs)} "
              "of stack on the Cortex-M7.", "", "### Cortex-M7 code and data", "",
              "| | " + " | ".join(m for m, _ in reports) + " |", "|---|" + "---|" * len(reports)]
    rows = (("the controller's share, flash (text: code and constants, with the libm it calls)", lambda n: f"{n['flash']} B"),
            ("the controller's share, RAM (data + bss)", lambda n: f"{n['data']} + {n['bss']} B"),
            ("`ctl_step` itself (code)", lambda n: f"{n['ctl_step']} B"),
            ("the runtime's functions (ctl, genfn, traj)", lambda n: f"{n['runtime']} B"),
            ("the generated functions (the laws and `tip`)", lambda n: f"{n['generated']} B"),
            ("the controller's state `g_ctl` (bss)", lambda n: f"{n['state']} B"))
    for label, value in rows:
        lines.append(f"| {label} | " + " | ".join(value(n) for _, n in reports) + " |")
    return "\n".join(lines)


def rewrite(doc, block):
    """``doc`` with the text between its markers replaced by ``block``."""
    start, end = doc.find(BEGIN + "\n"), doc.find("\n" + END)
    if start < 0 or end < start:
        raise NumbersError(f"the document has no block between {BEGIN!r} and {END!r}")
    return doc[:start + len(BEGIN) + 1] + block + doc[end:]


def main(argv=None):
    args = sys.argv[1:] if argv is None else argv
    if len(args) < 2:
        print(__doc__.split("\n\n")[1], file=sys.stderr)
        return 2
    doc, reports = Path(args[0]), args[1:]
    try:
        text = rewrite(doc.read_text(), tables([read_report(r) for r in reports]))
    except (NumbersError, OSError) as e:
        print(f"flight_numbers: {e}", file=sys.stderr)
        return 1
    if text != doc.read_text():
        write_text(doc, text)
    print(f"flight_numbers: {doc} from {', '.join(reports)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
