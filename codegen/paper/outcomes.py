"""The paper's six simulations as measured outcomes (and the versions of Sim. B beside them): each
check reads the logs of the runs.

The measures (also in docs/outcomes.md):

* base deflection: the peak of ``|q_b - q_rest|`` over the logged run (for JEMRMS over the three
  macro joints, in a time window where stated);
* tip error in y: the peak of ``|tip_1 - tip_ref_1|``;
* smoothness: the peak step-to-step change of the joint rates, divided by the step (the largest
  joint acceleration actually applied, rad/s^2) and of the torques (N m per step); a run is
  smoother when both are smaller;
* momentum hold: the largest ``|p(t) - p_held|`` over the MC windows divided by ``|p_held|``,
  with ``p_held`` the momentum logged at the window's entry step (the sample held, eq. 24);
* momentum decay: ``|p|`` at the end of the run over its peak along the run.

Each outcome is measured on the scenario that reproduces it and, where the paper's run has more
than one version here (Sim. B: the printed equations, the self-motion damping, the automatic
switching), on the other versions too, side by side (:data:`CHECKS`).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from ..contract import MODES
from ..model import load_model


@dataclass(frozen=True)
class Outcome:
    """One reproduced (or not) outcome of the paper."""

    key: str
    scenarios: tuple
    paper: str
    measured: str
    passed: bool
    #: the same check on the other versions of the run: ``(label, scenario, measured, passed)``
    variants: tuple = ()


def peak_deflection(run, model, window=None):
    """Peak ``|q_b - q_rest|`` over the run (or over ``window = (t0, t1)``)."""
    q_b = run.stack("q")[:, : model.k] - model.q_rest[: model.k]
    keep = np.ones(len(run.t), bool) if window is None else (run.t >= window[0]) & (run.t <= window[1])
    return float(np.abs(q_b[keep]).max()) if keep.any() else float("nan")  # nan: the run ended before


def peak_tip_error(run, axis):
    """Peak ``|tip - tip_ref|`` along one world axis (m)."""
    return float(np.abs(run[f"tip_{axis}"] - run[f"tip_ref_{axis}"]).max())


def smoothness(run, model):
    """(peak joint acceleration applied, rad/s^2; peak torque change per step, N m)."""
    dt = run.metrics["dt"]
    rates = run.stack("v")[:, model.k:]
    torques = run.stack("tau")
    return (float(np.abs(np.diff(rates, axis=0)).max() / dt), float(np.abs(np.diff(torques, axis=0)).max()))


def det_sign_changes(run):
    """Number of sign changes of the logged det A (through an exact zero too; touching zero is
    not a change)."""
    d = run["detA"][np.isfinite(run["detA"])]
    d = d[d != 0.0]
    return int(np.count_nonzero(np.sign(d[:-1]) * np.sign(d[1:]) < 0))


def momentum_hold(run):
    """Largest relative drift of the held momentum over the MC steps of a run: each MC window
    against the momentum logged at its own entry step (the runtime samples anew at every entry)."""
    mc = run["mode"] == MODES.index("mc")
    starts = np.flatnonzero(mc & ~np.concatenate([[False], mc[:-1]]))
    if len(starts) == 0 or starts[0] == 0:
        return float("inf")  # no MC, or MC from the first row: no sample was held before it
    p = run.stack("momentum")
    held = p[starts - 1][np.searchsorted(starts, np.flatnonzero(mc), side="right") - 1]
    return float((np.linalg.norm(p[mc] - held, axis=1) / np.linalg.norm(held, axis=1)).max())


def momentum_decay(run):
    """``|p|`` at the last logged step over its peak along the run (``nan`` if it is never
    nonzero)."""
    norm = np.linalg.norm(run.stack("momentum"), axis=1)
    return float(norm[-1] / norm.max()) if norm.max() > 0 else float("nan")


def _completed(run):
    return run.metrics["status"] == "completed"


def planar_slow(vs, vs_off):
    model = load_model("planar3")
    ratio = peak_deflection(vs, model) / peak_deflection(vs_off, model)
    crossings = det_sign_changes(vs_off)
    return [
        Outcome("slow_deflection", (vs.ref, vs_off.ref),
                "VS kept on near the singularity makes the base vibrate strongly (Fig. 5); "
                "with VS off it barely deflects (Fig. 6): peak deflection ratio >= 3",
                f"{peak_deflection(vs, model) * 1e3:.3g} mm / {peak_deflection(vs_off, model) * 1e3:.3g} mm "
                f"= {ratio:.3g}", ratio >= 3.0),
        Outcome("slow_crossing", (vs_off.ref,),
                "with VS off the singularity is crossed (det A changes sign) and the motion completes",
                f"{crossings} sign change(s) of det A; {vs_off.metrics['status']} at "
                f"{vs_off.metrics['final_time']:.3f} s", crossings >= 1 and _completed(vs_off)),
    ]


def planar_fast(vs_off, mc):
    model = load_model("planar3")
    d_off, d_mc = peak_deflection(vs_off, model), peak_deflection(mc, model)
    e_off, e_mc = peak_tip_error(vs_off, 1), peak_tip_error(mc, 1)
    (a_off, t_off), (a_mc, t_mc) = smoothness(vs_off, model), smoothness(mc, model)
    return [
        Outcome("fast_deflection", (vs_off.ref, mc.ref),
                "without MC the base deflects significantly (Fig. 7), with MC little (Fig. 8): "
                "peak deflection ratio >= 3",
                f"{d_off * 1e3:.3g} mm / {d_mc * 1e3:.3g} mm = {d_off / d_mc:.3g}", d_off >= 3.0 * d_mc),
        Outcome("fast_tracking", (vs_off.ref, mc.ref),
                "the tip error in y is comparable with and without MC: peak with MC <= 2 x without",
                f"{e_mc * 1e3:.3g} mm with MC, {e_off * 1e3:.3g} mm without", e_mc <= 2.0 * e_off),
        Outcome("fast_smoothness", (vs_off.ref, mc.ref),
                "joint rates and torques are smoother with MC (Fig. 8 (d) vs Fig. 7 (d)): peak joint "
                "acceleration and peak torque step both smaller",
                f"{a_mc:.3g} vs {a_off:.3g} rad/s^2; {t_mc:.3g} vs {t_off:.3g} N m per step",
                a_mc < a_off and t_mc < t_off),
        Outcome("fast_completes", (mc.ref,), "with MC the motion completes",
                f"{mc.metrics['status']} at {mc.metrics['final_time']:.3f} s", _completed(mc)),
    ]


def jemrms_sim_a(run):
    t = run.metrics["final_time"]
    return [Outcome("sim_a_breakdown", (run.ref,),
                    "Sim. A (VS stopped near the singularity) breaks down, between about 11 s and 15 s "
                    "in the paper: detected and reported between 9 s and 20 s",
                    f"{run.metrics['status']} at {t:.3f} s ({run.metrics['reason']})",
                    run.metrics["status"] == "breakdown" and 9.0 <= t <= 20.0)]


def jemrms_sim_b(run):
    model = load_model("jemrms_sfa")
    drift = momentum_hold(run)
    late = peak_deflection(run, model, (35.0, 40.0))
    middle = peak_deflection(run, model, (15.0, 20.0))
    decay = momentum_decay(run)
    final = run.metrics["final_tip_error"]
    return [
        Outcome("sim_b_completes", (run.ref,), "Sim. B (MC from 8 s to 15 s) is stable to the end (40 s)",
                f"{run.metrics['status']} at {run.metrics['final_time']:.3f} s",
                _completed(run) and run.metrics["final_time"] >= 40.0 - 1e-9),
        Outcome("sim_b_momentum", (run.ref,),
                "MC holds the mini part's momentum (y, z) constant: within 1 % of the held value",
                f"largest drift {100 * drift:.3g} %", drift <= 0.01),
        Outcome("sim_b_tip", (run.ref,), "the tip reaches the goal: final position error below 1 mm",
                f"{final * 1e3:.3g} mm at {run.metrics['final_time']:.3f} s", _completed(run) and final < 1e-3),
        Outcome("sim_b_decay", (run.ref,),
                "VS after 15 s drives the deflection and the mini part's momentum towards zero: peak macro "
                "deflection over the last 5 s smaller than over 15-20 s, momentum at 40 s under 1 % of its peak",
                (f"{np.degrees(late):.3g} deg (35-40 s) vs {np.degrees(middle):.3g} deg (15-20 s); momentum at "
                 f"the end {100 * decay:.3g} % of its peak" if np.isfinite(late)
                 else f"no 35-40 s: the run ended at {run.metrics['final_time']:.3f} s"),
                bool(late < middle) and _completed(run) and decay < 0.01),
    ]


def _sr_run_ok(run):
    """Completed, never switched, final tip error under 1 mm, no torque clamped."""
    m = run.metrics
    return (_completed(run) and m["mode_switches"] == 0 and m["final_tip_error"] < 1e-3
            and m["saturations"] == 0)


def _beyond(key, sr, best, ratio, model, paper_text, tip_reference=None):
    """One claim of the switching-free law: its run ``sr`` against the paper's best mode ``best``
    on the same path: peak base deflection at most ``ratio`` times, peak tip error at most twice
    that of ``tip_reference`` (``best`` by default), and a clean run (:func:`_sr_run_ok`)."""
    tip_reference = tip_reference or best
    d_sr, d_best = peak_deflection(sr, model), peak_deflection(best, model)
    e_sr, e_ref = sr.metrics["max_tip_error"], tip_reference.metrics["max_tip_error"]
    passed = _sr_run_ok(sr) and d_sr <= ratio * d_best and e_sr <= 2.0 * e_ref
    measured = (f"{sr.metrics['status']}, {sr.metrics['mode_switches']} switches, "
                f"{sr.metrics['saturations']} saturated steps; peak deflection {d_sr:.3g} vs {d_best:.3g} "
                f"({best.ref.split('/')[1]}) = {d_sr / d_best:.2f} x (at most {ratio:.3g} x); peak tip error "
                f"{e_sr * 1e3:.3g} mm vs {e_ref * 1e3:.3g} mm ({tip_reference.ref.split('/')[1]})")
    return Outcome(key, (sr.ref, best.ref), paper_text, measured, passed)


def beyond_the_paper(runs):
    """The switching-free law against the paper's best mode on each path (ours; docs/design.md)."""
    planar, jemrms = load_model("planar3"), load_model("jemrms_sfa")
    return [
        _beyond("sr_slow", runs["planar3/slow_sr"], runs["planar3/slow_vs_off"], 0.7, planar,
                "slow path, no switching: peak deflection <= 0.7 x the paper's best mode (VS off)"),
        _beyond("sr_fast", runs["planar3/fast_sr"], runs["planar3/fast_vs_off"], 1.0 / 3.0, planar,
                "fast path, no switching: peak deflection <= 1/3 x VS off"),
        _beyond("sr_fast_retime", runs["planar3/fast_sr_retime"], runs["planar3/fast_mc"], 1.0, planar,
                "fast path with the path-timing slack: peak deflection <= the paper's MC (which gives up the tip's "
                "x and re-times the path)"),
        _beyond("sr_jemrms", runs["jemrms_sfa/sim_sr"], runs["jemrms_sfa/sim_b"], 0.3, jemrms,
                "JEMRMS/SFA, no switching: peak macro deflection <= 0.3 x Sim. B (MC with the self-motion damping)"),
    ]


#: The scenarios :func:`beyond_the_paper` reads.
BEYOND_SCENARIOS = ("planar3/slow_sr", "planar3/slow_vs_off", "planar3/fast_sr", "planar3/fast_vs_off",
                    "planar3/fast_sr_retime", "planar3/fast_mc", "jemrms_sfa/sim_sr", "jemrms_sfa/sim_b")


def sim_b_reason(printed, extended, auto):
    """One paragraph: why the printed equations fail Sim. B and the extended law passes."""
    pm, em, am = printed.metrics, extended.metrics, auto.metrics
    return (f"The printed equations hold the momentum through MC, but {pm['status']} at "
            f"{pm['final_time']:.2f} s, {pm['final_time'] - pm['t_out']:.2f} s after VS resumes at "
            f"{pm['t_out']:.1f} s: with A square the printed VS law has no row that acts on a self-motion "
            "of the arm (joint rates that move neither the tip nor, at that instant, the macro joints), and "
            "MC leaves one behind; under VS it feeds its own coupling momentum and grows until a joint rate "
            "passes the breakdown bound. The extended law adds the self-motion damping -K_L P_Je qdot to VS "
            "from the neighbourhood exit on (the null-space damping of acceleration-level redundancy "
            f"resolution, docs/design.md): the same run {em['status']} at {em['final_time']:.0f} s. "
            f"Switched on the reaction margin instead of by hand, it enters MC at {am['t_in']:.2f} s and "
            f"leaves it at {am['t_out']:.2f} s, and {am['status']} at {am['final_time']:.0f} s.")



#: The paper's comparisons: the scenarios each needs, the function that checks them, and the
#: other versions of the same run measured beside it (label, scenarios).
CHECKS = (
    (("planar3/slow_vs", "planar3/slow_vs_off"), planar_slow, ()),
    (("planar3/fast_vs_off", "planar3/fast_mc"), planar_fast, ()),
    (("jemrms_sfa/sim_a",), jemrms_sim_a, ()),
    (("jemrms_sfa/sim_b",), jemrms_sim_b,
     (("the printed equations", ("jemrms_sfa/sim_b_printed",)),
      ("automatic switching on the reaction margin (ours)", ("jemrms_sfa/sim_b_auto",)))),
)

#: Every scenario the outcomes read.
SCENARIOS = tuple(dict.fromkeys([r for refs, _, variants in CHECKS
                                 for r in refs + tuple(v for _, vr in variants for v in vr)]
                                + list(BEYOND_SCENARIOS)))


def evaluate(runs):
    """Every outcome, from a dict of :class:`codegen.logs.Run` keyed by scenario; each carries the
    same check on the other versions of its run (:attr:`Outcome.variants`)."""
    out = []
    for refs, check, variants in CHECKS:
        main = check(*(runs[r] for r in refs))
        beside = [(label, check(*(runs[r] for r in vrefs))) for label, vrefs in variants]
        for i, outcome in enumerate(main):
            extra = tuple((label, other[i].scenarios[0], other[i].measured, other[i].passed)
                          for label, other in beside)
            out.append(dataclasses.replace(outcome, variants=extra))
    return out
