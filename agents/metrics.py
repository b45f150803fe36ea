r"""One metrics module for every policy: the expert, SB3 models and residual models alike.

Episodes are accumulated **streaming**, one vector-env step at a time, in per-row running sums
(:class:`EpisodeAccumulator`); only a handful of scalars per *finished* episode is kept
(:class:`EpisodeTable`), never the states. :func:`summarize` turns the table into rates and means,
each with a seeded 95 % percentile-bootstrap confidence interval over episodes.

Per step the accumulator takes, for ``N`` rows (sub-environments):

==================  ===========  =============================================================
``active``          ``(N,)``     rows that carry a real transition (False: autoreset, or a row
                                 past its episode quota)
``dt``              ``(N,)``     simulated time this step covered
``positions``       ``(N, dim K)`` the ``K`` objects / grippers after the step (``dim`` 2, or 3 in space), object ``k`` at
                                 ``dim k .. dim k + dim - 1`` (two objects: ``(P0, P1, Q0, Q1)``)
``target_distance`` ``(N, K)``   each object's distance to its own target centre
``target_radius``   ``(N, K)``   each target's radius ``rp`` ("away from the target" = outside)
``control``         ``(N, A)``   applied control in action units (physical control / bound)
``liapunov_rate``   ``(N,)``     dL/dt at the step
``clearance``       ``(N, K)``   margin to each antitarget type (``clearance_names``), < 0 inside
``reward``          ``(N,)``
``done``            ``(N,)``     the episode ended at this step (terminated or truncated)
``is_success``      ``(N,)``
``violation``       ``(N,)``     name of the violated antitarget type, ``""`` for none
``time``            ``(N,)``     simulated time after the step
==================  ===========  =============================================================

Outcomes are exclusive, in this order of precedence:

* **success** — the env reported ``is_success`` when the episode ended;
* **violation** — the episode was terminated by an antitarget violation (real geometry, joint or
  speed limit; ``collision`` counts only the geometric ones, see :func:`is_collision`);
* **trap** — not a success, no violation, and some object was *stalled away from its target*:
  its speed stayed below :attr:`TrapThresholds.speed` for at least
  :attr:`TrapThresholds.duration` time units while it was outside its target disk
  (distance to the centre > ``rp``). This is the Liapunov controller's open problem: a critical
  point of L other than the target (the damping drives the speed to zero there);
* **timeout** — truncated at the final time, still moving (slow, but not stalled).

Continuous metrics: time to target (time of the success, successes only), path length over
straight-line distance (``sum_k path_k / sum_k |start_k - target_k|``, successes only), minimum
clearance over the episode (overall and per antitarget type), control effort
``∫ sum_i (u_i / bound_i)^2 dt``, the share of steps with ``dL/dt > LIAPUNOV_RATE_TOL`` and the
return.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np

from findpath_env.systems import SPECS

#: outcome codes of :attr:`EpisodeTable.outcome`
OUTCOMES = ("success", "violation", "trap", "timeout")
SUCCESS, VIOLATION, TRAP, TIMEOUT = range(4)
#: dL/dt above this counts as an increase of L (absorbs round-off when the expert is at rest)
LIAPUNOV_RATE_TOL = 1e-9
#: violation names that are limits of the robot itself, not collisions
LIMIT_WORDS = ("limit", "speed", "extension", "joint", "bounds")


@dataclass(frozen=True)
class TrapThresholds:
    """When an object counts as stalled away from its target (see the module docstring)."""

    speed: float  #: object / gripper speed below this (length units per time unit) ...
    duration: float  #: ... for at least this long (time units), outside its target disk


class _SpecThresholds(Mapping):
    """System name -> :class:`TrapThresholds`, read from the registered specs when asked (a
    system folder registered after this import has its thresholds too)."""

    def __getitem__(self, name: str) -> TrapThresholds:
        s = SPECS[name]
        return TrapThresholds(speed=s.trap_speed, duration=s.trap_duration)

    def __iter__(self):
        return iter(SPECS)

    def __len__(self) -> int:
        return len(SPECS)


#: Per system: its spec's ``trap_speed`` and ``trap_duration`` (the reasons are given there)
TRAP_THRESHOLDS: Mapping[str, TrapThresholds] = _SpecThresholds()


def is_collision(name: str) -> bool:
    """Whether a violation name is a geometric collision (not a joint or speed limit)."""
    low = name.lower()
    return bool(name) and not any(word in low for word in LIMIT_WORDS)


@dataclass
class EpisodeTable:
    """Scalars of finished episodes, one entry per episode (arrays of length ``E``)."""

    outcome: np.ndarray  #: (E,) int, index into OUTCOMES
    violation: np.ndarray  #: (E,) str, "" when none
    time: np.ndarray  #: (E,) simulated time at the end
    path_ratio: np.ndarray  #: (E,) path length / straight-line distance
    min_clearance: np.ndarray  #: (E, K) per antitarget type
    control_effort: np.ndarray  #: (E,)
    liapunov_increase: np.ndarray  #: (E,) share of steps with dL/dt > tol
    ret: np.ndarray  #: (E,) return
    steps: np.ndarray  #: (E,) int
    row: np.ndarray  #: (E,) int, the vector-env row (sub-env) the episode ran in
    clearance_names: tuple[str, ...] = ()

    def __len__(self) -> int:
        return len(self.outcome)

    @classmethod
    def concatenate(cls, tables: Sequence["EpisodeTable"]) -> "EpisodeTable":
        """One table of all episodes of ``tables`` (same clearance names)."""
        if not tables:
            raise ValueError("no episode tables to concatenate")
        names = tables[0].clearance_names
        if any(t.clearance_names != names for t in tables):
            raise ValueError("episode tables have different clearance names")
        fields = [f for f in cls.__dataclass_fields__ if f != "clearance_names"]
        return cls(**{f: np.concatenate([getattr(t, f) for t in tables]) for f in fields},
                   clearance_names=names)


class EpisodeAccumulator:
    """Streaming per-row running sums over a vector env; see the module docstring for inputs."""

    def __init__(self, n_rows: int, clearance_names: Sequence[str], trap: TrapThresholds,
                 num_objects: int = 2, dim: int = 2):
        self.n = int(n_rows)
        self.dim = int(dim)  # position components per object (3 for point masses in space)
        self.names = tuple(clearance_names)
        self.trap = trap
        self.num_objects = objects = int(num_objects)
        k = len(self.names)
        self._prev = np.zeros((self.n, self.dim * objects))
        self._straight = np.zeros((self.n, objects))
        self._path = np.zeros((self.n, objects))
        self._stall = np.zeros((self.n, objects))
        self._trapped = np.zeros(self.n, dtype=bool)
        self._clear = np.full((self.n, k), np.inf)
        self._effort = np.zeros(self.n)
        self._rising = np.zeros(self.n)
        self._ret = np.zeros(self.n)
        self._steps = np.zeros(self.n, dtype=np.int64)
        self._done: list[dict[str, np.ndarray]] = []

    def begin(self, rows: np.ndarray, positions: np.ndarray, target_distance: np.ndarray) -> None:
        """Start episodes on the boolean ``rows`` ``(N,)`` at ``positions`` ``(N, dim K)``."""
        rows = np.asarray(rows, dtype=bool)
        self._prev[rows] = positions[rows]
        self._straight[rows] = target_distance[rows]
        for a in (self._path, self._stall, self._effort, self._rising, self._ret, self._steps):
            a[rows] = 0
        self._trapped[rows] = False
        self._clear[rows] = np.inf

    def update(self, *, active, dt, positions, target_distance, target_radius, control,
               liapunov_rate, clearance, reward, done, is_success, violation, time) -> int:
        """Add one step; returns the number of episodes that finished in it."""
        a = np.asarray(active, dtype=bool)
        rows = slice(None) if a.all() else a  # basic slicing (no copies) in the common case
        dt = np.broadcast_to(np.asarray(dt, dtype=np.float64), (self.n,))[rows]
        pos = positions[rows]
        prev = self._prev[rows]
        d = self.dim
        step = np.hypot(pos[:, 0::d] - prev[:, 0::d], pos[:, 1::d] - prev[:, 1::d])  # (n, K)
        for c in range(2, d):  # space: |(x, y, z)| = hypot(hypot(x, y), z)
            step = np.hypot(step, pos[:, c::d] - prev[:, c::d])
        self._path[rows] += step
        speed = step / np.where(dt > 0, dt, np.inf)[:, None]
        stalled = (speed < self.trap.speed) & (target_distance[rows] > target_radius[rows])
        stall = np.where(stalled, self._stall[rows] + dt[:, None], 0.0)
        self._stall[rows] = stall
        self._trapped[rows] |= np.any(stall >= self.trap.duration - 1e-12, axis=1)
        self._prev[rows] = pos
        self._clear[rows] = np.minimum(self._clear[rows], clearance[rows])
        self._effort[rows] += np.einsum("ij,ij->i", control[rows], control[rows]) * dt
        self._rising[rows] += liapunov_rate[rows] > LIAPUNOV_RATE_TOL
        self._ret[rows] += reward[rows]
        self._steps[rows] += 1
        end = a & np.asarray(done, dtype=bool)
        if end.any():
            self._finish(end, np.asarray(is_success, dtype=bool), np.asarray(violation), time)
        return int(end.sum())

    def _finish(self, end, is_success, violation, time) -> None:
        viol = np.array([str(v) if v is not None else "" for v in violation[end]], dtype=object)
        success = is_success[end]
        outcome = np.where(success, SUCCESS, np.where(viol != "", VIOLATION,
                                                      np.where(self._trapped[end], TRAP, TIMEOUT)))
        straight = self._straight[end].sum(axis=1)
        self._done.append({
            "outcome": outcome.astype(np.int64),
            "violation": np.where(success, "", viol).astype(str),
            "time": np.asarray(time, dtype=np.float64)[end],
            "path_ratio": self._path[end].sum(axis=1) / np.where(straight > 0, straight, np.nan),
            "min_clearance": self._clear[end].copy(),
            "control_effort": self._effort[end].copy(),
            "liapunov_increase": self._rising[end] / np.maximum(self._steps[end], 1),
            "ret": self._ret[end].copy(),
            "steps": self._steps[end].copy(),
            "row": np.flatnonzero(end),
        })

    def table(self) -> EpisodeTable:
        """The finished episodes so far, in the order they finished."""
        if not self._done:
            k = len(self.names)
            empty = {f: np.zeros(0) for f in EpisodeTable.__dataclass_fields__
                     if f != "clearance_names"}
            empty.update(outcome=np.zeros(0, dtype=np.int64), violation=np.zeros(0, dtype=str),
                         min_clearance=np.zeros((0, k)), steps=np.zeros(0, dtype=np.int64),
                         row=np.zeros(0, dtype=np.int64))
            return EpisodeTable(**empty, clearance_names=self.names)
        return EpisodeTable(**{f: np.concatenate([d[f] for d in self._done]) for f in self._done[0]},
                            clearance_names=self.names)


# ---------------------------------------------------------------------- statistics
def bootstrap_ci(values: np.ndarray, rng: np.random.Generator, n_boot: int = 2000,
                 level: float = 0.95) -> tuple[float, float]:
    """Percentile bootstrap interval of the mean of ``values`` ``(E,)``; NaN-free input."""
    values = np.asarray(values, dtype=np.float64)
    if values.size == 0:
        return (float("nan"), float("nan"))
    idx = rng.integers(0, values.size, size=(n_boot, values.size))
    means = values[idx].mean(axis=1)
    tail = 100 * (1 - level) / 2
    lo, hi = np.percentile(means, [tail, 100 - tail])
    return (float(lo), float(hi))


def _stat(values, rng: np.random.Generator, n_boot: int) -> tuple[float | None, list | None]:
    values = np.asarray(values, dtype=np.float64)
    values = values[np.isfinite(values)]
    if values.size == 0:
        return None, None
    return float(values.mean()), list(bootstrap_ci(values, rng, n_boot))


def summarize(table: EpisodeTable, seed: int = 0, n_boot: int = 2000) -> dict:
    """Rates and means of ``table`` with 95 % bootstrap CIs (``<name>_ci``), seeded by ``seed``.

    Keys: ``episodes``, ``success_rate``, ``collision_rate``, ``violation_rate``,
    ``trap_rate``, ``timeout_rate``, ``time_to_target``, ``path_ratio``, ``min_clearance``,
    ``control_effort``, ``liapunov_increase_share``, ``return``, each followed by ``..._ci``;
    ``violation_rate_by_type`` / ``min_clearance_by_type`` (dicts by antitarget type, CIs in
    ``..._ci``). Time to target and path ratio are over successes only; None when undefined.
    """
    rng = np.random.default_rng(seed)
    out: dict = {"episodes": len(table)}
    success = table.outcome == SUCCESS

    def put(name: str, values) -> None:
        out[name], out[f"{name}_ci"] = _stat(values, rng, n_boot)

    put("success_rate", success)
    put("collision_rate", np.array([is_collision(v) for v in table.violation], dtype=float))
    put("violation_rate", table.outcome == VIOLATION)
    put("trap_rate", table.outcome == TRAP)
    put("timeout_rate", table.outcome == TIMEOUT)
    put("time_to_target", table.time[success])
    put("path_ratio", table.path_ratio[success])
    put("min_clearance", table.min_clearance.min(axis=1) if table.min_clearance.size else [])
    put("control_effort", table.control_effort)
    put("liapunov_increase_share", table.liapunov_increase)
    put("return", table.ret)
    types = sorted(set(table.violation) - {""})
    out["violation_rate_by_type"], out["violation_rate_by_type_ci"] = {}, {}
    for name in types:
        mean, ci = _stat(table.violation == name, rng, n_boot)
        out["violation_rate_by_type"][name], out["violation_rate_by_type_ci"][name] = mean, ci
    out["min_clearance_by_type"], out["min_clearance_by_type_ci"] = {}, {}
    for j, name in enumerate(table.clearance_names):
        mean, ci = _stat(table.min_clearance[:, j], rng, n_boot)
        out["min_clearance_by_type"][name], out["min_clearance_by_type_ci"][name] = mean, ci
    return out


def format_summary(summary: Mapping) -> str:
    """A few human-readable lines of a :func:`summarize` result."""
    def f(name: str, digits: int = 3) -> str:
        v, ci = summary.get(name), summary.get(f"{name}_ci")
        if v is None:
            return f"{name:24s} n/a"
        return f"{name:24s} {v:.{digits}f}  [{ci[0]:.{digits}f}, {ci[1]:.{digits}f}]"

    lines = [f"episodes                 {summary['episodes']}"]
    lines += [f(n) for n in ("success_rate", "collision_rate", "violation_rate", "trap_rate",
                             "timeout_rate", "time_to_target", "path_ratio", "min_clearance",
                             "control_effort", "liapunov_increase_share", "return")]
    for name, v in summary.get("violation_rate_by_type", {}).items():
        lines.append(f"  violation {name:14s} {v:.3f}")
    return "\n".join(lines)
