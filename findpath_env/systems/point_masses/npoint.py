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
from types import SimpleNamespace

import numpy as np
from numba.extending import register_jitable

from findpath_env.systems.base import KernelMaths, normalised_actions
from findpath_env.systems.spec import SystemSpec, param_index

NAME = "npoint"
MIN_OBJECTS, MAX_OBJECTS = 2, 8
#: an episode is trapped after TRAP_DURATION time units of every object slower than TRAP_SPEED
#: away from its target (the spec's thresholds; the two point masses share them)
TRAP_SPEED, TRAP_DURATION = 0.05, 3.0


DIMS = (2, 3)
#: the coordinate names of a position, velocity, target or control component
AXES = ("x", "y", "z")


def check_num_objects(num_objects) -> int:
    """``num_objects`` as an int, or a ValueError naming the range ``MIN_OBJECTS..MAX_OBJECTS``."""
    if isinstance(num_objects, bool) or not isinstance(num_objects, (int, np.integer)) or \
            not MIN_OBJECTS <= num_objects <= MAX_OBJECTS:
        raise ValueError(f"num_objects must be an integer in {MIN_OBJECTS}..{MAX_OBJECTS}, "
                         f"got {num_objects!r}")
    return int(num_objects)


def check_dim(dim) -> int:
    """``dim`` as an int, or a ValueError naming the allowed values ``DIMS``."""
    if isinstance(dim, bool) or not isinstance(dim, (int, np.integer)) or dim not in DIMS:
        raise ValueError(f"dim must be one of {', '.join(map(str, DIMS))} (the plane or space), "
                         f"got {dim!r}")
    return int(dim)


def n_params(n: int, dim: int = 2) -> int:
    """Length of the parameter vector for ``n`` objects in ``dim`` dimensions:
    ``2 n^2 + 2 dim n`` (``2 n^2 + 4 n`` in the plane)."""
    return 2 * n * n + 2 * dim * n


def state_names(n: int, dim: int = 2) -> tuple[str, ...]:
    """``x_i, vx_i, y_i, vy_i[, z_i, vz_i]`` for i = 1..n (1-based, as the paper numbers objects)."""
    return tuple(f"{v}{c}{i + 1}" for i in range(n) for c in AXES[:dim] for v in ("", "v"))


def control_names(n: int, dim: int = 2) -> tuple[str, ...]:
    return tuple(f"u{i + 1}{c}" for i in range(n) for c in AXES[:dim])


def param_names(n: int, dim: int = 2) -> tuple[str, ...]:
    """Names of the parameter vector, in its order (1-based object numbers)."""
    names = [f"p{i + 1}c{k + 1}" for i in range(n) for k in range(dim)]
    names += [f"rp{i + 1}" for i in range(n)] + [f"rap{i + 1}" for i in range(n)]
    names += [f"b{kind}_{i + 1}_{j + 1}" for i in range(n) for j in range(n) if j != i
              for kind in ("T", "O")]
    names += [f"a{i + 1}{c}" for i in range(n) for c in AXES[:dim]]
    return tuple(names)


def barrier_names(n: int) -> tuple[str, ...]:
    """``T_i_j, O_i_j`` for every ordered pair, in :func:`barriers_into` order."""
    return tuple(f"{kind}_{i + 1}_{j + 1}" for i in range(n) for j in range(n) if j != i
                 for kind in ("T", "O"))


#: the parameter vector's blocks for N objects, as slices (:func:`param_blocks`)
ParamBlocks = namedtuple("ParamBlocks", "targets target_radii avoidance_radii betas damping")


def param_blocks(n: int, dim: int = 2) -> ParamBlocks:
    """Slices of the five blocks of the parameter vector for ``n`` objects (module docstring):
    ``p[..., param_blocks(n).target_radii]`` is ``rp_1..rp_n``; ``targets`` holds
    ``(p_1x, p_1y[, p_1z], p_2x, ...)``."""
    damping = dim * n + 2 * n + 2 * n * (n - 1)
    return ParamBlocks(slice(0, dim * n), slice(dim * n, (dim + 1) * n),
                       slice((dim + 1) * n, (dim + 2) * n), slice((dim + 2) * n, damping),
                       slice(damping, damping + dim * n))


def dims_of(params) -> tuple[int, int]:
    """``(N, dim)`` from a parameter vector's length ``2 N^2 + 2 dim N`` (unique over N = 2..8
    and dim in {2, 3}), or a ValueError naming the allowed lengths."""
    size = np.shape(params)[-1]
    for dim in DIMS:
        for n in range(MIN_OBJECTS, MAX_OBJECTS + 1):
            if n_params(n, dim) == size:
                return n, dim
    raise ValueError(f"params must have 2N^2 + 2 dim N entries for some N in "
                     f"{MIN_OBJECTS}..{MAX_OBJECTS} and dim in {DIMS}, got {size}")


# --------------------------------------------------------------------------- the functions
def _build(dim: int, prefix: str) -> SimpleNamespace:
    """The maths in ``dim`` dimensions, jitable (``dim`` a closure constant, so numba unrolls
    the component loops). Object ``i``'s component ``c`` is at ``s[2 dim i + 2 c]`` (its
    velocity after it), target component at ``p[dim i + c]``. Every sum over components starts
    from the first term and adds the others in order, so ``dim = 2`` performs exactly the planar
    operations (``ex * ex + ey * ey``) and a zero third component adds an exact ``+ 0.0``."""
    D = dim
    W = 2 * dim  # state entries per object
    fns = {}

    def jitable(fn):
        fn.__name__ = f"{prefix}_{fn.__name__}"
        fn.__qualname__ = f"{prefix}_{fn.__qualname__}"
        fns[fn.__name__[len(prefix) + 1:]] = jitted = register_jitable(fn)
        return jitted

    @jitable
    def target_radius_index(n, j):
        """Position of ``rp_j``."""
        return D * n + j

    @jitable
    def avoidance_radius_index(n, j):
        """Position of ``rap_j``."""
        return (D + 1) * n + j

    @jitable
    def beta_index(n, i, j):
        """Position of ``bT_ij`` in the parameter vector (``bO_ij`` follows it); ``j != i``."""
        return (D + 2) * n + 2 * (i * (n - 1) + (j if j < i else j - 1))

    @jitable
    def damping_index(n, i):
        """Position of ``a_i``'s first component (the others follow it)."""
        return (D + 2) * n + 2 * n * (n - 1) + D * i

    @jitable
    def attraction(s, p, i):
        """``F_i = |x_i - p_i|^2 / 2``."""
        e = s[W * i] - p[D * i]
        acc = e * e
        for c in range(1, D):
            e = s[W * i + 2 * c] - p[D * i + c]
            acc = acc + e * e
        return 0.5 * acc

    @jitable
    def target_barrier(s, p, i, j):
        """``T_ij = (|x_i - p_j|^2 - rp_j^2) / 2`` (> 0 outside j's target)."""
        d = s[W * i] - p[D * j]
        acc = d * d
        for c in range(1, D):
            d = s[W * i + 2 * c] - p[D * j + c]
            acc = acc + d * d
        r = p[target_radius_index(len(s) // W, j)]
        return 0.5 * (acc - r * r)

    @jitable
    def object_barrier(s, p, i, j):
        """``O_ij = (|x_i - x_j|^2 - rap_j^2) / 2`` (> 0 outside j's avoidance region)."""
        d = s[W * i] - s[W * j]
        acc = d * d
        for c in range(1, D):
            d = s[W * i + 2 * c] - s[W * j + 2 * c]
            acc = acc + d * d
        r = p[avoidance_radius_index(len(s) // W, j)]
        return 0.5 * (acc - r * r)

    @jitable
    def barrier_sum(s, p, i, start):
        """``start + sum_{j != i} (bT_ij / T_ij + bO_ij / O_ij)``, summed in that order (``start``
        0 for L, 1 for its gradient: each as the two-point source adds it)."""
        n = len(s) // W
        total = start
        for j in range(n):
            if j != i:
                k = beta_index(n, i, j)
                total = total + p[k] / target_barrier(s, p, i, j)
                total = total + p[k + 1] / object_barrier(s, p, i, j)
        return total

    @jitable
    def kinetic(s, i):
        """``|v_i|^2``."""
        v = s[W * i + 1]
        acc = v * v
        for c in range(1, D):
            v = s[W * i + 2 * c + 1]
            acc = acc + v * v
        return acc

    @jitable
    def liapunov(s, p):
        """``L`` (defined where every ``T_ij, O_ij > 0``)."""
        n = len(s) // W
        L = 0.0
        for i in range(n):
            F = attraction(s, p, i)
            L = L + (F + 0.5 * kinetic(s, i))
            L = L + F * barrier_sum(s, p, i, 0.0)
        return L

    @jitable
    def gradient_into(s, p, out):
        """Exact ``dL/ds`` into ``out`` (the state's shape). Position components::

            dL/dx_i = (x_i - p_i)(1 + sum_j (bT_ij/T_ij + bO_ij/O_ij)) - sum_j (x_i - p_j) bT_ij F_i/T_ij^2
                      - sum_j (x_i - x_j) (bO_ij F_i/O_ij^2 + bO_ji F_j/O_ji^2)

        the last bracket collecting the other objects' terms ``F_j bO_ji / O_ji``; velocity
        components are the velocities (L depends on them only through ``V0_i``). The position
        components accumulate in ``out`` (component by component, in the planar order)."""
        n = len(s) // W
        for i in range(n):
            F = attraction(s, p, i)
            weight = barrier_sum(s, p, i, 1.0)
            for c in range(D):
                out[W * i + 2 * c] = (s[W * i + 2 * c] - p[D * i + c]) * weight
            for j in range(n):
                if j != i:
                    k = beta_index(n, i, j)
                    T = target_barrier(s, p, i, j)
                    AT = p[k] * F / (T * T)
                    for c in range(D):
                        out[W * i + 2 * c] = out[W * i + 2 * c] - (s[W * i + 2 * c] - p[D * j + c]) * AT
                    O = object_barrier(s, p, i, j)
                    Oji = object_barrier(s, p, j, i)
                    # O_ij and O_ji both depend on x_i - x_j: the mutual-avoidance coupling
                    A = p[k + 1] * F / (O * O) + p[beta_index(n, j, i) + 1] * attraction(s, p, j) / (Oji * Oji)
                    for c in range(D):
                        out[W * i + 2 * c] = out[W * i + 2 * c] - (s[W * i + 2 * c] - s[W * j + 2 * c]) * A
            for c in range(D):
                out[W * i + 2 * c + 1] = s[W * i + 2 * c + 1]
        return out

    @jitable
    def expert_control_into(s, p, grad, out):
        """The Liapunov control law ``u_i = -grad_{x_i} L - a_i v_i`` into ``out`` (length
        ``dim N``); ``grad`` is scratch of the state's shape (it holds ``dL/ds`` afterwards)."""
        n = len(s) // W
        gradient_into(s, p, grad)
        for i in range(n):
            d = damping_index(n, i)
            for c in range(D):
                out[D * i + c] = -grad[W * i + 2 * c] - p[d + c] * s[W * i + 2 * c + 1]
        return out

    @jitable
    def dynamics_into(s, u, out):
        """``ds/dt`` of the double integrators under accelerations ``u`` into ``out``."""
        n = len(s) // W
        for i in range(n):
            for c in range(D):
                out[W * i + 2 * c] = s[W * i + 2 * c + 1]
                out[W * i + 2 * c + 1] = u[D * i + c]
        return out

    @jitable
    def barriers_into(s, p, out):
        """``T_ij, O_ij`` for every ordered pair (``barrier_names`` order) into ``out``
        (length ``2N(N-1)``); the state is admissible where all are positive."""
        n = len(s) // W
        m = 0
        for i in range(n):
            for j in range(n):
                if j != i:
                    out[m] = target_barrier(s, p, i, j)
                    out[m + 1] = object_barrier(s, p, i, j)
                    m += 2
        return out

    @jitable
    def target_gap(s, p, i, j):
        """``|x_i - p_j|``."""
        acc = (s[W * i] - p[D * j]) ** 2
        for c in range(1, D):
            acc = acc + (s[W * i + 2 * c] - p[D * j + c]) ** 2
        return acc ** 0.5

    @jitable
    def object_gap(s, i, j):
        """``|x_i - x_j|``."""
        acc = (s[W * i] - s[W * j]) ** 2
        for c in range(1, D):
            acc = acc + (s[W * i + 2 * c] - s[W * j + 2 * c]) ** 2
        return acc ** 0.5

    @jitable
    def margins_into(s, p, out):
        """Signed distances outside each antitarget, in ``barrier_names`` order."""
        n = len(s) // W
        m = 0
        for i in range(n):
            for j in range(n):
                if j != i:
                    out[m] = target_gap(s, p, i, j) - p[target_radius_index(n, j)]
                    out[m + 1] = object_gap(s, i, j) - p[avoidance_radius_index(n, j)]
                    m += 2
        return out

    @jitable
    def target_distance_into(s, p, out):
        """Distance of each object to its own target centre into ``out`` (length ``N``)."""
        n = len(s) // W
        for i in range(n):
            out[i] = target_gap(s, p, i, i)
        return out

    @jitable
    def steered_into(s, p, rho, grad, out):
        """The law with the accelerations ``rho`` added to it: for unit masses without
        saturation the same as a residual added after the law (the arms' differs)."""
        expert_control_into(s, p, grad, out)
        for j in range(len(rho)):
            out[j] = out[j] + rho[j]
        return out

    @jitable
    def speeds_into(s, p, out):
        """Each object's speed ``|v_i|`` into ``out`` (length ``N``)."""
        for i in range(len(s) // W):
            out[i] = kinetic(s, i) ** 0.5
        return out

    @jitable
    def dynamics(s, u, p, out):
        return dynamics_into(s, u, out)

    @jitable
    def observe_views(s, p, lim, out):
        """The N views (:func:`view_names`) of state ``s`` into ``out``, clipped to
        ``[-lim, lim]``. View ``k`` (``dim (3N - 1)`` numbers) is what object ``k`` sees, its
        own block first, each entry a ``dim``-vector::

            x_k - p_k, v_k                             own position relative to own target, velocity
            for m = 1 .. N-1, j = (k + m) mod N:       the others, in cyclic order after k
                x_j - x_k, v_j - v_k, x_k - p_j        j relative to k (a moving antitarget), its
                                                       relative velocity, k relative to j's target
        """
        n = len(s) // W
        size = D * (3 * n - 1)
        for k in range(n):
            b = k * size
            for c in range(D):
                xk = s[W * k + 2 * c]
                out[b + c] = min(max(xk - p[D * k + c], -lim), lim)
                out[b + D + c] = min(max(s[W * k + 2 * c + 1], -lim), lim)
            for m in range(1, n):
                j = (k + m) % n
                e = b + 2 * D + 3 * D * (m - 1)
                for c in range(D):
                    xk = s[W * k + 2 * c]
                    out[e + c] = min(max(s[W * j + 2 * c] - xk, -lim), lim)
                    out[e + D + c] = min(max(s[W * j + 2 * c + 1] - s[W * k + 2 * c + 1], -lim), lim)
                    out[e + 2 * D + c] = min(max(xk - p[D * j + c], -lim), lim)

    @jitable
    def centroid(p, n, c):
        """Component ``c`` of the targets' centroid."""
        m = 0.0
        for i in range(n):
            m += p[D * i + c]
        return m / n

    @jitable
    def swept_gap(s_old, s, i, j):
        """Distance from the origin to the segment from ``x_j - x_i`` at ``s_old`` to it at
        ``s`` (:func:`findpath_env.systems.shapes.point_segment_distance` in ``dim``
        dimensions, the same operations for ``dim = 2``)."""
        a = s_old[W * j] - s_old[W * i]
        d = (s[W * j] - s[W * i]) - a
        num = (0.0 - a) * d
        den = d * d
        for c in range(1, D):
            a = s_old[W * j + 2 * c] - s_old[W * i + 2 * c]
            d = (s[W * j + 2 * c] - s[W * i + 2 * c]) - a
            num = num + (0.0 - a) * d
            den = den + d * d
        t = num / np.maximum(den, TINY)
        t = np.minimum(np.maximum(t, 0.0), 1.0)
        a = s_old[W * j] - s_old[W * i]
        d = (s[W * j] - s[W * i]) - a
        acc = (0.0 - (a + t * d)) ** 2
        for c in range(1, D):
            a = s_old[W * j + 2 * c] - s_old[W * i + 2 * c]
            d = (s[W * j + 2 * c] - s[W * i + 2 * c]) - a
            acc = acc + (0.0 - (a + t * d)) ** 2
        return acc ** 0.5

    @jitable
    def clearances_into(s_old, s, p, radius, arena_radius, out):
        """``(collision, target, out_of_bounds)`` at ``s`` into ``out`` (:data:`TASK_CLEARANCES`):
        ``collision`` the closest pair of object balls of ``radius``, also along the straight
        line between consecutive samples of their relative position (``s_old`` to ``s``: fast
        objects cannot tunnel through each other; pass ``s_old = s`` for a state without a
        previous one), ``target`` the deepest centre inside another object's target,
        ``out_of_bounds`` ``arena_radius`` minus the farthest object's distance from the
        targets' centroid (a frame the observation carries, so the arena keeps the task Markov
        and translation invariant)."""
        n = len(s) // W
        collision = np.inf
        target = np.inf
        far = 0.0
        for i in range(n):
            acc = (s[W * i] - centroid(p, n, 0)) ** 2
            for c in range(1, D):
                acc = acc + (s[W * i + 2 * c] - centroid(p, n, c)) ** 2
            far = max(far, acc ** 0.5)
            for j in range(n):
                if j == i:
                    continue
                target = min(target, target_gap(s, p, i, j) - p[D * n + j])
                if j > i:
                    swept = swept_gap(s_old, s, i, j) - 2.0 * radius
                    end = object_gap(s, i, j) - 2.0 * radius
                    collision = min(collision, min(end, swept))
        out[0] = collision
        out[1] = target
        out[2] = arena_radius - far
        return out

    return SimpleNamespace(dim=dim, n_barriers=n_barriers, **fns)


TINY = 1e-300  # as findpath_env.systems.shapes


@register_jitable
def n_barriers(n):
    """``2N(N-1)``: a target and an object barrier for every ordered pair."""
    return 2 * n * (n - 1)


#: the maths per dimension: ``MATHS[dim].liapunov`` ... (the planar names are this module's)
MATHS = {2: _build(2, "npoint2"), 3: _build(3, "npoint3")}


def maths(dim: int) -> SimpleNamespace:
    """The jitable functions of the ``dim``-dimensional maths (:func:`_build`)."""
    return MATHS[check_dim(dim)]


_PLANE = MATHS[2]
target_radius_index = _PLANE.target_radius_index
avoidance_radius_index = _PLANE.avoidance_radius_index
beta_index = _PLANE.beta_index
damping_index = _PLANE.damping_index
attraction = _PLANE.attraction
target_barrier = _PLANE.target_barrier
object_barrier = _PLANE.object_barrier
barrier_sum = _PLANE.barrier_sum
liapunov = _PLANE.liapunov
gradient_into = _PLANE.gradient_into
expert_control_into = _PLANE.expert_control_into
dynamics_into = _PLANE.dynamics_into
barriers_into = _PLANE.barriers_into
margins_into = _PLANE.margins_into
target_distance_into = _PLANE.target_distance_into
steered_into = _PLANE.steered_into
speeds_into = _PLANE.speeds_into
observe_views = _PLANE.observe_views
clearances_into = _PLANE.clearances_into


def view_size(n: int, dim: int = 2) -> int:
    """Length of one object's view: ``dim (3 n - 1)`` (``6 n - 2`` in the plane)."""
    return dim * (3 * n - 1)


def view_names(n: int, dim: int = 2) -> tuple[str, ...]:
    """Names of the ``n dim (3n - 1)`` entries of :func:`observe_views` (0-based objects, ``k``
    the viewer)."""
    ax = AXES[:dim]
    names = []
    for k in range(n):
        names += [f"x{k}-p{k}.{c}" for c in ax] + [f"v{k}.{c}" for c in ax]
        for m in range(1, n):
            j = (k + m) % n
            names += [f"x{j}-x{k}.{c}" for c in ax] + [f"v{j}-v{k}.{c}" for c in ax] + \
                [f"x{k}-p{j}.{c}" for c in ax]
    return tuple(names)


#: the task's clearances (:func:`clearances_into`), in violation order
TASK_CLEARANCES = ("collision", "target", "out_of_bounds")


def kernel_maths(observe=None, tag: str | None = None, dim: int = 2) -> KernelMaths:
    """The N-point maths in ``dim`` dimensions for the compiled kernels, with the observation
    ``observe`` (the N views by default; the two-point env passes its own); ``tag`` defaults to
    ``"npoint"`` in the plane and ``"npoint3"`` in space."""
    m = maths(dim)
    return KernelMaths(
        tag=tag or ("npoint" if dim == 2 else f"npoint{dim}"), object_state=2 * dim,
        object_control=dim, clearance_names=TASK_CLEARANCES,
        dynamics=m.dynamics, expert=m.expert_control_into, steered=m.steered_into,
        liapunov=m.liapunov, gradient=m.gradient_into, barriers=m.barriers_into,
        margins=m.margins_into, n_barriers=n_barriers, target_distances=m.target_distance_into,
        speeds=m.speeds_into, observe=observe or m.observe_views, clearances=m.clearances_into)


#: the compiled kernels' maths per dimension
KERNEL_MATHS_BY_DIM = {dim: kernel_maths(dim=dim) for dim in DIMS}
KERNEL_MATHS = KERNEL_MATHS_BY_DIM[2]


SPEC_OBSERVATION_LIMIT = 1.0e3  # the observation's clip (SPEC.observation_limit)


# --------------------------------------------------------------------------- array interface
def _checked(a, width: int, name: str, system) -> np.ndarray:
    a = np.asarray(a, dtype=np.float64)
    if a.ndim == 0 or a.shape[-1] != width:
        where = f"num_objects={system.num_objects}" + (f", dim={system.dim}" if system.dim != 2 else "")
        raise ValueError(f"{name} must have shape (..., {width}) for {where}, got {a.shape}")
    return a


def _components(arrays, widths, names, system) -> tuple[tuple[np.ndarray, ...], tuple[int, ...]]:
    """The arrays ``(..., width)`` broadcast to one leading shape, components first
    ``(width, ...)``, and that leading shape."""
    arrays = [_checked(a, w, name, system) for a, w, name in zip(arrays, widths, names)]
    lead = np.broadcast_shapes(*(a.shape[:-1] for a in arrays))
    return tuple(np.moveaxis(np.broadcast_to(a, lead + a.shape[-1:]), -1, 0) for a in arrays), lead


class NPointSystem:
    """The functions above on ``(..., 2 dim N)`` state arrays and ``(..., 2N^2 + 2 dim N)``
    parameters (or ``(P,)`` for one scenario), in pure NumPy; results have the broadcast
    leading shape. ``dim`` is 2 (the plane, the default) or 3 (space)."""

    def __init__(self, num_objects: int, dim: int = 2):
        self.num_objects = n = check_num_objects(num_objects)
        self.dim = d = check_dim(dim)
        self.state_names = state_names(n, d)
        self.control_names = control_names(n, d)
        self.param_names = param_names(n, d)
        self.barrier_names = barrier_names(n)
        self.maths = maths(d)
        #: the maths the compiled kernels inline (:class:`findpath_env.integrate.Stepper`)
        self.kernel_maths = KERNEL_MATHS_BY_DIM[d]

    def __repr__(self) -> str:
        return f"NPointSystem({self.num_objects})" if self.dim == 2 else \
            f"NPointSystem({self.num_objects}, dim={self.dim})"

    @property
    def state_size(self) -> int:
        return 2 * self.dim * self.num_objects

    @property
    def control_size(self) -> int:
        return self.dim * self.num_objects

    def _broadcast(self, states, params) -> tuple[np.ndarray, np.ndarray, tuple[int, ...]]:
        (s, p), lead = _components((states, params), (self.state_size, len(self.param_names)),
                                   ("states", "params"), self)
        return s, p, lead

    def _apply(self, fn, width: int, states, params) -> np.ndarray:
        s, p, lead = self._broadcast(states, params)
        out = np.empty((width,) + lead)
        fn(s, p, out)
        return np.moveaxis(out, 0, -1)

    def liapunov(self, states, params) -> np.ndarray:
        """L, shape ``(...)``."""
        s, p, lead = self._broadcast(states, params)
        return np.broadcast_to(self.maths.liapunov(s, p), lead).copy()

    def gradient(self, states, params) -> np.ndarray:
        """Exact ``dL/ds``, shape ``(..., 2 dim N)``."""
        return self._apply(self.maths.gradient_into, self.state_size, states, params)

    def expert_control(self, states, params) -> np.ndarray:
        """The control law, shape ``(..., dim N)``."""
        s, p, lead = self._broadcast(states, params)
        out = np.empty((self.control_size,) + lead)
        self.maths.expert_control_into(s, p, np.empty(s.shape), out)
        return np.moveaxis(out, 0, -1)

    def dynamics(self, states, controls) -> np.ndarray:
        """``ds/dt``, shape ``(..., 2 dim N)``; ``controls`` ``(..., dim N)``."""
        (s, u), lead = _components((states, controls), (self.state_size, self.control_size),
                                   ("states", "controls"), self)
        out = np.empty((self.state_size,) + lead)
        self.maths.dynamics_into(s, u, out)
        return np.moveaxis(out, 0, -1)

    def liapunov_rate(self, states, controls, params) -> np.ndarray:
        """``dL/dt = grad L . f(s, u)``, shape ``(...)``."""
        return np.sum(self.gradient(states, params) * self.dynamics(states, controls), axis=-1)

    def barriers(self, states, params) -> np.ndarray:
        """``(..., 2N(N-1))`` in ``barrier_names`` order (> 0 is admissible)."""
        return self._apply(self.maths.barriers_into, len(self.barrier_names), states, params)

    def margins(self, states, params) -> np.ndarray:
        """Signed distances outside each antitarget, ``(..., 2N(N-1))``."""
        return self._apply(self.maths.margins_into, len(self.barrier_names), states, params)

    def target_distance(self, states, params) -> np.ndarray:
        """Distance of each object to its own target centre, ``(..., N)``."""
        return self._apply(self.maths.target_distance_into, self.num_objects, states, params)

    def positions(self, states, params) -> np.ndarray:
        """Object positions ``(..., dim N)``, object ``k`` at ``dim k .. dim k + dim - 1``."""
        s = np.asarray(states, dtype=np.float64)
        lead = s.shape[:-1]
        return s.reshape(lead + (self.num_objects, -1))[..., 0::2].reshape(lead + (-1,))

    def expert_actions(self, obs: np.ndarray, base_params: np.ndarray,
                       control_bound: np.ndarray) -> np.ndarray:
        """Normalised centralised expert actions from observations (:func:`expert_actions`)."""
        return expert_actions(obs, base_params, control_bound)

    def agent_views(self, n_obs: int) -> list[tuple[np.ndarray | None, np.ndarray | None]]:
        """Per agent, ``(order, None)``: agent ``k`` sees its own view, block ``k`` of the
        centralised observation (:func:`observe_views`)."""
        size = n_obs // self.num_objects
        return [(np.arange(k * size, (k + 1) * size), None) for k in range(self.num_objects)]

    def agent_expert_actions(self, view: np.ndarray, agent: int, base_params: np.ndarray,
                             control_bound: np.ndarray) -> np.ndarray:
        """Object ``agent``'s normalised expert action from its own view
        (:func:`agent_expert_actions`)."""
        return agent_expert_actions(view, agent, base_params, control_bound)

    def observation(self, states, params, limit: float = SPEC_OBSERVATION_LIMIT) -> np.ndarray:
        """The N views (:func:`observe_views`), ``(..., N dim (3N - 1))``, one state at a time
        (the views clip with ``min``/``max`` of numbers, as the compiled kernels do)."""
        s, p, lead = self._broadcast(states, params)
        s, p = s.reshape(len(s), -1), p.reshape(len(p), -1)
        out = np.empty((int(np.prod(lead, dtype=int)), self.num_objects * view_size(self.num_objects, self.dim)))
        for r in range(len(out)):
            self.maths.observe_views(s[:, r].tolist(), p[:, r].tolist(), float(limit), out[r])
        return out.reshape(lead + out.shape[-1:])


# --------------------------------------------------------------------------- the expert
def relabelled_params(params: np.ndarray, order) -> np.ndarray:
    """``params`` ``(..., P)`` with the objects renumbered: new object ``m`` is old object
    ``order[m]`` (targets, radii, every ``bT/bO`` pair and damping follow it)."""
    n = len(order)
    n_, dim = dims_of(params)
    m_ = maths(dim)
    idx = np.empty(n_params(n, dim), dtype=np.intp)
    comps = np.arange(dim)
    for m, i in enumerate(order):
        idx[dim * m:dim * m + dim] = dim * i + comps
        idx[m_.target_radius_index(n, m)] = m_.target_radius_index(n, i)
        idx[m_.avoidance_radius_index(n, m)] = m_.avoidance_radius_index(n, i)
        for m2, j in enumerate(order):
            if m2 != m:
                idx[m_.beta_index(n, m, m2)] = m_.beta_index(n, i, j)
                idx[m_.beta_index(n, m, m2) + 1] = m_.beta_index(n, i, j) + 1
        idx[m_.damping_index(n, m) + comps] = m_.damping_index(n, i) + comps
    return np.asarray(params)[..., idx]


def decode_view(view: np.ndarray, base_params: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """States ``(..., 2 dim N)`` and parameters ``(..., P)`` that reproduce one view
    ``(..., dim (3N - 1))`` (object ``0`` of the result is the viewer, ``m`` the ``m``-th after
    it in cyclic order), in the frame with the viewer at the origin; ``base_params`` ``(P,)``
    gives the fixed entries (already in that order) and the dimension, the targets are
    overwritten."""
    v = np.asarray(view, dtype=np.float64)
    n, D = dims_of(base_params)
    if v.shape[-1] != view_size(n, D):
        raise ValueError(f"view must have {view_size(n, D)} entries for num_objects={n}, dim={D}, "
                         f"got {v.shape[-1]}")
    W = 2 * D
    params = np.broadcast_to(np.asarray(base_params, dtype=np.float64),
                             v.shape[:-1] + (n_params(n, D),)).copy()
    s = np.zeros(v.shape[:-1] + (W * n,))
    for c in range(D):
        params[..., c] = -v[..., c]          # p_0 = x_0 - (x_0 - p_0), x_0 = 0
        s[..., 2 * c + 1] = v[..., D + c]
    for m in range(1, n):
        e = 2 * D + 3 * D * (m - 1)
        for c in range(D):
            s[..., W * m + 2 * c] = v[..., e + c]
            s[..., W * m + 2 * c + 1] = v[..., e + D + c] + v[..., D + c]
            params[..., D * m + c] = -v[..., e + 2 * D + c]
    return s, params


def expert_actions(central_obs: np.ndarray, base_params: np.ndarray,
                   control_bound: np.ndarray) -> np.ndarray:
    """Normalised centralised expert actions ``(..., dim N)`` float32 from observations
    ``(..., N dim (3N - 1))``: the Liapunov law on the state decoded from object 0's view."""
    n, dim = dims_of(base_params)
    s, p = decode_view(np.asarray(central_obs)[..., :view_size(n, dim)], base_params)
    with np.errstate(all="ignore"):
        u = NPointSystem(n, dim).expert_control(s, p)
    return normalised_actions(u, np.broadcast_to(control_bound, (dim * n,)))


def agent_expert_actions(view: np.ndarray, agent: int, base_params: np.ndarray,
                         control_bound: np.ndarray) -> np.ndarray:
    """Object ``agent``'s normalised expert action ``(..., dim)`` from its own view
    ``(..., dim (3N - 1))``: the law on the decoded, relabelled scene, object 0's part."""
    n, dim = dims_of(base_params)
    order = [(agent + m) % n for m in range(n)]
    s, p = decode_view(view, relabelled_params(base_params, order))
    with np.errstate(all="ignore"):
        u = NPointSystem(n, dim).expert_control(s, p)[..., 0:dim]
    return normalised_actions(u, np.asarray(control_bound)[dim * agent:dim * agent + dim])


def _objects_of(params: np.ndarray) -> int:
    """N from a parameter vector's length ``2N^2 + 2 dim N``."""
    return dims_of(params)[0]


def planar_in_space(states, params, z_damping: float = 5.0) -> tuple[np.ndarray, np.ndarray]:
    """Planar states ``(..., 4N)`` and parameters ``(..., 2N^2 + 4N)`` as their 3-D
    counterparts ``(..., 6N)`` and ``(..., 2N^2 + 6N)``: every ``z``, ``z'`` and target ``z``
    0, the third damping component ``z_damping``. The 3-D law keeps such a state in the plane
    and reproduces the planar trajectory to the last bit (docs/npoint3d.md#the-plane-inside-space)."""
    s2 = np.asarray(states, dtype=np.float64)
    p2 = np.asarray(params, dtype=np.float64)
    n, dim = dims_of(p2)
    if dim != 2 or s2.shape[-1] != 4 * n:
        raise ValueError(f"planar_in_space needs planar states (..., {4 * n}) and parameters, "
                         f"got {s2.shape} and {p2.shape}")
    lead_s, lead_p = s2.shape[:-1], p2.shape[:-1]
    s3 = np.zeros(lead_s + (n, 6))
    s3[..., :4] = s2.reshape(lead_s + (n, 4))
    b2, b3 = param_blocks(n, 2), param_blocks(n, 3)
    p3 = np.zeros(lead_p + (n_params(n, 3),))
    p3[..., b3.targets] = np.concatenate(
        [p2[..., b2.targets].reshape(lead_p + (n, 2)), np.zeros(lead_p + (n, 1))], -1).reshape(lead_p + (3 * n,))
    for block in ("target_radii", "avoidance_radii", "betas"):
        p3[..., getattr(b3, block)] = p2[..., getattr(b2, block)]
    p3[..., b3.damping] = np.concatenate(
        [p2[..., b2.damping].reshape(lead_p + (n, 2)), np.full(lead_p + (n, 1), float(z_damping))],
        -1).reshape(lead_p + (3 * n,))
    return s3.reshape(lead_s + (6 * n,)), p3


#: the N-point family: its layouts depend on ``num_objects`` (the functions above), so the
#: fixed-layout fields are empty; its kernels are every system's (:data:`KERNEL_MATHS`)
SPEC = SystemSpec(
    name=NAME, maths=sys.modules[__name__], state_names=(), control_names=(), params=(),
    P=param_index(()), object_names=(), object_label="object", observation_names=(),
    observation_limit=SPEC_OBSERVATION_LIMIT, agent_views=(), clearance_names=TASK_CLEARANCES[:2],
    task_clearance_names=TASK_CLEARANCES, safety_key="object_radius",
    safety_defaults={}, scenario_fields={}, scenario_defaults={},
    target_condition_names=(), target_condition_labels={},
    success_defaults=None,  # the distribution's (npoint_scenarios)
    # point masses move over ~25 units at speeds ~1-5 (Example 1): 0.05/s is < 0.2 % of the
    # course per second, for 3 time units: about a tenth of an episode and longer than any
    # slow-down of the expert near an antitarget seen on the paper's examples (the N point
    # masses move in the same arena at the same speeds: ring of targets, arena ring + 33, B = 15)
    trap_speed=TRAP_SPEED, trap_duration=TRAP_DURATION,
    env_id="FindPathNPoint-v0", env_entry_point="findpath_env.envs.npoint:FindPathNPointEnv",
    pettingzoo_module="findpath_env.pettingzoo.n_point_v0", variable_objects=True,
)
