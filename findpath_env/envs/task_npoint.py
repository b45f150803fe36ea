r"""The task of N point masses (N = 2..8), written once for every N: the kernels of
``FindPathNPoint-v0`` (:mod:`findpath_env.envs.npoint`), its native vector env and
``n_point_v0``, compiled with numba from :mod:`findpath_env.systems.npoint` and
:mod:`findpath_env.integrate_npoint`.

It is :mod:`findpath_env.envs.task`'s transition for N objects, with the same pieces: the same
:class:`~findpath_env.envs.task.TaskConfig` vector (``C_*``), the same reward functions
(:func:`~findpath_env.envs.task.potential_floor`, ``distance_potential``,
``liapunov_potential``, ``shaping_term``, ``add_substep_reward``), the same decision interval
(``frame_skip`` RK4 steps, the first ending one ends it), the same stage rule
``clip(w expert(s) + residual_scale B a, -B, B)`` (plain mode: ``w = 0``, zero-order hold) and
the same order of checks after every RK4 step:

1. the action (``2N`` numbers) must be finite, else ``BAD_ACTION`` and the row is untouched;
2. one RK4 step (:func:`findpath_env.integrate_npoint.rk4`), a non-finite result keeps the last
   state and is the ``non_finite`` violation;
3. clearances (:func:`findpath_env.integrate_npoint.clearances`): ``collision`` (the closest
   pair of object discs, also swept between the samples), ``target`` (the deepest centre in
   another object's target), ``out_of_bounds`` (``arena_radius`` minus the farthest object's
   distance from the targets' centroid); the first negative one is the violation;
4. success: every object within ``success_tolerance`` of its centre, slower than
   ``success_speed``, no violation; arrival times as the two-object task;
5. reward ``w (gamma Phi(s') - Phi(s)) + bonus [success] - penalty [violation] - c sum_k
   |a_k|^2 / 4``, ``Phi`` of :mod:`findpath_env.envs.task` on the N-object Liapunov function (or
   the distances), floor at a violation.

For N = 2 every one of these performs the two-object kernel's floating-point operations in the
same order (the maths are bit-equal, :mod:`findpath_env.systems.npoint`), so ``FindPathNPoint-v0``
with two objects *is* ``FindPath2Point-v0`` on the same scenario, state and actions: the same
states, rewards, terminations and info, bit for bit (``tests/test_npoint_env.py``).

The state and the number of objects are 1-D arrays of length ``4N`` in the kernels (not the
two-object kernels' fixed tuples): one compiled kernel serves every N.

**Observation** (:func:`observation_names`): the N objects' *views* one after another. View
``k`` (``V = 6N - 2`` numbers) is what object ``k`` sees, its own block first::

    x_k - p_k, v_k                                 own position relative to own target, velocity
    for m = 1 .. N-1, j = (k + m) mod N:           the others, in cyclic order after k
        x_j - x_k, v_j - v_k, x_k - p_j            j relative to k (a moving antitarget), its
                                                   relative velocity, k relative to j's target

Every entry is a difference of positions or velocities, so the observation is translation
invariant, and view ``k`` alone determines the state up to a translation and every target
(:func:`decode_view`): each view is Markov, and so is their concatenation. Values are in the
arena's units (tens), clipped to ``[-1000, 1000]``; the cyclic order makes the views of a
symmetric scene the same function of the scene for every object (one shared policy).

**Output columns** (:func:`output_columns`): the fixed ones below, then per object its distance
to its target centre after the step (``dist``), speed, arrival time and control cost (``N`` each,
object order), the applied control (``control``, ``2N``: object ``k``'s at ``2k, 2k + 1``), then
the three clearances. The distances and the control are the two-object task's
``TARGET_DISTANCES`` and ``CONTROL`` for N objects (``output_columns(N).target_distances`` and
``.applied_control``): the control applied at the start of the step's decision interval in
action units (``u / control_bound``; plain mode: the held, clipped action; expert in the loop: the
first RK4 stage's ``clip(expert(s) + residual_scale B a, -B, B) / B``), 0 at a reset, so
consumers (``agents/evaluate.py``'s control effort) read it instead of recomputing it.
**Memory**: step count, the potential, the N arrival times.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
from numba import get_num_threads, njit, prange
from numba.extending import register_jitable

from findpath_env._numba import MATHS_STAMP, borrowed
from findpath_env.envs.task import (
    C_ARRIVAL_TOL, C_CONTROL_COST, C_DT, C_EXPERT_WEIGHT, C_FRAME_SKIP, C_LIAPUNOV_CAP,
    C_MAX_STEPS, C_OBS_LIMIT, C_POTENTIAL, C_RADIUS, C_ARENA_RADIUS, C_RESIDUAL_SCALE,
    C_SUCCESS_SPEED, C_SUCCESS_TOL, add_substep_reward, distance_potential, liapunov_potential,
    potential_floor, shaping_term,
)
from findpath_env.integrate_npoint import VIOLATIONS, clearances, rk4, stage_control
from findpath_env.systems.npoint import (
    NPointSystem, avoidance_radius_index, barriers_into, beta_index, check_num_objects,
    damping_index, dynamics_into, gradient_into, liapunov, n_params, target_radius_index,
)

NAME = "npoint"
#: the fixed columns of the step output; the per-object ones follow (:func:`output_columns`)
REWARD, SHAPING, COST, TERMINATED, TRUNCATED, SUCCESS, VIOLATION, TIME, LIAPUNOV, \
    LIAPUNOV_RATE, BAD_ACTION, SUBSTEPS = range(12)
FIXED_COLUMNS = 12
#: memory columns: step count, current potential, then the N arrival times
M_STEP, M_PHI = range(2)
M_ARRIVAL = 2
#: the task's clearances (:func:`findpath_env.integrate_npoint.clearances`) and violations
CLEARANCE_NAMES = VIOLATIONS[:3]
VIOLATION_NAMES = VIOLATIONS


def view_size(n: int) -> int:
    """Length of one object's view: ``4 + 6 (n - 1)``."""
    return 6 * n - 2


def observation_names(n: int) -> tuple[str, ...]:
    """Names of the ``n (6n - 2)`` observation entries (0-based objects, ``k`` the viewer)."""
    names = []
    for k in range(n):
        names += [f"x{k}-p{k}.x", f"x{k}-p{k}.y", f"v{k}.x", f"v{k}.y"]
        for m in range(1, n):
            j = (k + m) % n
            names += [f"x{j}-x{k}.x", f"x{j}-x{k}.y", f"v{j}-v{k}.x", f"v{j}-v{k}.y",
                      f"x{k}-p{j}.x", f"x{k}-p{j}.y"]
    return tuple(names)


def output_columns(n: int) -> SimpleNamespace:
    """First column of each per-object block (``dist``, ``speed``, ``arrival``, ``cost``: ``n``
    each; ``control``: ``2n``), of the clearances, and the row width ``width``; the slices
    ``target_distances`` (``n``) and ``applied_control`` (``2n``) are the two-object task's
    ``TARGET_DISTANCES`` and ``CONTROL`` (:mod:`findpath_env.envs.task`)."""
    base = FIXED_COLUMNS
    control, clearance = base + 4 * n, base + 6 * n
    return SimpleNamespace(dist=base, speed=base + n, arrival=base + 2 * n, cost=base + 3 * n,
                           control=control, clearance=clearance,
                           width=clearance + len(CLEARANCE_NAMES),
                           target_distances=slice(base, base + n),
                           applied_control=slice(control, control + 2 * n))


# ---------------------------------------------------------------------------- row pieces
@register_jitable
def _observe(s, p, lim, obs_row):
    """The N views (module docstring) of state ``s`` into ``obs_row``, clipped to ``[-lim, lim]``."""
    n = len(s) // 4
    size = 6 * n - 2
    for k in range(n):
        b = k * size
        xk, yk, vxk, vyk = s[4 * k], s[4 * k + 2], s[4 * k + 1], s[4 * k + 3]
        obs_row[b] = min(max(xk - p[2 * k], -lim), lim)
        obs_row[b + 1] = min(max(yk - p[2 * k + 1], -lim), lim)
        obs_row[b + 2] = min(max(vxk, -lim), lim)
        obs_row[b + 3] = min(max(vyk, -lim), lim)
        for m in range(1, n):
            j = (k + m) % n
            c = b + 4 + 6 * (m - 1)
            obs_row[c] = min(max(s[4 * j] - xk, -lim), lim)
            obs_row[c + 1] = min(max(s[4 * j + 2] - yk, -lim), lim)
            obs_row[c + 2] = min(max(s[4 * j + 1] - vxk, -lim), lim)
            obs_row[c + 3] = min(max(s[4 * j + 3] - vyk, -lim), lim)
            obs_row[c + 4] = min(max(xk - p[2 * j], -lim), lim)
            obs_row[c + 5] = min(max(yk - p[2 * j + 1], -lim), lim)


@register_jitable
def _check(i, s_old, s, p, cfg, memory, out):
    """The columns of row ``i`` that every RK4 step needs (L, distances, speeds, arrival times,
    clearances, the collision swept from ``s_old``); returns the violation code (-1: none) and
    ``L(s)``."""
    n = len(s) // 4
    L = liapunov(s, p)
    o = out[i]
    o[LIAPUNOV] = L if np.isfinite(L) else cfg[C_LIAPUNOV_CAP]
    t = memory[i, M_STEP] * cfg[C_DT]
    o[TIME] = t
    tol = cfg[C_ARRIVAL_TOL]
    dist, speed, arrival = FIXED_COLUMNS, FIXED_COLUMNS + n, FIXED_COLUMNS + 2 * n
    for k in range(n):
        d = ((s[4 * k] - p[2 * k]) ** 2 + (s[4 * k + 2] - p[2 * k + 1]) ** 2) ** 0.5
        o[dist + k] = d
        o[speed + k] = (s[4 * k + 1] * s[4 * k + 1] + s[4 * k + 3] * s[4 * k + 3]) ** 0.5
        if memory[i, M_ARRIVAL + k] == np.inf and d < tol:
            memory[i, M_ARRIVAL + k] = t
        o[arrival + k] = memory[i, M_ARRIVAL + k]
    c = clearances(s_old, s, p, cfg[C_RADIUS], cfg[C_ARENA_RADIUS])
    base = FIXED_COLUMNS + 6 * n
    code = -1
    for j in range(3):
        o[base + j] = c[j]
        if code < 0 and c[j] < 0.0:
            code = j
    return code, L


@register_jitable
def _observe_row(i, s, p, u, cfg, obs, out, work):
    """What only the decision's last state needs: the observation and ``dL/dt`` under ``u``, the
    control the stage rule gives at ``s`` (the two-object kernel writes the same values after
    every RK4 step; only the last ones are returned)."""
    _observe(s, p, cfg[C_OBS_LIMIT], obs[i])
    grad, f = work[0], work[2]
    gradient_into(s, p, grad)
    dynamics_into(s, u, f)
    rate = 0.0
    for j in range(len(s)):
        rate += grad[j] * f[j]
    out[i, LIAPUNOV_RATE] = rate if np.isfinite(rate) else 0.0


@register_jitable
def _potential(s, p, L, cfg, i, out, bar):
    """The configured potential at ``s`` (the distances are those ``_describe`` wrote; ``bar``
    is scratch for the ``2N(N-1)`` barriers)."""
    n = len(s) // 4
    if cfg[C_POTENTIAL] != 0.0:
        return distance_potential(out[i, FIXED_COLUMNS:FIXED_COLUMNS + n], cfg)
    barriers_into(s, p, bar)
    return liapunov_potential(bar, L, cfg)


@register_jitable
def _bounds(b, lo, hi):
    for j in range(len(b)):
        lo[j] = -b[j]
        hi[j] = b[j]


@register_jitable
def _reset_row(i, states, params, bound, cfg, memory, obs, out, work, bar):
    states, params, bound, cfg = borrowed(states), borrowed(params), borrowed(bound), borrowed(cfg)
    memory, obs, out, work, bar = borrowed(memory), borrowed(obs), borrowed(out), borrowed(work), borrowed(bar)
    s = states[i]
    p = params[i]
    n = len(s) // 4
    memory[i, M_STEP] = 0.0
    for k in range(n):
        memory[i, M_ARRIVAL + k] = np.inf
    lo, hi, r, u = work[7, :2 * n], work[8, :2 * n], work[9, :2 * n], work[10, :2 * n]
    _bounds(bound[i], lo, hi)
    for j in range(2 * n):
        r[j] = 0.0
    stage_control(s, p, r, cfg[C_EXPERT_WEIGHT], lo, hi, work[0], u)
    code, L = _check(i, s, s, p, cfg, memory, out)
    _observe_row(i, s, p, u, cfg, obs, out, work)
    memory[i, M_PHI] = _potential(s, p, L, cfg, i, out, bar)
    for j in range(VIOLATION):  # reward .. success: nothing happened yet
        out[i, j] = 0.0
    for k in range(n):
        out[i, FIXED_COLUMNS + 3 * n + k] = 0.0
    for j in range(2 * n):  # no control applied yet
        out[i, FIXED_COLUMNS + 4 * n + j] = 0.0
    out[i, VIOLATION] = -1.0
    out[i, BAD_ACTION] = 0.0
    out[i, SUBSTEPS] = 0.0


@register_jitable
def _step_row(i, states, params, actions, bound, cfg, memory, obs, out, work, bar):
    # borrowed: the row views and the calls below skip reference counting (findpath_env._numba)
    states, params, actions, bound = borrowed(states), borrowed(params), borrowed(actions), borrowed(bound)
    cfg, memory, obs, out = borrowed(cfg), borrowed(memory), borrowed(obs), borrowed(out)
    work, bar = borrowed(work), borrowed(bar)  # the scratch rows' views are taken in every stage
    a = actions[i]
    m = states.shape[1]
    n = m // 4
    for j in range(2 * n):
        if not np.isfinite(a[j]):
            out[i, BAD_ACTION] = 1.0
            return
    out[i, BAD_ACTION] = 0.0
    # work rows: 0-6 RK4 scratch, 7 lo, 8 hi, 9 residual, 10 control, 11 costs, 12 old, 13 new
    lo, hi, r, u = work[7, :2 * n], work[8, :2 * n], work[9, :2 * n], work[10, :2 * n]
    costs, s_old, new = work[11, :n], work[12, :m], work[13, :m]
    b = bound[i]
    _bounds(b, lo, hi)
    k = cfg[C_RESIDUAL_SCALE]
    c = 0.25 * cfg[C_CONTROL_COST]
    w = cfg[C_EXPERT_WEIGHT]
    control = FIXED_COLUMNS + 4 * n
    for q in range(n):
        ax = min(max(a[2 * q], -1.0), 1.0)
        ay = min(max(a[2 * q + 1], -1.0), 1.0)
        r[2 * q] = k * ax * b[2 * q]
        r[2 * q + 1] = k * ay * b[2 * q + 1]
        costs[q] = c * (ax * ax + ay * ay)  # per RK4 step: a held action costs k times over k steps
        if w == 0.0:  # the held action itself is the control in action units (u / B would round it)
            out[i, control + 2 * q], out[i, control + 2 * q + 1] = k * ax, k * ay
    s = states[i]
    p = params[i]
    floor = potential_floor(cfg)
    tol, vmax = cfg[C_SUCCESS_TOL], cfg[C_SUCCESS_SPEED]
    reward = shaping_sum = 0.0
    success = terminated = truncated = False
    code = -1
    n_sub = 0
    for _ in range(int(cfg[C_FRAME_SKIP])):
        for j in range(m):  # loops: numba's slice assignment checks for overlap and copies
            s_old[j] = s[j]
        rk4(s_old, p, r, w, lo, hi, cfg[C_DT], work, new, u)  # u: the first stage's control
        if n_sub == 0 and w != 0.0:  # the control at the decision's start, in action units
            for j in range(2 * n):
                out[i, control + j] = u[j] / b[j]
        finite = True
        for j in range(m):
            finite = finite and np.isfinite(new[j])
        if finite:
            for j in range(m):
                s[j] = new[j]
        memory[i, M_STEP] += 1.0
        n_sub += 1
        code, L = _check(i, s_old, s, p, cfg, memory, out)
        if not finite:
            code = len(VIOLATION_NAMES) - 1  # "non_finite", after the clearances
        # a violation ends the episode at the potential's floor (the two-object task's rule)
        phi = floor if code >= 0 else _potential(s, p, L, cfg, i, out, bar)
        shaping = shaping_term(phi, memory[i, M_PHI], cfg)
        memory[i, M_PHI] = phi
        shaping_sum += shaping
        success = code < 0
        for q in range(n):
            success = success and out[i, FIXED_COLUMNS + q] < tol and out[i, FIXED_COLUMNS + n + q] < vmax
        reward = add_substep_reward(reward, shaping, costs, success, code >= 0, cfg)
        terminated = success or code >= 0
        truncated = not terminated and memory[i, M_STEP] >= cfg[C_MAX_STEPS]
        if terminated or truncated:
            break
    if w != 0.0:  # the control rule at the last state (a held control stays as it is)
        stage_control(s, p, r, w, lo, hi, work[0], u)
    else:
        for j in range(2 * n):
            u[j] = work[1, j]
    _observe_row(i, s, p, u, cfg, obs, out, work)
    out[i, REWARD], out[i, SHAPING] = reward, shaping_sum
    total = 0.0
    for q in range(n):
        out[i, FIXED_COLUMNS + 3 * n + q] = n_sub * costs[q]
        total += n_sub * costs[q]
    out[i, COST] = total
    out[i, TERMINATED] = 1.0 if terminated else 0.0
    out[i, TRUNCATED] = 1.0 if truncated else 0.0
    out[i, SUCCESS] = 1.0 if success else 0.0
    out[i, VIOLATION] = code
    out[i, SUBSTEPS] = n_sub


#: rows of the per-row scratch ``work`` ``(WORK_ROWS, 4N)``: RK4's 7, bounds, residual, control,
#: costs, the previous and the new state
WORK_ROWS = 14


@register_jitable
def _scratch(m):
    """One row's scratch for ``m = 4N`` state components: ``work`` and the barriers."""
    n = m // 4
    return np.empty((WORK_ROWS, m)), np.empty(2 * n * (n - 1))


def _build() -> SimpleNamespace:
    """The kernels; the maths' source stamp in their closure keys numba's on-disk cache on the
    maths they inline (:mod:`findpath_env._numba`). error_model="numpy": a division by zero near
    an antitarget gives inf/NaN (caught by the non-finite guards) instead of raising."""
    tag = f"{NAME}_{MATHS_STAMP}"

    @njit(cache=True, error_model="numpy")
    def step_one(states, params, actions, bound, cfg, memory, obs, out):
        if len(tag) == 0:
            return
        work, bar = _scratch(states.shape[1])
        _step_row(0, states, params, actions, bound, cfg, memory, obs, out, work, bar)

    @njit(cache=True, parallel=True, error_model="numpy")
    def step_batch(states, params, actions, bound, cfg, memory, obs, out, active):
        if len(tag) == 0:
            return
        for i in prange(states.shape[0]):
            if active[i]:
                work, bar = _scratch(states.shape[1])
                _step_row(i, states, params, actions, bound, cfg, memory, obs, out, work, bar)

    @njit(cache=True, error_model="numpy")
    def step_rows(states, params, actions, bound, cfg, memory, obs, out, active):
        """``step_batch`` on the calling thread (bit for bit: rows are independent)."""
        if len(tag) == 0:
            return
        work, bar = _scratch(states.shape[1])
        for i in range(states.shape[0]):
            if active[i]:
                _step_row(i, states, params, actions, bound, cfg, memory, obs, out, work, bar)

    @njit(cache=True, error_model="numpy")
    def reset_rows(rows, states, params, bound, cfg, memory, obs, out):
        if len(tag) == 0:
            return
        work, bar = _scratch(states.shape[1])
        for i in rows:
            _reset_row(i, states, params, bound, cfg, memory, obs, out, work, bar)

    return SimpleNamespace(step_one=step_one, step_batch=step_batch, step_rows=step_rows,
                           reset_rows=reset_rows)


_KERNELS = _build()


class NPointTaskKernels:
    """The compiled N-point task for one ``num_objects`` and its buffers' shapes: the interface
    of :class:`findpath_env.envs.task.TaskKernels` (``step_one``, ``step_batch``,
    ``step_rows``, ``batch_stepper``, ``reset_rows``, ``buffers``), with ``states`` ``(R, 4N)``,
    ``params`` ``(R, 2N^2 + 4N)``, ``actions`` and ``bound`` ``(R, 2N)``, ``memory``
    ``(R, 2 + N)``, ``obs`` ``(R, N (6N - 2))`` float32, ``out`` ``(R, output_columns(N).width)``."""

    def __init__(self, num_objects: int):
        self.num_objects = n = check_num_objects(num_objects)
        self.system = NAME
        self.n_obs = n * view_size(n)
        self.n_params = n_params(n)
        self.clearance_names = CLEARANCE_NAMES
        self.violation_names = VIOLATION_NAMES
        self.columns = output_columns(n)
        self.n_out = self.columns.width
        k = _KERNELS
        self.step_one, self.step_batch, self.step_rows = k.step_one, k.step_batch, k.step_rows
        self.reset_rows = k.reset_rows

    def batch_stepper(self):
        """``step_batch`` with more than one numba thread, else ``step_rows``."""
        return self.step_batch if get_num_threads() > 1 else self.step_rows

    def buffers(self, rows: int, n_params_: int | None = None) -> SimpleNamespace:
        """Fresh zeroed buffers for ``rows`` rows."""
        n = self.num_objects
        return SimpleNamespace(
            states=np.zeros((rows, 4 * n)), params=np.zeros((rows, self.n_params)),
            actions=np.zeros((rows, 2 * n)), bound=np.zeros((rows, 2 * n)),
            memory=np.zeros((rows, M_ARRIVAL + n)),
            obs=np.zeros((rows, self.n_obs), dtype=np.float32), out=np.zeros((rows, self.n_out)),
        )


# ---------------------------------------------------------------------------- the expert
def relabelled_params(params: np.ndarray, order) -> np.ndarray:
    """``params`` ``(..., 2N^2 + 4N)`` with the objects renumbered: new object ``m`` is old
    object ``order[m]`` (targets, radii, every ``bT/bO`` pair and damping follow it)."""
    n = len(order)
    idx = np.empty(n_params(n), dtype=np.intp)
    for m, i in enumerate(order):
        idx[2 * m:2 * m + 2] = (2 * i, 2 * i + 1)
        idx[target_radius_index(n, m)] = target_radius_index(n, i)
        idx[avoidance_radius_index(n, m)] = avoidance_radius_index(n, i)
        for m2, j in enumerate(order):
            if m2 != m:
                idx[beta_index(n, m, m2)] = beta_index(n, i, j)
                idx[beta_index(n, m, m2) + 1] = beta_index(n, i, j) + 1
        idx[damping_index(n, m):damping_index(n, m) + 2] = damping_index(n, i) + np.arange(2)
    return np.asarray(params)[..., idx]


def decode_view(view: np.ndarray, base_params: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """States ``(..., 4N)`` and parameters ``(..., P)`` that reproduce one view ``(..., 6N - 2)``
    (object ``0`` of the result is the viewer, ``m`` the ``m``-th after it in cyclic order), in
    the frame with the viewer at the origin; ``base_params`` ``(P,)`` gives the fixed entries
    (already in that order), the targets are overwritten."""
    v = np.asarray(view, dtype=np.float64)
    n = (v.shape[-1] + 2) // 6
    params = np.broadcast_to(np.asarray(base_params, dtype=np.float64),
                             v.shape[:-1] + (n_params(n),)).copy()
    s = np.zeros(v.shape[:-1] + (4 * n,))
    params[..., 0:2] = -v[..., 0:2]          # p_0 = x_0 - (x_0 - p_0), x_0 = 0
    s[..., 1], s[..., 3] = v[..., 2], v[..., 3]
    for m in range(1, n):
        c = 4 + 6 * (m - 1)
        s[..., 4 * m], s[..., 4 * m + 2] = v[..., c], v[..., c + 1]
        s[..., 4 * m + 1] = v[..., c + 2] + v[..., 2]
        s[..., 4 * m + 3] = v[..., c + 3] + v[..., 3]
        params[..., 2 * m:2 * m + 2] = -v[..., c + 4:c + 6]
    return s, params


def _normalised(u: np.ndarray, control_bound: np.ndarray) -> np.ndarray:
    """``clip(u / B, -1, 1)`` float32, a non-finite control (only on an antitarget's boundary)
    pushed to the bound (as :func:`findpath_env.envs.task.expert_actions`)."""
    with np.errstate(all="ignore"):
        u = u / control_bound
    return np.clip(np.nan_to_num(u, nan=0.0, posinf=1.0, neginf=-1.0), -1.0, 1.0).astype(np.float32)


def expert_actions(central_obs: np.ndarray, base_params: np.ndarray,
                   control_bound: np.ndarray) -> np.ndarray:
    """Normalised centralised expert actions ``(..., 2N)`` float32 from observations
    ``(..., N (6N - 2))``: the Liapunov law on the state decoded from object 0's view."""
    n = NPointSystem(_objects_of(base_params)).num_objects
    s, p = decode_view(np.asarray(central_obs)[..., :view_size(n)], base_params)
    with np.errstate(all="ignore"):
        u = NPointSystem(n).expert_control(s, p)
    return _normalised(u, np.broadcast_to(control_bound, (2 * n,)))


def agent_expert_actions(view: np.ndarray, agent: int, base_params: np.ndarray,
                         control_bound: np.ndarray) -> np.ndarray:
    """Object ``agent``'s normalised expert action ``(..., 2)`` from its own view
    ``(..., 6N - 2)``: the law on the decoded, relabelled scene, object 0's part."""
    n = _objects_of(base_params)
    order = [(agent + m) % n for m in range(n)]
    s, p = decode_view(view, relabelled_params(base_params, order))
    with np.errstate(all="ignore"):
        u = NPointSystem(n).expert_control(s, p)[..., 0:2]
    return _normalised(u, np.asarray(control_bound)[2 * agent:2 * agent + 2])


def _objects_of(params: np.ndarray) -> int:
    """N from a parameter vector's length ``2N^2 + 4N``."""
    size = np.shape(params)[-1]
    n = int(round((-4 + (16 + 8 * size) ** 0.5) / 4))
    if n_params(n) != size:
        raise ValueError(f"params must have 2N^2 + 4N entries for some N in 2..8, got {size}")
    return n
