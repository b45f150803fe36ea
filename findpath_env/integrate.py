r"""Classical RK4 for both systems, in the two modes the project needs.

* **closed loop** — the control is recomputed from the state in every RK4 stage, as the paper
  integrates its examples;
* **zero-order hold** — a given control is held over the whole step, as an RL environment does.

Both are one formula: in every stage the control is ``clip(w * expert(s) + held, lo, hi)``, where
``held`` (4 numbers, argument ``held``) is what stays fixed over the step and ``w`` (argument
``expert_weight``) weighs the expert recomputed in each stage: ``w = 1`` is the closed loop
(``held`` is the residual on the expert, zero for the pure expert; the envs'
``expert_in_the_loop`` mode) and ``w = 0`` the zero-order hold (``held`` is the whole control).
With infinite bounds and ``held = 0`` this is exactly the paper's closed loop.

The stage functions are written once on component tuples (:mod:`findpath_env.systems`) and run
either as plain NumPy on ``(8, N)`` component arrays (:func:`rk4_step_numpy`, the reference) or
compiled by numba in :class:`Stepper` (serial for one state, ``prange`` over a batch). The two are
tested against each other.
"""

from __future__ import annotations

from types import ModuleType, SimpleNamespace

import numpy as np
from numba import njit, prange
from numba.extending import register_jitable

from findpath_env._numba import MATHS_STAMP
from findpath_env.systems import SYSTEMS, System, get_system


@register_jitable
def _clip4(u, lo, hi):
    """``(min(max(u_j, lo_j), hi_j))_j``, NaN-propagating as NumPy."""
    return (
        np.minimum(np.maximum(u[0], lo[0]), hi[0]),
        np.minimum(np.maximum(u[1], lo[1]), hi[1]),
        np.minimum(np.maximum(u[2], lo[2]), hi[2]),
        np.minimum(np.maximum(u[3], lo[3]), hi[3]),
    )


@register_jitable
def _axpy(s, h, k):
    return (
        s[0] + h * k[0], s[1] + h * k[1], s[2] + h * k[2], s[3] + h * k[3],
        s[4] + h * k[4], s[5] + h * k[5], s[6] + h * k[6], s[7] + h * k[7],
    )


def jitable_as(system: str):
    """``register_jitable`` under a per-system name that also carries the maths' source stamp
    (:data:`findpath_env._numba.MATHS_STAMP`). Kernels built by one factory for both systems
    would otherwise share their helpers' names, which numba uses to tell inlined helpers (and
    on-disk cache entries) apart; the stamp makes an edit of the maths invalidate the cache."""
    prefix = f"{system}_{MATHS_STAMP}"

    def decorate(fn):
        fn.__name__ = f"{prefix}_{fn.__name__}"
        fn.__qualname__ = f"{prefix}_{fn.__qualname__}"
        return register_jitable(fn)
    return decorate


def _compile(mod: ModuleType) -> SimpleNamespace:
    """The RK4 stage functions of one system module and their numba kernels. The system's maths
    enter as closure constants, so numba inlines them and caches each system's kernels."""
    expert_control, steered_control, dynamics = mod.expert_control, mod.steered_control, mod.dynamics
    liapunov, gradient, barriers = mod.liapunov, mod.gradient, mod.barriers
    margins, target_distance = mod.margins, mod.target_distance
    tag = mod.NAME
    stamp = f"{tag}_{MATHS_STAMP}"  # the other kernels carry it in their helpers' names

    @jitable_as(tag)
    def stage_control(s, p, r, w, lo, hi, steer):
        """``clip(w * expert(s) + r, lo, hi)`` (``r``: the held part); the expert is not
        evaluated when ``w == 0``. ``steer != 0`` (with ``w != 0``): ``clip(steered(s, r), lo,
        hi)`` instead, ``r`` entering the control law itself (the system's ``steered_control``:
        added to the accelerations the law demands, before its speed barriers and saturation)."""
        if w != 0.0:
            if steer != 0.0:
                return _clip4(steered_control(s, p, r), lo, hi)
            e = expert_control(s, p)
            return _clip4((w * e[0] + r[0], w * e[1] + r[1], w * e[2] + r[2], w * e[3] + r[3]),
                          lo, hi)
        return _clip4(r, lo, hi)

    @jitable_as(tag)
    def rk4(s, p, r, w, lo, hi, h, steer):
        """One RK4 step from the state tuple ``s``; returns the new state and the control
        applied in the first stage (the control 'at' the start of the step). Under zero-order
        hold (``w == 0``) the stage control is the same in all four stages and computed once.
        ``steer``: as in :func:`stage_control` (the envs' ``residual_space="acceleration"``)."""
        held = w == 0.0
        u1 = _clip4(r, lo, hi) if held else stage_control(s, p, r, w, lo, hi, steer)
        k1 = dynamics(s, u1, p)
        s2 = _axpy(s, 0.5 * h, k1)
        k2 = dynamics(s2, u1 if held else stage_control(s2, p, r, w, lo, hi, steer), p)
        s3 = _axpy(s, 0.5 * h, k2)
        k3 = dynamics(s3, u1 if held else stage_control(s3, p, r, w, lo, hi, steer), p)
        s4 = _axpy(s, h, k3)
        k4 = dynamics(s4, u1 if held else stage_control(s4, p, r, w, lo, hi, steer), p)
        c = h / 6.0
        new = (
            s[0] + c * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0]),
            s[1] + c * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1]),
            s[2] + c * (k1[2] + 2.0 * k2[2] + 2.0 * k3[2] + k4[2]),
            s[3] + c * (k1[3] + 2.0 * k2[3] + 2.0 * k3[3] + k4[3]),
            s[4] + c * (k1[4] + 2.0 * k2[4] + 2.0 * k3[4] + k4[4]),
            s[5] + c * (k1[5] + 2.0 * k2[5] + 2.0 * k3[5] + k4[5]),
            s[6] + c * (k1[6] + 2.0 * k2[6] + 2.0 * k3[6] + k4[6]),
            s[7] + c * (k1[7] + 2.0 * k2[7] + 2.0 * k3[7] + k4[7]),
        )
        return new, u1

    @njit(cache=True, parallel=True)
    def rk4_batch(states, params, held, w, lo, hi, h, out_s, out_u):
        for i in prange(states.shape[0]):
            new, u = rk4(_row(states, i), params[i], held[i], w, lo[i], hi[i], h, 0.0)
            _store(out_s, i, new)
            _store(out_u, i, u)

    @njit(cache=True, parallel=True)
    def rk4_batch_shared(states, params, held, w, lo, hi, h, out_s, out_u):
        """As ``rk4_batch`` with one parameter vector, held control and bounds for every row: read
        once into tuples, not a row of broadcast ``(N, .)`` arrays per step (a batch of one
        scenario: ``Stepper.step`` with 1-D arguments)."""
        r = (held[0], held[1], held[2], held[3])
        lo_ = (lo[0], lo[1], lo[2], lo[3])
        hi_ = (hi[0], hi[1], hi[2], hi[3])
        for i in prange(states.shape[0]):
            new, u = rk4(_row(states, i), params, r, w, lo_, hi_, h, 0.0)
            _store(out_s, i, new)
            _store(out_u, i, u)

    @njit(cache=True)
    def rk4_single(state, params, held, w, lo, hi, h):
        s = (state[0], state[1], state[2], state[3], state[4], state[5], state[6], state[7])
        return rk4(s, params, held, w, lo, hi, h, 0.0)

    @njit(cache=True)
    def simulate(state, params, held, w, lo, hi, h, out_s, out_u):
        """Integrate ``out_u.shape[0]`` steps; ``out_s[k]`` is the state at ``k h``."""
        s = (state[0], state[1], state[2], state[3], state[4], state[5], state[6], state[7])
        _store(out_s, 0, s)
        for k in range(out_u.shape[0]):
            s, u = rk4(s, params, held, w, lo, hi, h, 0.0)
            _store(out_s, k + 1, s)
            _store(out_u, k, u)

    @njit(cache=True, parallel=True)
    def evaluate(states, params, controls, out):
        """Columns: L, dL/dt (under ``controls``), 2 target distances, nb barriers, nb margins."""
        if len(stamp) == 0:  # in the closure: keys the cache on the maths (findpath_env._numba)
            return
        for i in prange(states.shape[0]):
            s = _row(states, i)
            p = params[i]
            u = (controls[i, 0], controls[i, 1], controls[i, 2], controls[i, 3])
            g = gradient(s, p)
            f = dynamics(s, u, p)
            rate = 0.0
            for j in range(8):
                rate += g[j] * f[j]
            out[i, 0] = liapunov(s, p)
            out[i, 1] = rate
            d = target_distance(s, p)
            out[i, 2] = d[0]
            out[i, 3] = d[1]
            b = barriers(s, p)
            m = margins(s, p)
            nb = len(b)
            for j in range(nb):
                out[i, 4 + j] = b[j]
                out[i, 4 + nb + j] = m[j]

    return SimpleNamespace(stage_control=stage_control, rk4=rk4, rk4_batch=rk4_batch,
                           rk4_batch_shared=rk4_batch_shared,
                           rk4_single=rk4_single,
                           simulate=simulate, evaluate=evaluate)


@register_jitable
def _row(a, i):
    return (a[i, 0], a[i, 1], a[i, 2], a[i, 3], a[i, 4], a[i, 5], a[i, 6], a[i, 7])


@register_jitable
def _store(out, i, t):
    for j in range(len(t)):
        out[i, j] = t[j]


def _as_rows(a, n: int, width: int, name: str) -> np.ndarray:
    """``a`` broadcast to ``(n, width)`` float64 (a view where possible)."""
    a = np.asarray(a, dtype=np.float64)
    if a.shape[-1:] != (width,):
        raise ValueError(f"{name} must have shape ({width},) or ({n}, {width}), got {a.shape}")
    return np.broadcast_to(a, (n, width))


_INF4 = np.full(4, np.inf)
_ZERO4 = np.zeros(4)


class Stepper:
    """numba-compiled RK4 for one system.

    ``expert_weight`` 1 is the closed loop (``held`` added to the expert in every stage: the
    residual), 0 the zero-order hold of ``held`` (the whole control). ``lo``/``hi`` bound the
    applied control (default unbounded).
    Parameters broadcast: ``params`` may be ``(P,)`` or ``(N, P)``, bounds ``(4,)`` or ``(N, 4)``.
    """

    def __init__(self, system: System | str):
        self.system = get_system(system) if isinstance(system, str) else system
        self._k = _KERNELS[self.system.name]
        self.n_params = len(self.system.param_names)
        self.n_barriers = len(self.system.barrier_names)

    def step(self, states, params, held=_ZERO4, expert_weight=1.0, lo=-_INF4, hi=_INF4, h=0.01):
        """One RK4 step of a batch ``states`` ``(N, 8)``; returns ``(new_states, controls)``
        with the control applied in each first stage, ``(N, 4)``."""
        states = np.ascontiguousarray(states, dtype=np.float64)
        if states.ndim != 2 or states.shape[1] != 8:
            raise ValueError(f"states must have shape (N, 8), got {states.shape}")
        n = states.shape[0]
        out_s = np.empty_like(states)
        out_u = np.empty((n, 4))
        shared = [np.asarray(a, dtype=np.float64) for a in (params, held, lo, hi)]
        if all(a.ndim == 1 for a in shared):  # one scenario for the whole batch
            p, r, lo_, hi_ = (np.ascontiguousarray(_as_rows(a, 1, w, name)[0]) for a, w, name in
                              zip(shared, (self.n_params, 4, 4, 4), ("params", "held", "lo", "hi")))
            self._k.rk4_batch_shared(states, p, r, float(expert_weight), lo_, hi_, float(h), out_s, out_u)
            return out_s, out_u
        self._k.rk4_batch(
            states, _as_rows(params, n, self.n_params, "params"),
            _as_rows(held, n, 4, "held"), float(expert_weight),
            _as_rows(lo, n, 4, "lo"), _as_rows(hi, n, 4, "hi"), float(h), out_s, out_u,
        )
        return out_s, out_u

    def step_one(self, state, params, held=_ZERO4, expert_weight=1.0, lo=-_INF4, hi=_INF4, h=0.01):
        """One RK4 step of a single state; returns ``(new_state tuple, control tuple)``.
        Arguments are 1-D float64 arrays and floats (no validation: the env's hot path)."""
        return self._k.rk4_single(state, params, held, expert_weight, lo, hi, h)

    def simulate(self, state, params, h, n_steps, held=_ZERO4, expert_weight=1.0,
                 lo=-_INF4, hi=_INF4):
        """Trajectory of ``n_steps`` RK4 steps: states ``(n_steps + 1, 8)`` at ``t = k h`` and
        the applied (first-stage) controls ``(n_steps, 4)``."""
        out_s = np.empty((int(n_steps) + 1, 8))
        out_u = np.empty((int(n_steps), 4))
        f64 = lambda a: np.ascontiguousarray(a, dtype=np.float64)  # noqa: E731
        self._k.simulate(f64(state), f64(params), f64(held), float(expert_weight),
                         f64(lo), f64(hi), float(h), out_s, out_u)
        return out_s, out_u

    def evaluate(self, states, params, controls) -> dict[str, np.ndarray]:
        """L, dL/dt under ``controls``, target distances ``(N, 2)``, barriers and margins
        ``(N, nb)`` of a batch, in one compiled pass."""
        states = np.ascontiguousarray(states, dtype=np.float64)
        n, nb = states.shape[0], self.n_barriers
        out = np.empty((n, 4 + 2 * nb))
        self._k.evaluate(states, _as_rows(params, n, self.n_params, "params"),
                         _as_rows(controls, n, 4, "controls"), out)
        return {
            "liapunov": out[:, 0], "liapunov_rate": out[:, 1], "target_distance": out[:, 2:4],
            "barriers": out[:, 4:4 + nb], "margins": out[:, 4 + nb:],
        }


_KERNELS: dict[str, SimpleNamespace] = {name: _compile(s.module) for name, s in SYSTEMS.items()}


def kernels(system: System | str) -> SimpleNamespace:
    """The compiled pieces of a system: ``stage_control`` and ``rk4`` (the jitable control rule
    and one-step function on state tuples, for other kernels to inline), ``rk4_batch``, ``rk4_single``, ``simulate``, ``evaluate``."""
    return _KERNELS[system if isinstance(system, str) else system.name]


def rk4_step_numpy(system: System, states, params, held=_ZERO4, expert_weight=1.0,
                   lo=-_INF4, hi=_INF4, h=0.01):
    """Reference pure-NumPy RK4 step of ``(..., 8)`` states (same source as :class:`Stepper`)."""
    s = tuple(np.moveaxis(np.asarray(states, dtype=np.float64), -1, 0))
    p = np.moveaxis(np.asarray(params, dtype=np.float64), -1, 0)
    r, lo_, hi_ = (np.moveaxis(np.asarray(a, dtype=np.float64), -1, 0) for a in (held, lo, hi))
    new, u = _KERNELS[system.name].rk4(s, p, r, float(expert_weight), lo_, hi_, float(h), 0.0)
    return np.stack(np.broadcast_arrays(*new), -1), np.stack(np.broadcast_arrays(*u), -1)


_STEPPERS: dict[str, Stepper] = {}


def get_stepper(system: System | str) -> Stepper:
    """The (shared) :class:`Stepper` of a system."""
    name = system if isinstance(system, str) else system.name
    if name not in _STEPPERS:
        _STEPPERS[name] = Stepper(name)
    return _STEPPERS[name]
