"""The paper's examples simulated for ``findpath reproduce``: the closed loop (the control
recomputed in every RK4 stage), its zero-order-hold twin and the real-geometry clearances
along a run."""

from __future__ import annotations

import time
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from findpath_env import geometry
from findpath_env.integrate import get_stepper
from findpath_env.scenario import PAPER_EXAMPLES, Scenario, arrived, load_scenario
from findpath_env.systems import get_system

#: no control bound: the closed loop and its zero-order-hold twin apply the law as it is
_INF4 = np.full(4, np.inf)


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


