"""The ``fbm analyze`` subcommand."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from ..cli import count_in
from ..contract import MODES
from ..paths import OUT_DIR
from .along_run import DEFAULT_ZETA_MIN, analyze, format_growth
from .page import write_index
from .points import DEFAULT_POINTS

def _print_summary(result):
    print(f"  {len(result['points'])} points, {result['seconds']:.1f} s; run {result['run']['status']} "
          f"at t = {result['run']['final_time']} s")

    def when(x):
        return "never" if x is None else f"{x['t']:.3f} s"

    if result.get("note"):
        print(f"  {result['note']}")
    for mode in MODES if result["summary"] else ():
        s = result["summary"][mode]
        mz, g = s["min_base_zeta"], s["max_abscissa_by_group"]
        un = s["unstable"]
        self_max = g["self"]["value"] if g["self"]["value"] is not None else float("nan")
        print(f"  {mode:7s} base: least damping {mz['zeta']:.3g} at {mz['t']:.3f} s, first unstable "
              f"{when(un['base']['first'])}; tip: first unstable {when(un['tip']['first'])}; "
              f"self-motion: largest Re {self_max:.3g} 1/s "
              f"at {g['self']['t']:.3f} s")
    growth = result.get("frozen_growth")
    if growth:
        print("  frozen growth in the logged mode (exp of the integral of max(Re, 0)): "
              + "; ".join(f"{g} x{format_growth(x)} (largest Re {x['max_re']:.3g} 1/s)" for g, x in growth.items()))
    sm = result["self_motion"]["summary"]
    for phase in ("before_exit", "after_exit"):
        cells = []
        for key, label in (("without", "without K_L"), ("with", f"with K_L = {sm['kl']}")):
            x = sm[phase][key]
            if x is not None:
                cells.append(f"{label} {x['value']:.3g} 1/s at {x['t']:.3f} s")
        if cells:
            print(f"  VS self-motion, rightmost pole {phase.replace('_', ' ')}: " + "; ".join(cells))
    for sw in result["switching"]:
        rate = sw["common_decay_rate"]
        extra = "" if rate is None else f"; best common rate {rate['alpha']:.4g} 1/s"
        print(f"  switch {sw['from']} -> {sw['to']} at t = {sw['t']:.3f} s: {sw['verdict']}{extra}")


def _cmd_analyze(args):
    import sys

    from ..errors import LogError
    from ..paths import REPO_ROOT, relative
    from ..scenario import expand_refs

    def show(path):
        path = Path(path).resolve()
        return relative(path) if path.is_relative_to(REPO_ROOT) else str(path)

    results = []
    for ref in expand_refs(args.scenarios):
        print(f"== analyze {ref}", flush=True)
        try:
            result = analyze(ref, args.out, log_dir=args.logs, points=args.points, bode_times=args.bode_times,
                             zeta_min=args.zeta_min, simulate=args.simulate, rates=args.rates)
        except (FileNotFoundError, LogError) as e:
            print(f"fbm: error: {e}", file=sys.stderr)
            raise SystemExit(1) from e
        _print_summary(result)
        print(f"  {show(result['json_file'])}", flush=True)
        results.append(result)
    print(f"report: {show(write_index(results, args.out))}")


def _finite(text):
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"expected a finite number, got '{text}'")
    return value


def add_parser(subparsers):
    """Add the ``analyze`` subcommand to ``fbm``'s subparsers; returns the parser."""
    p = subparsers.add_parser(
        "analyze", help="linearised stability analysis along logged runs (poles, damping, Bode, switching LMI); "
                        "out/analysis/")
    p.add_argument("scenarios", nargs="+", metavar="SCENARIO",
                   help="<model>/<name> (a scenario with a log in out/), or <model> for all its scenarios")
    p.add_argument("--points", type=count_in(2, 100000), default=DEFAULT_POINTS,
                   help=f"points frozen evenly along the run, more near switches, 2 to 100000 "
                        f"(default: {DEFAULT_POINTS})")
    p.add_argument("--bode-times", type=_finite, nargs="+", metavar="T",
                   help="times of the frequency responses (default: start, before each switch, min |det A|)")
    p.add_argument("--zeta-min", type=_finite, default=DEFAULT_ZETA_MIN,
                   help=f"damping ratio below which a base mode is poorly damped (default: {DEFAULT_ZETA_MIN})")
    p.add_argument("--rates", choices=("auto", "always", "never"), default="auto",
                   help="bisect for the best common decay rate at the switches (default: auto)")
    p.add_argument("--simulate", action="store_true", help="run the scenarios first (fbm simulate)")
    p.add_argument("--out", type=Path, default=OUT_DIR,
                   help="output folder (default: out/); results in <out>/analysis/")
    p.add_argument("--logs", type=Path, default=None, help="folder of the logs (default: the output folder)")
    p.set_defaults(run=_cmd_analyze)
    return p
