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
from numba import prange
from numba.extending import register_jitable

from findpath_env import integrate
from findpath_env._numba import MATHS_STAMP, cached_kernel
from findpath_env.systems.point_masses import npoint
from findpath_env.systems.point_masses.npoint import NPointSystem, check_dim, check_num_objects, n_params

#: outcome codes of :func:`rollouts` (those of :data:`agents.metrics.OUTCOMES`)
OUTCOMES = ("success", "violation", "trap", "timeout")
SUCCESS, VIOLATION, TRAP, TIMEOUT = range(4)
#: violation codes of :func:`rollouts`
VIOLATIONS = npoint.TASK_CLEARANCES + ("non_finite",)
#: columns of :func:`rollouts`' output: outcome, violation code (-1: none), end time, RK4 steps,
#: objects inside their own target disk at the end
O_OUTCOME, O_VIOLATION, O_TIME, O_STEPS, O_HOME = range(5)
N_OUT = 5


def _build(maths):
    """The kernels of one dimension's maths (``maths.object_control`` components per position,
    a closure constant); the maths' source stamp in their closure keys numba's on-disk cache on
    the maths they inline (:mod:`findpath_env._numba`). Sums over components start from the
    first and add the others in order: in the plane the operations of the planar source."""
    _rk4 = integrate.kernels(maths).rk4
    clearances = maths.clearances
    D = maths.object_control
    W = maths.object_state
    tag = f"{maths.tag}_{MATHS_STAMP}"

    @integrate.jitable_as(maths.tag)
    def rk4_closed_loop(s, p, lo, hi, h, work, out):
        """One closed-loop RK4 step from ``s`` into ``out``: the one RK4
        (:mod:`findpath_env.integrate`) with the law clipped to ``[lo, hi]`` in every stage and
        a zero residual; ``work`` is ``(WORK_ROWS + 2, len(s))`` scratch (the last two rows: the
        zero residual and the first stage's control)."""
        r, first = work[integrate.WORK_ROWS], work[integrate.WORK_ROWS + 1]
        for j in range(len(lo)):
            r[j] = 0.0
        _rk4(s, p, r[:len(lo)], 1.0, lo, hi, h, 0.0, work, out, first[:len(lo)])

    @register_jitable
    def gap(s, p, i):
        """``|x_i - p_i|``."""
        acc = (s[W * i] - p[D * i]) ** 2
        for c in range(1, D):
            acc = acc + (s[W * i + 2 * c] - p[D * i + c]) ** 2
        return acc ** 0.5

    @cached_kernel(maths.tag)
    def simulate(state, params, lo, hi, h, out):
        """``out.shape[0] - 1`` closed-loop steps; ``out[k]`` is the state at ``k h``."""
        if len(tag) == 0:
            return
        work = np.empty((integrate.WORK_ROWS + 2, state.size))
        out[0] = state
        for k in range(out.shape[0] - 1):
            rk4_closed_loop(out[k], params, lo, hi, h, work, out[k + 1])

    @cached_kernel(maths.tag, parallel=True, error_model="numpy")
    def rollouts(states, params, lo, hi, h, n_steps, frame_skip, radius, arena_radius,
                 success_tolerance, success_speed, trap_speed, trap_duration, out):
        """One closed-loop episode per row of ``states`` ``(E, 2 dim N)`` / ``params``
        ``(E, P)``; ``out`` ``(E, N_OUT)`` gets the outcome (module docstring)."""
        if len(tag) == 0:
            return
        m = states.shape[1]
        n = m // W
        for e in prange(states.shape[0]):
            p = params[e]
            s = states[e].copy()
            s_old = np.empty(m)
            new = np.empty(m)
            work = np.empty((integrate.WORK_ROWS + 2, m))
            clear = np.empty(3)
            prev = np.empty(D * n)
            stall = np.zeros(n)
            for i in range(n):
                for c in range(D):
                    prev[D * i + c] = s[W * i + 2 * c]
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
                    speed = s[W * i + 1] ** 2
                    for k in range(1, D):
                        speed = speed + s[W * i + 2 * k + 1] ** 2
                    speed = speed ** 0.5
                    success = success and gap(s, p, i) < success_tolerance and speed < success_speed
                terminated = success or code >= 0
                truncated = not terminated and step >= n_steps
                if sub == frame_skip or terminated or truncated:  # one decision interval
                    dt = sub * h
                    for i in range(n):
                        moved = (s[W * i] - prev[D * i]) ** 2
                        for k in range(1, D):
                            moved = moved + (s[W * i + 2 * k] - prev[D * i + k]) ** 2
                        moved = moved ** 0.5
                        away = gap(s, p, i) > p[D * n + i]
                        stall[i] = stall[i] + dt if moved / dt < trap_speed and away else 0.0
                        trapped = trapped or stall[i] >= trap_duration - 1e-12
                        for k in range(D):
                            prev[D * i + k] = s[W * i + 2 * k]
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
                home += gap(s, p, i) < p[D * n + i]
            out[e, O_HOME] = home

    return rk4_closed_loop, simulate, rollouts


_KERNELS = {dim: _build(npoint.KERNEL_MATHS_BY_DIM[dim]) for dim in npoint.DIMS}
#: the planar closed-loop step (jitable), for other kernels and the tests
rk4_closed_loop = _KERNELS[2][0]


def _rows(a, n_rows: int, width: int, name: str, n: int) -> np.ndarray:
    a = np.asarray(a, dtype=np.float64)
    if a.ndim != 2 or a.shape != (n_rows, width):
        raise ValueError(f"{name} must have shape ({n_rows}, {width}) for num_objects={n}, "
                         f"got {a.shape}")
    return np.ascontiguousarray(a)


def _bounds(bound, width: int) -> tuple[np.ndarray, np.ndarray]:
    b = np.broadcast_to(np.asarray(bound, dtype=np.float64), (width,))
    if not np.all(b > 0):
        raise ValueError(f"control bound must be > 0 (inf: unbounded), got {bound!r}")
    return np.ascontiguousarray(-b), np.ascontiguousarray(b)


def simulate(num_objects: int, state, params, h: float, n_steps: int, bound=np.inf,
             dim: int = 2) -> np.ndarray:
    """Closed-loop trajectory: states ``(n_steps + 1, 2 dim N)`` at ``t = k h`` from ``state``
    ``(2 dim N,)`` under the law clipped to ``[-bound, bound]`` (a number or ``(dim N,)``)."""
    n, dim = check_num_objects(num_objects), check_dim(dim)
    s, p = (np.ascontiguousarray(a, dtype=np.float64) for a in (state, params))
    for a, width, name in ((s, 2 * dim * n, "state"), (p, n_params(n, dim), "params")):
        if a.shape != (width,):
            where = f"num_objects={n}" + (f", dim={dim}" if dim != 2 else "")
            raise ValueError(f"{name} must have shape ({width},) for {where}, got {a.shape}")
    lo, hi = _bounds(bound, dim * n)
    out = np.empty((int(n_steps) + 1, 2 * dim * n))
    _KERNELS[dim][1](s, p, lo, hi, float(h), out)
    return out


def rollouts(num_objects: int, states, params, *, h: float, n_steps: int, frame_skip: int,
             bound, radius: float, arena_radius: float, success_tolerance: float,
             success_speed: float, trap_speed: float, trap_duration: float,
             dim: int = 2) -> np.ndarray:
    """Closed-loop episodes (in ``dim`` dimensions) from ``states`` ``(E, 2 dim N)`` with ``params`` ``(E, P)``: an
    ``(E, N_OUT)`` array (columns ``O_OUTCOME``, ``O_VIOLATION``, ``O_TIME``, ``O_STEPS``, ``O_HOME``).
    Rows are independent, so the result does not depend on numba's thread count."""
    n, dim = check_num_objects(num_objects), check_dim(dim)
    states = np.asarray(states)
    e = states.shape[0] if states.ndim == 2 else 0
    s = _rows(states, e, 2 * dim * n, "states", n)
    p = _rows(params, e, n_params(n, dim), "params", n)
    lo, hi = _bounds(bound, dim * n)
    out = np.empty((e, N_OUT))
    _KERNELS[dim][2](s, p, lo, hi, float(h), int(n_steps), int(frame_skip), float(radius),
              float(arena_radius), float(success_tolerance), float(success_speed),
              float(trap_speed), float(trap_duration), out)
    return out


__all__ = ["NPointSystem", "OUTCOMES", "VIOLATIONS", "rk4_closed_loop", "rollouts", "simulate"]
