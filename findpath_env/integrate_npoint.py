r"""Closed-loop RK4 for N point masses (:mod:`findpath_env.systems.npoint`), compiled with numba.

The same classical RK4 as :mod:`findpath_env.integrate`, stage for stage: in every stage the
control is the Liapunov law clipped to ``[lo, hi]`` (the environments' expert-in-the-loop mode
with a zero residual; infinite bounds are the paper's closed loop), and the new state is
``s + h/6 (k1 + 2 k2 + 2 k3 + k4)`` with the stage states ``s + (h/2) k1``, ``s + (h/2) k2``,
``s + h k3``. For N = 2 it equals :meth:`findpath_env.integrate.Stepper.simulate` of the
two-point system bit for bit (``tests/test_npoint.py``).

The state has ``4N`` components, so the stages work on 1-D arrays (a scratch ``(7, 4N)`` array
per trajectory) rather than on the fixed-length tuples of the two-object kernels.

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

from findpath_env._numba import MATHS_STAMP
from findpath_env.geometry import point_distance, point_segment_distance
from findpath_env.systems import npoint
from findpath_env.systems.npoint import (
    NPointSystem, check_num_objects, dynamics_into, expert_control_into, n_params,
)

#: outcome codes of :func:`rollouts` (those of :data:`agents.metrics.OUTCOMES`)
OUTCOMES = ("success", "violation", "trap", "timeout")
SUCCESS, VIOLATION, TRAP, TIMEOUT = range(4)
#: violation codes of :func:`rollouts`
VIOLATIONS = npoint.TASK_CLEARANCES + ("non_finite",)
#: columns of :func:`rollouts`' output: outcome, violation code (-1: none), end time, RK4 steps,
#: objects inside their own target disk at the end
O_OUTCOME, O_VIOLATION, O_TIME, O_STEPS, O_HOME = range(5)
N_OUT = 5


@register_jitable
def stage_control(s, p, r, w, lo, hi, grad, u):
    """``clip(w * expert(s) + r, lo, hi)`` into ``u`` (``integrate.py``'s stage rule; ``r = None``:
    ``clip(expert(s), lo, hi)``, the closed loop); NaN-propagating as NumPy. ``grad`` is scratch."""
    if r is None:
        expert_control_into(s, p, grad, u)
        for j in range(len(lo)):
            u[j] = np.minimum(np.maximum(u[j], lo[j]), hi[j])
    elif w != 0.0:
        expert_control_into(s, p, grad, u)
        for j in range(len(lo)):
            u[j] = np.minimum(np.maximum(w * u[j] + r[j], lo[j]), hi[j])
    else:
        for j in range(len(lo)):
            u[j] = np.minimum(np.maximum(r[j], lo[j]), hi[j])


@register_jitable
def _stage(s, p, r, w, lo, hi, h, k, grad, u, st, out):
    """``out = f(st, u)`` for ``st = s + h k`` (``k = None``: ``st = s``), ``u`` the stage rule
    at ``st``."""
    if k is None:
        for j in range(len(s)):  # a loop: numba's slice assignment checks for overlap and copies
            st[j] = s[j]
    else:
        for j in range(len(s)):
            st[j] = s[j] + h * k[j]
    stage_control(st, p, r, w, lo, hi, grad, u)
    dynamics_into(st, u, out)


@register_jitable
def _held_stage(s, h, k, u, st, out):
    """``out = f(s + h k, u)`` for a held control ``u`` (``k = None``: at ``s``)."""
    if k is None:
        dynamics_into(s, u, out)
    else:
        for j in range(len(s)):
            st[j] = s[j] + h * k[j]
        dynamics_into(st, u, out)


@register_jitable
def _rk4_held(s, r, lo, hi, h, work, out):
    """:func:`rk4` under zero-order hold. Kept apart from the law's stages: a function that
    merely contains a call of the control law costs about 0.1 us more per call (measured), and
    the held path has five such calls per step."""
    u, k1, k2, k3, k4, st = work[1], work[2], work[3], work[4], work[5], work[6]
    for j in range(len(lo)):
        u[j] = np.minimum(np.maximum(r[j], lo[j]), hi[j])
    _held_stage(s, 0.0, None, u, st, k1)
    _held_stage(s, 0.5 * h, k1, u, st, k2)
    _held_stage(s, 0.5 * h, k2, u, st, k3)
    _held_stage(s, h, k3, u, st, k4)
    c = h / 6.0
    for j in range(len(s)):
        out[j] = s[j] + c * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j])


@register_jitable
def rk4(s, p, r, w, lo, hi, h, work, out, first=None):
    """One RK4 step from ``s`` (``4N``) into ``out`` under the stage rule of
    :func:`stage_control` (``w = 0``: zero-order hold of ``clip(r)``, computed once, as
    :mod:`findpath_env.integrate` does); ``work`` is ``(7, 4N)`` scratch (rows: gradient, control,
    k1..k4, stage state); under zero-order hold ``work[1]`` keeps the held control. ``first``
    ``(2N,)``, if given, receives the first stage's control (the control at ``s``, which the
    two-object ``rk4`` returns; under zero-order hold it is ``work[1]``, and ``first`` is not
    written)."""
    if r is not None and w == 0.0:
        _rk4_held(s, r, lo, hi, h, work, out)
        return
    grad, u, k1, k2, k3, k4, st = work[0], work[1], work[2], work[3], work[4], work[5], work[6]
    _stage(s, p, r, w, lo, hi, 0.0, None, grad, u, st, k1)
    if first is not None:  # pruned at compile time when None
        for j in range(len(lo)):
            first[j] = u[j]
    _stage(s, p, r, w, lo, hi, 0.5 * h, k1, grad, u, st, k2)
    _stage(s, p, r, w, lo, hi, 0.5 * h, k2, grad, u, st, k3)
    _stage(s, p, r, w, lo, hi, h, k3, grad, u, st, k4)
    c = h / 6.0
    for j in range(len(s)):
        out[j] = s[j] + c * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j])


@register_jitable
def rk4_closed_loop(s, p, lo, hi, h, work, out):
    """One closed-loop RK4 step from ``s`` (``4N``) into ``out``: :func:`rk4` with the law
    clipped to ``[lo, hi]`` in every stage; ``work`` is ``(7, 4N)`` scratch."""
    rk4(s, p, None, 1.0, lo, hi, h, work, out, None)


@register_jitable
def clearances(s_old, s, p, radius, arena_radius):
    """``(collision, target, out_of_bounds)`` at ``s`` (collision swept from ``s_old``; pass
    ``s_old = s`` for a state without a previous one). For N = 2 these are the two-point task's
    clearances bit for bit (:mod:`findpath_env.envs.task`)."""
    n = len(s) // 4
    collision = np.inf
    target = np.inf
    mx = 0.0
    my = 0.0
    for i in range(n):
        mx += p[2 * i]
        my += p[2 * i + 1]
    mx /= n
    my /= n
    far = 0.0
    for i in range(n):
        xi, yi = s[4 * i], s[4 * i + 2]
        far = max(far, ((xi - mx) ** 2 + (yi - my) ** 2) ** 0.5)
        for j in range(n):
            if j == i:
                continue
            d = ((xi - p[2 * j]) ** 2 + (yi - p[2 * j + 1]) ** 2) ** 0.5 - p[2 * n + j]
            target = min(target, d)
            if j > i:
                swept = point_segment_distance(
                    0.0, 0.0, s_old[4 * j] - s_old[4 * i], s_old[4 * j + 2] - s_old[4 * i + 2],
                    s[4 * j] - s[4 * i], s[4 * j + 2] - s[4 * i + 2]) - 2.0 * radius
                end = point_distance(xi, yi, s[4 * j], s[4 * j + 2]) - 2.0 * radius
                # the smaller of the end and the swept distance, as the two-point task takes them
                collision = min(collision, min(end, swept))
    return collision, target, arena_radius - far


def _build():
    """The kernels; the maths' source stamp in their closure keys numba's on-disk cache on the
    maths they inline (:mod:`findpath_env._numba`)."""
    tag = f"npoint_{MATHS_STAMP}"

    @njit(cache=True)
    def simulate(state, params, lo, hi, h, out):
        """``out.shape[0] - 1`` closed-loop steps; ``out[k]`` is the state at ``k h``."""
        if len(tag) == 0:
            return
        work = np.empty((7, state.size))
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
            work = np.empty((7, m))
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
                c = clearances(s_old, s, p, radius, arena_radius)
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
