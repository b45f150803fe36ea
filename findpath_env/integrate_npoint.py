r"""Whole closed-loop episodes of N point masses (:mod:`findpath_env.systems.point_masses.npoint`), compiled
with numba on the one RK4 (:mod:`findpath_env.integrate`): in every stage the control is the
Liapunov law clipped to ``[lo, hi]`` (the environments' expert-in-the-loop mode with a zero
residual; infinite bounds are the paper's closed loop). For N = 2 it equals
:meth:`findpath_env.integrate.Stepper.simulate` of the two-point system bit for bit
(``tests/test_npoint.py``).

:func:`rollouts` runs whole episodes and classifies each as the task and :mod:`agents.metrics`
do for two objects, after every RK4 step (violation, success) and every decision interval of
``frame_skip`` steps (trap):

* **violation** — the first negative clearance, in :data:`VIOLATIONS` order: ``collision`` (two
  discs of ``radius`` overlap; checked along the straight line between consecutive samples of
  their relative position, as the two-point task does), ``target`` (an object's centre inside
  another object's target), ``out_of_bounds`` (an object farther than ``arena_radius`` from the
  targets' centroid; for N = 2 the midpoint) or ``non_finite`` (the RK4 step left the floats;
  the last finite state is kept);
* **success** — no violation and every object within ``success_tolerance`` of its target centre
  and slower than ``success_speed``;
* **trap** — neither, and some object's mean speed over each decision interval stayed below
  ``trap_speed`` for at least ``trap_duration`` while outside its own target disk;
* **timeout** — none of these by ``n_steps``.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange
from numba.extending import register_jitable

from findpath_env import integrate
from findpath_env._numba import MATHS_STAMP
from findpath_env.systems.point_masses import npoint
from findpath_env.systems.point_masses.npoint import NPointSystem, check_num_objects, n_params

#: outcome codes of :func:`rollouts` (those of :data:`agents.metrics.OUTCOMES`)
OUTCOMES = ("success", "violation", "trap", "timeout")
SUCCESS, VIOLATION, TRAP, TIMEOUT = range(4)
#: violation codes of :func:`rollouts`
VIOLATIONS = npoint.TASK_CLEARANCES + ("non_finite",)
#: columns of :func:`rollouts`' output: outcome, violation code (-1: none), end time, RK4 steps,
#: objects inside their own target disk at the end
O_OUTCOME, O_VIOLATION, O_TIME, O_STEPS, O_HOME = range(5)
N_OUT = 5


_SIM = integrate.kernels(npoint.KERNEL_MATHS)
_rk4 = _SIM.rk4


@register_jitable
def rk4_closed_loop(s, p, lo, hi, h, work, out):
    """One closed-loop RK4 step from ``s`` (``4N``) into ``out``: the one RK4
    (:mod:`findpath_env.integrate`) with the law clipped to ``[lo, hi]`` in every stage and a
    zero residual; ``work`` is ``(WORK_ROWS + 2, 4N)`` scratch (the last two rows: the zero
    residual and the first stage's control)."""
    r, first = work[integrate.WORK_ROWS], work[integrate.WORK_ROWS + 1]
    for j in range(len(lo)):
        r[j] = 0.0
    _rk4(s, p, r[:len(lo)], 1.0, lo, hi, h, 0.0, work, out, first[:len(lo)])


clearances = npoint.clearances_into


def _build():
    """The kernels; the maths' source stamp in their closure keys numba's on-disk cache on the
    maths they inline (:mod:`findpath_env._numba`)."""
    tag = f"npoint_{MATHS_STAMP}"

    @njit(cache=True)
    def simulate(state, params, lo, hi, h, out):
        """``out.shape[0] - 1`` closed-loop steps; ``out[k]`` is the state at ``k h``."""
        if len(tag) == 0:
            return
        work = np.empty((integrate.WORK_ROWS + 2, state.size))
        out[0] = state
        for k in range(out.shape[0] - 1):
            rk4_closed_loop(out[k], params, lo, hi, h, work, out[k + 1])

    @njit(cache=True, parallel=True, error_model="numpy")
    def rollouts(states, params, lo, hi, h, n_steps, frame_skip, radius, arena_radius,
                 success_tolerance, success_speed, trap_speed, trap_duration, out):
        """One closed-loop episode per row of ``states`` ``(E, 4N)`` / ``params`` ``(E, P)``;
        ``out`` ``(E, N_OUT)`` gets the outcome (module docstring)."""
        if len(tag) == 0:
            return
        m = states.shape[1]
        n = m // 4
        for e in prange(states.shape[0]):
            p = params[e]
            s = states[e].copy()
            s_old = np.empty(m)
            new = np.empty(m)
            work = np.empty((integrate.WORK_ROWS + 2, m))
            clear = np.empty(3)
            prev = np.empty(2 * n)
            stall = np.zeros(n)
            for i in range(n):
                prev[2 * i], prev[2 * i + 1] = s[4 * i], s[4 * i + 2]
            trapped = False
            success = False
            code = -1
            step = 0
            sub = 0
            while True:
                s_old[:] = s
                rk4_closed_loop(s_old, p, lo, hi, h, work, new)
                finite = True
                for j in range(m):
                    finite = finite and np.isfinite(new[j])
                if finite:
                    s[:] = new
                step += 1
                sub += 1
                c = clearances(s_old, s, p, radius, arena_radius, clear)
                code = -1
                for j in range(3):
                    if code < 0 and c[j] < 0.0:
                        code = j
                if not finite:
                    code = 3
                success = code < 0
                for i in range(n):
                    speed = (s[4 * i + 1] ** 2 + s[4 * i + 3] ** 2) ** 0.5
                    dist = ((s[4 * i] - p[2 * i]) ** 2 + (s[4 * i + 2] - p[2 * i + 1]) ** 2) ** 0.5
                    success = success and dist < success_tolerance and speed < success_speed
                terminated = success or code >= 0
                truncated = not terminated and step >= n_steps
                if sub == frame_skip or terminated or truncated:  # one decision interval
                    dt = sub * h
                    for i in range(n):
                        x, y = s[4 * i], s[4 * i + 2]
                        moved = ((x - prev[2 * i]) ** 2 + (y - prev[2 * i + 1]) ** 2) ** 0.5
                        away = ((x - p[2 * i]) ** 2 + (y - p[2 * i + 1]) ** 2) ** 0.5 > p[2 * n + i]
                        stall[i] = stall[i] + dt if moved / dt < trap_speed and away else 0.0
                        trapped = trapped or stall[i] >= trap_duration - 1e-12
                        prev[2 * i], prev[2 * i + 1] = x, y
                    sub = 0
                if terminated or truncated:
                    break
            out[e, O_OUTCOME] = SUCCESS if success else (VIOLATION if code >= 0 else
                                                         (TRAP if trapped else TIMEOUT))
            out[e, O_VIOLATION] = code
            out[e, O_TIME] = step * h
            out[e, O_STEPS] = step
            home = 0
            for i in range(n):
                home += ((s[4 * i] - p[2 * i]) ** 2 + (s[4 * i + 2] - p[2 * i + 1]) ** 2) ** 0.5 \
                    < p[2 * n + i]
            out[e, O_HOME] = home

    return simulate, rollouts


_simulate, _rollouts = _build()


def _rows(a, n_rows: int, width: int, name: str, n: int) -> np.ndarray:
    a = np.asarray(a, dtype=np.float64)
    if a.ndim != 2 or a.shape != (n_rows, width):
        raise ValueError(f"{name} must have shape ({n_rows}, {width}) for num_objects={n}, "
                         f"got {a.shape}")
    return np.ascontiguousarray(a)


def _bounds(bound, n: int) -> tuple[np.ndarray, np.ndarray]:
    b = np.broadcast_to(np.asarray(bound, dtype=np.float64), (2 * n,))
    if not np.all(b > 0):
        raise ValueError(f"control bound must be > 0 (inf: unbounded), got {bound!r}")
    return np.ascontiguousarray(-b), np.ascontiguousarray(b)


def simulate(num_objects: int, state, params, h: float, n_steps: int, bound=np.inf) -> np.ndarray:
    """Closed-loop trajectory: states ``(n_steps + 1, 4N)`` at ``t = k h`` from ``state``
    ``(4N,)`` under the law clipped to ``[-bound, bound]`` (a number or ``(2N,)``)."""
    n = check_num_objects(num_objects)
    s, p = (np.ascontiguousarray(a, dtype=np.float64) for a in (state, params))
    for a, width, name in ((s, 4 * n, "state"), (p, n_params(n), "params")):
        if a.shape != (width,):
            raise ValueError(f"{name} must have shape ({width},) for num_objects={n}, got {a.shape}")
    lo, hi = _bounds(bound, n)
    out = np.empty((int(n_steps) + 1, 4 * n))
    _simulate(s, p, lo, hi, float(h), out)
    return out


def rollouts(num_objects: int, states, params, *, h: float, n_steps: int, frame_skip: int,
             bound, radius: float, arena_radius: float, success_tolerance: float,
             success_speed: float, trap_speed: float, trap_duration: float) -> np.ndarray:
    """Closed-loop episodes from ``states`` ``(E, 4N)`` with ``params`` ``(E, P)``: an
    ``(E, N_OUT)`` array (columns ``O_OUTCOME``, ``O_VIOLATION``, ``O_TIME``, ``O_STEPS``, ``O_HOME``).
    Rows are independent, so the result does not depend on numba's thread count."""
    n = check_num_objects(num_objects)
    states = np.asarray(states)
    e = states.shape[0] if states.ndim == 2 else 0
    s = _rows(states, e, 4 * n, "states", n)
    p = _rows(params, e, n_params(n), "params", n)
    lo, hi = _bounds(bound, n)
    out = np.empty((e, N_OUT))
    _rollouts(s, p, lo, hi, float(h), int(n_steps), int(frame_skip), float(radius),
              float(arena_radius), float(success_tolerance), float(success_speed),
              float(trap_speed), float(trap_duration), out)
    return out


__all__ = ["NPointSystem", "OUTCOMES", "VIOLATIONS", "rk4_closed_loop", "rollouts", "simulate"]
