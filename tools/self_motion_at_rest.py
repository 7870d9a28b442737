#!/usr/bin/env python3
"""What the VS law does with a self-motion when the tip is at rest (docs/outcomes.md).

usage: self_motion_at_rest.py SCENARIO [--momentum L ...] [--seconds T] [--kl K_L]

Starts the model of SCENARIO (``<model>/<name>``, for its gains and breakdown bound) at its rest
posture with the macro part still and the joints in a self-motion,
``qdot = A^-1 [0; L0]`` (the tip at rest, coupling momentum L0), holds the tip reference at the
start pose and runs the generated VS law with the generated forward dynamics (RK4, 1 ms, torque
held over the step, as the runtime does), with the self-motion damping ``K_L`` of ``--kl``
(default 0: the printed law). Prints a Markdown table: per L0, the joint-rate norm
at the start, at T/2 and at T, and when a joint rate exceeds the scenario's breakdown bound
(``plant_max_rate``), if it does. The library must be built (``make runtime``).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from codegen.emit.compiled import load_compiled  # noqa: E402
from codegen.contract import gain_slices  # noqa: E402
from codegen.reference.loop import rk4_step  # noqa: E402
from codegen.scenario import load_scenario  # noqa: E402

DT = 1e-3


def sample_steps(seconds):
    """The steps at which :func:`run` records the joint-rate norm: 0, T/2 and T."""
    steps = int(round(seconds / DT))
    return 0, steps // 2, steps


def run(model, f, gains, L0, seconds, max_rate):
    """Joint-rate norms keyed by the steps of :func:`sample_steps`, and the breakdown time (or None)."""
    k = model.k
    q = model.q_rest.copy()
    p0, R0 = (np.array(x) for x in f["tip"](q))
    ref = np.concatenate([p0.ravel(), R0.ravel(order="F"), np.zeros(12)])
    A = np.array(f["A"](q))
    v = np.concatenate([np.zeros(k), np.linalg.solve(A, np.concatenate([np.zeros(model.m), L0]))])
    samples = sample_steps(seconds)

    def fd(*x):
        return np.array(f["fd"](*x)).ravel()

    norms = {}
    for step in range(samples[-1] + 1):
        if step in samples:
            norms[step] = float(np.linalg.norm(v[k:]))
        if not np.all(np.isfinite(v)) or np.max(np.abs(v)) > max_rate:
            return norms, step * DT
        hold = np.zeros(model.control.momentum_rows(k))
        tau = np.array(f["ctrl_vs"](q, v, ref, hold, gains, np.zeros(k))[0]).ravel()
        q, v, _ = rk4_step(fd, q, v, tau, DT)
    return norms, None


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("scenario", help="<model>/<name>")
    parser.add_argument("--momentum", type=float, default=[1.0, 5.0], nargs="+",
                        help="magnitudes of L0, each along every coupling row in turn (default: 1 5)")
    parser.add_argument("--seconds", type=float, default=20.0, help="length of each run (default: 20)")
    parser.add_argument("--kl", type=float, default=0.0,
                        help="self-motion damping K_L of the VS law, 1/s (default: 0, the printed law)")
    args = parser.parse_args(argv)
    scenario = load_scenario(args.scenario)
    model, p = scenario.model, scenario.params
    f = load_compiled(model.name)
    if not (np.isfinite(args.kl) and args.kl >= 0):
        parser.error(f"--kl must be a finite number >= 0, got {args.kl}")
    gains = scenario.law_gains()
    gains[gain_slices(model)["kl"]] = args.kl
    print(f"{model.name}: VS with the gains of {scenario.ref} and K_L = {args.kl:g} 1/s, the tip held at its "
          "start pose; joint-rate norms in rad/s\n")
    print(f"| L0 (coupling momentum) | rate norm at 0 | at {args.seconds / 2:g} s | at {args.seconds:g} s "
          "| breakdown |\n|---|---|---|---|---|")
    for size in args.momentum:
        for row in range(model.k):
            L0 = np.zeros(model.k)
            L0[row] = size
            norms, broke = run(model, f, gains, L0, args.seconds, p["plant_max_rate"])
            cells = [f"{norms[s]:.3f}" if s in norms else "-" for s in sample_steps(args.seconds)]
            print("| [" + ", ".join(f"{x:g}" for x in L0) + "] | " + " | ".join(cells)
                  + f" | {'at %.2f s' % broke if broke is not None else 'none'} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
