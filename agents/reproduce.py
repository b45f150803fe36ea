"""``findpath reproduce``: the paper's four examples with the closed-loop RK4 (the control
recomputed in every RK4 stage), checked against the paper and against the findings in
docs/findings.md.

Writes to ``--out`` (default ``results/paper/``), each file atomically:

* ``reproduction.json`` — per example ``arrival_time``, ``paper_arrival_time``,
  ``final_distance``, ``min_margin`` (per antitarget), ``max_dLdt``, ``steps_L_increased`` and
  more (real-geometry clearances, zero-order-hold arrivals); the findings (docs/findings.md) under
  ``findings``;
* ``reproduction.md`` — the paper's numbers beside ours and each finding confirmed or refuted;
* PNG figures in the paper's spirit (Figs 3, 4, 5, 6, 10, 11) and ``README_SNIPPET.md``.
"""

from __future__ import annotations

import argparse
import json
import math
import time
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any, Callable, Iterable

import matplotlib
import numpy as np
from matplotlib.figure import Figure

from findpath_env import geometry, records
from findpath_env.integrate import get_stepper
from findpath_env.render import COLOURS as OBJECT_COLOURS
from findpath_env.render import Panel, scene_figure, scene_limits, series_figure, stamp_provenance
from findpath_env.scenario import PAPER_EXAMPLES, Scenario, ScenarioError, arrived, load_scenario
from findpath_env.systems.arms import arm as arm_module
from findpath_env.systems import get_system

DEFAULT_OUT = "results/paper/"
#: initial upward speeds x4(0) of object 1 tried for the Example 2 sensitivity (paper: 5)
EX2_UPWARD_SPEEDS = (5.0, 3.0, 2.0, 1.5, 1.2, 1.0, 0.5, 0.0)
#: the claims of docs/findings.md, compared with our numbers in the findings
SPEC_EX4_GAP = 0.07
SPEC_EX3_MAX_DLDT = 58.0
SPEC_EX3_VIOLATION_UNTIL = 1.6
SPEC_EX2_BELOW_SPEED = 1.0
SPEC_ZOH_SHIFT_POINTS = 0.2
SPEC_ZOH_SHIFT_ARMS = 0.03
_INF4 = np.full(4, np.inf)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", default=DEFAULT_OUT, metavar="DIR",
                        help=f"output directory (default {DEFAULT_OUT})")
    parser.add_argument("--no-progress", action="store_true", help="do not show a progress bar")


# ============================================================================ trajectories
@dataclass(frozen=True)
class Trajectory:
    """A simulated example: ``states (T, 8)`` at ``scenario.times`` and the control applied at
    every sample ``controls (T, 4)`` (the first-stage control; at the last sample the expert's
    control there)."""

    scenario: Scenario
    states: np.ndarray
    controls: np.ndarray

    @property
    def times(self) -> np.ndarray:
        """``(T,)`` sample times."""
        return self.scenario.times[: len(self.states)]

    @cached_property
    def evaluation(self) -> dict[str, np.ndarray]:
        """L ``(T,)``, dL/dt under the applied control ``(T,)``, target distances ``(T, 2)``,
        barriers and margins ``(T, nb)`` (one compiled pass)."""
        sc = self.scenario
        return get_stepper(sc.system).evaluate(self.states, sc.params, self.controls)

    def arrival_times(self) -> list[float | None]:
        """First sample time each object is within ``arrival_tolerance`` of its target centre."""
        return first_times(arrived(self.evaluation["target_distance"],
                                   self.scenario.arrival_tolerance), self.times)


def first_times(mask: np.ndarray, times: np.ndarray) -> list[float | None]:
    """Per column of ``mask (T, k)``, the first time it is true (``None`` if never)."""
    return [float(times[np.argmax(col)]) if col.any() else None for col in np.asarray(mask).T]


def _with_final_control(scenario: Scenario, states: np.ndarray, controls: np.ndarray) -> np.ndarray:
    """``controls (n, 4)`` extended by the expert's control at the last state: ``(n + 1, 4)``."""
    last = get_system(scenario.system).expert_control(states[-1], scenario.params)
    return np.vstack([controls, last[None]])


def closed_loop(scenario: Scenario) -> Trajectory:
    """The paper's integration: RK4 with the expert recomputed in every stage."""
    states, controls = get_stepper(scenario.system).simulate(
        scenario.initial_state, scenario.params, scenario.dt, scenario.n_steps)
    return Trajectory(scenario, states, _with_final_control(scenario, states, controls))


def zero_order_hold(scenario: Scenario) -> Trajectory:
    """RK4 with the expert's control computed at the start of each step and held over it
    (what an RL environment stepping the expert does)."""
    system, stepper = get_system(scenario.system), get_stepper(scenario.system)
    n, p = scenario.n_steps, np.ascontiguousarray(scenario.params)
    states, controls = np.empty((n + 1, 8)), np.empty((n, 4))
    states[0] = scenario.initial_state
    for k in range(n):
        controls[k] = system.expert_control(states[k], p)
        new, _ = stepper.step_one(states[k], p, controls[k], 0.0, -_INF4, _INF4, scenario.dt)
        states[k + 1] = new
    return Trajectory(scenario, states, _with_final_control(scenario, states, controls))


def warm_up() -> float:
    """Load (or compile) the numba kernels of both systems; returns the seconds it took."""
    start = time.perf_counter()
    for name in ("example1", "example3"):
        sc = load_scenario(name)
        get_stepper(sc.system).simulate(sc.initial_state, sc.params, sc.dt, 1)
        get_stepper(sc.system).evaluate(np.asarray([sc.initial_state]), sc.params, np.zeros(4))
    return time.perf_counter() - start


# ============================================================================ real geometry
def clearances(traj: Trajectory) -> dict[str, float]:
    """Smallest real-geometry clearance of each kind along the trajectory
    (docs/corrections.md#real-geometry, from :mod:`findpath_env.geometry`; below 0 is a
    violation). Points: ``collision`` (centre distance minus twice the object radius),
    ``target`` (outside the other's target disk);
    arms: ``base`` (gripper vs the other base disk), ``segment`` (gripper vs the other arm's
    base-to-gripper segment), ``links`` (segment vs segment), joint and speed limits."""
    sc = traj.scenario
    names = geometry.clearance_names(sc.system)
    values = geometry.clearances(sc.system, traj.states, sc.params, sc.safety_radius)
    return dict(zip(names, values.min(axis=0).tolist()))


# ============================================================================ summaries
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


# ============================================================================ provenance
def provenance(out: Path) -> dict[str, str]:
    """Command, commit (``+uncommitted`` when code or configs differ from it), machine, date."""
    return records.provenance(f"findpath reproduce --out {out}")


# ============================================================================ figures
#: times at which the objects / arms are drawn in the path figures
INSTANTS = {"example1": (0.0, 6.0, 9.0, 12.0, 15.0, 30.0), "example2": (0.0, 6.0, 12.0, 30.0, 100.0),
            "example3": (0.0, 2.0, 5.0, 10.0, 15.0, 30.0),
            "example4": (0.0, 4.0, 10.0, 20.0, 36.3, 50.0)}


def _indices(traj: Trajectory, times: Iterable[float]) -> list[int]:
    """Sample indices nearest to ``times``."""
    return sorted({int(np.argmin(np.abs(traj.times - t))) for t in times})


def _paths(traj: Trajectory, title: str) -> Figure:
    sc = traj.scenario
    labels = get_system(sc.system).spec.scene_axis_labels
    return scene_figure(sc.system, sc.params, traj.states, traj.times, title,
                        instants=_indices(traj, INSTANTS[sc.name]), xlabel=labels[0],
                        ylabel=labels[1])


def _liapunov(traj: Trajectory, title: str) -> Figure:
    """L(t) (log scale) and dL/dt under the applied control, positive rates shaded."""
    ev = traj.evaluation
    rate = ev["liapunov_rate"]
    return series_figure(traj.times, [
        Panel("L(t)", [("L", ev["liapunov"], "k", "-")], yscale="log"),
        Panel("dL/dt", [("dL/dt = grad L . f(s, u)", rate, "tab:purple", "-")], zero=True,
              shade=rate > 0, shade_label="dL/dt > 0"),
    ], title)


def _controls(traj: Trajectory, title: str) -> Figure:
    """The applied controls over time, one panel per object."""
    names, u = get_system(traj.scenario.system).control_names, traj.controls
    return series_figure(traj.times, [
        Panel(f"object {k + 1} control", [(names[2 * k], u[:, 2 * k], OBJECT_COLOURS[k], "-"),
                                  (names[2 * k + 1], u[:, 2 * k + 1], OBJECT_COLOURS[k], "--")], zero=True)
        for k in range(2)], title)


def _sweep_paths(rep: "Reproduction") -> Figure:
    """Example 2's scene with object 1's path for every initial upward speed of the sweep."""
    traj = rep.runs["example2"]
    sc = traj.scenario
    cmap = matplotlib.colormaps["viridis"]

    def overlay(ax) -> None:
        for j, run in enumerate(rep.sweep):
            side = _passes_T2(run)
            ax.plot(run.states[:, 0], run.states[:, 2], color=cmap(j / max(len(rep.sweep) - 1, 1)),
                    lw=1.0, ls="-" if side == "above" else "--",
                    label=f"object 1, x4(0) = {run.scenario.initial_state[3]:g}: {side} T2")

    return scene_figure(sc.system, sc.params, traj.states, traj.times,
                        "Example 2: object 1's path vs its initial upward speed x4(0) "
                        "(the paper: 5, and 'below')", instants=[0], xlabel="x1 / y1",
                        ylabel="x3 / y3", extra=overlay,
                        limits=scene_limits(sc.system, sc.params,
                                            np.concatenate([r.states for r in rep.sweep])))


@dataclass(frozen=True)
class Reproduction:
    """Everything one ``findpath reproduce`` computed: the closed-loop runs, their
    zero-order-hold twins, the Example 2 sweep and the JSON data."""

    runs: dict[str, Trajectory]
    zoh: dict[str, Trajectory]
    sweep: list[Trajectory]
    data: dict[str, Any]


def _ex2_title(rep: Reproduction) -> str:
    side = rep.data["findings"]["example2_below"]["paper_initial_state"]["object1_passes_T2"]
    return f"Example 2 (paper Fig. 6): object 1 passes {side} T2 (the paper: 'below')"


#: (file, drawing function, example, title or title function of the Reproduction)
_FIGURE_SPECS = (
    ("example1_paths.png", _paths, "example1",
     "Example 1 (paper Fig. 3): each shortest path is blocked by the other's target"),
    ("example1_liapunov.png", _liapunov, "example1",
     "Example 1 (paper Fig. 4): Liapunov function and its rate of change"),
    ("example1_controls.png", _controls, "example1",
     "Example 1 (paper Fig. 5): the controls (accelerations) over time"),
    ("example2_paths.png", _paths, "example2", _ex2_title),
    ("example3_arms.png", _paths, "example3",
     "Example 3 (paper Fig. 10): the arms at several instants"),
    ("example3_liapunov.png", _liapunov, "example3",
     "Example 3: L and dL/dt with acceleration saturation"),
    ("example4_arms.png", _paths, "example4",
     "Example 4 (paper Fig. 11): each target blocked by the other's base"),
    ("example4_liapunov.png", _liapunov, "example4",
     "Example 4: L and dL/dt with acceleration saturation"),
)


def _figure(draw: Callable[[Trajectory, str], Figure], example: str,
            title: str | Callable[[Reproduction], str]) -> Callable[[Reproduction], Figure]:
    """A figure function drawing ``example`` of a Reproduction with ``draw``."""
    return lambda rep: draw(rep.runs[example], title if isinstance(title, str) else title(rep))


FIGURES: dict[str, Callable[[Reproduction], Figure]] = {
    **{name: _figure(*spec) for name, *spec in _FIGURE_SPECS},
    "example2_sweep.png": _sweep_paths,
}


# ============================================================================ markdown
def _fmt(x: Any) -> str:
    """A number, list of numbers or ``None`` for a Markdown cell."""
    if x is None:
        return "—"
    if isinstance(x, (list, tuple)):
        return " / ".join(_fmt(v) for v in x)
    if isinstance(x, float):
        return f"{x:.4g}" if abs(x) < 1e-3 or abs(x) >= 1e4 else f"{x:.4f}".rstrip("0").rstrip(".")
    return str(x)


def comparison_table(data: dict[str, Any]) -> str:
    """Paper vs ours, one row per example."""
    rows = ["| example | system | paper arrival | ours | ours − paper | final distance | "
            "smallest margin (antitarget) | max dL/dt | steps L increased |",
            "|---|---|---|---|---|---|---|---|---|"]
    for name, s in data["examples"].items():
        key = min(s["min_margin"], key=s["min_margin"].get)
        rows.append(f"| {name} | {s['system']} | {_fmt(s['paper_arrival_time'])} | "
                    f"{_fmt(s['arrival_time'])} | {_fmt(s['arrival_minus_paper'])} | "
                    f"{_fmt(s['final_distance'])} | {_fmt(s['min_margin'][key])} "
                    f"({key}: {s['antitargets'][key]}) | {_fmt(s['max_dLdt'])} | "
                    f"{s['steps_L_increased']} |")
    return "\n".join(rows)


def _verdict(finding: dict[str, Any]) -> str:
    return "**confirmed**" if finding.get("confirmed") else "**refuted**"


def _findings_md(f: dict[str, Any]) -> list[str]:
    ex2, sat, gap = f["example2_below"], f["example3_saturation"], f["example4_gap"]
    zoh, link = f["zero_order_hold"], f["link_centre"]["examples"]
    paper2 = ex2["paper_initial_state"]
    sweep = ", ".join(f"x4(0) = {_fmt(r['x4_0'])}: {r['object1_passes_T2']}" for r in ex2["sweep_x4_0"])
    lines = [
        f"1. *{gap['spec']}* — {_verdict(gap)}: ours {_fmt(gap['ours'])}, paper {_fmt(gap['paper'])}, "
        f"gap {_fmt(gap['paper_minus_ours'])}; at the paper's time gripper 2 is "
        f"{_fmt(gap['distance_at_paper_time'])} m from its target centre.",
        f"2. *{ex2['spec']}* — {_verdict(ex2)}: with the paper's initial state object 1 passes "
        f"**{paper2['object1_passes_T2']}** T2; {paper2['first_to_arrive']} arrives first "
        f"(arrivals {_fmt(paper2['arrival_time'])}, entering the target disks at "
        f"{_fmt(paper2['enters_target_disk'])}). Sweep of object 1's initial upward speed: {sweep}.",
        f"3. *{sat['spec']}* — {_verdict(sat)}: max dL/dt = {_fmt(sat['max_dLdt'])} at "
        f"t = {_fmt(sat['time_of_max_dLdt'])}; dL/dt > 0 last at t = "
        f"{_fmt(sat['last_time_dLdt_positive'])} ({_fmt(sat['time_dLdt_positive'])} time units in all); "
        f"demanded accelerations at t = 0: "
        + ", ".join(f"{k} = {_fmt(v)}" for k, v in sat["demanded_acceleration_at_0"].items())
        + f" (limit {_fmt(sat['accel_limit'])}). Without saturation: arrivals "
        f"{_fmt(sat['without_saturation']['arrival_time'])}, max dL/dt = "
        f"{_fmt(sat['without_saturation']['max_dLdt'])}.",
        f"4. *{zoh['spec']}* — {_verdict(zoh)}: largest shift Example 1 "
        f"{_fmt(zoh['max_shift_example1'])}, arms {_fmt(zoh['max_shift_arms'])}. "
        + "; ".join(f"{n}: {_fmt(v['zero_order_hold'])} (shift {_fmt(v['shift'])})"
                    for n, v in zoh["examples"].items()) + ".",
        f"5. *{f['domain']['spec']}* — {_verdict(f['domain'])}: smallest barrier value per example "
        + ", ".join(f"{n} {_fmt(v)}" for n, v in f["domain"]["min_barrier"].items()) + ".",
        "6. *Link-disk centre* (an interpretation choice, docs/corrections.md#link-disk-centre; "
        "`paper` (x3 − r)/2 vs `link` (x3 + r)/2): "
        + "; ".join(f"{n}: paper {_fmt(v['paper'])}, link {_fmt(v['link'])}"
                    + (f" (shift {_fmt(v['link_minus_paper'])}, smallest margin "
                       f"{_fmt(v['link_min_margin'])})" if v.get("link") else f" ({v.get('error')})")
                    for n, v in link.items()) + ".",
    ]
    return lines


def _clearance_table(data: dict[str, Any]) -> str:
    rows = ["| example | clearance (length units; < 0 is a contact) |", "|---|---|"]
    for name, s in data["examples"].items():
        rows.append(f"| {name} | " + ", ".join(f"{k} {_fmt(v)}" for k, v in s["clearance"].items())
                    + " |")
    return "\n".join(rows)


def markdown(data: dict[str, Any]) -> str:
    """The ``reproduction.md`` report."""
    tm = data["timing"]
    figures = "\n".join(f"![{name}]({name})" for name in FIGURES)
    return "\n".join([
        "# Reproduction of Vanualailai, Ha & Nakagiri (1998)", "",
        f"- command: `{data['command']}`", f"- commit: `{data['commit']}`",
        f"- machine: {data['machine']}", f"- date: {data['date']}",
        f"- wall time of the four closed-loop simulations: {tm['simulations_s']:.3f} s "
        f"(plus {tm['jit_load_s']:.3f} s loading the numba kernels; analyses "
        f"{tm['analysis_s']:.3f} s; figures {tm['figures_s']:.3f} s)", "",
        "Closed-loop RK4 with the control recomputed in every stage "
        "(docs/corrections.md#per-stage-control). Arrival = first "
        "sample within the scenario's `arrival_tolerance` of the target centre (1.4 for the "
        "points, 0.001 m for the arms). dL/dt is grad L · f(s, u) with the applied control. "
        "Margins are signed distances outside each Liapunov antitarget (`System.margins`).", "",
        "## Paper vs ours", "", comparison_table(data), "",
        "## Real-geometry clearance (docs/corrections.md#real-geometry)", "",
        "From `findpath_env.geometry` (smallest over the trajectory; < 0 is a violation). Points: "
        "`collision` = centre distance − 2 · object radius, `target` = outside the other's target "
        "disk. Arms (capsules of the link radius around base→gripper): `base` gripper vs the other "
        "base disk, `segment` gripper vs the other arm's segment, `links` segment vs segment, then "
        "the extension (m), angular (rad/s) and linear (m/s) speed limits.", "", _clearance_table(data), "",
        "## Findings (docs/findings.md)", "", *_findings_md(data["findings"]), "",
        "## Figures", "", figures, "",
    ])


def readme_snippet(data: dict[str, Any], out: Path) -> str:
    """The table and one figure for the README."""
    return "\n".join([
        "| example | paper arrival | ours (closed-loop RK4) |", "|---|---|---|",
        *(f"| {n} | {_fmt(s['paper_arrival_time'])} | {_fmt(s['arrival_time'])} |"
          for n, s in data["examples"].items()), "",
        f"![Example 4, the arms at several instants]({Path(out).as_posix().rstrip('/')}/example4_arms.png)",
        "", f"Full report: [{Path(out).as_posix().rstrip('/')}/reproduction.md]"
        f"({Path(out).as_posix().rstrip('/')}/reproduction.md)", ""])


# ============================================================================ main
def simulate_all(progress) -> tuple[dict[str, Trajectory], float]:
    """The four closed-loop runs and the wall time of the four simulations (seconds)."""
    runs, wall = {}, 0.0
    for name in PAPER_EXAMPLES:
        sc = load_scenario(name)
        start = time.perf_counter()
        runs[name] = closed_loop(sc)
        wall += time.perf_counter() - start
        progress(f"simulated {name}")
    return runs, wall


def _progress_bar(total: int, enabled: bool):
    """A tqdm bar (or a no-op) and its update function ``step(description)``."""
    from tqdm import tqdm

    bar = tqdm(total=total, disable=not enabled, desc="reproduce", unit="step", leave=False)

    def step(description: str) -> None:
        bar.set_postfix_str(description)
        bar.update(1)

    return bar, step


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


def write_figures(rep: Reproduction, out: Path, prov: dict[str, str],
                  step: Callable[[str], None]) -> None:
    """Every figure of ``FIGURES``, with the provenance footer, atomically as PNG."""
    for name, draw in FIGURES.items():
        fig = draw(rep)
        stamp_provenance(fig, prov, fontsize=6)
        records.atomic_write_with(out / name, lambda tmp, f=fig: f.savefig(tmp, dpi=120, format="png"))
        step(name)


def run(args: argparse.Namespace) -> int:
    from agents.user_input import output_dir

    out = output_dir(args.out)
    prov = provenance(out)
    bar, step = _progress_bar(len(PAPER_EXAMPLES) * 2 + 5 + len(FIGURES),
                              not getattr(args, "no_progress", False))
    try:
        jit = warm_up()
        step("numba kernels loaded")
        runs, wall = simulate_all(step)
        start = time.perf_counter()
        rep = analyse(runs, step)
        timing = {"simulations_s": round(wall, 4), "jit_load_s": round(jit, 4),
                  "analysis_s": round(time.perf_counter() - start, 4)}
        data = {**prov, "timing": timing, **rep.data}
        rep.data.update(data)
        start = time.perf_counter()
        write_figures(rep, out, prov, step)
        timing["figures_s"] = round(time.perf_counter() - start, 4)
        records.atomic_write(out / "reproduction.json", json.dumps(data, indent=2) + "\n")
        records.atomic_write(out / "reproduction.md", markdown(data))
        records.atomic_write(out / "README_SNIPPET.md", readme_snippet(data, out))
        step("reports")
    finally:
        bar.close()
    print(f"findpath reproduce: four simulations in {wall:.3f} s; wrote {out}/reproduction.json, "
          f"reproduction.md, README_SNIPPET.md and {len(FIGURES)} figures")
    return 0
