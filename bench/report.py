"""docs/performance.md from out/bench.json: every number in it comes from the JSON.

usage: python bench/report.py [BENCH_JSON [PERFORMANCE_MD]]   (default out/bench.json, docs/performance.md)

`make bench` writes both (bench/run.py calls :func:`render`).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
COLUMNS = ("generated", "plain", "expert")
LABELS = {"fd": "fd", "rk4": "RK4 step"}
KEY_TEXT = {
    "ctrl_speedup_vs_expert_same_flags": "control step vs the expert baseline (worst mode)",
    "fd_speedup_vs_expert_same_flags": "fd vs the expert baseline",
    "rk4_speedup_vs_expert_same_flags": "RK4 step vs the expert baseline",
    "speedup_vs_plain_codegen": "vs plain CasADi code generation (worst function)",
    "cold_tick_speedup_vs_expert": "cold-cache control tick vs the expert's (worst mode)",
    "realtime_factor_generic": "closed loop, times real time at 1 ms, generic build",
}


def _functions(r):
    """The functions of a model's tables: fd, the RK4 step and the law of every mode the harness
    timed (``laws``, in mode order)."""
    return ("fd", "rk4", *r["laws"])


def _label(f):
    """``control, VS off`` for ``ctrl_vs_off``."""
    if f in LABELS:
        return LABELS[f]
    first, *rest = f.removeprefix("ctrl_").split("_")
    return "control, " + " ".join([first.upper(), *rest])


def _fmt(x, digits=3):
    if x is None:
        return "n/a"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if abs(x) >= 100:
        return f"{x:,.0f}"
    return f"{x:.{digits}g}"


def _against(x, threshold):
    """``x`` to 3 digits, or more where 3 would round it onto the other side of ``threshold``
    (3.997 against 4 is 3.997, not 4)."""
    if x is None:
        return _fmt(x)
    for digits in range(3, 10):
        text = _fmt(x, digits)
        if (float(text.replace(",", "")) >= threshold) == (x >= threshold):
            return text
    return repr(x)


def _ns(x):
    if x is None:
        return "n/a"
    if x >= 1e6:
        return f"{x / 1e6:.3g} ms"
    if x >= 1e3:
        return f"{x / 1e3:.3g} µs"
    return f"{x:.3g} ns"


def _tails(d):
    return f"{_ns(d['p50_ns'])} / {_ns(d['p99_ns'])} / {_ns(d['max_ns'])}"


def _value(v, threshold):
    if isinstance(v, dict):
        return ", ".join(f"{b} {_against(x, threshold)}" for b, x in v.items())
    return _against(v, threshold)


class _Doc:
    def __init__(self):
        self.lines = []

    def __call__(self, *lines):
        self.lines.extend(lines)

    def table(self, header, rows):
        self("| " + " | ".join(header) + " |", "|" + "---|" * len(header))
        for row in rows:
            self("| " + " | ".join(str(c) for c in row) + " |")
        self("")

    def text(self):
        return "\n".join(self.lines) + "\n"


def _machine(w, result):
    m = result["machine"]
    first = next(iter(result["models"].values()))["harness"]
    w("## Machine", "")
    w(f"- CPU: {m['cpu']}, {m['cores']} cores{' (virtual machine)' if m['virtualised'] else ''}, "
      f"ISA {', '.join(m['isa'])}; {m['memory_gib']} GiB; kernel {m['kernel']}.",
      f"- Compilers: {'; '.join(m['compilers'])}. Python {m['python']}, CasADi {m['casadi']}, NumPy {m['numpy']}.",
      f"- Clock: {result['clock_ghz']:.3g} GHz measured (a chain of dependent register-register adds, one per "
      f"cycle, timed in every harness process); time-stamp counter {first['ticks_per_ns']:.4g} GHz; "
      f"/proc/cpuinfo {m['cpuinfo_mhz']} MHz.")
    if result["pinned_cpu"] is None:
        w("- Pinning: not requested (`--no-pin`).")
    elif first["pin_error"]:
        w(f"- Pinning: refused ({first['pin_error']}); the processes ran where the scheduler put them.")
    else:
        w(f"- Pinning: every harness process pinned to CPU {result['pinned_cpu']} (`sched_setaffinity`); the "
          "Python reference ran unpinned.")
    w(f"- Load average (1, 5, 15 min) before: {result['loadavg_before']}, after the timing: "
      f"{result['loadavg_after_timing']} (the machine is shared: a load near 0 means a quiet machine, "
      "above 1 other jobs shared the cores).",
      f"- Date: {result['date']}; the whole `make bench` took {result['wall_s']:.0f} s.", "")


def _targets(w, result):
    for name, r in result["models"].items():
        targets = {k: t for k, t in r["targets"].items() if k in KEY_TEXT}
        if not targets:
            continue
        w(f"## Targets ({name})", "")
        rows = []
        for key, t in targets.items():
            v = t["value"]
            th = t["threshold"]
            cells = ([_against(v.get(b), th) for b in ("generic", "tuned")] if isinstance(v, dict)
                     else [_against(v, th), ""])
            rows.append([f"`{key}`: {KEY_TEXT[key]}", *cells,
                         f"{'>' if t['strict'] else '>='} {_fmt(t['threshold'])}", _fmt(t["met"])])
        w.table(["key", "generic", "tuned", "target", "met"], rows)
        met = [KEY_TEXT[k] for k, t in targets.items() if t["met"]]
        missed = [f"{KEY_TEXT[k]} ({_value(t['value'], t['threshold'])} against {_fmt(t['threshold'])})"
                  for k, t in targets.items() if not t["met"]]
        w(f"Met: {'; '.join(met) if met else 'none'}. Missed: {'; '.join(missed) if missed else 'none'}. "
          "A key with two builds must reach its target in both; each is the same-flags pair of one "
          "harness process, the median over the processes. Why the missed ones are missed, and what was "
          "tried: bench/notes.md.", "")


def _hot_table(w, r):
    header = ["function"]
    for b in r["builds"]:
        header += [f"{b}: generated", "plain", "expert", "vs plain", "vs expert"]
    rows = []
    for f in _functions(r):
        row = [_label(f)]
        for s in r["builds"].values():
            row += [_ns(s["hot"][f][c]["p50_ns"]) for c in COLUMNS]
            row += [_fmt(s["vs_plain"][f]), _fmt(s["vs_expert"][f])]
        rows.append(row)
    w.table(header, rows)


def _tail_table(w, r, part, ratios=None):
    """p50 / p99 / max per column; with ``ratios`` (a summary's keys for plain and expert), the
    per-process ratios of p50 too."""
    rows = []
    for f in _functions(r):
        for b, s in r["builds"].items():
            row = [_label(f), b, *[_tails(s[part][f][c]) for c in COLUMNS]]
            rows.append(row + ([_fmt(s[key][f]) for key in ratios] if ratios else []))
    w.table(["function", "build", *COLUMNS, *(["vs plain", "vs expert"] if ratios else [])], rows)


def _model(w, name, r):
    w(f"## {name}", "")
    w("Hot: the median time per call (p50), each function in its three columns, each build a "
      "same-flags triple in one process; the ratios are the columns' p50 over the generated one's.", "")
    _hot_table(w, r)
    w("Tails of the same calls: p50 / p99 / maximum of the per-call times (the maximum is the "
      "largest over the processes; it catches interrupts and the host's preemption).", "")
    _tail_table(w, r, "hot")
    w(f"Cold caches: one call per simulated tick after evicting the caches ({r['harness']['cold_ticks']} "
      "ticks per member and process), p50 / p99 / maximum.", "")
    _tail_table(w, r, "cold", ("cold_vs_plain", "cold_vs_expert"))
    loop = r["harness"]["closed_loop"]
    rows = [[b, _tails(s["hot"]["closed_loop"]["generated"]), _fmt(s["realtime_factor"])]
            for b, s in r["builds"].items()]
    w(f"Closed loop (`ctl_step` and `plant_rk4` of {r['loop_scenario']}, its first {loop['steps']} steps over "
      "and over; the runtime's objects as `make runtime` builds them, the generated library of the build):", "")
    w.table(["build", "per 1 ms step, p50 / p99 / max", "times real time"], rows)
    rows = []
    for b, s in r["builds"].items():
        vm = min(s["vs_casadi_vm"].values())
        py = min(s["vs_python"].values())
        rows.append([b, _fmt(vm), _fmt(py), _fmt(s["vs_mujoco_rk4"])])
    w("Other references, the generated C against: CasADi's virtual machine on the same SX laws and the "
      "Python reference (the worst mode), MuJoCo's RK4 step on the same URDF:", "")
    w.table(["build", "vs CasADi VM", "vs Python", "RK4 vs MuJoCo"], rows)
    rows = [[_label(f), f"{o['generated']:,}", f"{o['plain']:,}", _fmt(o["plain"] / o["generated"]),
             *[f"{s['ops_per_cycle'][f]:.2f}" for s in r["builds"].values()]] for f, o in r["ops"].items()]
    w("Operations (CasADi's instruction count, inputs, outputs and constants included) and operations per "
      "cycle of the generated C at the measured clock:", "")
    w.table(["function", "generated", "plain", "plain / generated",
             *[f"ops/cycle {b}" for b in r["builds"]]], rows)


def _checks(w, result):
    w("## Same numbers", "")
    w("Before timing, every harness process checks every pair on the input states: the largest "
      "norm-wise relative difference over the states, output by output, the worst over the processes. "
      "The generated C is the reference of every pair; the Python reference is compared with the "
      "first build's outputs. A benchmark of code that computes something else is worthless.", "")
    for name, r in result["models"].items():
        builds = list(r["builds"])
        rows = []
        for row in sorted({k.rsplit(" [", 1)[0] for k in r["checks"]}):
            cells = []
            for b in builds:
                v = r["checks"].get(f"{row} [{b}]", r["checks"].get(row) if b == builds[0] else None)
                cells.append(f"{v:.1e}" if v is not None else "")
            rows.append([row.replace("_", " "), *cells])
        w.table([name, *builds], rows)


def _pipeline(w, result):
    w("## Pipeline cost", "")
    rows = []
    for name, r in result["models"].items():
        p = r.get("pipeline")
        if p:
            rows.append([name, f"{p['generate_s']:.1f} s ({p['changed_parameter']}; in a fresh process, bridge "
                               "untouched)", f"{_fmt(p['compile_s'])} s (`{p['compile_flags']}`)",
                         f"{p['generated_c_bytes'] / 1e6:.2f} MB, {p['generated_c_lines']:,} lines",
                         f"{(p['object_text_bytes'] or 0) / 1e3:.0f} kB text"])
    w.table(["model", "generate after a parameter change", "compile of the generated C", "generated C",
             "object code"], rows)
    s = result.get("setup")
    if s:
        w(f"Set-up from scratch (measured once, {s['date']}, load average {s['loadavg_before']}, by "
          "`.venv/bin/python bench/run.py --measure-setup`): in a fresh `git clone` under /tmp, `make setup` "
          f"(venv, pip install from PyPI, the bridge's compilation) took {s['make_setup_s']:.0f} s, then "
          f"`make generate runtime` {_fmt(s['make_generate_runtime_s'])} s.", "")


def _method(w, result):
    first = next(iter(result["models"].values()))
    h = first["harness"]
    w("## How the figures are taken", "")
    w("- **Harness.** One C++ process per model and build (`bench/harness.cpp`). A build is one "
      "compiler family and one set of optimisation flags for the three columns it times "
      "(`bench/columns.hpp`): the generic build is the shipped one (the Makefile's `-O2`, generic "
      "x86-64), the tuned one the host's ISA. The flags, as `make bench` passed them:", "")
    w.table(["build", "flags"], [[b, f"`{s['flags']}`"] for b, s in first["builds"].items()])
    w("- **Per-call times.** The time-stamp counter is read, fenced, before and after every call "
      "(`bench/timing.hpp`), converted to ns at the counter's rate measured against "
      "`CLOCK_MONOTONIC`; the reading costs about 20 ns, the same for every column.",
      f"- **Hot.** Each member of a group (one function in each column) is calibrated to batches of "
      f"about {result['target_ms']:g} ms of consecutive calls, cycling through {first['states']} input "
      f"states, warmed up, then timed in {result['rounds']} rounds: each round one batch of every member "
      "of every group, the members of a group in a rotated order, so that a change of the machine's load "
      "affects all of them alike.",
      f"- **Cold.** Each tick evicts the caches, then times one call of one member: a read of "
      f"{h['evicted_bytes'] / 2**20:.0f} MiB (1.5 times the last-level cache plus the core's level 2, one "
      "load per line) and 128 KiB of straight-line code (the level 1 instruction and micro-op caches). "
      "The branch predictors are not reset.",
      f"- **Processes.** On a virtual machine a whole process is sometimes slowed for its whole life, so "
      f"every build runs in {result['processes']} processes, the builds alternating, and every key is the "
      "median over the processes of the per-process ratio (`per_process` in `out/bench.json` keeps them); "
      "a p99 is the median over the processes, a maximum the largest.",
      "- **Inputs.** Random states as in the tests (base deflections within 0.05, arm anywhere), away from "
      "the dynamic singularity: condition numbers of `J_e`, `H_bm P H_bm^T` and `A_mc` below 1e3, 1e4 "
      "and 1e5; the gains drawn as in the tests, the switching-free law's `sr_eps` and `sr_lambda` "
      "between 1e-4 and 1 (its reaction is damped in the states whose margin is below `sr_eps`).",
      "- **No allocation.** The harness counts `malloc`; no timed call allocates (checked by "
      "`tests/test_bench.py`).",
      "- **Clock.** 64 times 64 dependent register-register `add`s, one cycle each, timed like the "
      "other members (`perf` has no cycle counter in this VM).", "")


def _columns(w, result):
    first = next(iter(result["models"].values()))
    w("## The three columns", "")
    w("- **generated**: the generated C of `generated/<model>/` (node merging, exact right angles, the "
      "laws' factored routes, the generator's edits of CasADi's C); the RK4 step is `bench/rk4.hpp`, "
      "the same stages as the runtime's `plant_rk4`, on the column's `fd` (checked against `plant_rk4` "
      "bit for bit).",
      "- **plain**: the same Pinocchio algorithms on SX through the same bridge, without this "
      "project's additions (`codegen/derive/options.py`, `PLAIN`: no node merging, the URDF's numbers "
      "as parsed, the laws' equations as written: det A from its own QR, the null-space term from the "
      "projector and normal equations (the switching-free law's damped inverse too), `Vdot_b` from the "
      "Jacobian of `qddot_r`, `(d/dt H_bm) qdot` by "
      "AD of `H_bm qdot`, eq. 17 from the CRBA's blocks), CasADi's own CSE, and CasADi's C as it writes "
      "it (`bench/plain.py`).",
      f"- **expert**: Pinocchio compiled header-only with the build's flags (`bench/expert.cpp`): "
      f"{first['expert_baseline']}. Its choices, measured, are in bench/notes.md.", "")


def render(result):
    """The text of docs/performance.md for a result of bench/run.py."""
    w = _Doc()
    w("# Performance", "")
    w("Written by `make bench` (`bench/run.py`, `bench/report.py`) from `out/bench.json`; do not edit by "
      "hand, rerun it. Three implementations of each function are compared with the same compiler and the "
      "same flags in one process: the generated C, CasADi's plain code generation of the same Pinocchio "
      "algorithms, and an expert Pinocchio baseline compiled header-only. Method: the sections after the "
      "tables; the choices behind the baselines and the history of the generator's speed-ups (figures "
      "measured at the time, not by this run): bench/notes.md.", "")
    _machine(w, result)
    _targets(w, result)
    for name, r in result["models"].items():
        _model(w, name, r)
    _checks(w, result)
    _pipeline(w, result)
    _method(w, result)
    _columns(w, result)
    w("## How to rerun", "")
    w("`make bench` (on a quiet machine: the load average is reported above): it builds the harness the "
      "first time (`make bench-build`, a few minutes: most of it the expert baseline, header-only, per "
      f"model and build), then runs in about {result['wall_s'] / 60:.0f} minutes and rewrites "
      "`out/bench.json` (every key, the distributions, the checks) and this file. `make bench "
      "BENCH_ROUNDS=101` for more rounds; `.venv/bin/python bench/run.py --help` for the other options; "
      "`.venv/bin/python bench/report.py` rewrites this file from `out/bench.json`. The smoke test is "
      "`tests/test_bench.py`.")
    if "campaign_throughput" in result:  # bench/campaign.py's key, and its section (make bench-campaign)
        from campaign import render as campaign_section

        return w.text().rstrip("\n") + "\n\n" + campaign_section(result["campaign_throughput"])
    return w.text()


def main(argv):
    src = Path(argv[1]) if len(argv) > 1 else REPO / "out" / "bench.json"
    dest = Path(argv[2]) if len(argv) > 2 else REPO / "docs" / "performance.md"
    dest.write_text(render(json.loads(src.read_text())))
    print(f"wrote {dest}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
