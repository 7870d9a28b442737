"""Inputs of the benchmark harness for one model: the config, the input states, the control laws
saved for CasADi's virtual machine and the closed loop's parameter file.

Everything is written under ``build/bench/<model>/`` (or another folder) by :func:`prepare`.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from codegen.contract import MODES, input_layout, pack_gains
from codegen.emit.derived import derived_functions
from codegen.model import TWIST_COMPONENTS, load_model
from codegen.reference.controller import ReferenceController
from codegen.scenario import load_scenario, render_params

#: The scenario whose parameters drive the closed loop, per model (the first of the paper's).
LOOP_SCENARIO = {"planar3": "slow_vs", "jemrms_sfa": "sim_a"}
_AXES = ("x", "y", "z")


def _conditions(ref, q):
    """Condition numbers of what the laws invert at q: J_e, H_bm P H_bm^T, A_mc."""
    model, k = ref.model, ref.model.k
    M = ref._mass(q)
    J_w, _, R_b, _, _ = ref._kinematics(q, np.zeros(model.nv))
    to_base = np.zeros((6, 6))
    to_base[:3, :3] = to_base[3:, 3:] = R_b.T
    J = (to_base @ J_w[:, k:])[list(model.task_rows)]
    H = M[:k, k:]
    P = np.eye(model.n) - np.linalg.pinv(J) @ J
    keep = model.mc_task_rows
    A_mc = np.vstack([J[keep], ref.momentum_map(q)])
    return np.linalg.cond(J), np.linalg.cond(H @ P @ H.T), np.linalg.cond(A_mc)


def control_inputs(model, count, seed=7, max_condition=(1e3, 1e4, 1e5)):
    """``count`` random inputs of the laws (as in the tests), away from the dynamic singularity:
    the condition numbers of J_e, H_bm P H_bm^T and A_mc below ``max_condition`` (A itself mixes
    units, about 1e5 for jemrms_sfa anywhere, and is not inverted by the laws).

    Returns a list of dicts with the laws' inputs and a torque ``tau`` for the dynamics.
    """
    rng = np.random.default_rng(seed)
    ref_ctl = ReferenceController(model)
    pm, data = model.pin_model, model.pin_model.createData()
    ee = pm.getFrameId(model.ee_frame)
    sizes = dict(input_layout(model))
    k, n = model.k, model.n
    out = []
    while len(out) < count:
        q = model.q_rest.copy()
        q[:k] += rng.uniform(-0.05, 0.05, k)
        q[k:] = rng.uniform(-np.pi, np.pi, n)
        if any(c > bound for c, bound in zip(_conditions(ref_ctl, q), max_condition)):
            continue
        v = rng.normal(0.0, 1.0, model.nv)
        pin.framesForwardKinematics(pm, data, q)
        p, R = data.oMf[ee].translation.copy(), data.oMf[ee].rotation.copy()
        axis = rng.normal(size=3)
        R_d = pin.exp3(axis / np.linalg.norm(axis) * rng.uniform(0.0, 0.2)) @ R
        ref = np.concatenate([p + rng.normal(0, 0.01, 3), R_d.ravel(order="F"),
                              rng.normal(0, 0.1, 6), rng.normal(0, 0.5, 6)])
        out.append({
            "q_all": q, "v_all": v, "ref": ref,
            "mom_hold": rng.normal(0, 0.1, sizes["mom_hold"]),
            "gains": pack_gains(model, kp=rng.uniform(1e2, 2e4, 6), kd=rng.uniform(10, 200, 6),
                                kvs=rng.uniform(0, 20, k), kmc=rng.uniform(10, 200, sizes["mom_hold"]),
                                kl=rng.uniform(0.5, 5)),
            "vdot_b_meas": rng.normal(0, 0.1, k),
            "tau": rng.normal(0.0, 1.0, n),
        })
    return out


def _line(key, values):
    if isinstance(values, (str, int, float)):
        values = [values]
    return f"{key} " + " ".join(repr(float(v)) if isinstance(v, (float, np.floating)) else str(v)
                                for v in values)


def prepare(model_name, folder, states=16, seed=7):
    """Write the harness's inputs for a model into ``folder``; return the config's path and the
    model, the states and the scenario used."""
    folder.mkdir(parents=True, exist_ok=True)
    model = load_model(model_name)
    inputs = control_inputs(model, states, seed)
    with open(folder / "states.txt", "w") as f:
        f.write("# q_all v_all ref mom_hold gains vdot_b_meas tau\n")
        for s in inputs:
            row = np.concatenate([s["q_all"], s["v_all"], s["ref"], s["mom_hold"], s["gains"],
                                  s["vdot_b_meas"], s["tau"]])
            f.write(" ".join(repr(float(x)) for x in row) + "\n")
    laws = derived_functions(model)
    for mode in MODES:
        laws[f"ctrl_{mode}"].save(str(folder / f"ctrl_{mode}.casadi"))
    scenario = load_scenario(f"{model_name}/{LOOP_SCENARIO.get(model_name, 'sim_a')}")
    (folder / "loop.params").write_text(render_params(scenario))
    c = model.control
    pm = model.pin_model
    lines = [
        "# written by bench/prepare.py",
        _line("model", model.name),
        _line("urdf", str(model.urdf)),
        _line("ee_frame", model.ee_frame),
        _line("je_frame", model.je_frame),
        _line("subtree_joint", model.subtree_joint),
        _line("joint_names", [pm.names[i] for i in range(1, pm.njoints)]),
        _line("k", model.k), _line("n", model.n), _line("m", model.m),
        _line("task_rows", list(model.task_rows)),
        _line("gravity", [float(g) for g in model.gravity]),
        _line("base_stiffness", [float(x) for x in model.base_stiffness]),
        _line("base_damping", [float(x) for x in model.base_damping]),
        _line("arm_damping", [float(x) for x in model.arm_damping]),
        _line("q_rest", [float(x) for x in model.q_rest]),
        _line("zeta", c.zeta), _line("nullspace", c.nullspace),
        _line("base_acceleration", c.base_acceleration),
        _line("mc_keep", [model.task.index(x) for x in c.mc_task]),
        _line("mc_momentum", "coupling" if c.mc_momentum == "coupling" else "subtree"),
        _line("dt", float(scenario.params["dt"])),
        _line("states", str(folder / "states.txt")),
        _line("sil_params", str(folder / "loop.params")),
    ]
    if c.mc_momentum != "coupling":
        lines.append(_line("mc_momentum_axes", [_AXES.index(a) for a in c.mc_momentum]))
    for mode in MODES:
        lines.append(_line(f"vm_ctrl_{mode}", str(folder / f"ctrl_{mode}.casadi")))
    (folder / "config.txt").write_text("\n".join(lines) + "\n")
    return folder / "config.txt", model, inputs, scenario


assert TWIST_COMPONENTS[:3] == _AXES
