#!/usr/bin/env python3
"""Campaign throughput: SIL runs through the Dask engine against the same runs done bare, and the
machine's own ceiling for two runs at once.

usage: campaign.py [--repeats R] [--json FILE] [--doc FILE]

For each case (a model's scenario, its N runs drawn by a small campaign as `fbm campaign` draws
them: plants and sensors on, metrics only) five ways of doing the same N runs are timed, R rounds:

  bare        the engine's task (codegen.sim.campaign.run_chunk: render, run the SIL, read its
              metrics) for the N runs one after the other in this process, no engine;
  1 worker    the campaign engine (codegen.sim.engine.run_tasks, the chunks of `fbm campaign`)
              on a local cluster of 1 worker;
  2 workers   the same on a cluster of 2 workers;
  SIL alone   the SIL executable on the same N parameter files and nothing else, one process
              after the other (`xargs -P 1`);
  SIL, 2 at once  the same, two processes at a time, the next started as one ends (`xargs -P 2`).

Per round: the two engine ways one right after the other, the two SIL ways one right after the
other (each pair's order alternating between rounds), bare on its own, the three units rotated
every round, so that a change of the machine's load falls on both sides of a ratio alike. The
ratios are taken per round and their medians reported (with their range over the rounds):

  speedup_2   1-worker time / 2-worker time: the campaign's two-worker speed-up (target >= 1.7);
  ceiling_2   SIL-alone time / SIL-2-at-once time: what the machine gives two runs side by side,
              which no scheduler can beat;
  efficiency_2  speedup_2 / ceiling_2: the engine's share of the machine's ceiling;
  per_core_1  bare time / 1-worker time (1: the engine costs nothing; target >= 0.8);
  per_core_2  bare time / (2 x 2-worker time);
  sil_per_core_1, sil_per_core_2  the same against the SIL alone (one process at a time for one
              worker, two at a time for two workers): the engine and its Python per run against
              no Python at all (target >= 0.8 for both).

Each is also given as the ratio of the ways' fastest rounds ("best": other jobs on the machine only
ever add time, so a way's fastest round is the one they disturbed least).

The clusters are started before the timing and kept (their start is reported apart). Writes the
key "campaign_throughput" of out/bench.json (the other keys kept) and the section "Campaign
throughput" of docs/performance.md (between its markers; appended when missing).
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

from codegen.emit.atomic import write_text  # noqa: E402
from codegen.sim import campaign as cmp  # noqa: E402
from codegen.sim.engine import dask_client, run_tasks  # noqa: E402
from codegen.sim.simulate import sil_executable  # noqa: E402

#: (label, scenario, runs): a light planar run (about 13 ms: the engine's overhead shows), as many
#: as a shipped planar3 campaign has per scenario, and a JEMRMS run (about a tenth of a second).
CASES = (("planar3/slow_sr", "planar3/slow_sr", 200), ("jemrms_sfa/sim_a", "jemrms_sfa/sim_a", 48))
#: The key of out/bench.json this bench writes.
KEY = "campaign_throughput"
#: The targets: the engine on one worker within 20 % of the bare runs, two workers 1.7 x one.
TARGET_PER_CORE, TARGET_SPEEDUP = 0.8, 1.7
BEGIN = "<!-- campaign throughput: written by bench/campaign.py (make bench-campaign) -->"
END = "<!-- end of campaign throughput -->"

_CAMPAIGN = """
description = "bench: one scenario, plants and sensors drawn"
scenarios = ["{scenario}"]
seed = 1
runs = {runs}

[parameters]
plant_mass_scale = {{uniform = [0.9, 1.1]}}
plant_inertia_scale = {{uniform = [0.9, 1.1]}}
plant_stiffness_scale = {{uniform = [0.8, 1.2]}}
sensor_base_noise = {{value = 1e-6}}
sensor_rate_noise = {{value = 1e-5}}
sensor_base_delay = {{value = 1}}
"""


def specs_for(scenario, runs, folder):
    path = Path(folder) / f"bench_{scenario.replace('/', '_')}.toml"
    path.write_text(textwrap.dedent(_CAMPAIGN.format(scenario=scenario, runs=runs)))
    return cmp.run_specs(cmp.load_campaign(path), folder)


def bare(specs):
    """The engine's task for every run, one after the other in this process, no engine."""
    start = time.perf_counter()
    rows = cmp.run_chunk(specs)
    elapsed = time.perf_counter() - start
    assert all(r["status"] == "ok" for r in rows), [r["error"] for r in rows if r["status"] != "ok"]
    return elapsed


def engine(client, specs, workers):
    """The runs on the engine, in the chunks `fbm campaign` makes for that many workers."""
    start = time.perf_counter()
    done = run_tasks(client, cmp.run_chunk, cmp.chunks(specs, workers), cmp._chunk_failed, progress=False)
    elapsed = time.perf_counter() - start
    rows = [r for rs in done for r in rs]
    assert all(r["status"] == "ok" for r in rows), [r["error"] for r in rows if r["status"] != "ok"]
    return elapsed


def sil_jobs(specs, folder):
    """The SIL's arguments for every run (its parameter file, written here, and its output prefix),
    NUL-separated for xargs."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    args = []
    for i, spec in enumerate(specs):
        params = folder / f"run{i}.params"
        params.write_text(spec["params_text"])
        args += [params, folder / f"run{i}"]
    return b"".join(os.fsencode(a) + b"\0" for a in args)


def sil_alone(exe, jobs, at_once):
    """The runs as bare SIL processes, ``at_once`` at a time, the next started as one ends
    (``xargs -P``): the machine's own throughput, with nothing of Python in it."""
    start = time.perf_counter()
    subprocess.run(["xargs", "-0", "-n", "2", "-P", str(at_once), str(exe)], input=jobs,
                   stdout=subprocess.DEVNULL, check=True)
    return time.perf_counter() - start


def _rounds(units, repeats):
    """The order of every round: the units rotated, each pair's order alternating."""
    orders = []
    for r in range(repeats):
        rotated = units[r % len(units):] + units[:r % len(units)]
        orders.append([way for unit in rotated for way in (unit if r % 2 == 0 else unit[::-1])])
    return orders


def measure(clients, specs, repeats, folder):
    exe, jobs = sil_executable(specs[0]["model"]), sil_jobs(specs, folder)
    ways = {"bare": lambda: bare(specs), "1 worker": lambda: engine(clients[1], specs, 1),
            "2 workers": lambda: engine(clients[2], specs, 2), "SIL alone": lambda: sil_alone(exe, jobs, 1),
            "SIL, 2 at once": lambda: sil_alone(exe, jobs, 2)}
    units = [("1 worker", "2 workers"), ("SIL alone", "SIL, 2 at once"), ("bare",)]
    return summarise([{way: ways[way]() for way in order} for order in _rounds(units, repeats)], len(specs))


def ratios(t):
    """The ratios of a set of times, one per way (a round's, or the fastest of each way's)."""
    speedup, ceiling = t["1 worker"] / t["2 workers"], t["SIL alone"] / t["SIL, 2 at once"]
    return {"speedup_2": speedup, "ceiling_2": ceiling, "efficiency_2": speedup / ceiling,
            "per_core_1": t["bare"] / t["1 worker"], "per_core_2": t["bare"] / (2 * t["2 workers"]),
            "sil_per_core_1": t["SIL alone"] / t["1 worker"], "sil_per_core_2": t["SIL, 2 at once"] / t["2 workers"]}


def summarise(rounds, runs):
    """Per ratio the median over the rounds and its range, and the ratio of each way's fastest round
    (``best``: other jobs only ever add time, so the fastest round of a way is the one they
    disturbed least); the medians of the times per run."""
    per_round = [ratios(t) for t in rounds]
    seconds = {way: [t[way] for t in rounds] for way in rounds[0]}
    out = {"runs": runs, "seconds": seconds, "per_round": per_round,
           "per_run_ms": {way: 1e3 * statistics.median(times) / runs for way, times in seconds.items()},
           "best": ratios({way: min(times) for way, times in seconds.items()})}
    for key in per_round[0]:
        values = [r[key] for r in per_round]
        out[key], out[f"{key}_range"] = statistics.median(values), [min(values), max(values)]
    out["targets_met"] = {**{key: out[key] >= TARGET_PER_CORE for key in ("per_core_1", "sil_per_core_1", "sil_per_core_2")},
                          "speedup_2": out["speedup_2"] >= TARGET_SPEEDUP,
                          "speedup_2_measurable": out["ceiling_2"] >= TARGET_SPEEDUP}
    return out


def _range(c, key):
    """The median, its range over the rounds, and the ratio of the fastest rounds."""
    low, high = c[f"{key}_range"]
    return f"{c[key]:.2f} ({low:.2f}-{high:.2f}; best {c['best'][key]:.2f})"


def render(result):
    lines = [BEGIN, "", "## Campaign throughput", "",
             f"Written by `make bench-campaign` (`bench/campaign.py`, part of `make bench`) from the key `{KEY}` "
             f"of `out/bench.json`; do not edit. The same N SIL runs (a campaign's draws: plants and sensors on, "
             "metrics only) done five ways: the engine's task one run after the other without the engine (bare), "
             "on the campaign engine with one local worker and with two, and the SIL executable alone on the "
             "same parameter files, one process at a time and two at a time (`xargs -P`). "
             f"{result['repeats']} rounds; in each the two engine ways run one right after the other, so do the "
             "two SIL ways, and every ratio is taken within a round; medians over the rounds, in brackets their "
             "range and the ratio of each way's fastest round (best: the round other jobs disturbed least, as "
             f"they only ever add time). Load average before {result['load_before']}, after {result['load_after']} "
             "(other jobs may share the 2 cores; two processes can at most double the throughput of one on "
             "them, so a ceiling above 2 says that one run at a time went slower per run than two at a time, "
             "other jobs taking more from the former). Starting "
             f"the two local clusters took {result['cluster_start']:.1f} s (not in the times).", "",
             "- **speed-up, 2 workers**: one worker's time over two workers' (target >= 1.7);",
             "- **the machine's ceiling**: the SIL alone one process at a time over two at a time, the speed-up "
             "the machine itself gives two runs side by side: no scheduler can beat it, and a target above it "
             "cannot be measured on this machine;",
             "- **the engine's efficiency**: the speed-up over the ceiling (1: the engine loses nothing of what "
             "the machine gives);",
             "- **per core**: bare time over engine time times workers (1 = no overhead; target >= 0.8 on one "
             "worker);",
             "- **per core against the SIL alone**: the SIL alone's time over the engine's, one process at a time "
             "against one worker and two at a time against two workers (no Python at all on the SIL's side; "
             "target >= 0.8 for both).", "",
             "| case | runs | SIL alone per run | per core, 1 worker | speed-up, 2 workers | the machine's ceiling, "
             "2 SIL at once | the engine's efficiency | per core, 2 workers | per core against the SIL alone, "
             "1 / 2 workers | 1.7 met / measurable here |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for label, c in result["cases"].items():
        met = c["targets_met"]
        lines.append(f"| {label} | {c['runs']} | {c['per_run_ms']['SIL alone']:.1f} ms | {_range(c, 'per_core_1')} | "
                     f"{_range(c, 'speedup_2')} | {_range(c, 'ceiling_2')} | {_range(c, 'efficiency_2')} | "
                     f"{_range(c, 'per_core_2')} | {_range(c, 'sil_per_core_1')} / {_range(c, 'sil_per_core_2')} | "
                     f"{'yes' if met['speedup_2'] else 'no'} / "
                     f"{'yes' if met['speedup_2_measurable'] else 'no'} |")
    lines += ["", END, ""]
    return "\n".join(lines)


def write_doc(doc, section):
    text = doc.read_text() if doc.is_file() else ""
    if BEGIN in text and END in text:
        head, _, rest = text.partition(BEGIN)
        _, _, tail = rest.partition(END)
        text = head.rstrip("\n") + "\n\n" + section + tail.lstrip("\n")
    else:
        text = text.rstrip("\n") + "\n\n" + section
    write_text(doc, text)


def write_json(path, result):
    """``result`` as the key :data:`KEY` of the JSON file at ``path``, its other keys kept."""
    data = json.loads(path.read_text()) if path.is_file() else {}
    data[KEY] = result
    path.parent.mkdir(parents=True, exist_ok=True)
    write_text(path, json.dumps(data, indent=1) + "\n")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=7, help="rounds (default: 7)")
    ap.add_argument("--json", type=Path, default=REPO / "out" / "bench.json",
                    help=f"the JSON file whose key {KEY!r} is written (default: out/bench.json)")
    ap.add_argument("--doc", type=Path, default=REPO / "docs" / "performance.md")
    args = ap.parse_args(argv)
    if args.repeats < 1:
        ap.error(f"--repeats must be at least 1, got {args.repeats}")
    if shutil.which("xargs") is None:
        raise SystemExit("bench/campaign.py: xargs (findutils) is needed for the SIL-alone ways")
    load_before = [round(x, 2) for x in os.getloadavg()]
    start = time.perf_counter()
    with dask_client(workers=1) as one, dask_client(workers=2) as two, tempfile.TemporaryDirectory() as tmp:
        cluster_start = time.perf_counter() - start
        cases = {}
        for label, scenario, runs in CASES:
            specs = specs_for(scenario, runs, tmp)
            cases[label] = c = measure({1: one, 2: two}, specs, args.repeats, Path(tmp) / label.replace("/", "_"))
            print(f"{label}: {runs} runs, SIL alone {c['per_run_ms']['SIL alone']:.1f} ms per run; speed-up, 2 workers "
                  f"{_range(c, 'speedup_2')}; the machine's ceiling {_range(c, 'ceiling_2')}; efficiency "
                  f"{_range(c, 'efficiency_2')}; per core 1 worker {_range(c, 'per_core_1')}, 2 workers "
                  f"{_range(c, 'per_core_2')}; against the SIL alone {_range(c, 'sil_per_core_1')}, "
                  f"{_range(c, 'sil_per_core_2')}", flush=True)
    result = {"repeats": args.repeats, "load_before": load_before, "load_after": [round(x, 2) for x in os.getloadavg()],
              "cluster_start": cluster_start, "cases": cases}
    write_json(args.json, result)
    write_doc(args.doc, render(result))
    print(f"written: {args.json} ({KEY}), {args.doc}")


if __name__ == "__main__":
    main()
