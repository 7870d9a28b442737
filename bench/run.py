"""`make bench`: run the benchmark harness of every model and build, write out/bench.json, and
docs/performance.md from it (bench/report.py).

usage: python bench/run.py [--models M...] [--rounds N] [--target-ms T] [--cold-ticks C]
                           [--processes P] [--quick] [--out PATH] [--doc PATH | --no-doc]
                           [--no-pipeline] [--builds generic,tuned] [--cpu K | --no-pin]
       python bench/run.py --measure-setup      (once: `make setup` from a fresh clone in /tmp)

The C is timed by the C++ harness (bench/harness.cpp), one process per model and build
(generic: the shipped -O2 build; tuned: the host's ISA), each holding the generated C, the
plain code generation and the expert Pinocchio baseline compiled with that build's flags; the
builds' processes alternate, every process is pinned to one CPU where the machine allows it.
A ratio is of two medians of per-call times measured in one process; every key is the median of
that ratio over the processes of its build. The Python reference is timed here.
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
from report import render  # noqa: E402

from codegen.contract import MODES, output_layout  # noqa: E402
from codegen.reference.controller import ReferenceController  # noqa: E402

MODELS = ("planar3", "jemrms_sfa")
BUILDS = ("generic", "tuned")
#: The functions of the tables besides the control laws, each in the three columns; the laws
#: are the harness's, one per mode of the generated header (:func:`harness_laws`).
DYNAMICS = ("fd", "rk4")
COLUMNS = ("generated", "plain", "expert")
#: The harness's clock member: 4096 dependent adds, one cycle each.
CLOCK_CYCLES = 4096.0
SETUP_RECORD = REPO / "bench" / "setup_time.json"
#: Targets per model: (key, threshold, strict); a key per build must reach it in every build.
TARGETS = {
    "jemrms_sfa": [("ctrl_speedup_vs_expert_same_flags", 4.0, False),
                   ("fd_speedup_vs_expert_same_flags", 3.0, False),
                   ("rk4_speedup_vs_expert_same_flags", 3.0, False),
                   ("speedup_vs_plain_codegen", 1.5, False),
                   ("cold_tick_speedup_vs_expert", 1.0, True),
                   ("realtime_factor_generic", 300.0, False)],
}
GENERATE_TARGET_S = 60.0
#: The keys of a model, in the report's order.
KEYS = ("ctrl_speedup_vs_expert_same_flags", "fd_speedup_vs_expert_same_flags",
        "rk4_speedup_vs_expert_same_flags", "speedup_vs_plain_codegen", "cold_tick_speedup_vs_expert",
        "realtime_factor_generic")


# ---- the machine ---------------------------------------------------------------------------
def _read(path):
    try:
        return Path(path).read_text()
    except OSError:
        return ""


def loadavg():
    text = _read("/proc/loadavg").split()
    return [float(x) for x in text[:3]] if text else None


def _version(cmd):
    try:
        out = subprocess.run([cmd, "--version"], capture_output=True, text=True).stdout.splitlines()
    except OSError:
        return None
    return out[0] if out else None


def machine():
    cpuinfo = _read("/proc/cpuinfo")
    model = re.search(r"model name\s*:\s*(.*)", cpuinfo)
    mhz = re.search(r"cpu MHz\s*:\s*([\d.]+)", cpuinfo)
    mem = re.search(r"MemTotal:\s*(\d+)", _read("/proc/meminfo"))
    flags = re.search(r"flags\s*:\s*(.*)", cpuinfo)
    flag_set = set(flags.group(1).split()) if flags else set()
    return {
        "cpu": model.group(1).strip() if model else platform.processor(),
        "cores": os.cpu_count(),
        "cpuinfo_mhz": float(mhz.group(1)) if mhz else None,
        "isa": [f for f in ("sse4_2", "avx", "avx2", "fma", "avx512f") if f in flag_set],
        "virtualised": "hypervisor" in flag_set,
        "memory_gib": round(int(mem.group(1)) / 2**20, 1) if mem else None,
        "kernel": platform.release(),
        "compilers": [v for v in (_version("cc"), _version("c++"), _version("clang")) if v],
        "python": platform.python_version(),
        "numpy": np.__version__,
        "casadi": ca.__version__,
    }


def pin_cpu(args):
    """The CPU every harness process is pinned to (the last one this process may use), or None."""
    if args.no_pin:
        return None
    if args.cpu is not None:
        return args.cpu
    return max(os.sched_getaffinity(0))


# ---- one harness process ---------------------------------------------------------------------
def harness_laws(h):
    """The control laws a harness process timed, in mode order: one per mode of the generated
    header it was compiled against (FBM_MODES). They must be the modes of codegen/contract.py,
    which the Python reference runs: a harness built from other generated code is refused."""
    laws = list(h["ctrl_outputs"])
    expected = [f"ctrl_{m}" for m in MODES]
    if laws != expected:
        raise SystemExit(f"the harness of {h['model']} times {laws}, the contract's modes are {expected}: "
                         "run `make bench-build`")
    return laws


def op_counts(name, build_dir, laws):
    """CasADi's instruction counts (inputs, outputs and constants included) of each timed
    function, generated (the manifest) and plain (bench/plain.py's record)."""
    manifest = json.loads((REPO / "generated" / name / "manifest.json").read_text())
    generated = {f["name"][len(name) + 1:]: f["n_instructions"] for f in manifest["functions"]}
    plain = json.loads((build_dir / name / "plain" / f"{name}_plain.json").read_text())["n_instructions"]
    return {f: {"generated": generated[f], "plain": plain[f]} for f in ("fd", *laws)}


def run_harness(exe, config, out_json, args, cpu):
    cmd = [str(exe), str(config), str(out_json), "--rounds", str(args.rounds), "--target-ms", str(args.target_ms),
           "--cold-ticks", str(args.cold_ticks), "--loop-steps", str(args.loop_steps)]
    if cpu is not None:
        cmd += ["--cpu", str(cpu)]
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise SystemExit(f"{exe} failed ({proc.returncode}): {proc.stderr.strip()}")
    result = json.loads(Path(out_json).read_text())
    result["wall_s"] = time.perf_counter() - t0
    return result


def summarise(h, py_ns, ops):
    """Ratios and figures of one harness process (medians of per-call times)."""
    hot, cold = h["hot"], h["cold"]
    laws = harness_laws(h)
    functions = (*DYNAMICS, *laws)
    p50 = {g: {m: v["p50_ns"] for m, v in ms.items()} for g, ms in hot.items()}
    clock_hz = CLOCK_CYCLES / p50["clock"]["dependent_adds_4096"] * 1e9

    def ratio(times, group, slow):
        return times[group][slow]["p50_ns"] / times[group]["generated"]["p50_ns"]

    out = {
        "vs_expert": {f: ratio(hot, f, "expert") for f in functions},
        "vs_plain": {f: ratio(hot, f, "plain") for f in functions},
        "cold_vs_expert": {f: ratio(cold, f, "expert") for f in functions},
        "cold_vs_plain": {f: ratio(cold, f, "plain") for f in functions},
        "vs_casadi_vm": {f: ratio(hot, f, "casadi_vm") for f in laws},
        "vs_python": {f: py_ns[f] / p50[f]["generated"] for f in laws},
        "vs_mujoco_rk4": ratio(hot, "rk4", "mujoco") if "mujoco" in hot["rk4"] else None,
        "realtime_factor": h["dt"] / (p50["closed_loop"]["generated"] * 1e-9),
        "clock_hz": clock_hz,
        "ops_per_cycle": {f: ops[f]["generated"] / (p50[f]["generated"] * 1e-9 * clock_hz) for f in ops},
        "hot": hot,
        "cold": cold,
    }
    out["allocations_per_call"] = {f"{g}/{m}": v["allocs_per_call"] for g, ms in hot.items() for m, v in ms.items()}
    return out


def combine(items):
    """Leaf by leaf over equally shaped summaries: the median, but the largest of a maximum."""
    first = items[0]
    if isinstance(first, dict):
        return {k: (max(x[k] for x in items) if k == "max_ns" else combine([x[k] for x in items]))
                for k in first}
    if isinstance(first, (int, float)) and not isinstance(first, bool):
        values = [x for x in items if x is not None]
        return statistics.median(values) if values else None
    return first


# ---- the Python reference ----------------------------------------------------------------------
def time_python(model, inputs, rounds):
    """Median ns per ReferenceController.evaluate call, per law, and its outputs."""
    ref = ReferenceController(model)
    names = [n for n, _ in output_layout(model)]

    def call(mode, s):
        return ref.evaluate(mode, s["q_all"], s["v_all"], s["ref"], s["mom_hold"], s["gains"], s["vdot_b_meas"])

    outputs = {m: [np.concatenate([np.atleast_1d(call(m, s)[n]) for n in names]) for s in inputs] for m in MODES}
    samples = {m: [] for m in MODES}
    for r in range(rounds):
        for mode in MODES[r % len(MODES):] + MODES[:r % len(MODES)]:
            t0 = time.perf_counter()
            for s in inputs:
                call(mode, s)
            samples[mode].append((time.perf_counter() - t0) / len(inputs))
    return {f"ctrl_{m}": statistics.median(samples[m]) * 1e9 for m in MODES}, outputs


def rel_diff_outputs(a, e, sizes):
    worst, off = 0.0, 0
    for n in sizes:
        x, y = np.asarray(a[off:off + n]), np.asarray(e[off:off + n])
        scale = np.linalg.norm(y)
        worst = max(worst, float(np.linalg.norm(x - y) / scale if scale > 0 else np.linalg.norm(x)))
        off += n
    return worst


# ---- the keys --------------------------------------------------------------------------------
def model_keys(builds, laws):
    """The keys of out/bench.json for one model, per build where they have one (``laws``: the
    control laws timed, every mode's)."""
    def per_build(f):
        return {b: f(s) for b, s in builds.items()}

    keys = {
        "ctrl_speedup_vs_expert_same_flags": per_build(lambda s: min(s["vs_expert"][f] for f in laws)),
        "fd_speedup_vs_expert_same_flags": per_build(lambda s: s["vs_expert"]["fd"]),
        "rk4_speedup_vs_expert_same_flags": per_build(lambda s: s["vs_expert"]["rk4"]),
        "speedup_vs_plain_codegen": per_build(lambda s: min(s["vs_plain"].values())),
        "cold_tick_speedup_vs_expert": per_build(lambda s: min(s["cold_vs_expert"][f] for f in laws)),
        "realtime_factor": per_build(lambda s: s["realtime_factor"]),
    }
    keys["realtime_factor_generic"] = keys["realtime_factor"].get("generic")
    return keys


def check_targets(name, r):
    targets = {}
    for key, threshold, strict in TARGETS.get(name, []):
        value = r[key]
        values = list(value.values()) if isinstance(value, dict) else [value]
        met = all(v is not None and (v > threshold if strict else v >= threshold) for v in values)
        targets[key] = {"value": value, "threshold": threshold, "strict": strict, "met": met}
    if "pipeline" in r:
        g = r["pipeline"]["generate_s"]
        targets["generate_after_parameter_change_s"] = {"value": g, "threshold": GENERATE_TARGET_S,
                                                        "strict": True, "met": g < GENERATE_TARGET_S}
    return targets


# ---- pipeline cost and set-up ---------------------------------------------------------------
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


# ---- one model ---------------------------------------------------------------------------------
def bench_model(name, args, cpu, flags):
    folder = (args.work_dir / name) if args.work_dir else (args.build_dir / name / "inputs")
    config, model, inputs, scenario = prepare(name, folder, states=args.states)
    builds = [b for b in args.builds.split(",") if b]
    runs = {b: [] for b in builds}
    for p in range(args.processes):  # the builds' processes alternate in time
        for b in (builds if p % 2 == 0 else builds[::-1]):
            exe = args.build_dir / name / f"harness_{b}"
            if not exe.is_file():
                raise SystemExit(f"{exe} is not built; run `make bench-build`")
            runs[b].append(run_harness(exe, config, folder / f"harness_{b}_{p}.json", args, cpu))
    first = runs[builds[0]][0]
    laws = harness_laws(first)
    ops = op_counts(name, args.build_dir, laws)
    py_ns, py_outputs = time_python(model, inputs, args.rounds)
    sizes = [n for _, n in output_layout(model)]
    summaries, checks = {}, {}
    for b, hs in runs.items():
        per = [summarise(h, py_ns, ops) for h in hs]
        s = combine(per)
        s["per_process"] = [{k: x[k] for k in ("vs_expert", "vs_plain", "cold_vs_expert", "realtime_factor")}
                            for x in per]
        s["processes"] = len(hs)
        s["flags"] = flags.get(b, "")
        s["closed_loop_faults"] = sum(h["closed_loop"]["faults"] for h in hs)
        s["harness_wall_s"] = sum(h["wall_s"] for h in hs)
        summaries[b] = s
        for h in hs:
            for k, val in h["checks"].items():
                checks[f"{k} [{b}]"] = max(checks.get(f"{k} [{b}]", 0.0), val)
    for mode in MODES:
        gen = first["ctrl_outputs"][f"ctrl_{mode}"]
        checks[f"ctrl_{mode}_generated_vs_python"] = max(
            rel_diff_outputs(a, e, sizes) for a, e in zip(gen, py_outputs[mode]))
    return {**model_keys(summaries, laws), "laws": laws, "builds": summaries, "ops": ops, "checks": checks,
            "python_ns": py_ns, "loop_scenario": f"{name}/{LOOP_SCENARIO.get(name, 'sim_a')}",
            "expert_baseline": first["expert_baseline"], "mujoco": first["mujoco"], "states": len(inputs),
            "harness": {k: first[k] for k in ("rounds", "target_ms", "cold_ticks", "evicted_bytes",
                                              "ticks_per_ns", "cpu", "pin_error", "closed_loop")}}


def _short(value):
    if isinstance(value, dict):
        return ", ".join(f"{k} {_short(v)}" for k, v in value.items())
    return "n/a" if value is None else f"{value:.3g}"


def parse_args(argv):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--models", nargs="+", default=list(MODELS))
    ap.add_argument("--rounds", type=int, default=51, help="hot rounds: every member one batch per round")
    ap.add_argument("--target-ms", type=float, default=0.25, help="length of a batch")
    ap.add_argument("--cold-ticks", type=int, default=21, help="cold-cache calls per member and process")
    ap.add_argument("--loop-steps", type=int, default=2000)
    ap.add_argument("--states", type=int, default=16)
    ap.add_argument("--processes", type=int, default=5,
                    help="harness processes per build; every key is the median over them of the "
                         "per-process ratio (a process can be slowed as a whole, see docs/performance.md)")
    ap.add_argument("--quick", action="store_true", help="one round, short batches, one process (smoke test)")
    ap.add_argument("--out", type=Path, default=REPO / "out" / "bench.json")
    ap.add_argument("--doc", type=Path, default=REPO / "docs" / "performance.md")
    ap.add_argument("--no-doc", action="store_true")
    ap.add_argument("--no-pipeline", action="store_true")
    ap.add_argument("--builds", default=",".join(BUILDS))
    ap.add_argument("--build-dir", type=Path, default=REPO / "build" / "bench")
    ap.add_argument("--work-dir", type=Path, default=None,
                    help="where the harness inputs go (default BUILD_DIR/<model>/inputs)")
    ap.add_argument("--cpu", type=int, default=None, help="the CPU to pin to (default: the last allowed one)")
    ap.add_argument("--no-pin", action="store_true", help="do not pin the harness processes")
    ap.add_argument("--generic-flags", default="", help="compilers and flags of the generic build (for the report)")
    ap.add_argument("--tuned-flags", default="", help="compilers and flags of the tuned build (for the report)")
    ap.add_argument("--measure-setup", action="store_true")
    args = ap.parse_args(argv)
    if args.quick:
        args.rounds, args.target_ms, args.cold_ticks, args.loop_steps = 1, 0.02, 1, 20
        args.states, args.processes = 4, 1
    elif args.rounds < 7:
        ap.error("--rounds must be at least 7 (or use --quick)")
    return args


def main(argv=None):
    args = parse_args(argv)
    if args.measure_setup:
        measure_setup()
        return 0
    cpu = pin_cpu(args)
    flags = {"generic": args.generic_flags, "tuned": args.tuned_flags}
    t_start = time.perf_counter()
    result = {"date": datetime.datetime.now().isoformat(timespec="seconds"), "machine": machine(),
              "loadavg_before": loadavg(), "rounds": args.rounds, "target_ms": args.target_ms,
              "cold_ticks": args.cold_ticks, "quick": args.quick, "processes": args.processes,
              "pinned_cpu": cpu, "models": {}}
    for name in args.models:
        result["models"][name] = bench_model(name, args, cpu, flags)
    result["loadavg_after_timing"] = loadavg()
    for name, r in result["models"].items():
        r["cpu"] = result["machine"]["cpu"]
        if not args.no_pipeline:
            r["pipeline"] = pipeline_cost(name, args.generic_flags.split(";")[0] or "cc -O2")
        r["targets"] = check_targets(name, r)
    if SETUP_RECORD.is_file():
        result["setup"] = json.loads(SETUP_RECORD.read_text())
    result["loadavg_after"] = loadavg()
    result["wall_s"] = time.perf_counter() - t_start
    clocks = [s["clock_hz"] for r in result["models"].values() for s in r["builds"].values()]
    result["clock_ghz"] = statistics.median(clocks) / 1e9
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=1) + "\n")
    if not args.no_doc and not args.no_pipeline:
        args.doc.write_text(render(result))
    for name, r in result["models"].items():
        print(f"== {name}")
        for key in KEYS:
            t = r["targets"].get(key)
            mark = "" if not t else ("  target met" if t["met"] else f"  TARGET MISSED ({t['threshold']:g})")
            print(f"  {key:36s} {_short(r[key])}{mark}")
        print(f"  worst check: {max(r['checks'].values()):.1e}")
    print(f"wrote {args.out}" + ("" if args.no_doc or args.no_pipeline else f" and {args.doc}"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
