#!/usr/bin/env python3
"""No heap, no setjmp, and only libm below the controller: the undefined symbols of objects.

usage: check_symbols.py [--nm NM] --label LABEL --core OBJ... [--loader OBJ...]

Runs `NM -u` on every object. Fails (exit 1) when

  - any object (core or loader) references a heap function (malloc, calloc, realloc, free,
    aligned_alloc, posix_memalign, memalign, valloc, strdup, strndup) or setjmp/longjmp;
  - a core object (the controller, the trajectory, the plant, the generated code) references
    a symbol that is neither defined by another core object nor a C99 <math.h> function nor
    memcpy/memset/memmove (which compilers emit for struct copies): no stdio, no time, no
    errno, no system call below ctl_step.

The loader objects (params.o: the SIL's parameter file, host side) may use the C library
(stdio, strtod) but not the heap functions directly. What the C library does inside fopen
is not seen here (see docs/flight.md).
"""

from __future__ import annotations

import argparse
import re
import subprocess
import sys

HEAP = re.compile(r"^_?(malloc|calloc|realloc|free|aligned_alloc|posix_memalign|memalign|valloc|"
                  r"pvalloc|strdup|strndup|reallocarray|_?setjmp|_?longjmp|sigsetjmp|siglongjmp|"
                  r"__sigsetjmp)$")
MATH = ("acos asin atan atan2 cos sin tan cosh sinh tanh exp frexp ldexp log log10 modf pow "
        "sqrt ceil fabs floor fmod sincos exp2 expm1 log1p log2 cbrt hypot fmin fmax fma "
        "round trunc copysign").split()
CORE_OK = re.compile("^(" + "|".join(MATH) + r")f?$|^(memcpy|memset|memmove)$")


def nm(tool: str, obj: str, *flags: str) -> set[str]:
    out = subprocess.run([tool, *flags, obj], check=True, capture_output=True, text=True).stdout
    names = set()
    for line in out.splitlines():
        parts = line.split()
        if parts:
            names.add(parts[-1])
    return names


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--nm", default="nm")
    ap.add_argument("--label", required=True)
    ap.add_argument("--core", nargs="+", required=True)
    ap.add_argument("--loader", nargs="*", default=[])
    args = ap.parse_args(argv)
    findings = []
    undefined = {o: nm(args.nm, o, "-u") for o in args.core + args.loader}
    defined: set[str] = set()
    for o in args.core:
        defined |= nm(args.nm, o, "--defined-only", "-g")
    for o, names in sorted(undefined.items()):
        for name in sorted(names):
            if HEAP.match(name):
                findings.append(f"{o}: references {name}")
            elif o in args.core and name not in defined and not CORE_OK.match(name):
                findings.append(f"{o}: references {name}, which is not libm nor defined by the core")
    if findings:
        print(f"check_symbols: {args.label}: FAIL\n  " + "\n  ".join(findings), file=sys.stderr)
        return 1
    lib = sorted({n for o in args.core for n in undefined[o] if n not in defined})
    print(f"{args.label}: {len(args.core)} core objects, {len(args.loader)} loader objects: no heap "
          f"or setjmp symbol; the core calls only: {', '.join(lib) or 'nothing'} outside itself")
    return 0


if __name__ == "__main__":
    sys.exit(main())
