"""`make bench`: run the benchmark harness of every model and write out/bench.json and
docs/performance.md.

usage: python bench/run.py [--models M...] [--repeats N] [--target-ms T] [--quick] [--out PATH]
                           [--doc PATH | --no-doc] [--no-pipeline] [--variants shipped,tuned]
       python bench/run.py --measure-setup      (once: `make setup` from a fresh clone in /tmp)

Timings of C come from the C++ harness (bench/harness.cpp), one process per model and build of
the generated C; the Python reference is timed here. Every ratio is of two medians measured in
the same process (C) or the same `make bench` run (Python against C), each the median of
``--repeats`` samples (at least 7 unless --quick) after a warm-up.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import casadi as ca
import numpy as np

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO / "bench"))

from prepare import LOOP_SCENARIO, prepare  # noqa: E402

from codegen.contract import MODES, output_layout  # noqa: E402
from codegen.reference.controller import ReferenceController  # noqa: E402

MODELS = ("planar3", "jemrms_sfa")
VARIANTS = ("shipped", "tuned")
#: The build of the generated C whose figures are the headline keys.
HEADLINE = "tuned"
#: GR740 (quad-core LEON4FT at 250 MHz): one FPU operation per cycle per core at peak.
GR740_OPS_PER_MS = 250e3
SCALAR_FLOOR = 4.0
SETUP_RECORD = REPO / "bench" / "setup_time.json"
#: The speed targets, per model: (key, threshold, 'min' means value >= threshold).
TARGETS = {
    "planar3": [("ctrl_speedup_vs_pinocchio", 8.0), ("fd_speedup_vs_pinocchio", 4.0),
                ("rk4_speedup_vs_pinocchio", 4.0), ("speedup_vs_mujoco_rk4", 1.0)],
    "jemrms_sfa": [("ctrl_speedup_vs_pinocchio", 4.0), ("fd_speedup_vs_pinocchio", 4.0),
                   ("rk4_speedup_vs_pinocchio", 4.0), ("realtime_factor", 300.0),
                   ("speedup_vs_mujoco_rk4", 1.0), ("ops_per_cycle", 1.5)],
}
GENERATE_TARGET_S = 60.0
TERMS = ("mass", "bias", "Je", "detA", "fd")
HEADLINE_KEYS = ("ctrl_speedup_vs_pinocchio", "fd_speedup_vs_pinocchio", "rk4_speedup_vs_pinocchio",
                 "speedup_vs_casadi_vm", "speedup_vs_python", "realtime_factor", "speedup_vs_mujoco_rk4",
                 "ops_per_cycle")


def combine(items):
    """The median over processes, leaf by leaf, of equally shaped summaries."""
    first = items[0]
    if isinstance(first, dict):
        return {k: combine([x[k] for x in items]) for k in first}
    if isinstance(first, list):
        return [combine([x[i] for x in items]) for i in range(len(first))]
    if isinstance(first, (int, float)) and not isinstance(first, bool):
        values = [x for x in items if x is not None]
        return statistics.median(values) if values else None
    return first


# ---- the machine ---------------------------------------------------------------------------
def _read(path):
    try:
        return Path(path).read_text()
    except OSError:
        return ""


def loadavg():
    text = _read("/proc/loadavg").split()
    return [float(x) for x in text[:3]] if text else None


def machine():
    cpuinfo = _read("/proc/cpuinfo")
    model = re.search(r"model name\s*:\s*(.*)", cpuinfo)
    mhz = re.search(r"cpu MHz\s*:\s*([\d.]+)", cpuinfo)
    mem = re.search(r"MemTotal:\s*(\d+)", _read("/proc/meminfo"))
    flags = re.search(r"flags\s*:\s*(.*)", cpuinfo)
    hyper = "hypervisor" in (flags.group(1).split() if flags else [])
    cc = subprocess.run(["cc", "--version"], capture_output=True, text=True).stdout.splitlines()
    return {
        "cpu": model.group(1).strip() if model else platform.processor(),
        "cores": os.cpu_count(),
        "cpuinfo_mhz": float(mhz.group(1)) if mhz else None,
        "virtualised": hyper,
        "memory_gib": round(int(mem.group(1)) / 2**20, 1) if mem else None,
        "kernel": platform.release(),
        "compiler": cc[0] if cc else None,
        "python": platform.python_version(),
        "numpy": np.__version__,
        "casadi": ca.__version__,
    }


# ---- one model -----------------------------------------------------------------------------
def op_counts(folder):
    """Operations of each control law from its SX function: every instruction, and the
    instructions that compute (no input, output or constant)."""
    skip = {ca.OP_INPUT, ca.OP_OUTPUT, ca.OP_CONST}
    out = {}
    for mode in MODES:
        f = ca.Function.load(str(folder / f"ctrl_{mode}.casadi"))
        ids = [f.instruction_id(k) for k in range(f.n_instructions())]
        out[f"ctrl_{mode}"] = {"n_instructions": len(ids),
                               "computing": sum(1 for i in ids if i not in skip)}
    return out


def run_harness(exe, config, out_json, repeats, target_ms, loop_steps):
    cmd = [str(exe), str(config), str(out_json), "--repeats", str(repeats), "--target-ms", str(target_ms)]
    if loop_steps:
        cmd += ["--loop-steps", str(loop_steps)]
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise SystemExit(f"{exe} failed ({proc.returncode}): {proc.stderr.strip()}")
    result = json.loads(Path(out_json).read_text())
    result["wall_s"] = time.perf_counter() - t0
    return result


def time_python(model, inputs, repeats):
    """Median seconds per ReferenceController.evaluate call, per mode, and its outputs."""
    ref = ReferenceController(model)
    outputs, medians, samples = {}, {}, {}
    names = [n for n, _ in output_layout(model)]

    def call(mode, s):
        return ref.evaluate(mode, s["q_all"], s["v_all"], s["ref"], s["mom_hold"], s["gains"],
                            s["vdot_b_meas"])

    for mode in MODES:  # warm-up, and the outputs for the check
        outputs[mode] = [np.concatenate([np.atleast_1d(call(mode, s)[n]) for n in names]) for s in inputs]
    for mode in MODES:
        samples[mode] = []
    for r in range(repeats):
        for mode in (MODES[r % 3:] + MODES[:r % 3]):
            t0 = time.perf_counter()
            for s in inputs:
                call(mode, s)
            samples[mode].append((time.perf_counter() - t0) / len(inputs))
    for mode in MODES:
        medians[mode] = statistics.median(samples[mode])
    return medians, samples, outputs


def rel_diff_outputs(a, e, sizes):
    worst, off = 0.0, 0
    for n in sizes:
        x, y = np.asarray(a[off:off + n]), np.asarray(e[off:off + n])
        scale = np.linalg.norm(y)
        worst = max(worst, float(np.linalg.norm(x - y) / scale if scale > 0 else np.linalg.norm(x)))
        off += n
    return worst


def summarise(model, h, py_medians, ops, mujoco_reason):
    """The keys of out/bench.json for one model and one build, from a harness result."""
    g = h["groups"]
    med = {name: {m: v["median_ns"] for m, v in members.items()} for name, members in g.items()}

    def ratio(group, slow, fast="generated"):
        return med[group][slow] / med[group][fast]

    by_mode = {mode: ratio(f"ctrl_{mode}", "pinocchio") for mode in MODES}
    vm_by_mode = {mode: ratio(f"ctrl_{mode}", "casadi_vm") for mode in MODES}
    py_by_mode = {mode: py_medians[mode] * 1e9 / med[f"ctrl_{mode}"]["generated"] for mode in MODES}
    # clock: the dependent-add chain timed in each control group (64 cycles per sample unit)
    clock_by_mode = {mode: 64.0 / med[f"ctrl_{mode}"]["clock"] * 1e9 for mode in MODES}
    clock_hz = 64.0 / med["clock"]["dependent_add_x64"] * 1e9
    opc_by_mode, opc_comp, gr740 = {}, {}, {}
    for mode in MODES:
        n = ops[f"ctrl_{mode}"]
        cycles = med[f"ctrl_{mode}"]["generated"] * 1e-9 * clock_by_mode[mode]
        opc_by_mode[mode] = n["n_instructions"] / cycles
        opc_comp[mode] = n["computing"] / cycles
        gr740[mode] = n["n_instructions"] / GR740_OPS_PER_MS
    mujoco = None
    if "mujoco" in med["rk4"]:
        mujoco = ratio("rk4", "mujoco")
    loop_ns = med["closed_loop"]["closed_loop"]
    out = {
        "ctrl_speedup_vs_pinocchio": min(by_mode.values()),
        "fd_speedup_vs_pinocchio": ratio("fd", "pinocchio"),
        "rk4_speedup_vs_pinocchio": ratio("rk4", "pinocchio"),
        "speedup_vs_casadi_vm": min(vm_by_mode.values()),
        "speedup_vs_python": min(py_by_mode.values()),
        "realtime_factor": h["dt"] / (loop_ns * 1e-9),
        "speedup_vs_mujoco_rk4": mujoco,
        "ops_per_cycle": min(opc_by_mode.values()),
        "by_mode": {mode: {"ctrl_speedup_vs_pinocchio": by_mode[mode],
                           "speedup_vs_casadi_vm": vm_by_mode[mode],
                           "speedup_vs_python": py_by_mode[mode],
                           "ops_per_cycle": opc_by_mode[mode],
                           "computing_ops_per_cycle": opc_comp[mode],
                           "ratio_to_scalar_floor": opc_by_mode[mode] / SCALAR_FLOOR,
                           "gr740_share_of_1ms_at_peak": gr740[mode],
                           "clock_hz": clock_by_mode[mode]} for mode in MODES},
        "term_speedup_vs_pinocchio": {t: ratio(t, "pinocchio") for t in TERMS},
        "clock_hz": clock_hz,
        "gr740_share_of_1ms_at_peak": max(gr740.values()),
        "ratio_to_scalar_floor": min(opc_by_mode.values()) / SCALAR_FLOOR,
        "medians_ns": med,
        "python_medians_ns": {f"ctrl_{m}": py_medians[m] * 1e9 for m in MODES},
        "closed_loop_ns_per_step": loop_ns,
        "closed_loop_steps": h["closed_loop"]["steps"],
        "closed_loop_faults": h["closed_loop"]["faults"],
        "allocations_per_call": {f"{gname}/{m}": v["allocs_per_call"]
                                 for gname, members in g.items() for m, v in members.items()},
        "spread": {f"{gname}/{m}": [v["min_ns"], v["max_ns"]]
                   for gname, members in g.items() for m, v in members.items()},
    }
    if mujoco is None:
        out["speedup_vs_mujoco_rk4_reason"] = mujoco_reason
    return out


def pipeline_cost(model_name, compile_flags):
    """Wall time of regenerating a model after one parameter changes (on a copy, in a fresh
    process like `make generate`, the bridge untouched), of compiling the result (with
    ``compile_flags``, the compiler first), and sizes."""
    src = REPO / "models" / model_name
    with tempfile.TemporaryDirectory() as tmp:
        copy = Path(tmp) / model_name  # the folder names the model (codegen/model.py)
        shutil.copytree(src, copy)
        toml = copy / "model.toml"
        text = toml.read_text()
        # the [base] damping, scaled by 1.1
        head, sep, rest = text.partition("[base]")
        m = re.search(r"^damping\s*=\s*\[([^\]]*)\]", rest, flags=re.M)
        values = [float(x) * 1.1 for x in m.group(1).split(",")]
        rest = rest[:m.start()] + f"damping = [{', '.join(repr(v) for v in values)}]" + rest[m.end():]
        toml.write_text(head + sep + rest)
        dest = Path(tmp) / "generated"
        code = ("import sys; from codegen.emit.generate import generate; "
                "generate(sys.argv[1], destination=sys.argv[2])")
        t0 = time.perf_counter()
        proc = subprocess.run([sys.executable, "-c", code, str(toml), str(dest)], capture_output=True,
                              text=True, cwd=REPO)
        generate_s = time.perf_counter() - t0
        if proc.returncode != 0:
            raise SystemExit(f"generate on a copy of {model_name} failed: {proc.stderr.strip()}")
        c_file = next(dest.rglob(f"{model_name}.c"))
        t0 = time.perf_counter()
        proc = subprocess.run([*compile_flags.split(), "-c", str(c_file), "-o", str(Path(tmp) / "g.o")],
                              capture_output=True, text=True)
        compile_s = time.perf_counter() - t0
        changed = c_file.read_bytes() != (REPO / "generated" / model_name / f"{model_name}.c").read_bytes()
    shipped = REPO / "generated" / model_name / f"{model_name}.c"
    obj = REPO / "build" / model_name / f"{model_name}.o"
    size = subprocess.run(["size", str(obj)], capture_output=True, text=True).stdout.splitlines()
    return {
        "changed_parameter": "[base].damping x 1.1",
        "generate_s": generate_s,
        "generated_c_changed": changed,
        "compile_s": compile_s if proc.returncode == 0 else None,
        "compile_flags": compile_flags,
        "generated_c_bytes": shipped.stat().st_size,
        "generated_c_lines": len(shipped.read_text().splitlines()),
        "object_text_bytes": int(size[1].split()[0]) if len(size) > 1 else None,
    }


# ---- setup from scratch (measured once) ----------------------------------------------------
def measure_setup():
    """`make setup` in a fresh clone under /tmp; the record goes to bench/setup_time.json."""
    with tempfile.TemporaryDirectory(prefix="fbm-setup-") as tmp:
        clone = Path(tmp) / "clone"
        subprocess.run(["git", "clone", "--quiet", str(REPO), str(clone)], check=True)
        before = loadavg()
        t0 = time.perf_counter()
        proc = subprocess.run(["make", "setup"], cwd=clone, capture_output=True, text=True)
        wall = time.perf_counter() - t0
        if proc.returncode != 0:
            raise SystemExit(f"make setup failed in the clone: {proc.stderr.strip()[-2000:]}")
        t0 = time.perf_counter()
        proc = subprocess.run(["make", "generate", "runtime"], cwd=clone, capture_output=True, text=True)
        build = time.perf_counter() - t0
    record = {"make_setup_s": wall, "make_generate_runtime_s": build if proc.returncode == 0 else None,
              "date": datetime.date.today().isoformat(), "loadavg_before": before,
              "loadavg_after": loadavg(), "machine": machine(),
              "how": "git clone of the repository into /tmp, then `make setup` (venv, pip install from "
                     "PyPI, bridge compile), then `make generate runtime`"}
    SETUP_RECORD.write_text(json.dumps(record, indent=2) + "\n")
    print(json.dumps(record, indent=2))


# ---- report --------------------------------------------------------------------------------
def _fmt(x, digits=3):
    if x is None:
        return "n/a"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if abs(x) >= 100:
        return f"{x:,.0f}"
    return f"{x:.{digits}g}"


def _ns(x):
    if x >= 1e6:
        return f"{x / 1e6:.3g} ms"
    if x >= 1e3:
        return f"{x / 1e3:.3g} µs"
    return f"{x:.3g} ns"


def render_doc(result):
    L = []
    w = L.append
    m = result["machine"]
    w("# Performance")
    w("")
    w("Written by `make bench` (`bench/run.py`); do not edit by hand, rerun it. Every time is the "
      f"median of {result['repeats']} samples after a warm-up; every ratio is of two medians measured "
      "in the same harness process, where the members of a comparison are timed in turn (the order "
      "rotated every round), so that a change of the machine's load affects both sides alike; every "
      f"key is the median of that ratio over {result['processes']} harness processes per build. The "
      "Python reference is timed by the driver in the same run. Method and analysis: the sections "
      "after the tables.")
    w("")
    w("## Machine")
    w("")
    w(f"- CPU: {m['cpu']}, {m['cores']} cores{' (virtual machine)' if m['virtualised'] else ''}, "
      f"{m['memory_gib']} GiB; kernel {m['kernel']}; {m['compiler']}; Python {m['python']}, "
      f"CasADi {m['casadi']}, NumPy {m['numpy']}.")
    w(f"- Clock: {result['clock_ghz']:.3g} GHz measured (a chain of dependent register-register adds, "
      f"one per cycle, timed in the same process; `perf stat` has no cycle counter in this VM); "
      f"/proc/cpuinfo says {m['cpuinfo_mhz']} MHz (the nominal TSC rate).")
    w(f"- Load average (1, 5, 15 min) before: {result['loadavg_before']}, after: {result['loadavg_after']} "
      "(other jobs were running: absolute times are noisy, ratios much less so).")
    w(f"- Date: {result['date']}; total run {result['wall_s']:.0f} s.")
    w("")
    w("## Summary")
    w("")
    for name, r in result["models"].items():
        w(f"### {name}")
        w("")
        w(f"Headline build of the generated C: `{r['headline_build']}` (`{r['builds'][r['headline_build']]['cflags']}`).")
        w("")
        w("| key | value | target | met |")
        w("|---|---|---|---|")
        for key in ("ctrl_speedup_vs_pinocchio", "fd_speedup_vs_pinocchio", "rk4_speedup_vs_pinocchio",
                    "speedup_vs_casadi_vm", "speedup_vs_python", "realtime_factor", "speedup_vs_mujoco_rk4",
                    "ops_per_cycle"):
            t = r["targets"].get(key)
            value = f"{r[key]:.2f}" if key == "ops_per_cycle" and r[key] is not None else _fmt(r[key])
            w(f"| `{key}` | {value} | {'>= ' + _fmt(t['threshold']) if t else ''} | "
              f"{_fmt(t['met']) if t else ''} |")
        t = r["targets"]["generate_after_parameter_change_s"]
        w(f"| generate after a parameter change | {t['value']:.1f} s | < {t['threshold']:.0f} s | {_fmt(t['met'])} |")
        w("")
        w("Control step and speed-ups are the worst of the three modes; per mode below.")
        w("")
    w("## Control step, per mode")
    w("")
    w("| model | mode | generated | Pinocchio C++ | CasADi VM | Python | vs Pinocchio | vs VM | vs Python | ops | ops/cycle | of floor (4/cycle) | GR740 share of 1 ms |")
    w("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for name, r in result["models"].items():
        h = r["builds"][r["headline_build"]]
        for mode in MODES:
            md = h["medians_ns"][f"ctrl_{mode}"]
            bm = h["by_mode"][mode]
            w(f"| {name} | {mode} | {_ns(md['generated'])} | {_ns(md['pinocchio'])} | {_ns(md['casadi_vm'])} | "
              f"{_ns(h['python_medians_ns'][f'ctrl_{mode}'])} | {_fmt(bm['ctrl_speedup_vs_pinocchio'])} | "
              f"{_fmt(bm['speedup_vs_casadi_vm'])} | {_fmt(bm['speedup_vs_python'])} | "
              f"{r['ops'][f'ctrl_{mode}']['n_instructions']:,} | {bm['ops_per_cycle']:.2f} | "
              f"{bm['ratio_to_scalar_floor']:.0%} | {bm['gr740_share_of_1ms_at_peak']:.1%} |")
    w("")
    w("`ops` is CasADi's instruction count of the law (`n_instructions`, also in the manifest; "
      "it includes the inputs, outputs and constants, a few per cent); ops/cycle = ops / (time x "
      "measured clock); the GR740 share is ops / 250 kflop, the fraction of a 1 ms period one "
      "LEON4FT core at 250 MHz would need at its peak of one operation per cycle (a floor: the real "
      "share is several times larger, divisions and square roots take many cycles there).")
    w("")
    w("## Terms, simulation, closed loop")
    w("")
    w("| model | term | generated | Pinocchio C++ | speed-up |")
    w("|---|---|---|---|---|")
    for name, r in result["models"].items():
        h = r["builds"][r["headline_build"]]
        for t in TERMS:
            md = h["medians_ns"][t]
            w(f"| {name} | {t} | {_ns(md['generated'])} | {_ns(md['pinocchio'])} | {_fmt(h['term_speedup_vs_pinocchio'][t])} |")
        md = h["medians_ns"]["rk4"]
        mj = _ns(md["mujoco"]) if "mujoco" in md else "n/a"
        w(f"| {name} | RK4 step (MuJoCo: {mj}) | {_ns(md['generated'])} | {_ns(md['pinocchio'])} | "
          f"{_fmt(h['rk4_speedup_vs_pinocchio'])} (vs MuJoCo {_fmt(h['speedup_vs_mujoco_rk4'])}) |")
        w(f"| {name} | closed loop (ctl_step + plant_rk4), per 1 ms step | {_ns(h['closed_loop_ns_per_step'])} | | "
          f"{_fmt(h['realtime_factor'])} x real time |")
    w("")
    w("## Builds of the generated C")
    w("")
    w("| model | build | flags | ctrl vs Pinocchio | fd | RK4 | real time | vs MuJoCo | ops/cycle |")
    w("|---|---|---|---|---|---|---|---|---|")
    for name, r in result["models"].items():
        for b, h in r["builds"].items():
            w(f"| {name} | {b} | `{h['cflags']}` | {_fmt(h['ctrl_speedup_vs_pinocchio'])} | "
              f"{_fmt(h['fd_speedup_vs_pinocchio'])} | {_fmt(h['rk4_speedup_vs_pinocchio'])} | "
              f"{_fmt(h['realtime_factor'])} | {_fmt(h['speedup_vs_mujoco_rk4'])} | {h['ops_per_cycle']:.2f} |")
    w("")
    w("## Same numbers")
    w("")
    w("Before timing, the harness checks every pair on the input states (maximum norm-wise relative "
      "difference over the states, output by output, worst of the processes); a benchmark of wrong "
      "code is worthless. The Python reference is compared with the shipped build's outputs.")
    w("")
    for name, r in result["models"].items():
        builds = list(r["builds"])
        w(f"| {name} | " + " | ".join(builds) + " |")
        w("|---|" + "---|" * len(builds))
        rows = sorted({k.rsplit(" [", 1)[0] for k in r["checks"]})
        for row in rows:
            cells = []
            for b in builds:
                v = r["checks"].get(f"{row} [{b}]", r["checks"].get(row) if b == builds[0] else None)
                cells.append(f"{v:.1e}" if v is not None else "")
            w(f"| {row.replace('_', ' ')} | " + " | ".join(cells) + " |")
        w("")
    w("## Pipeline cost")
    w("")
    w("| model | generate after a parameter change | compile of the generated C | generated C | object code |")
    w("|---|---|---|---|---|")
    for name, r in result["models"].items():
        p = r.get("pipeline")
        if p:
            w(f"| {name} | {p['generate_s']:.1f} s ({p['changed_parameter']}; in a fresh process, bridge "
              f"untouched) | {_fmt(p['compile_s'])} s (`{p['compile_flags']}`) | {p['generated_c_bytes'] / 1e6:.2f} MB, "
              f"{p['generated_c_lines']:,} lines | {(p['object_text_bytes'] or 0) / 1e3:.0f} kB text |")
    s = result.get("setup")
    if s:
        w("")
        w(f"Set-up from scratch (measured once, {s['date']}, load average {s['loadavg_before']}, by "
          "`.venv/bin/python bench/run.py --measure-setup`): in a fresh `git clone` under /tmp, `make setup` "
          f"(venv, pip install from PyPI, the bridge's compilation) took {s['make_setup_s']:.0f} s, then "
          f"`make generate runtime` {_fmt(s['make_generate_runtime_s'])} s.")
    w("")
    for section in result.get("notes", []):
        w(section)
        w("")
    w("## How to rerun")
    w("")
    w("`make bench`: the first time it installs `mujoco-core` into the venv and builds the harness "
      "(four executables, about 4 minutes here, most of it the Pinocchio baseline), then it runs in "
      f"about {result['wall_s']:.0f} s and rewrites `out/bench.json` (every key, the raw medians, "
      "every sample, the checks) and this file (the sections after the tables come from "
      "`bench/notes.md`). `make bench BENCH_REPEATS=101` for more samples; "
      "`.venv/bin/python bench/run.py --help` for the other options (processes, batch length, "
      "`--quick`); `.venv/bin/python bench/run.py --measure-setup` remeasures the set-up from "
      "scratch. The smoke test is `tests/test_bench.py` (skipped until `make bench-build` has run).")
    return "\n".join(L) + "\n"


NOTES_FILE = REPO / "bench" / "notes.md"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--models", nargs="+", default=list(MODELS))
    ap.add_argument("--repeats", type=int, default=51)
    ap.add_argument("--target-ms", type=float, default=0.25)
    ap.add_argument("--loop-steps", type=int, default=2000)
    ap.add_argument("--states", type=int, default=16)
    ap.add_argument("--processes", type=int, default=5,
                    help="harness processes per build; every key is the median over them of the "
                         "per-process ratio (a process can be slowed as a whole, see docs/performance.md)")
    ap.add_argument("--quick", action="store_true", help="one repeat, short batches (smoke test)")
    ap.add_argument("--out", type=Path, default=REPO / "out" / "bench.json")
    ap.add_argument("--doc", type=Path, default=REPO / "docs" / "performance.md")
    ap.add_argument("--no-doc", action="store_true")
    ap.add_argument("--no-pipeline", action="store_true")
    ap.add_argument("--variants", default=",".join(VARIANTS))
    ap.add_argument("--build-dir", type=Path, default=REPO / "build" / "bench")
    ap.add_argument("--work-dir", type=Path, default=None,
                    help="where the harness inputs go (default BUILD_DIR/<model>/inputs)")
    ap.add_argument("--shipped-cflags", default="", help="compiler and flags of the shipped build (for the report)")
    ap.add_argument("--tuned-cflags", default="", help="compiler and flags of the tuned build (for the report)")
    ap.add_argument("--measure-setup", action="store_true")
    args = ap.parse_args(argv)
    if args.measure_setup:
        measure_setup()
        return 0
    if args.quick:
        args.repeats, args.target_ms, args.loop_steps, args.states, args.processes = 1, 0.02, 20, 4, 1
    elif args.repeats < 7:
        ap.error("--repeats must be at least 7 (or use --quick)")
    variants = [v for v in args.variants.split(",") if v]
    cflags = {"shipped": args.shipped_cflags, "tuned": args.tuned_cflags}
    t_start = time.perf_counter()
    result = {"date": datetime.datetime.now().isoformat(timespec="seconds"), "machine": machine(),
              "loadavg_before": loadavg(), "repeats": args.repeats, "target_ms": args.target_ms,
              "quick": args.quick, "processes": args.processes, "models": {}}
    mujoco_reason = subprocess.run([sys.executable, str(REPO / "bench" / "flags.py"), "mujoco-status"],
                                   capture_output=True, text=True, cwd=REPO).stdout.strip()
    for name in args.models:
        folder = (args.work_dir / name) if args.work_dir else (args.build_dir / name / "inputs")
        config, model, inputs, scenario = prepare(name, folder, states=args.states)
        ops = op_counts(folder)
        manifest = json.loads((REPO / "generated" / name / "manifest.json").read_text())
        n_instr = {f["name"][len(name) + 1:]: f["n_instructions"] for f in manifest["functions"]}
        for mode in MODES:
            ops[f"ctrl_{mode}"]["manifest_n_instructions"] = n_instr[f"ctrl_{mode}"]
        builds, checks = {}, {}
        runs = {v: [] for v in variants}
        for p in range(args.processes):  # the builds' processes alternate in time
            for v in (variants if p % 2 == 0 else variants[::-1]):
                exe = args.build_dir / name / f"harness_{v}"
                if not exe.is_file():
                    raise SystemExit(f"{exe} is not built; run `make bench-build`")
                runs[v].append(run_harness(exe, config, folder / f"harness_{v}_{p}.json", args.repeats,
                                           args.target_ms, args.loop_steps))
        py_medians, py_samples, py_outputs = time_python(model, inputs, args.repeats)
        sizes = [n for _, n in output_layout(model)]
        for v, hs in runs.items():
            h = hs[0]
            reason = h["mujoco"]["status"] if h["mujoco"]["status"] != "ok" else mujoco_reason
            if reason == "unavailable":
                reason = "the mujoco-core wheel is not installed (pip could not install it)"
            per = [summarise(model, x, py_medians, ops, reason) for x in hs]
            s = combine(per)
            s["closed_loop_faults"] = sum(x["closed_loop_faults"] for x in per)
            s["per_process"] = [{k: x[k] for k in HEADLINE_KEYS} for x in per]
            s["processes"] = len(hs)
            s["cflags"] = cflags.get(v, "")
            s["harness_wall_s"] = sum(x["wall_s"] for x in hs)
            builds[v] = s
            for x in hs:
                for k, val in x["checks"].items():
                    checks[f"{k} [{v}]"] = max(checks.get(f"{k} [{v}]", 0.0), val)
        raw = {v: hs[0] for v, hs in runs.items()}
        first = raw[variants[0]]
        for mode in MODES:
            gen = first["ctrl_outputs"][f"ctrl_{mode}"]
            checks[f"ctrl_{mode}_generated_vs_python"] = max(
                rel_diff_outputs(a, e, sizes) for a, e in zip(gen, py_outputs[mode]))
        headline = HEADLINE if HEADLINE in builds else variants[0]
        r = {"headline_build": headline, **{k: builds[headline][k] for k in HEADLINE_KEYS}}
        if builds[headline]["speedup_vs_mujoco_rk4"] is None:
            r["speedup_vs_mujoco_rk4_reason"] = builds[headline]["speedup_vs_mujoco_rk4_reason"]
        r.update(builds=builds, ops=ops, checks=checks, python_samples_s=py_samples,
                 loop_scenario=f"{name}/{LOOP_SCENARIO.get(name, 'sim_a')}",
                 pinocchio_baseline=first["pinocchio_baseline"], mujoco=first["mujoco"],
                 states=len(inputs))
        result["models"][name] = r
    result["loadavg_after_timing"] = loadavg()
    for name in args.models:
        r = result["models"][name]
        if not args.no_pipeline:
            r["pipeline"] = pipeline_cost(name, args.shipped_cflags or "cc -O2")
        targets = {}
        for key, threshold in TARGETS.get(name, []):
            value = r[key]
            targets[key] = {"value": value, "threshold": threshold,
                            "met": value is not None and value >= threshold}
        if "pipeline" in r:
            g = r["pipeline"]["generate_s"]
            targets["generate_after_parameter_change_s"] = {"value": g, "threshold": GENERATE_TARGET_S,
                                                            "met": g < GENERATE_TARGET_S}
        r["targets"] = targets
    if SETUP_RECORD.is_file():
        result["setup"] = json.loads(SETUP_RECORD.read_text())
    result["loadavg_after"] = loadavg()
    result["wall_s"] = time.perf_counter() - t_start
    clocks = [h["clock_hz"] for r in result["models"].values() for h in r["builds"].values()]
    result["clock_ghz"] = statistics.median(clocks) / 1e9
    if NOTES_FILE.is_file():
        result["notes"] = [NOTES_FILE.read_text().strip()]
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=1) + "\n")
    if not args.no_doc and all("pipeline" in r for r in result["models"].values()):
        args.doc.write_text(render_doc(result))
    for name, r in result["models"].items():
        print(f"== {name} ({r['headline_build']} build)")
        for key in ("ctrl_speedup_vs_pinocchio", "fd_speedup_vs_pinocchio", "rk4_speedup_vs_pinocchio",
                    "speedup_vs_casadi_vm", "speedup_vs_python", "realtime_factor", "speedup_vs_mujoco_rk4",
                    "ops_per_cycle"):
            t = r.get("targets", {}).get(key)
            mark = "" if not t else ("  target met" if t["met"] else f"  TARGET MISSED (>= {t['threshold']})")
            print(f"  {key:28s} {_fmt(r[key])}{mark}")
        print(f"  worst check: {max(r['checks'].values()):.1e}")
    print(f"wrote {args.out}" + ("" if args.no_doc else f" and {args.doc}"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
