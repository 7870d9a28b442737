#!/usr/bin/env python3
"""Render every shipped scenario of a model into SIL parameter files, for the flight checks.

usage: render_scenarios.py MODEL OUT_DIR [--max-time SECONDS]

Writes OUT_DIR/<name>.params (codegen.scenario.render_params, unchanged) for every
models/MODEL/scenarios/<name>.toml, and, with --max-time, OUT_DIR/<name>.short.params: the
same scenario compressed in time so that duration + rest <= SECONDS (duration, rest, t_in
and t_out scaled by one factor; gains, limits and dt unchanged; a scenario already short
enough is copied as it is). The compressed runs move faster and may break down sooner: they
are for valgrind, which runs 30 to 50 times slower than the code, not for the outcomes.
Prints the names written. Files are rewritten only when their text changes.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path

from codegen.scenario import list_scenarios, load_scenario, render_params

SCALED = ("duration", "rest", "t_in", "t_out")


def write_if_changed(path: Path, text: str) -> None:
    if not path.is_file() or path.read_text() != text:
        path.write_text(text)


def compressed(scenario, max_time: float):
    """The scenario with duration, rest, t_in and t_out scaled to fit max_time."""
    p = dict(scenario.params)
    total = p["duration"] + p["rest"]
    if total <= max_time:
        return scenario
    f = max_time / total
    for key in SCALED:
        p[key] = p[key] * f
    return dataclasses.replace(scenario, params=p)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("model")
    ap.add_argument("out_dir", type=Path)
    ap.add_argument("--max-time", type=float, default=None)
    args = ap.parse_args(argv)
    refs = list_scenarios(args.model)
    if not refs:
        print(f"render_scenarios: no scenarios for {args.model}", file=sys.stderr)
        return 1
    args.out_dir.mkdir(parents=True, exist_ok=True)
    for ref in refs:
        scenario = load_scenario(ref)
        name = ref.partition("/")[2]
        write_if_changed(args.out_dir / f"{name}.params", render_params(scenario))
        if args.max_time is not None:
            short = compressed(scenario, args.max_time)
            text = render_params(short).replace(
                "by codegen.scenario; do not edit",
                f"by codegen.scenario, compressed to at most {args.max_time:g} s by "
                "tools/render_scenarios.py", 1)
            write_if_changed(args.out_dir / f"{name}.short.params", text)
        print(name)
    return 0


if __name__ == "__main__":
    sys.exit(main())
