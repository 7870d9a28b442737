#!/usr/bin/env python3
"""Code and data of the controller in a Cortex-M image, from arm-none-eabi-size and -nm.

usage: arm_size.py --label LABEL --prefix PREFIX IMAGE.elf BASELINE.elf [--report FILE]

IMAGE.elf is tools/arm_image.c linked with the runtime and the generated code
(--gc-sections: only what ctl_init, ctl_step and ctl_terminate reach is kept); BASELINE.elf
is the same start-up code without the controller. Prints the sizes of both and their
difference (the controller's share, with the libm functions it pulls in), the symbols of
ctl_step and of the generated functions, and the controller's static state.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

SIZE = "arm-none-eabi-size"
NM = "arm-none-eabi-nm"


def berkeley(elf: Path) -> tuple[int, int, int]:
    out = subprocess.run([SIZE, "-B", str(elf)], check=True, capture_output=True, text=True).stdout
    text, data, bss = out.splitlines()[1].split()[:3]
    return int(text), int(data), int(bss)


def symbols(elf: Path) -> list[tuple[str, int, str]]:
    """(name, size, type) of every sized symbol."""
    out = subprocess.run([NM, "--size-sort", "-S", str(elf)], check=True, capture_output=True,
                         text=True).stdout
    rows = []
    for line in out.splitlines():
        parts = line.split()
        if len(parts) == 4:
            rows.append((parts[3], int(parts[1], 16), parts[2]))
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("image", type=Path)
    ap.add_argument("baseline", type=Path)
    ap.add_argument("--label", required=True)
    ap.add_argument("--prefix", required=True)
    ap.add_argument("--report", type=Path)
    args = ap.parse_args(argv)
    img, base = berkeley(args.image), berkeley(args.baseline)
    syms = symbols(args.image)
    by_name = {n: (s, t) for n, s, t in syms}
    if "ctl_step" not in by_name:
        print(f"arm_size: ctl_step is not in {args.image}", file=sys.stderr)
        return 1
    gen = [(n, s) for n, s, t in syms if n.startswith(args.prefix) and t in "Tt"]
    gen_code = sum(s for _, s in gen)
    runtime = ("ctl_step", "ctl_init", "ctl_terminate", "ctl_params_check", "ctl_params_default",
               "ctl_in_range", "genfn_call", "genfn_check", "traj_init", "traj_replan", "traj_time_law",
               "traj_reference", "traj_project")
    rt_code = sum(by_name[n][0] for n in runtime if n in by_name)
    lines = [
        f"{args.label}: image with the controller: text {img[0]} B, data {img[1]} B, bss {img[2]} B",
        f"{args.label}: start-up alone:             text {base[0]} B, data {base[1]} B, bss {base[2]} B",
        f"{args.label}: the controller's share:     text {img[0] - base[0]} B (flash, code and "
        f"constants, with libm), data {img[1] - base[1]} B, bss {img[2] - base[2]} B (RAM)",
        f"{args.label}: ctl_step itself: {by_name['ctl_step'][0]} B of code; the runtime's "
        f"functions {rt_code} B; the generated functions {gen_code} B",
        f"{args.label}: controller state g_ctl: {by_name.get('g_ctl', (0, ''))[0]} B (bss)",
        f"{args.label}: generated functions in the image (bytes of code):",
    ]
    lines += [f"    {n}: {s}" for n, s in sorted(gen, key=lambda x: -x[1])]
    text = "\n".join(lines) + "\n"
    print(text, end="")
    if args.report:
        args.report.write_text(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
