r"""N point masses, N = 2..8: the paper's Section 3 generalised (docs/npoint.md).

State ``s`` (length ``4N``): object ``i`` (0-based) is the block ``s[4i:4i+4]`` =
``(x, x', y, y')``, at ``x_i = (s[4i], s[4i+2])`` with velocity ``v_i = (s[4i+1], s[4i+3])``.
Controls ``u`` (length ``2N``): ``(u[2i], u[2i+1])`` is object ``i``'s acceleration. For N = 2
both are the two-point layout of :mod:`findpath_env.systems.point_masses.point` (``x``, then ``y``).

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
same source runs both ways, like :mod:`findpath_env.systems.point_masses.point`, and compiled by numba inside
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

from findpath_env.systems.base import KernelMaths
from findpath_env.systems.shapes import point_distance, point_segment_distance
from findpath_env.systems.spec import SystemSpec, param_index

NAME = "npoint"
MIN_OBJECTS, MAX_OBJECTS = 2, 8
#: an episode is trapped after TRAP_DURATION time units of every object slower than TRAP_SPEED
#: away from its target (the spec's thresholds; the two point masses share them)
TRAP_SPEED, TRAP_DURATION = 0.05, 3.0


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


@register_jitable
def steered_into(s, p, rho, grad, out):
    """The law with the accelerations ``rho`` added to it: for unit masses without saturation
    the same as a residual added after the law (the arms' differs)."""
    expert_control_into(s, p, grad, out)
    for j in range(len(rho)):
        out[j] = out[j] + rho[j]
    return out


@register_jitable
def n_barriers(n):
    """``2N(N-1)``: a target and an object barrier for every ordered pair."""
    return 2 * n * (n - 1)


@register_jitable
def speeds_into(s, out):
    """Each object's speed ``|v_i|`` into ``out`` (length ``N``)."""
    for i in range(len(s) // 4):
        out[i] = (s[4 * i + 1] * s[4 * i + 1] + s[4 * i + 3] * s[4 * i + 3]) ** 0.5
    return out


@register_jitable
def _dynamics(s, u, p, out):
    return dynamics_into(s, u, out)


@register_jitable
def observe_views(s, p, lim, out):
    """The N views (:func:`view_names`) of state ``s`` into ``out``, clipped to ``[-lim, lim]``.

    View ``k`` (``6N - 2`` numbers) is what object ``k`` sees, its own block first::

        x_k - p_k, v_k                             own position relative to own target, velocity
        for m = 1 .. N-1, j = (k + m) mod N:       the others, in cyclic order after k
            x_j - x_k, v_j - v_k, x_k - p_j        j relative to k (a moving antitarget), its
                                                   relative velocity, k relative to j's target
    """
    n = len(s) // 4
    size = 6 * n - 2
    for k in range(n):
        b = k * size
        xk, yk, vxk, vyk = s[4 * k], s[4 * k + 2], s[4 * k + 1], s[4 * k + 3]
        out[b] = min(max(xk - p[2 * k], -lim), lim)
        out[b + 1] = min(max(yk - p[2 * k + 1], -lim), lim)
        out[b + 2] = min(max(vxk, -lim), lim)
        out[b + 3] = min(max(vyk, -lim), lim)
        for m in range(1, n):
            j = (k + m) % n
            c = b + 4 + 6 * (m - 1)
            out[c] = min(max(s[4 * j] - xk, -lim), lim)
            out[c + 1] = min(max(s[4 * j + 2] - yk, -lim), lim)
            out[c + 2] = min(max(s[4 * j + 1] - vxk, -lim), lim)
            out[c + 3] = min(max(s[4 * j + 3] - vyk, -lim), lim)
            out[c + 4] = min(max(xk - p[2 * j], -lim), lim)
            out[c + 5] = min(max(yk - p[2 * j + 1], -lim), lim)


def view_size(n: int) -> int:
    """Length of one object's view: ``4 + 6 (n - 1)``."""
    return 6 * n - 2


def view_names(n: int) -> tuple[str, ...]:
    """Names of the ``n (6n - 2)`` entries of :func:`observe_views` (0-based objects, ``k`` the
    viewer)."""
    names = []
    for k in range(n):
        names += [f"x{k}-p{k}.x", f"x{k}-p{k}.y", f"v{k}.x", f"v{k}.y"]
        for m in range(1, n):
            j = (k + m) % n
            names += [f"x{j}-x{k}.x", f"x{j}-x{k}.y", f"v{j}-v{k}.x", f"v{j}-v{k}.y",
                      f"x{k}-p{j}.x", f"x{k}-p{j}.y"]
    return tuple(names)


@register_jitable
def clearances_into(s_old, s, p, radius, arena_radius, out):
    """``(collision, target, out_of_bounds)`` at ``s`` into ``out`` (:data:`TASK_CLEARANCES`):
    ``collision`` the closest pair of object discs of ``radius``, also along the straight line
    between consecutive samples of their relative position (``s_old`` to ``s``: fast objects
    cannot tunnel through each other; pass ``s_old = s`` for a state without a previous one),
    ``target`` the deepest centre inside another object's target, ``out_of_bounds``
    ``arena_radius`` minus the farthest object's distance from the targets' centroid (a frame
    the observation carries, so the arena keeps the task Markov and translation invariant)."""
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
                collision = min(collision, min(end, swept))
    out[0] = collision
    out[1] = target
    out[2] = arena_radius - far
    return out


#: the task's clearances (:func:`clearances_into`), in violation order
TASK_CLEARANCES = ("collision", "target", "out_of_bounds")


def kernel_maths(observe=observe_views, tag: str = "npoint") -> KernelMaths:
    """The N-point maths for the compiled kernels, with the observation ``observe`` (the N
    views by default; the two-point env passes its own)."""
    return KernelMaths(
        tag=tag, object_state=4, object_control=2, clearance_names=TASK_CLEARANCES,
        dynamics=_dynamics, expert=expert_control_into, steered=steered_into,
        liapunov=liapunov, gradient=gradient_into, barriers=barriers_into, margins=margins_into,
        n_barriers=n_barriers, target_distances=target_distance_into, speeds=speeds_into,
        observe=observe, clearances=clearances_into)


KERNEL_MATHS = kernel_maths()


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
        #: the maths the compiled kernels inline (:class:`findpath_env.integrate.Stepper`)
        self.kernel_maths = KERNEL_MATHS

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


# --------------------------------------------------------------------------- the expert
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


#: the N-point family: its layouts depend on ``num_objects`` (the functions above), so the
#: fixed-layout fields are empty; its kernels are every system's (:data:`KERNEL_MATHS`)
SPEC = SystemSpec(
    name=NAME, maths=sys.modules[__name__], state_names=(), control_names=(), params=(),
    P=param_index(()), object_names=(), object_label="object", observation_names=(),
    observation_limit=1.0e3, agent_views=(), clearance_names=TASK_CLEARANCES[:2],
    task_clearance_names=TASK_CLEARANCES, safety_key="object_radius",
    safety_defaults={}, scenario_fields={}, scenario_defaults={},
    target_condition_names=(), target_condition_labels={},
    success_defaults=None,  # the distribution's (npoint_scenarios)
    # point masses move over ~25 units at speeds ~1-5 (Example 1): 0.05/s is < 0.2 % of the
    # course per second, for 3 time units: about a tenth of an episode and longer than any
    # slow-down of the expert near an antitarget seen on the paper's examples (the N point
    # masses move in the same arena at the same speeds: ring of targets, arena ring + 33, B = 15)
    trap_speed=TRAP_SPEED, trap_duration=TRAP_DURATION,
    env_id="FindPathNPoint-v0", variable_objects=True,
)
