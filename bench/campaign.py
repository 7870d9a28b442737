#!/usr/bin/env python3
"""Campaign throughput: SIL runs through the Dask engine against the same runs done bare.

usage: campaign.py [--repeats R] [--json FILE] [--doc FILE]

For each case (a model's scenario, its runs drawn by a small campaign as `fbm campaign` draws
them: plants and sensors on, metrics only) three ways of doing the same N runs are timed in turn,
R times (the order rotated every round, so a change of the machine's load affects all alike):

  bare      the SIL executable run N times one after the other from this process (what a
            script would do without the engine: render, run, read the metrics), one core;
  1 worker  the campaign engine (codegen.sim.engine.run_tasks) on a local cluster of 1 worker;
  2 workers the same on a cluster of 2 workers.

The clusters are started before the timing and kept (their start is reported apart). From the
medians: `per_core_1` = bare time / 1-worker time (1: no overhead; the target is >= 0.8, within
20 %), `speedup_2` = 1-worker time / 2-worker time (target >= 1.7) and `per_core_2` = bare time /
(2 x 2-worker time). Writes out/bench-campaign.json and the section "Campaign throughput" of
docs/performance.md (between its markers; appended when missing).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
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

#: (label, scenario, runs): a light planar run (tens of ms: the engine's overhead shows) and a
#: JEMRMS run (a few tenths of a second).
CASES = (("planar3/slow_sr", "planar3/slow_sr", 96), ("jemrms_sfa/sim_a", "jemrms_sfa/sim_a", 24))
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


def bare(specs, at_once=1):
    """The runs without the engine: the same work as its tasks (codegen.sim.campaign.run_chunk)
    in this process, one after the other, or in ``at_once`` threads of consecutive runs (the SIL
    is a subprocess: what the machine itself gives for runs side by side)."""
    from concurrent.futures import ThreadPoolExecutor

    part = -(-len(specs) // at_once)
    start = time.perf_counter()
    with ThreadPoolExecutor(at_once) as pool:
        rows = [r for rs in pool.map(cmp.run_chunk, [specs[i:i + part] for i in range(0, len(specs), part)]) for r in rs]
    assert all(r["status"] == "ok" for r in rows)
    return time.perf_counter() - start


def engine(client, specs, workers):
    start = time.perf_counter()
    done = run_tasks(client, cmp.run_chunk, cmp.chunks(specs, workers), cmp._chunk_failed, progress=False)
    rows = [r for rs in done for r in rs]
    assert all(r["status"] == "ok" for r in rows), [r["error"] for r in rows if r["status"] != "ok"]
    return time.perf_counter() - start


def measure(clients, specs, repeats):
    ways = [("bare", lambda: bare(specs)), ("1 worker", lambda: engine(clients[1], specs, 1)),
            ("bare, 2 at once", lambda: bare(specs, 2)), ("2 workers", lambda: engine(clients[2], specs, 2))]
    times = {name: [] for name, _ in ways}
    for r in range(repeats):
        for name, run in ways[r % len(ways):] + ways[:r % len(ways)]:
            times[name].append(run())
    med = {name: statistics.median(t) for name, t in times.items()}
    best = {name: min(t) for name, t in times.items()}
    return {"runs": len(specs), "seconds": times, "median": med, "best": best,
            "per_run_bare": med["bare"] / len(specs),
            "per_core_1": med["bare"] / med["1 worker"], "speedup_2": med["1 worker"] / med["2 workers"],
            "per_core_2": med["bare"] / (2 * med["2 workers"]), "bare_speedup_2": med["bare"] / med["bare, 2 at once"],
            # the same from the fastest round of each way (the rounds least disturbed by other jobs)
            "best_per_core_1": best["bare"] / best["1 worker"], "best_speedup_2": best["1 worker"] / best["2 workers"],
            "best_bare_speedup_2": best["bare"] / best["bare, 2 at once"]}


def render(result):
    lines = [BEGIN, "", "## Campaign throughput", "",
             f"Written by `make bench-campaign` (`bench/campaign.py`, part of `make bench`); do not edit. The same N SIL "
             f"runs (a campaign's draws: plants and sensors on, metrics only) done bare one after the other, on the "
             f"campaign engine with one local worker and with two; {result['repeats']} rounds, the order rotated, "
             f"medians. Per core: bare time over engine time times workers (1 = no overhead; target >= 0.8). "
             f"Speed-up: one worker's time over two workers'. Load average before {result['load_before']}, after "
             f"{result['load_after']} (other jobs share the 2 cores: the two-worker figures are the sensitive ones). "
             f"Starting the two local clusters took {result['cluster_start']:.1f} s (not in the times).", "",
             "Best: the same ratios from the fastest round of each way (the one least disturbed by other jobs). "
             "The machine's own speed-up is the bare runs two at once against one after the other: no engine can "
             "beat it, so the engine's share (speed-up over the machine's) says what the engine costs.", "",
             "| case | runs | bare per run | per core, 1 worker (median, best) | speed-up, 2 workers (median, best) | "
             "the machine's speed-up, bare two at once (median, best) | engine's share (median) | per core, 2 workers | "
             "targets met (medians) |",
             "|---|---|---|---|---|---|---|---|---|"]
    for label, c in result["cases"].items():
        met = c["per_core_1"] >= 0.8 and c["per_core_2"] >= 0.8 and c["speedup_2"] >= 1.7
        lines.append(f"| {label} | {c['runs']} | {1e3 * c['per_run_bare']:.1f} ms | {c['per_core_1']:.2f}, "
                     f"{c['best_per_core_1']:.2f} | {c['speedup_2']:.2f}, {c['best_speedup_2']:.2f} | "
                     f"{c['bare_speedup_2']:.2f}, {c['best_bare_speedup_2']:.2f} | "
                     f"{c['speedup_2'] / c['bare_speedup_2']:.2f} | {c['per_core_2']:.2f} | {'yes' if met else 'no'} |")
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


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--json", type=Path, default=REPO / "out" / "bench-campaign.json")
    ap.add_argument("--doc", type=Path, default=REPO / "docs" / "performance.md")
    args = ap.parse_args(argv)
    load_before = [round(x, 2) for x in os.getloadavg()]
    start = time.perf_counter()
    with dask_client(workers=1) as one, dask_client(workers=2) as two, tempfile.TemporaryDirectory() as tmp:
        cluster_start = time.perf_counter() - start
        cases = {}
        for label, scenario, runs in CASES:
            specs = specs_for(scenario, runs, tmp)
            cases[label] = measure({1: one, 2: two}, specs, args.repeats)
            c = cases[label]
            print(f"{label}: {runs} runs, bare {1e3 * c['per_run_bare']:.1f} ms per run; per core 1 worker "
                  f"{c['per_core_1']:.2f}, 2 workers {c['per_core_2']:.2f}; speed-up {c['speedup_2']:.2f} "
                  f"(bare, two at once: {c['bare_speedup_2']:.2f}); best rounds: per core {c['best_per_core_1']:.2f}, speed-up "
                  f"{c['best_speedup_2']:.2f} (bare {c['best_bare_speedup_2']:.2f})", flush=True)
    result = {"repeats": args.repeats, "load_before": load_before, "load_after": [round(x, 2) for x in os.getloadavg()],
              "cluster_start": cluster_start, "cases": cases}
    args.json.parent.mkdir(parents=True, exist_ok=True)
    write_text(args.json, json.dumps(result, indent=1) + "\n")
    write_doc(args.doc, render(result))
    print(f"written: {args.json}, {args.doc}")


if __name__ == "__main__":
    main()
