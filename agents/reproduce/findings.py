"""The findings of docs/findings.md, checked on the simulated examples: each a record with
our numbers, the claim it tests and whether the evidence confirms it."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Callable, Iterable

import numpy as np

from agents.reproduce.simulate import Trajectory, clearances, closed_loop, first_times, zero_order_hold
from findpath_env.scenario import ScenarioError
from findpath_env.systems import get_system
from findpath_env.systems.arms import arm as arm_module


#: initial upward speeds x4(0) of object 1 tried for the Example 2 sensitivity (paper: 5)
EX2_UPWARD_SPEEDS = (5.0, 3.0, 2.0, 1.5, 1.2, 1.0, 0.5, 0.0)
#: the claims of docs/findings.md, compared with our numbers in the findings
SPEC_EX4_GAP = 0.07
SPEC_EX3_MAX_DLDT = 58.0
SPEC_EX3_VIOLATION_UNTIL = 1.6
SPEC_EX2_BELOW_SPEED = 1.0
SPEC_ZOH_SHIFT_POINTS = 0.2
SPEC_ZOH_SHIFT_ARMS = 0.03


def _rounded(x: float | None, digits: int = 6) -> float | None:
    """``x`` to ``digits`` decimals (``None`` stays ``None``)."""
    return None if x is None else round(float(x), digits)


def _sig(x: float | None, digits: int = 6) -> float | None:
    """``x`` to ``digits`` significant digits (``None`` stays ``None``)."""
    return None if x is None else float(f"{float(x):.{digits}g}")


def _times(values: Iterable[float | None]) -> list[float | None]:
    return [_rounded(v, 4) for v in values]


def _shift(ours: list[float | None], ref: list[float | None]) -> list[float | None]:
    """Element-wise ``ours - ref`` (``None`` where either is missing)."""
    return [None if a is None or b is None else round(a - b, 4) for a, b in zip(ours, ref)]


def summarise(traj: Trajectory) -> dict[str, Any]:
    """The per-example record plus extras (see the module docstring)."""
    sc, ev = traj.scenario, traj.evaluation
    system = get_system(sc.system)
    L, rate = ev["liapunov"], ev["liapunov_rate"]
    dL = np.diff(L)
    arrival = traj.arrival_times()
    paper = list(sc.paper.get("arrival_time", [None, None]))
    rp = np.array([sc.parameters["rp1"], sc.parameters["rp2"]])
    return {
        "system": sc.system,
        "arrival_time": _times(arrival),
        "paper_arrival_time": paper,
        "arrival_minus_paper": _shift(_times(arrival), paper),
        "final_distance": [_sig(d) for d in ev["target_distance"][-1]],
        "min_margin": {n: _rounded(m) for n, m in zip(system.barrier_names, ev["margins"].min(0))},
        "min_barrier": {n: _sig(b) for n, b in zip(system.barrier_names, ev["barriers"].min(0))},
        "antitargets": dict(system.barrier_labels),
        "max_dLdt": _sig(rate.max()),
        "time_of_max_dLdt": _rounded(traj.times[int(np.argmax(rate))], 4),
        "steps_L_increased": int(np.sum(dL > 0)),
        "max_L_increase": _sig(max(float(dL.max()), 0.0)),
        "enters_target_disk": _times(first_times(ev["target_distance"] < rp, traj.times)),
        "clearance": {k: _rounded(v) for k, v in clearances(traj).items()},
        "arrival_tolerance": sc.arrival_tolerance, "dt": sc.dt, "t_final": sc.t_final,
        "n_steps": sc.n_steps,
    }


# ============================================================================ findings
def verdict(finding: dict[str, Any]) -> str:
    """A finding's verdict as the reports print it: confirmed only where its evidence says so."""
    return "**confirmed**" if finding.get("confirmed") else "**refuted**"


def _close(a: float | None, b: float, tol: float) -> bool:
    return a is not None and abs(a - b) <= tol


def finding_zoh(runs: dict[str, Trajectory], zoh: dict[str, Trajectory]) -> dict[str, Any]:
    """docs/findings.md#zero-order-hold: holding the expert's control over a step shifts Ex1 by
    ~0.2, the arms by <= 0.03."""
    per = {}
    for name, traj in runs.items():
        ours, held = _times(traj.arrival_times()), _times(zoh[name].arrival_times())
        per[name] = {"closed_loop": ours, "zero_order_hold": held, "shift": _shift(held, ours)}
    shifts = lambda names: [abs(s) for n in names for s in per[n]["shift"] if s is not None]  # noqa: E731
    arms = shifts(["example3", "example4"])
    ex1 = shifts(["example1"])
    ok = bool(ex1) and max(ex1) <= 2 * SPEC_ZOH_SHIFT_POINTS and max(ex1) >= 0.5 * SPEC_ZOH_SHIFT_POINTS \
        and bool(arms) and max(arms) <= SPEC_ZOH_SHIFT_ARMS
    return {"spec": f"zero-order hold shifts Example 1 by about {SPEC_ZOH_SHIFT_POINTS} and the arms "
                    f"by at most {SPEC_ZOH_SHIFT_ARMS}",
            "examples": per, "max_shift_example1": max(ex1, default=None),
            "max_shift_arms": max(arms, default=None), "confirmed": ok}


def _passes_T2(traj: Trajectory) -> str:
    """Whether object 1 passes 'above' or 'below' T2's centre (its height when it first crosses
    the vertical through p2), or 'never' crosses it."""
    p2 = traj.scenario.parameters["p2"]
    x1, x3 = traj.states[:, 0], traj.states[:, 2]
    crossed = np.flatnonzero(np.diff(np.sign(x1 - p2[0])) != 0)
    if not len(crossed):
        return "never crosses"
    return "above" if x3[crossed[0] + 1] > p2[1] else "below"


def _ex2_record(traj: Trajectory) -> dict[str, Any]:
    arrival = _times(traj.arrival_times())
    rp = np.array([traj.scenario.parameters["rp1"], traj.scenario.parameters["rp2"]])
    enters = _times(first_times(traj.evaluation["target_distance"] < rp, traj.times))
    done = [a if a is not None else math.inf for a in arrival]
    first = "none" if min(done) == math.inf else ("object 1" if done[0] < done[1] else
                                                  "object 2" if done[1] < done[0] else "both")
    return {"x4_0": float(traj.scenario.initial_state[3]), "object1_passes_T2": _passes_T2(traj),
            "arrival_time": arrival, "enters_target_disk": enters, "first_to_arrive": first}


def upward_speed_sweep(traj: Trajectory) -> list[Trajectory]:
    """Example 2 rerun with object 1's initial upward speed x4(0) set to each of
    ``EX2_UPWARD_SPEEDS`` (the paper's own value reuses ``traj``)."""
    sc, runs = traj.scenario, []
    for speed in EX2_UPWARD_SPEEDS:
        state = list(sc.initial_state)
        state[3] = speed
        runs.append(traj if speed == sc.initial_state[3] else
                    closed_loop(sc.replace(initial_state=state)))
    return runs


def finding_ex2(traj: Trajectory, sweep_runs: list[Trajectory]) -> dict[str, Any]:
    """docs/findings.md#example-2-above: the paper's 'below' is not reproduced; object 1 passes
    above T2 unless its initial upward speed x4(0) is <= 1 (``sweep_runs`` from
    :func:`upward_speed_sweep`)."""
    sweep = [_ex2_record(r) for r in sweep_runs]
    paper_run = _ex2_record(traj)
    below_iff_slow = all((r["object1_passes_T2"] == "below") == (r["x4_0"] <= SPEC_EX2_BELOW_SPEED)
                         for r in sweep)
    return {"spec": "object 1 passes above T2 (the paper says 'below') unless its initial upward "
                    f"speed is <= {SPEC_EX2_BELOW_SPEED}",
            "paper_initial_state": paper_run, "sweep_x4_0": sweep,
            "confirmed": paper_run["object1_passes_T2"] == "above" and below_iff_slow}


def finding_ex3_saturation(traj: Trajectory) -> dict[str, Any]:
    """docs/findings.md#example-3-saturation: with saturation, dL/dt > 0 for t < 1.6, up to ~+58
    at t = 0 (demanded x4' of 14 clipped to 1). Also the same example without saturation."""
    sc, rate, t = traj.scenario, traj.evaluation["liapunov_rate"], traj.times
    positive = rate > 0
    demanded = arm_module.demanded_acceleration(tuple(sc.initial_state), sc.params)
    unsat = closed_loop(sc.replace(parameters={"saturation": False}))
    last = float(t[np.flatnonzero(positive)[-1]]) if positive.any() else None
    ok = _close(float(rate.max()), SPEC_EX3_MAX_DLDT, 0.05 * SPEC_EX3_MAX_DLDT) and \
        _close(last, SPEC_EX3_VIOLATION_UNTIL, 0.1 * SPEC_EX3_VIOLATION_UNTIL)
    return {"spec": f"with saturation, dL/dt > 0 for t < {SPEC_EX3_VIOLATION_UNTIL}, up to about "
                    f"+{SPEC_EX3_MAX_DLDT} at t = 0 (demanded x4' of 14 clipped to 1)",
            "max_dLdt": _sig(rate.max()), "time_of_max_dLdt": _rounded(t[np.argmax(rate)], 4),
            "dLdt_at_0": _rounded(rate[0]), "last_time_dLdt_positive": _rounded(last, 4),
            "time_dLdt_positive": _rounded(positive.sum() * sc.dt, 4),
            "demanded_acceleration_at_0": {n: _rounded(a) for n, a in
                                           zip(("x2'", "x4'", "y2'", "y4'"), demanded)},
            "accel_limit": sc.parameters["accel_limit"],
            "without_saturation": {"arrival_time": _times(unsat.arrival_times()),
                                   "max_dLdt": _sig(unsat.evaluation["liapunov_rate"].max()),
                                   "min_barrier": _sig(unsat.evaluation["barriers"].min())},
            "confirmed": ok}


def finding_link_centre(runs: dict[str, Trajectory]) -> dict[str, Any]:
    """Arrival times of the arm examples with the real link's disk centre ``(x3 + r)/2``
    beside the paper's ``(x3 - r)/2``."""
    per = {}
    for name in ("example3", "example4"):
        paper = runs[name]
        try:
            link = closed_loop(paper.scenario.replace(parameters={"link_centre": "link"}))
        except ScenarioError as exc:
            per[name] = {"paper": _times(paper.arrival_times()), "link": None, "error": str(exc)}
            continue
        per[name] = {"paper": _times(paper.arrival_times()), "link": _times(link.arrival_times()),
                     "link_minus_paper": _shift(_times(link.arrival_times()),
                                                _times(paper.arrival_times())),
                     "link_min_margin": _rounded(link.evaluation["margins"].min()),
                     "link_min_barrier": _sig(link.evaluation["barriers"].min())}
    return {"spec": "link-disk centre option: 'paper' (x3 - r)/2 (default) vs 'link' (x3 + r)/2",
            "examples": per}


def finding_ex4_gap(traj: Trajectory) -> dict[str, Any]:
    """docs/findings.md#example-4-gap: Example 4's robot 2 arrives 0.07 before the paper's 46.9."""
    ours = traj.arrival_times()[1]
    paper = traj.scenario.paper["arrival_time"][1]
    gap = None if ours is None else round(paper - ours, 4)
    k = min(int(round(paper / traj.scenario.dt)), len(traj.states) - 1)
    return {"spec": f"Example 4 robot 2 arrives {SPEC_EX4_GAP} before the paper's {paper}",
            "ours": _rounded(ours, 4), "paper": paper, "paper_minus_ours": gap,
            "distance_at_paper_time": _sig(traj.evaluation["target_distance"][k, 1]),
            "confirmed": _close(gap, SPEC_EX4_GAP, 0.01)}


def finding_domain(summaries: dict[str, dict[str, Any]]) -> dict[str, Any]:
    """docs/findings.md#no-antitarget-reached: no V_k or W_k reaches 0 in any example."""
    smallest = {n: min(s["min_barrier"].values()) for n, s in summaries.items()}
    return {"spec": "no V_k or W_k reaches 0 in any example (no collision)",
            "min_barrier": smallest, "confirmed": all(v > 0 for v in smallest.values())}




@dataclass(frozen=True)
class Reproduction:
    """Everything one ``findpath reproduce`` computed: the closed-loop runs, their
    zero-order-hold twins, the Example 2 sweep and the JSON data."""

    runs: dict[str, Trajectory]
    zoh: dict[str, Trajectory]
    sweep: list[Trajectory]
    data: dict[str, Any]



def analyse(runs: dict[str, Trajectory], step: Callable[[str], None]) -> Reproduction:
    """Summaries, zero-order-hold twins, the Example 2 sweep and the findings (docs/findings.md)."""
    summaries = {name: summarise(traj) for name, traj in runs.items()}
    step("summaries")
    zoh = {}
    for name, traj in runs.items():
        zoh[name] = zero_order_hold(traj.scenario)
        summaries[name]["zoh_arrival_time"] = _times(zoh[name].arrival_times())
        step(f"zero-order hold {name}")
    sweep = upward_speed_sweep(runs["example2"])
    findings = {"zero_order_hold": finding_zoh(runs, zoh),
                "example2_below": finding_ex2(runs["example2"], sweep)}
    step("example 2 sweep")
    findings["example3_saturation"] = finding_ex3_saturation(runs["example3"])
    findings["link_centre"] = finding_link_centre(runs)
    step("saturation, link centre")
    findings["example4_gap"] = finding_ex4_gap(runs["example4"])
    findings["domain"] = finding_domain(summaries)
    return Reproduction(runs, zoh, sweep, {"examples": summaries, "findings": findings})

