r"""N point masses, N = 2..8: the paper's Section 3 generalised (docs/npoint.md).

State ``s`` (length ``4N``): object ``i`` (0-based) is the block ``s[4i:4i+4]`` =
``(x, x', y, y')``, at ``x_i = (s[4i], s[4i+2])`` with velocity ``v_i = (s[4i+1], s[4i+3])``.
Controls ``u`` (length ``2N``): ``(u[2i], u[2i+1])`` is object ``i``'s acceleration. For N = 2
both are the two-point layout of :mod:`findpath_env.systems.point` (``x``, then ``y``).

For object ``i``, with target ``p_i`` (radius ``rp_i``) and avoidance radius ``rap_i``::

    F_i  = |x_i - p_i|^2 / 2,          V0_i = F_i + |v_i|^2 / 2
    T_ij = (|x_i - p_j|^2 - rp_j^2) / 2       j's target, a fixed antitarget of i   (j != i)
    O_ij = (|x_i - x_j|^2 - rap_j^2) / 2      j itself, a moving antitarget of i
    L    = sum_i [ V0_i + F_i sum_{j != i} (bT_ij / T_ij + bO_ij / O_ij) ]
    u_i  = -grad_{x_i} L - a_i * v_i          (a_i = (a_ix, a_iy), componentwise)

so that ``dL/dt = -sum_i (a_ix x_i'^2 + a_iy y_i'^2) <= 0``.

Parameter vector (length ``2N^2 + 4N``; :func:`param_names`), field-major so that for N = 2 it
*is* the two-point ``point.PARAMS`` vector::

    p_i      (2N)       targets, object by object                 positions 2i, 2i+1
    rp_i     (N)        target radii                              target_radius_index(N, i)
    rap_i    (N)        avoidance radii                           avoidance_radius_index(N, i)
    bT_ij, bO_ij (2N(N-1)) for i, then j != i ascending           beta_index(N, i, j) (+1)
    a_ix, a_iy (2N)     convergence (damping)                     damping_index(N, i) (+1)

:func:`param_blocks` gives the five blocks as slices, for array code.

Every function takes ``s`` indexable by ``0..4N-1`` and ``p`` by the positions above, and infers
``N = len(s) // 4``. ``s`` is a 1-D float array (numba, one state) or an array ``(4N, ...)`` of
components (NumPy, batched over any trailing shape that broadcasts with ``p``'s components): the
same source runs both ways, like :mod:`findpath_env.systems.point`, and compiled by numba inside
:mod:`findpath_env.integrate_npoint`. The ``*_into`` forms write into a preallocated ``out`` of
the state's (or control's) shape and allocate nothing; :class:`NPointSystem` is the
``(..., 4N)`` array interface.

**Summation order.** The sums run over ``j`` ascending and, inside one ``j``, the target term
before the object term, with the accumulator starting at 0 (``0.0 + x == x`` exactly). For N = 2
this reproduces the two-point source's operations one by one, so the two agree to the last bit
(``tests/test_npoint.py``).
"""

from __future__ import annotations

import sys
from collections import namedtuple

import numpy as np
from numba.extending import register_jitable

from findpath_env.systems import point
from findpath_env.systems.spec import SystemSpec, param_index

NAME = "npoint"
MIN_OBJECTS, MAX_OBJECTS = 2, 8


def check_num_objects(num_objects) -> int:
    """``num_objects`` as an int, or a ValueError naming the range ``MIN_OBJECTS..MAX_OBJECTS``."""
    if isinstance(num_objects, bool) or not isinstance(num_objects, (int, np.integer)) or \
            not MIN_OBJECTS <= num_objects <= MAX_OBJECTS:
        raise ValueError(f"num_objects must be an integer in {MIN_OBJECTS}..{MAX_OBJECTS}, "
                         f"got {num_objects!r}")
    return int(num_objects)


def n_params(n: int) -> int:
    """Length of the parameter vector for ``n`` objects: ``2 n^2 + 4 n``."""
    return 2 * n * n + 4 * n


def state_names(n: int) -> tuple[str, ...]:
    """``x_i, vx_i, y_i, vy_i`` for i = 1..n (1-based, as the paper numbers objects)."""
    return tuple(f"{c}{i + 1}" for i in range(n) for c in ("x", "vx", "y", "vy"))


def control_names(n: int) -> tuple[str, ...]:
    return tuple(f"u{i + 1}{c}" for i in range(n) for c in ("x", "y"))


def param_names(n: int) -> tuple[str, ...]:
    """Names of the parameter vector, in its order (1-based object numbers)."""
    names = [f"p{i + 1}c{k + 1}" for i in range(n) for k in range(2)]
    names += [f"rp{i + 1}" for i in range(n)] + [f"rap{i + 1}" for i in range(n)]
    names += [f"b{kind}_{i + 1}_{j + 1}" for i in range(n) for j in range(n) if j != i
              for kind in ("T", "O")]
    names += [f"a{i + 1}{c}" for i in range(n) for c in ("x", "y")]
    return tuple(names)


def barrier_names(n: int) -> tuple[str, ...]:
    """``T_i_j, O_i_j`` for every ordered pair, in :func:`barriers_into` order."""
    return tuple(f"{kind}_{i + 1}_{j + 1}" for i in range(n) for j in range(n) if j != i
                 for kind in ("T", "O"))


#: the parameter vector's blocks for N objects, as slices (:func:`param_blocks`)
ParamBlocks = namedtuple("ParamBlocks", "targets target_radii avoidance_radii betas damping")


def param_blocks(n: int) -> ParamBlocks:
    """Slices of the five blocks of the parameter vector for ``n`` objects (module docstring):
    ``p[..., param_blocks(n).target_radii]`` is ``rp_1..rp_n``; ``targets`` holds
    ``(p_1x, p_1y, p_2x, ...)``."""
    damping = damping_index(n, 0)
    return ParamBlocks(slice(0, 2 * n), slice(2 * n, 3 * n), slice(3 * n, 4 * n),
                       slice(4 * n, damping), slice(damping, damping + 2 * n))


# --------------------------------------------------------------------------- layout (jitable)
@register_jitable
def target_radius_index(n, j):
    """Position of ``rp_j``."""
    return 2 * n + j


@register_jitable
def avoidance_radius_index(n, j):
    """Position of ``rap_j``."""
    return 3 * n + j


@register_jitable
def beta_index(n, i, j):
    """Position of ``bT_ij`` in the parameter vector (``bO_ij`` follows it); ``j != i``."""
    return 4 * n + 2 * (i * (n - 1) + (j if j < i else j - 1))


@register_jitable
def damping_index(n, i):
    """Position of ``a_ix`` (``a_iy`` follows it)."""
    return 4 * n + 2 * n * (n - 1) + 2 * i


# --------------------------------------------------------------------------- the functions
@register_jitable
def attraction(s, p, i):
    """``F_i = |x_i - p_i|^2 / 2``."""
    ex = s[4 * i] - p[2 * i]
    ey = s[4 * i + 2] - p[2 * i + 1]
    return 0.5 * (ex * ex + ey * ey)


@register_jitable
def _outside(ax, ay, bx, by, r):
    """``(|a - b|^2 - r^2) / 2``: positive exactly when ``a`` is outside the disk ``(b, r)``."""
    dx = ax - bx
    dy = ay - by
    return 0.5 * (dx * dx + dy * dy - r * r)


@register_jitable
def target_barrier(s, p, i, j):
    """``T_ij = (|x_i - p_j|^2 - rp_j^2) / 2`` (> 0 outside j's target)."""
    return _outside(s[4 * i], s[4 * i + 2], p[2 * j], p[2 * j + 1],
                    p[target_radius_index(len(s) // 4, j)])


@register_jitable
def object_barrier(s, p, i, j):
    """``O_ij = (|x_i - x_j|^2 - rap_j^2) / 2`` (> 0 outside j's avoidance disk)."""
    return _outside(s[4 * i], s[4 * i + 2], s[4 * j], s[4 * j + 2],
                    p[avoidance_radius_index(len(s) // 4, j)])


@register_jitable
def barrier_sum(s, p, i, start):
    """``start + sum_{j != i} (bT_ij / T_ij + bO_ij / O_ij)``, summed in that order (``start``
    0 for L, 1 for its gradient: each as the two-point source adds it)."""
    n = len(s) // 4
    total = start
    for j in range(n):
        if j != i:
            k = beta_index(n, i, j)
            total = total + p[k] / target_barrier(s, p, i, j)
            total = total + p[k + 1] / object_barrier(s, p, i, j)
    return total


@register_jitable
def liapunov(s, p):
    """``L`` (defined where every ``T_ij, O_ij > 0``)."""
    n = len(s) // 4
    L = 0.0
    for i in range(n):
        F = attraction(s, p, i)
        L = L + (F + 0.5 * (s[4 * i + 1] * s[4 * i + 1] + s[4 * i + 3] * s[4 * i + 3]))
        L = L + F * barrier_sum(s, p, i, 0.0)
    return L


@register_jitable
def gradient_into(s, p, out):
    """Exact ``dL/ds`` into ``out`` (the state's shape). Position components::

        dL/dx_i = (x_i - p_i)(1 + sum_j (bT_ij/T_ij + bO_ij/O_ij)) - sum_j (x_i - p_j) bT_ij F_i/T_ij^2
                  - sum_j (x_i - x_j) (bO_ij F_i/O_ij^2 + bO_ji F_j/O_ji^2)

    the last bracket collecting the other objects' terms ``F_j bO_ji / O_ji``; velocity
    components are the velocities (L depends on them only through ``V0_i``)."""
    n = len(s) // 4
    for i in range(n):
        xi = s[4 * i]
        yi = s[4 * i + 2]
        F = attraction(s, p, i)
        weight = barrier_sum(s, p, i, 1.0)
        gx = (xi - p[2 * i]) * weight
        gy = (yi - p[2 * i + 1]) * weight
        for j in range(n):
            if j != i:
                k = beta_index(n, i, j)
                T = target_barrier(s, p, i, j)
                AT = p[k] * F / (T * T)
                gx = gx - (xi - p[2 * j]) * AT
                gy = gy - (yi - p[2 * j + 1]) * AT
                O = object_barrier(s, p, i, j)
                Oji = object_barrier(s, p, j, i)
                # O_ij and O_ji both depend on x_i - x_j: the mutual-avoidance coupling
                A = p[k + 1] * F / (O * O) + p[beta_index(n, j, i) + 1] * attraction(s, p, j) / (Oji * Oji)
                gx = gx - (xi - s[4 * j]) * A
                gy = gy - (yi - s[4 * j + 2]) * A
        out[4 * i] = gx
        out[4 * i + 1] = s[4 * i + 1]
        out[4 * i + 2] = gy
        out[4 * i + 3] = s[4 * i + 3]
    return out


@register_jitable
def expert_control_into(s, p, grad, out):
    """The Liapunov control law ``u_i = -grad_{x_i} L - a_i v_i`` into ``out`` (length ``2N``);
    ``grad`` is scratch of the state's shape (it holds ``dL/ds`` afterwards)."""
    n = len(s) // 4
    gradient_into(s, p, grad)
    for i in range(n):
        d = damping_index(n, i)
        out[2 * i] = -grad[4 * i] - p[d] * s[4 * i + 1]
        out[2 * i + 1] = -grad[4 * i + 2] - p[d + 1] * s[4 * i + 3]
    return out


@register_jitable
def dynamics_into(s, u, out):
    """``ds/dt`` of the double integrators under accelerations ``u`` into ``out``."""
    n = len(s) // 4
    for i in range(n):
        out[4 * i] = s[4 * i + 1]
        out[4 * i + 1] = u[2 * i]
        out[4 * i + 2] = s[4 * i + 3]
        out[4 * i + 3] = u[2 * i + 1]
    return out


@register_jitable
def barriers_into(s, p, out):
    """``T_ij, O_ij`` for every ordered pair (``barrier_names`` order) into ``out``
    (length ``2N(N-1)``); the state is admissible where all are positive."""
    n = len(s) // 4
    m = 0
    for i in range(n):
        for j in range(n):
            if j != i:
                out[m] = target_barrier(s, p, i, j)
                out[m + 1] = object_barrier(s, p, i, j)
                m += 2
    return out


@register_jitable
def margins_into(s, p, out):
    """Signed distances outside each antitarget disk, in ``barrier_names`` order."""
    n = len(s) // 4
    m = 0
    for i in range(n):
        for j in range(n):
            if j != i:
                out[m] = ((s[4 * i] - p[2 * j]) ** 2 + (s[4 * i + 2] - p[2 * j + 1]) ** 2) ** 0.5 \
                    - p[target_radius_index(n, j)]
                out[m + 1] = ((s[4 * i] - s[4 * j]) ** 2 + (s[4 * i + 2] - s[4 * j + 2]) ** 2) ** 0.5 \
                    - p[avoidance_radius_index(n, j)]
                m += 2
    return out


@register_jitable
def target_distance_into(s, p, out):
    """Distance of each object to its own target centre into ``out`` (length ``N``)."""
    n = len(s) // 4
    for i in range(n):
        out[i] = ((s[4 * i] - p[2 * i]) ** 2 + (s[4 * i + 2] - p[2 * i + 1]) ** 2) ** 0.5
    return out


# --------------------------------------------------------------------------- array interface
def _checked(a, width: int, name: str, n: int) -> np.ndarray:
    a = np.asarray(a, dtype=np.float64)
    if a.ndim == 0 or a.shape[-1] != width:
        raise ValueError(f"{name} must have shape (..., {width}) for num_objects={n}, "
                         f"got {a.shape}")
    return a


def _components(arrays, widths, names, n: int) -> tuple[tuple[np.ndarray, ...], tuple[int, ...]]:
    """The arrays ``(..., width)`` broadcast to one leading shape, components first
    ``(width, ...)``, and that leading shape."""
    arrays = [_checked(a, w, name, n) for a, w, name in zip(arrays, widths, names)]
    lead = np.broadcast_shapes(*(a.shape[:-1] for a in arrays))
    return tuple(np.moveaxis(np.broadcast_to(a, lead + a.shape[-1:]), -1, 0) for a in arrays), lead


class NPointSystem:
    """The functions above on ``(..., 4N)`` state arrays and ``(..., 2N^2 + 4N)`` parameters
    (or ``(P,)`` for one scenario), in pure NumPy; results have the broadcast leading shape."""

    def __init__(self, num_objects: int):
        self.num_objects = n = check_num_objects(num_objects)
        self.state_names = state_names(n)
        self.control_names = control_names(n)
        self.param_names = param_names(n)
        self.barrier_names = barrier_names(n)

    def __repr__(self) -> str:
        return f"NPointSystem({self.num_objects})"

    def _broadcast(self, states, params) -> tuple[np.ndarray, np.ndarray, tuple[int, ...]]:
        n = self.num_objects
        (s, p), lead = _components((states, params), (4 * n, len(self.param_names)),
                                   ("states", "params"), n)
        return s, p, lead

    def _apply(self, fn, width: int, states, params) -> np.ndarray:
        s, p, lead = self._broadcast(states, params)
        out = np.empty((width,) + lead)
        fn(s, p, out)
        return np.moveaxis(out, 0, -1)

    def liapunov(self, states, params) -> np.ndarray:
        """L, shape ``(...)``."""
        s, p, lead = self._broadcast(states, params)
        return np.broadcast_to(liapunov(s, p), lead).copy()

    def gradient(self, states, params) -> np.ndarray:
        """Exact ``dL/ds``, shape ``(..., 4N)``."""
        return self._apply(gradient_into, 4 * self.num_objects, states, params)

    def expert_control(self, states, params) -> np.ndarray:
        """The control law, shape ``(..., 2N)``."""
        s, p, lead = self._broadcast(states, params)
        out = np.empty((2 * self.num_objects,) + lead)
        expert_control_into(s, p, np.empty(s.shape), out)
        return np.moveaxis(out, 0, -1)

    def dynamics(self, states, controls) -> np.ndarray:
        """``ds/dt``, shape ``(..., 4N)``; ``controls`` ``(..., 2N)``."""
        n = self.num_objects
        (s, u), lead = _components((states, controls), (4 * n, 2 * n), ("states", "controls"), n)
        out = np.empty((4 * n,) + lead)
        dynamics_into(s, u, out)
        return np.moveaxis(out, 0, -1)

    def liapunov_rate(self, states, controls, params) -> np.ndarray:
        """``dL/dt = grad L . f(s, u)``, shape ``(...)``."""
        return np.sum(self.gradient(states, params) * self.dynamics(states, controls), axis=-1)

    def barriers(self, states, params) -> np.ndarray:
        """``(..., 2N(N-1))`` in ``barrier_names`` order (> 0 is admissible)."""
        return self._apply(barriers_into, len(self.barrier_names), states, params)

    def margins(self, states, params) -> np.ndarray:
        """Signed distances outside each antitarget, ``(..., 2N(N-1))``."""
        return self._apply(margins_into, len(self.barrier_names), states, params)

    def target_distance(self, states, params) -> np.ndarray:
        """Distance of each object to its own target centre, ``(..., N)``."""
        return self._apply(target_distance_into, self.num_objects, states, params)


#: the task's clearances (:func:`findpath_env.integrate_npoint.clearances`), in violation order
TASK_CLEARANCES = ("collision", "target", "out_of_bounds")

#: the N-point family: its layouts depend on ``num_objects`` (the functions above), so the
#: fixed-layout fields are empty; its kernels are :mod:`findpath_env.integrate_npoint` and
#: :mod:`findpath_env.envs.task_npoint`
SPEC = SystemSpec(
    name=NAME, maths=sys.modules[__name__], state_names=(), control_names=(), params=(),
    P=param_index(()), object_names=(), object_label="object", observation_names=(),
    observation_limit=1.0e3, agent_views=(), clearance_names=TASK_CLEARANCES[:2],
    task_clearance_names=TASK_CLEARANCES, safety_key="object_radius",
    safety_defaults={}, scenario_fields={}, scenario_defaults={},
    target_condition_names=(), target_condition_labels={},
    success_defaults=None,  # the distribution's (npoint_scenarios)
    # N point masses move in the same arena at the same speeds and bound as the two point masses
    # (its distribution: ring of targets, arena radius ring + 33, B = 15)
    trap_speed=point.SPEC.trap_speed, trap_duration=point.SPEC.trap_duration,
    env_id="FindPathNPoint-v0", variable_objects=True,
)
