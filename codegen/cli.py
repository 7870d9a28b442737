"""The ``fbm`` command line: build the bridge, generate C, scan a path, simulate, sweep paths, run
campaigns and singularity maps on Dask, analyse, report."""

from __future__ import annotations

import argparse
import os
import signal
import sys
from pathlib import Path

from .errors import BridgeError, Interrupted, LogError, ModelError
from .paths import MODELS_DIR, OUT_DIR

OUT_ANALYSIS = OUT_DIR / "analysis" / "analysis.html"


def _cmd_build_bridge(args):
    from .derive.bridge import build_bridge

    print("building the Pinocchio-CasADi bridge (about 2 minutes, 4 GB of memory)...", flush=True)
    build_bridge()
    print("bridge built")


def _cmd_generate(args):
    from .emit.generate import generate
    from .paths import discover_models, relative

    for ref in args.models or discover_models():
        out = generate(ref, into=args.into)
        print(f"{out.name}: generated {relative(out)}/")


def _cmd_new_model(args):
    from .model import load_model
    from .new_model import new_model
    from .paths import relative

    folder = new_model(args.name, args.urdf, into=args.into, mount_axes=_axes(args.mount),
                       flexible=_axes(args.flexible), tip=args.tip)
    model = load_model(folder)
    print(f"{args.name}: wrote {relative(folder)}/ (model.toml, {args.urdf.name}, scenarios/first.toml, README.md)")
    print(f"  flexible  {', '.join(model.flexible_joints)} (k = {model.k})")
    print(f"  actuated  {', '.join(model.actuated_joints)} (n = {model.n})")
    print(f"  locked    {', '.join(name for name, _ in model.locked) or 'none'}")
    print(f"  tip       {model.ee_frame}, task {', '.join(model.task)} (m = {model.m})")
    in_tree = folder.resolve().parent == MODELS_DIR.resolve()
    build = "make runtime" if in_tree else f"make runtime MODEL_DIRS={folder}"
    first = f"{args.name}/first" if in_tree else str(folder / "scenarios" / "first.toml")
    print(f"the assumptions to fill in: {relative(folder / 'README.md')}; then `{build}` and `fbm simulate {first}`")


def _axes(text):
    return tuple(a.strip() for a in text.split(",") if a.strip()) if text and text != "none" else ()


def _cmd_path_scan(args):
    from .sim.scan import format_table, scan_path

    rows = scan_path(args.model, samples=args.samples)
    print(format_table(rows))


def count_in(low, high):
    """An argparse type: an integer in [low, high]."""
    def parse(text):
        try:
            value = int(text)
        except ValueError:
            value = None
        if value is None or not low <= value <= high:
            raise argparse.ArgumentTypeError(f"expected an integer in [{low}, {high}], got '{text}'")
        return value
    return parse


def _positive_seconds(text):
    try:
        value = float(text)
    except ValueError:
        value = float("nan")
    if not value > 0.0:
        raise argparse.ArgumentTypeError(f"expected a positive number of seconds, got '{text}'")
    return value


def _cmd_run_scan(args):
    from .sim.scan import format_run_table, scan_run

    print(format_run_table(scan_run(args.scenario, every=args.every)))


def _positive_int(text):
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a positive whole number, got '{text}'")
    return value


def _cmd_sweep(args):
    from .sim.sweep import format_markdown, sweep

    sections = []
    for model in args.models:
        print(f"== sweep {model}: {args.paths} paths, seed {args.seed}", flush=True)
        sections.append(format_markdown(sweep(model, count=args.paths, seed=args.seed, out_dir=args.out)))
        print(sections[-1], flush=True)
    if args.markdown:
        command = f"fbm sweep {' '.join(args.models)} --markdown {args.markdown}"
        Path(args.markdown).write_text(SWEEP_PAGE.format(command=command) + "\n".join(sections))
        print(f"written: {args.markdown}")


#: The head of the page `fbm sweep --markdown` writes (docs/sweep.md by `make sweep`).
SWEEP_PAGE = """# The path sweep: the paper's switching and the switching-free law on other paths

Written by `{command}` (`make sweep`); do not edit.
Straight tip paths drawn with a fixed seed through or near the dynamic singularity
(`codegen/sim/sweep.py` says how), each run by the laws of the model's `sweep.toml`: the paper's
switching as the shipped scenarios set it (their hand-set times and thresholds: they were tuned
for the paper's path) and the switching-free law, with the paper's durations. A cell is the peak base deflection (m or rad) /
the peak tip error / the peak torque over its limit of a run that completes (final tip error
under 1 mm), or how and when it ended otherwise.

"""


def _cmd_simulate(args):
    from .scenario import expand_refs
    from .sim.simulate import run_scenario, summary_table

    for ref in expand_refs(args.scenarios):
        print(f"== simulate {ref}", flush=True)
        metrics = run_scenario(ref, out_dir=args.out, progress=not args.quiet,
                               allow_large_log=args.allow_large_log)
        print(summary_table(ref, metrics), flush=True)


def _cmd_campaign(args):
    from .paths import relative, shown
    from .interrupts import first_stop_only
    from .sim.campaign import CampaignInterrupted, format_summary, load_campaign, results_dir, run_campaign
    from .sim.engine import dask_client

    campaigns = [load_campaign(path) for path in args.files]  # every file checked before any run
    with first_stop_only(), dask_client(args.scheduler, args.workers) as client:
        for i, campaign in enumerate(campaigns):
            print(f"== campaign {campaign.name}: {relative(campaign.path)}", flush=True)
            try:
                _, summary = run_campaign(campaign, client, out_dir=args.out, progress=not args.quiet)
            except CampaignInterrupted as e:
                if campaigns[i + 1:]:
                    e.detail += f"; not started: {', '.join(c.name for c in campaigns[i + 1:])}"
                raise
            print(format_summary(summary))
            print(f"results: {shown(results_dir(campaign, args.out))}/", flush=True)


def _cmd_campaign_report(args):
    from .paper.campaigns import write_campaign_report
    from .paths import shown

    print(f"report: {shown(write_campaign_report(args.out))}")


def _cmd_singularity_map(args):
    from .model import load_model
    from .paths import relative
    from .sim.engine import dask_client
    from .sim.singmap import singularity_map, write_map

    models = [load_model(name).name for name in args.models]  # every model checked before the cluster starts
    with dask_client(args.scheduler, args.workers) as client:
        for model in models:
            result = singularity_map(model, client, samples=args.samples, batch=args.batch)
            for path in write_map(result, args.out):
                print(f"{model}: {relative(path)}")


def _add_engine_options(p):
    p.add_argument("--scheduler", metavar="ADDRESS", default=None,
                   help="an existing Dask scheduler (tcp://host:8786); default: a local cluster")
    p.add_argument("--workers", type=_positive_int, default=None,
                   help="workers of the local cluster (default: one per core)")
    p.add_argument("--out", type=Path, default=OUT_DIR, help="output folder (default: out/)")


def _cmd_report(args):
    from .paths import relative
    from .paper.report import write_report, write_run_report
    from .scenario import expand_refs, load_scenario

    if args.scenarios:
        by_model = {}
        for ref in expand_refs(args.scenarios):
            by_model.setdefault(load_scenario(ref).model.name, []).append(ref)
        for name, refs in by_model.items():
            analysis = args.analysis or OUT_DIR / name / "analysis" / "analysis.html"
            print(f"report: {relative(write_run_report(refs, analysis=analysis))}")
        return
    from .logs import load_run
    from .paper.outcomes import BEYOND_SCENARIOS, beyond_the_paper

    path, results = write_report(analysis=args.analysis or OUT_ANALYSIS)
    beyond = beyond_the_paper({ref: load_run(ref) for ref in BEYOND_SCENARIOS})
    width = max(len(o.key) for o in results + beyond)
    for o in results:
        print(f"  {'pass' if o.passed else 'FAIL'}  {o.key.ljust(width)}  {o.measured}")
    print(f"{sum(o.passed for o in results)} of {len(results)} outcomes of the paper reproduced")
    for o in beyond:
        print(f"  {'pass' if o.passed else 'FAIL'}  {o.key.ljust(width)}  {o.measured}")
    print(f"{sum(o.passed for o in beyond)} of {len(beyond)} claims of the switching-free law (ours) hold")
    print(f"report: {relative(path)}")


def build_parser():
    """The argument parser of ``fbm`` (its ``--help`` is the reference of the command line)."""
    parser = argparse.ArgumentParser(
        prog="fbm",
        description="Reaction control of flexible-base manipulators: symbolic terms from "
                    "Pinocchio's CasADi interface, generated C, simulation and analysis.")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    p = sub.add_parser("build-bridge", help="compile the Pinocchio-CasADi bridge (done by make setup)")
    p.set_defaults(run=_cmd_build_bridge)

    p = sub.add_parser("generate", help="generate C and manifest.json into generated/<model>/")
    p.add_argument("models", nargs="*", metavar="MODEL",
                   help="model name under models/, or a model folder (default: every models/*/model.toml)")
    p.add_argument("--into", type=Path, default=None, metavar="DIR",
                   help="write <DIR>/<model>/ instead of generated/<model>/")
    p.set_defaults(run=_cmd_generate)

    p = sub.add_parser("new-model", help="a model folder from a URDF: a commented model.toml, the URDF, "
                                         "a first scenario and a README of the assumptions to fill in")
    p.add_argument("name", metavar="NAME", help="the model's name (a lower-case C identifier)")
    p.add_argument("--urdf", type=Path, required=True, metavar="PATH", help="the robot's URDF, copied unchanged")
    p.add_argument("--into", type=Path, default=MODELS_DIR, metavar="DIR",
                   help="write <DIR>/<NAME>/ (default: models/)")
    p.add_argument("--mount", default="x,y", metavar="AXES",
                   help="springs added under the URDF's root: axes from x,y,z (prismatic), rx,ry,rz (revolute), "
                        "comma-separated, or 'none' (default: x,y)")
    p.add_argument("--flexible", default="", metavar="JOINTS",
                   help="joints of the URDF that are springs, comma-separated (default: none)")
    p.add_argument("--tip", default=None, metavar="LINK",
                   help="the end-effector link (default: guessed from the link names)")
    p.set_defaults(run=_cmd_new_model)

    p = sub.add_parser("path-scan",
                       help="det A along the model's straight tip path (pseudo-inverse resolution)")
    p.add_argument("model", metavar="MODEL")
    p.add_argument("--samples", type=count_in(2, 4001), default=11,
                   help="rows of the table, 2 to 4001 (default: 11)")
    p.set_defaults(run=_cmd_path_scan)

    p = sub.add_parser("run-scan",
                       help="det A, the scale-aware measures, the reaction margins and the self-motion along a logged run")
    p.add_argument("scenario", metavar="SCENARIO", help="<model>/<name>, run before by `fbm simulate`")
    p.add_argument("--every", type=_positive_seconds, default=1.0, help="seconds between rows (default: 1)")
    p.set_defaults(run=_cmd_run_scan)
    p = sub.add_parser("simulate", help="run scenarios with the C runtime; logs in out/<model>/")
    p.add_argument("scenarios", nargs="+", metavar="SCENARIO",
                   help="<model>/<name> (models/<model>/scenarios/<name>.toml), <model> for all, or "
                        "the path of a scenario file of a model kept elsewhere")
    p.add_argument("--quiet", action="store_true",
                   help="no progress (by default: a bar on a terminal, one line per run in a log)")
    p.add_argument("--out", type=Path, default=OUT_DIR, metavar="DIR",
                   help="output folder (default: out/); logs in DIR/<model>/")
    p.add_argument("--allow-large-log", action="store_true",
                   help="run even when the log could exceed 1e9 bytes (fbm_sil's estimate from above)")
    p.set_defaults(run=_cmd_simulate)

    p = sub.add_parser("sweep", help="straight tip paths through or near the singularity, each run with the "
                                     "paper's switching and with the switching-free law")
    p.add_argument("models", nargs="+", metavar="MODEL")
    p.add_argument("--paths", type=_positive_int, default=20, help="paths per model (default: 20)")
    p.add_argument("--seed", type=int, default=0, help="seed of the paths (default: 0)")
    p.add_argument("--out", type=Path, default=OUT_DIR, help="output folder (default: out/); runs in <out>/sweep/")
    p.add_argument("--markdown", type=Path, default=None, help="also write the tables to this file")
    p.set_defaults(run=_cmd_sweep)

    p = sub.add_parser("campaign", help="a grid or Monte Carlo of SIL runs over scenarios and parameter "
                                        "distributions, on Dask; results in <out>/campaigns/<name>/",
                       description="Run campaign files (docs/campaigns.md) on a Dask cluster; results in "
                                   "<out>/campaigns/<name>/runs.parquet and summary.json. Ctrl-C (or SIGTERM) "
                                   "writes the runs that finished, records the others as cancelled, and exits "
                                   "with 128 + the signal (130 for Ctrl-C).")
    p.add_argument("files", nargs="+", type=Path, metavar="FILE", help="campaign files (.toml, docs/campaigns.md)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    _add_engine_options(p)
    p.set_defaults(run=_cmd_campaign)

    p = sub.add_parser("campaign-report", help="<out>/campaigns/report.html from the campaigns' results")
    p.add_argument("--out", type=Path, default=OUT_DIR, help="output folder (default: out/)")
    p.set_defaults(run=_cmd_campaign_report)

    p = sub.add_parser("singularity-map", help="det A and the reaction margin over a grid of postures, "
                                               "with the generated C on Dask: <out>/maps/<model>.png, .svg")
    p.add_argument("models", nargs="+", metavar="MODEL")
    p.add_argument("--samples", type=_positive_int, default=201, help="grid points per axis (default: 201)")
    p.add_argument("--batch", type=_positive_int, default=4096, help="postures per task (default: 4096)")
    _add_engine_options(p)
    p.set_defaults(run=_cmd_singularity_map)

    p = sub.add_parser("report", help="figures and out/report.html from the logs of the paper's scenarios and "
                                      "the versions of Sim. B; with scenarios, out/<model>/report.html of those runs")
    p.add_argument("scenarios", nargs="*", metavar="SCENARIO",
                   help="<model>/<name>, <model> for all its scenarios, or a scenario file: a report of these "
                        "runs (any model) instead of the paper's")
    p.add_argument("--analysis", type=Path, default=None, metavar="HTML",
                   help="the analysis page to link (default: out/analysis/analysis.html for the paper's report, "
                        "out/<model>/analysis/analysis.html for a run report)")
    p.set_defaults(run=_cmd_report)

    from .analysis import add_parser as add_analyze
    add_analyze(sub)
    return parser


def _raise_interrupted(signum, frame):
    raise Interrupted(signum)


def _os_error(e):
    what = e.strerror or str(e)
    return f"{what}: {e.filename}" if e.filename else what


def _one_line(text):
    """A message of several lines (a tool's standard error quoted in it) as one line."""
    return "; ".join(part.strip() for part in str(text).splitlines() if part.strip())


def main(argv=None):
    """Entry point of the ``fbm`` console script; returns the exit status.

    Every failure is one line on standard error and a non-zero status: 1 for bad input, a
    missing or stale build, a failed run or an unwritable output (a full disk), 128 + the
    signal's number for SIGINT (Ctrl-C), SIGTERM and SIGHUP (what a command was writing is
    removed first; ``fbm campaign`` writes the runs that finished and says how many), 70 for an
    internal error (a bug: ``FBM_TRACEBACK=1`` shows its traceback).
    """
    previous = {signum: signal.signal(signum, _raise_interrupted) for signum in (signal.SIGTERM, signal.SIGHUP)}
    try:
        return _run(argv)
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)


def _run(argv):
    try:
        args = build_parser().parse_args(argv)
        args.run(args)
    except (ModelError, BridgeError, LogError) as e:
        print(f"fbm: error: {_one_line(e)}", file=sys.stderr)
        return 1
    except OSError as e:
        print(f"fbm: error: {_one_line(_os_error(e))}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("fbm: interrupted", file=sys.stderr)
        return 128 + signal.SIGINT
    except Interrupted as e:
        what = "interrupted" if e.signum == signal.SIGINT else f"stopped by {signal.Signals(e.signum).name}"
        print(f"fbm: {what}{': ' + e.detail if e.detail else ''}", file=sys.stderr)
        return 128 + e.signum
    except Exception as e:  # a bug: one line, unless asked for the traceback
        if os.environ.get("FBM_TRACEBACK"):
            raise
        print(f"fbm: internal error: {type(e).__name__}: {_one_line(e)} (set FBM_TRACEBACK=1 to see where)",
              file=sys.stderr)
        return 70
    return 0


if __name__ == "__main__":
    sys.exit(main())
