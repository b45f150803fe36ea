r"""Classical RK4 for every system, written once, in the modes the project needs.

* **closed loop** — the control is recomputed from the state in every RK4 stage, as the paper
  integrates its examples;
* **zero-order hold** — a given control is held over the whole step, as an RL environment does;
* **steered** — the held part enters the control law itself (the systems' ``steered``: added to
  the accelerations the law demands, before the arms' speed barriers and saturation).

All are one formula: in every stage the control is ``clip(w * expert(s) + held, lo, hi)``, where
``held`` is what stays fixed over the step and ``w`` (argument ``expert_weight``) weighs the
expert recomputed in each stage: ``w = 1`` is the closed loop (``held`` is the residual on the
expert, zero for the pure expert; the envs' ``expert_in_the_loop`` mode) and ``w = 0`` the
zero-order hold (``held`` is the whole control). With infinite bounds and ``held = 0`` this is
exactly the paper's closed loop.

The stages work on 1-D arrays and a per-trajectory scratch ``work`` (:data:`WORK_ROWS` rows of
the state's length), with the system's maths (:class:`~findpath_env.systems.base.KernelMaths`)
inlined as closure constants: one source for every system and any number of objects. The same
functions run as plain Python on NumPy component arrays (:func:`rk4_step_numpy`, the reference)
and compiled by numba in :class:`Stepper` (serial for one state, ``prange`` over a batch); the two
are tested against each other.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
from numba import prange
from numba.extending import register_jitable

from findpath_env._numba import MATHS_STAMP, borrowed, cached_kernel
from findpath_env.systems import System, get_system
from findpath_env.systems.base import KernelMaths, jitable_as

#: rows of the stages' scratch ``work``: the expert's scratch, the control, k1..k4, the stage state
W_EXPERT, W_CONTROL, W_K1, W_K2, W_K3, W_K4, W_STAGE = range(7)
WORK_ROWS = 7
#: rows of a parallel batch that share one scratch
CHUNK = 64


@register_jitable
def clip_into(u, lo, hi):
    """``u_j = min(max(u_j, lo_j), hi_j)`` in place, NaN-propagating as NumPy."""
    for j in range(len(lo)):
        u[j] = np.minimum(np.maximum(u[j], lo[j]), hi[j])


def build(maths: KernelMaths) -> SimpleNamespace:
    """The RK4 stage functions of one system's maths and their numba kernels. The maths enter
    as closure constants, so numba inlines them and caches each build's kernels apart."""
    dynamics, expert, steered = maths.dynamics, maths.expert, maths.steered
    liapunov, gradient, barriers, margins = (maths.liapunov, maths.gradient, maths.barriers,
                                             maths.margins)
    target_distances, n_barriers = maths.target_distances, maths.n_barriers
    per_object = maths.object_state
    tag = maths.tag
    stamp = f"{tag}_{MATHS_STAMP}"  # the kernels carry it in their closure (findpath_env._numba)

    @jitable_as(tag)
    def stage_control(s, p, r, w, lo, hi, steer, work, u):
        """``clip(w * expert(s) + r, lo, hi)`` into ``u`` (``r``: the held part); the expert is
        not evaluated when ``w == 0``. ``steer != 0`` (with ``w != 0``): ``clip(steered(s, r),
        lo, hi)`` instead, ``r`` entering the control law itself."""
        if w != 0.0:
            if steer != 0.0:
                steered(s, p, r, work, u)
            else:
                expert(s, p, work, u)
                for j in range(len(lo)):
                    u[j] = w * u[j] + r[j]
        else:
            for j in range(len(lo)):
                u[j] = r[j]
        clip_into(u, lo, hi)

    @jitable_as(tag)
    def rk4_held(s, p, r, lo, hi, h, work, out):
        """:func:`rk4` under zero-order hold: ``clip(r)`` computed once, held in all stages.
        Kept apart from the law's stages: a function that merely contains a call of the control
        law costs more per call (measured), and the held path has five such calls per step."""
        m = len(s)
        u, st = work[W_CONTROL, :len(lo)], work[W_STAGE, :m]
        for j in range(len(lo)):
            u[j] = r[j]
        clip_into(u, lo, hi)
        # the stages in one loop rather than a stage function: LLVM does not inline calls that
        # pass arrays, and one call per stage is a visible share of a point-mass step
        dynamics(s, u, p, work[W_K1, :m])
        for q in range(1, 4):
            step = h if q == 3 else 0.5 * h
            before = work[W_K1 + q - 1, :m]
            for j in range(m):
                st[j] = s[j] + step * before[j]
            dynamics(st, u, p, work[W_K1 + q, :m])
        k1, k2, k3, k4 = work[W_K1, :m], work[W_K2, :m], work[W_K3, :m], work[W_K4, :m]
        c = h / 6.0
        for j in range(m):
            out[j] = s[j] + c * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j])

    @jitable_as(tag)
    def rk4(s, p, r, w, lo, hi, h, steer, work, out, first):
        """One RK4 step from ``s`` into ``out`` under the stage rule of :func:`stage_control`
        (``w = 0``: zero-order hold of ``clip(r)``). ``first`` receives the first stage's
        control (the control 'at' the start of the step)."""
        if w == 0.0:
            rk4_held(s, p, r, lo, hi, h, work, out)
            for j in range(len(lo)):
                first[j] = work[W_CONTROL, j]
            return
        m = len(s)
        # rows cut to the state's length: the maths read the number of objects from len(s)
        u, st, scratch = work[W_CONTROL, :len(lo)], work[W_STAGE, :m], work[W_EXPERT, :m]
        for q in range(4):  # stage q at st = s + step k_(q-1) (the state itself for q = 0)
            if q == 0:
                for j in range(m):  # a loop: numba's slice assignment checks for overlap
                    st[j] = s[j]
            else:
                step = h if q == 3 else 0.5 * h
                before = work[W_K1 + q - 1, :m]
                for j in range(m):
                    st[j] = s[j] + step * before[j]
            stage_control(st, p, r, w, lo, hi, steer, scratch, u)
            if q == 0:
                for j in range(len(lo)):
                    first[j] = u[j]
            dynamics(st, u, p, work[W_K1 + q, :m])
        k1, k2, k3, k4 = work[W_K1, :m], work[W_K2, :m], work[W_K3, :m], work[W_K4, :m]
        c = h / 6.0
        for j in range(m):
            out[j] = s[j] + c * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j])

    @cached_kernel(tag, parallel=True)
    def rk4_batch(states, params, held, w, lo, hi, h, steer, out_s, out_u):
        """One RK4 step of every row (``params``, ``held``, ``lo``, ``hi``: one row each)."""
        if len(stamp) == 0:
            return
        rows = states.shape[0]
        for c in prange((rows + CHUNK - 1) // CHUNK):  # one scratch per chunk of rows
            scratch = np.empty((WORK_ROWS, states.shape[1]))
            # borrowed: the row views and the stages' slices skip reference counting
            work = borrowed(scratch)
            st, pr, hd, lw, hg = (borrowed(states), borrowed(params), borrowed(held),
                                  borrowed(lo), borrowed(hi))
            os_, ou = borrowed(out_s), borrowed(out_u)
            for i in range(c * CHUNK, min(rows, (c + 1) * CHUNK)):
                rk4(st[i], pr[i], hd[i], w, lw[i], hg[i], h, steer, work, os_[i], ou[i])

    @cached_kernel(tag)
    def simulate(state, params, held, w, lo, hi, h, steer, out_s, out_u):
        """Integrate ``out_u.shape[0]`` steps; ``out_s[k]`` is the state at ``k h``."""
        if len(stamp) == 0:
            return
        work = np.empty((WORK_ROWS, state.size))
        out_s[0] = state
        for k in range(out_u.shape[0]):
            rk4(out_s[k], params, held, w, lo, hi, h, steer, work, out_s[k + 1], out_u[k])

    @cached_kernel(tag, parallel=True)
    def evaluate(states, params, controls, out):
        """Columns: L, dL/dt (under ``controls``), K target distances, nb barriers, nb margins."""
        if len(stamp) == 0:
            return
        m = states.shape[1]
        k = m // per_object
        nb = n_barriers(k)
        for i in prange(states.shape[0]):
            s = states[i]
            p = params[i]
            g = np.empty(m)
            f = np.empty(m)
            gradient(s, p, g)
            dynamics(s, controls[i], p, f)
            rate = 0.0
            for j in range(m):
                rate += g[j] * f[j]
            out[i, 0] = liapunov(s, p)
            out[i, 1] = rate
            target_distances(s, p, out[i, 2:2 + k])
            barriers(s, p, out[i, 2 + k:2 + k + nb])
            margins(s, p, out[i, 2 + k + nb:2 + k + 2 * nb])

    return SimpleNamespace(stage_control=stage_control, rk4=rk4, rk4_batch=rk4_batch,
                           simulate=simulate, evaluate=evaluate)


def _as_rows(a, n: int, width: int, name: str) -> np.ndarray:
    """``a`` broadcast to ``(n, width)`` float64 (a view where possible: no copy per call)."""
    a = np.asarray(a, dtype=np.float64)
    if a.shape[-1:] != (width,):
        raise ValueError(f"{name} must have shape ({width},) or ({n}, {width}), got {a.shape}")
    return np.broadcast_to(a, (n, width))


_BUILDS: dict[str, SimpleNamespace] = {}


def kernels(maths: KernelMaths) -> SimpleNamespace:
    """The compiled pieces of a system's maths (built once per ``maths.tag``): ``stage_control``
    and ``rk4`` (jitable, for other kernels to inline), ``rk4_batch``, ``simulate``,
    ``evaluate``."""
    if maths.tag not in _BUILDS:
        _BUILDS[maths.tag] = build(maths)
    return _BUILDS[maths.tag]


class Stepper:
    """numba-compiled RK4 for one system (a fixed-layout :class:`System` or its name, or an
    array interface with ``kernel_maths``, e.g. :class:`~findpath_env.systems.point_masses.npoint.NPointSystem`).

    ``expert_weight`` 1 is the closed loop (``held`` added to the expert in every stage: the
    residual), 0 the zero-order hold of ``held`` (the whole control). ``lo``/``hi`` bound the
    applied control (default unbounded). Parameters broadcast: ``params`` may be ``(P,)`` or
    ``(N, P)``, bounds ``(C,)`` or ``(N, C)``.
    """

    def __init__(self, system):
        self.system = get_system(system) if isinstance(system, str) else system
        self.maths: KernelMaths = self.system.kernel_maths
        self._k = kernels(self.maths)
        self.n_state = len(self.system.state_names)
        self.n_control = len(self.system.control_names)
        self.n_params = len(self.system.param_names)
        self.n_barriers = len(self.system.barrier_names)
        self.n_objects = self.n_state // self.maths.object_state

    def _controls(self, a, n: int, name: str) -> np.ndarray:
        return _as_rows(a, n, self.n_control, name)

    def step(self, states, params, held=None, expert_weight=1.0, lo=None, hi=None, h=0.01,
             steer=False):
        """One RK4 step of a batch ``states`` ``(N, S)``; returns ``(new_states, controls)``
        with the control applied in each first stage, ``(N, C)``."""
        states = np.ascontiguousarray(states, dtype=np.float64)
        if states.ndim != 2 or states.shape[1] != self.n_state:
            raise ValueError(f"states must have shape (N, {self.n_state}), got {states.shape}")
        n = states.shape[0]
        out_s = np.empty_like(states)
        out_u = np.empty((n, self.n_control))
        c = self.n_control
        self._k.rk4_batch(states, _as_rows(params, n, self.n_params, "params"),
                          self._controls(np.zeros(c) if held is None else held, n, "held"),
                          float(expert_weight),
                          self._controls(np.full(c, -np.inf) if lo is None else lo, n, "lo"),
                          self._controls(np.full(c, np.inf) if hi is None else hi, n, "hi"),
                          float(h), 1.0 if steer else 0.0, out_s, out_u)
        return out_s, out_u

    def step_one(self, state, params, held=None, expert_weight=1.0, lo=None, hi=None, h=0.01,
                 steer=False):
        """One RK4 step of a single state ``(S,)``: ``(new_state, control)``."""
        new, u = self.step(np.asarray(state, dtype=np.float64)[None], params, held,
                           expert_weight, lo, hi, h, steer)
        return new[0], u[0]

    def simulate(self, state, params, h, n_steps, held=None, expert_weight=1.0, lo=None,
                 hi=None, steer=False):
        """Trajectory of ``n_steps`` RK4 steps: states ``(n_steps + 1, S)`` at ``t = k h`` and
        the applied (first-stage) controls ``(n_steps, C)``."""
        c = self.n_control
        out_s = np.empty((int(n_steps) + 1, self.n_state))
        out_u = np.empty((int(n_steps), c))
        f64 = lambda a, default: np.ascontiguousarray(  # noqa: E731
            np.full(c, default) if a is None else a, dtype=np.float64)
        state = np.ascontiguousarray(state, dtype=np.float64)
        if state.shape != (self.n_state,):
            raise ValueError(f"state must have shape ({self.n_state},), got {state.shape}")
        self._k.simulate(state, _as_rows(params, 1, self.n_params, "params")[0],
                         f64(held, 0.0), float(expert_weight), f64(lo, -np.inf), f64(hi, np.inf),
                         float(h), 1.0 if steer else 0.0, out_s, out_u)
        return out_s, out_u

    def evaluate(self, states, params, controls) -> dict[str, np.ndarray]:
        """L, dL/dt under ``controls``, target distances ``(N, K)``, barriers and margins
        ``(N, nb)`` of a batch, in one compiled pass."""
        states = np.ascontiguousarray(states, dtype=np.float64)
        n, nb, k = states.shape[0], self.n_barriers, self.n_objects
        out = np.empty((n, 2 + k + 2 * nb))
        self._k.evaluate(states, _as_rows(params, n, self.n_params, "params"),
                         self._controls(controls, n, "controls"), out)
        return {
            "liapunov": out[:, 0], "liapunov_rate": out[:, 1],
            "target_distance": out[:, 2:2 + k], "barriers": out[:, 2 + k:2 + k + nb],
            "margins": out[:, 2 + k + nb:],
        }


def rk4_step_numpy(system: System | str, states, params, held=None, expert_weight=1.0,
                   lo=None, hi=None, h=0.01, steer=False):
    """Reference pure-NumPy RK4 step of ``(..., S)`` states: the same source as
    :class:`Stepper`, run by Python on component arrays ``(S, ...)``."""
    system = get_system(system) if isinstance(system, str) else system
    k = kernels(system.kernel_maths)
    s = np.moveaxis(np.asarray(states, dtype=np.float64), -1, 0)
    c = len(system.control_names)
    lead = s.shape[1:]
    comp = lambda a, default: np.moveaxis(np.broadcast_to(  # noqa: E731
        np.asarray(np.full(c, default) if a is None else a, dtype=np.float64), lead + (c,)), -1, 0)
    params = np.asarray(params, dtype=np.float64)
    p = np.moveaxis(np.broadcast_to(params, lead + params.shape[-1:]), -1, 0)
    work = np.empty((WORK_ROWS,) + s.shape)
    out, first = np.empty(s.shape), np.empty((c,) + lead)
    with np.errstate(all="ignore"):
        k.rk4(s, p, comp(held, 0.0), float(expert_weight), comp(lo, -np.inf),
                      comp(hi, np.inf), float(h), 1.0 if steer else 0.0, work, out, first)
    return np.moveaxis(out, 0, -1), np.moveaxis(first, 0, -1)


_STEPPERS: dict[str, Stepper] = {}


def get_stepper(system: System | str) -> Stepper:
    """The (shared) :class:`Stepper` of a fixed-layout system."""
    name = system if isinstance(system, str) else system.name
    if name not in _STEPPERS:
        _STEPPERS[name] = Stepper(name)
    return _STEPPERS[name]


__all__ = ["Stepper", "WORK_ROWS", "build", "clip_into", "get_stepper", "jitable_as",
           "kernels", "rk4_step_numpy"]
