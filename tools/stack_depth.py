#!/usr/bin/env python3
"""Stack-depth and recursion check from GCC's -fstack-usage (.su) and -fcallgraph-info=su (.ci).

usage: stack_depth.py --prefix PREFIX --genfn-source FILE... --entry NAME... [--budget BYTES]
                      [--allow-external REGEX] [--report FILE] OBJ_DIR

OBJ_DIR holds the .su and .ci files of one build (the runtime without sil.c and the generated
code of one model). The script fails (exit 1) when

  - a frame of the .su files is not `static` (`dynamic` or `dynamic,bounded`);
  - the call graph has a cycle (recursion, direct or through other functions);
  - an indirect call is made outside genfn.c's genfn_call, genfn_check, genfn_check_layout and
    its sizes_match (the only function pointer calls of the runtime: the descriptors of the
    generated functions);
  - an entry reaches an external function that does not match --allow-external (by default
    the C99 <math.h> functions and memcpy/memset/memmove; the frames of these library
    functions are not known to GCC and are not counted);
  - the worst depth of an entry exceeds --budget.

Indirect calls are resolved with the descriptors GENFN(term) written in the given source
files (ctl.c for ctl_step) and the laws of the modes listed in a generated header given as a
source (`#define FBM_MODES(X) X(VS, ctrl_vs, "vs") ...`): genfn_call may call PREFIX<term>,
genfn_check PREFIX<term>_work, PREFIX<term>_sparsity_out and PREFIX<term>_n_out,
genfn_check_layout PREFIX<term>_n_in and _n_out, sizes_match PREFIX<term>_sparsity_in and
_sparsity_out. The worst depth of an entry is the largest
sum of frames along a call path from it (frames as GCC reports them; on x86-64 a frame
includes the return address, and a leaf may use 128 bytes below the stack pointer that its
frame does not count: --red-zone 128 adds them).
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

NODE = re.compile(r'^node: \{ title: "([^"]+)" label: "([^"]*)"( shape : ellipse)? \}')
EDGE = re.compile(r'^edge: \{ sourcename: "([^"]+)" targetname: "([^"]+)"')
FRAME = re.compile(r"(\d+) bytes \(([a-z,]+)\)")
GENFN = re.compile(r"\bGENFN\((\w+)\)")
MODE_LAW = re.compile(r"\bX\(\w+, (\w+), \"\w+\"\)")
INDIRECT = "__indirect_call"
#: The functions that call the generated code through its descriptors, and the suffixes of the
#: generated functions each may reach.
INDIRECT_CALLERS = {"genfn_call": ("",), "genfn_check": ("_work", "_sparsity_out", "_n_out"),
                    "genfn_check_layout": ("_n_in", "_n_out"),
                    "genfn.c:sizes_match": ("_sparsity_in", "_sparsity_out")}
MATH = ("acos asin atan atan2 cos sin tan cosh sinh tanh exp frexp ldexp log log10 modf pow "
        "sqrt ceil fabs floor fmod sincos exp2 expm1 log1p log2 cbrt hypot fmin fmax fma "
        "round trunc copysign").split()
DEFAULT_ALLOW = "^(" + "|".join(MATH + ["memcpy", "memset", "memmove"]) + ")f?$"


class CheckError(Exception):
    """A finding of the check."""


def short(title: str) -> str:
    """`/path/to/ctl.c:safe_torque` -> `ctl.c:safe_torque`; global names unchanged."""
    if ":" in title:
        path, _, name = title.rpartition(":")
        return f"{Path(path).name}:{name}"
    return title


def read_su(obj_dir: Path) -> list[str]:
    """Every non-static frame of the .su files, as text."""
    bad = []
    files = sorted(obj_dir.glob("*.su"))
    if not files:
        raise CheckError(f"no .su files in {obj_dir}")
    for su in files:
        for line in su.read_text().splitlines():
            fields = line.split("\t")
            if len(fields) != 3:
                raise CheckError(f"{su}: unexpected line {line!r}")
            if fields[2] != "static":
                bad.append(f"{su.name}: {fields[0]} {fields[1]} bytes ({fields[2]})")
    return bad


def read_ci(obj_dir: Path):
    """Frames of the defined functions, and edges (the indirect ones tagged with their caller)."""
    frames: dict[str, tuple[int, str]] = {}
    edges: dict[str, set[str]] = {}
    files = sorted(obj_dir.glob("*.ci"))
    if not files:
        raise CheckError(f"no .ci files in {obj_dir}")
    for ci in files:
        for line in ci.read_text().splitlines():
            m = NODE.match(line)
            if m:
                title, label, external = m.groups()
                if not external and title != INDIRECT:
                    f = FRAME.search(label)
                    if f is None:
                        raise CheckError(f"{ci.name}: no frame size for {title}")
                    frames[title] = (int(f.group(1)), f.group(2))
                continue
            m = EDGE.match(line)
            if m:
                src, dst = m.groups()
                edges.setdefault(src, set()).add(dst)
    return frames, edges


def genfn_terms(sources: list[Path]) -> list[str]:
    terms: list[str] = []
    for src in sources:
        text = src.read_text()
        modes = [line for line in text.splitlines() if line.startswith("#define FBM_MODES(X)")]
        for term in GENFN.findall(text) + [t for line in modes for t in MODE_LAW.findall(line)]:
            if term != "term" and term not in terms:
                terms.append(term)
    return terms


def resolve(edges, prefix: str, terms: list[str]):
    """The call graph with the indirect calls of genfn_call/genfn_check resolved."""
    targets = {caller: {prefix + t + s for t in terms for s in suffixes}
               for caller, suffixes in INDIRECT_CALLERS.items()}
    graph: dict[str, set[str]] = {}
    for src, dsts in edges.items():
        out = set()
        for dst in dsts:
            if dst == INDIRECT:
                if short(src) not in INDIRECT_CALLERS:
                    raise CheckError(f"indirect call in {short(src)}: only {', '.join(INDIRECT_CALLERS)} "
                                     "may call through a pointer")
                out |= targets[short(src)]
            else:
                out.add(dst)
        graph[src] = out
    return graph


def find_cycle(graph) -> list[str] | None:
    """A cycle of the graph as a list of functions, or None (iterative depth-first search)."""
    WHITE, GREY, BLACK = 0, 1, 2
    colour: dict[str, int] = {}
    for root in sorted(graph):
        if colour.get(root, WHITE) != WHITE:
            continue
        stack = [(root, iter(sorted(graph.get(root, ()))))]
        path = [root]
        colour[root] = GREY
        while stack:
            node, it = stack[-1]
            nxt = next(it, None)
            if nxt is None:
                colour[node] = BLACK
                stack.pop()
                path.pop()
                continue
            c = colour.get(nxt, WHITE)
            if c == GREY:
                return path[path.index(nxt):] + [nxt]
            if c == WHITE:
                colour[nxt] = GREY
                stack.append((nxt, iter(sorted(graph.get(nxt, ())))))
                path.append(nxt)
    return None


def worst_path(graph, frames, entry: str, allow: re.Pattern, externals: set[str]):
    """(depth, path) of the deepest call chain from entry; externals collects library calls.
    Iterative: a node is expanded, its callees are resolved, then the node (the graph is
    acyclic, checked before)."""
    if entry not in frames:
        raise CheckError(f"entry {entry} is not defined in the analysed objects")
    memo: dict[str, tuple[int, list[str]]] = {}
    stack = [(entry, False)]
    while stack:
        node, expanded = stack.pop()
        if node in memo:
            continue
        if node not in frames:
            if not allow.match(short(node)):
                raise CheckError(f"{entry} reaches the external function {short(node)}, "
                                 "which is not one of the allowed library functions")
            externals.add(short(node))
            memo[node] = (0, [])
        elif not expanded:
            stack.append((node, True))
            stack.extend((d, False) for d in sorted(graph.get(node, ())) if d not in memo)
        else:
            best, best_path = 0, []
            for d in sorted(graph.get(node, ())):
                dd, dp = memo[d]
                if dd > best:
                    best, best_path = dd, dp
            memo[node] = (frames[node][0] + best, [node] + best_path)
    return memo[entry]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("obj_dir", type=Path)
    ap.add_argument("--prefix", required=True, help="prefix of the generated functions, e.g. planar3_")
    ap.add_argument("--genfn-source", type=Path, action="append", required=True,
                    help="a source file whose GENFN(term) descriptors the entries may call")
    ap.add_argument("--entry", action="append", required=True)
    ap.add_argument("--budget", type=int, default=0, help="largest accepted depth of an entry (bytes)")
    ap.add_argument("--allow-external", default=DEFAULT_ALLOW)
    ap.add_argument("--red-zone", type=int, default=0,
                    help="bytes below the stack pointer a leaf may use without a frame (x86-64: 128), "
                         "added to every depth")
    ap.add_argument("--report", type=Path)
    ap.add_argument("--label", default="")
    args = ap.parse_args(argv)
    lines: list[str] = []
    try:
        bad = read_su(args.obj_dir)
        if bad:
            raise CheckError("frames that are not static:\n  " + "\n  ".join(bad))
        frames, edges = read_ci(args.obj_dir)
        graph = resolve(edges, args.prefix, genfn_terms(args.genfn_source))
        cycle = find_cycle(graph)
        if cycle:
            raise CheckError("recursion: " + " -> ".join(short(c) for c in cycle))
        allow = re.compile(args.allow_external)
        lines.append(f"{args.label}: {len(frames)} functions, every frame static, no recursion")
        for entry in args.entry:
            externals: set[str] = set()
            depth, path = worst_path(graph, frames, entry, allow, externals)
            depth += args.red_zone
            chain = " -> ".join(f"{short(p)} ({frames[p][0]})" for p in path)
            zone = f" (with the {args.red_zone}-byte red zone)" if args.red_zone else ""
            lines.append(f"{args.label}: worst stack depth of {entry}: {depth} bytes{zone}")
            lines.append(f"  path: {chain}")
            lines.append("  library calls not counted: " + (", ".join(sorted(externals)) or "none"))
            if args.budget and depth > args.budget:
                raise CheckError(f"{entry}: worst stack depth {depth} bytes exceeds the budget of "
                                 f"{args.budget} bytes")
    except CheckError as e:
        print("\n".join(lines))
        print(f"stack_depth: {args.label}: FAIL: {e}", file=sys.stderr)
        return 1
    text = "\n".join(lines) + "\n"
    print(text, end="")
    if args.report:
        args.report.write_text(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
