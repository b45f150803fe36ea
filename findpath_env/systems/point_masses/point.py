r"""Two point masses (paper Section 3): dynamics, attraction and antitarget functions, Liapunov
function, its gradient and the Liapunov control law.

State ``s = (x1, x2, x3, x4, y1, y2, y3, y4)``: object 1 is at ``(x1, x3)`` with velocity
``(x2, x4)``, object 2 at ``(y1, y3)`` with velocity ``(y2, y4)``. Controls ``(u1, u2, v1, v2)``
are accelerations (double integrators)::

    x1' = x2,  x2' = u1,  x3' = x4,  x4' = u2        (y likewise with v1, v2)

Attraction and antitargets (paper §3.3, docs/models.md#point-masses)::

    F  = |X - p1|^2 / 2,  V0 = F + (x2^2 + x4^2)/2         X = (x1, x3), Y = (y1, y3)
    V1 = (|X - p2|^2 - rp2^2) / 2                           object 2's target T2
    V2 = (|X - Y|^2 - rap2^2) / 2                           object 2's avoidance disk
    G, W0, W1 = (|Y - p1|^2 - rp1^2)/2, W2 = (|X - Y|^2 - rap1^2)/2 mirror these
    L  = V0 + F (b11/V1 + b12/V2) + W0 + G (b21/W1 + b22/W2)

Control law (3)-(6): ``u1 = -dL/dx1 - a1x x2``, ``u2 = -dL/dx3 - a1y x4`` (v alike), which makes
``dL/dt = -a1x x2^2 - a1y x4^2 - a2x y2^2 - a2y y4^2``.

Every function here takes ``s`` (anything indexable by 0..7: a tuple of floats, a ``(8,)`` array,
or a sequence of 8 arrays of one shape) and ``p`` (indexable by the ``PARAMS`` positions, floats or
arrays broadcasting with the state) and returns a tuple. The same source therefore runs on Python
floats, on NumPy arrays (batched over any leading shape) and compiled by numba inside the batched
kernels of :mod:`findpath_env.integrate`. Use :class:`findpath_env.systems.System` for the
``(..., 8)`` array interface.
"""

from __future__ import annotations

import sys

import numpy as np
from numba.extending import register_jitable

from findpath_env.systems.point_masses import npoint
from findpath_env.systems.shapes import point_distance, point_segment_distance
from findpath_env.systems.base import tuple_kernel_maths
from findpath_env.systems.spec import SystemSpec, param_index

NAME = "point"
STATE = ("x1", "x2", "x3", "x4", "y1", "y2", "y3", "y4")
CONTROLS = ("u1", "u2", "v1", "v2")
#: parameter vector layout (positions are used by the maths below)
PARAMS = (
    "p1c1", "p1c2", "p2c1", "p2c2", "rp1", "rp2", "rap1", "rap2",
    "b11", "b12", "b21", "b22", "a1x", "a1y", "a2x", "a2y",
)
#: named positions in ``PARAMS``: ``p[P.rap2]``
P = param_index(PARAMS)
#: antitarget functions, in the order :func:`barriers` returns them
BARRIERS = ("V1", "V2", "W1", "W2")
BARRIER_LABELS = {
    "V1": "object 1 vs target T2",
    "V2": "object 1 vs object 2's avoidance disk",
    "W1": "object 2 vs target T1",
    "W2": "object 2 vs object 1's avoidance disk",
}


@register_jitable
def dynamics(s, u, p):
    """Time derivative of the state under controls ``u = (u1, u2, v1, v2)``."""
    return (s[1], u[0], s[3], u[1], s[5], u[2], s[7], u[3])


@register_jitable
def terms(s, p):
    """``(F, G, V0, W0, V1, V2, W1, W2)``: attraction and antitarget functions."""
    ex = s[0] - p[P.p1c1]
    ey = s[2] - p[P.p1c2]
    gx = s[4] - p[P.p2c1]
    gy = s[6] - p[P.p2c2]
    F = 0.5 * (ex * ex + ey * ey)
    G = 0.5 * (gx * gx + gy * gy)
    V0 = F + 0.5 * (s[1] * s[1] + s[3] * s[3])
    W0 = G + 0.5 * (s[5] * s[5] + s[7] * s[7])
    d1x = s[0] - p[P.p2c1]
    d1y = s[2] - p[P.p2c2]
    h1x = s[4] - p[P.p1c1]
    h1y = s[6] - p[P.p1c2]
    dx = s[0] - s[4]
    dy = s[2] - s[6]
    dd = dx * dx + dy * dy
    V1 = 0.5 * (d1x * d1x + d1y * d1y - p[P.rp2] * p[P.rp2])
    V2 = 0.5 * (dd - p[P.rap2] * p[P.rap2])
    W1 = 0.5 * (h1x * h1x + h1y * h1y - p[P.rp1] * p[P.rp1])
    W2 = 0.5 * (dd - p[P.rap1] * p[P.rap1])
    return (F, G, V0, W0, V1, V2, W1, W2)


@register_jitable
def barriers(s, p):
    """``(V1, V2, W1, W2)``; the state is admissible where all are positive."""
    F, G, V0, W0, V1, V2, W1, W2 = terms(s, p)
    return (V1, V2, W1, W2)


@register_jitable
def margins(s, p):
    """Signed distance (length units) outside each antitarget disk, in ``BARRIERS`` order."""
    d1 = ((s[0] - p[P.p2c1]) ** 2 + (s[2] - p[P.p2c2]) ** 2) ** 0.5
    h1 = ((s[4] - p[P.p1c1]) ** 2 + (s[6] - p[P.p1c2]) ** 2) ** 0.5
    d = ((s[0] - s[4]) ** 2 + (s[2] - s[6]) ** 2) ** 0.5
    return (d1 - p[P.rp2], d - p[P.rap2], h1 - p[P.rp1], d - p[P.rap1])


@register_jitable
def liapunov(s, p):
    """The Liapunov function L (defined where all antitarget functions are positive)."""
    F, G, V0, W0, V1, V2, W1, W2 = terms(s, p)
    return V0 + F * (p[P.b11] / V1 + p[P.b12] / V2) + W0 + G * (p[P.b21] / W1 + p[P.b22] / W2)


@register_jitable
def gradient(s, p):
    """Exact gradient ``dL/ds`` (8 components) by the chain rule."""
    F, G, V0, W0, V1, V2, W1, W2 = terms(s, p)
    SV = 1.0 + p[P.b11] / V1 + p[P.b12] / V2
    SW = 1.0 + p[P.b21] / W1 + p[P.b22] / W2
    AV1 = p[P.b11] * F / (V1 * V1)
    AW1 = p[P.b21] * G / (W1 * W1)
    # V2 and W2 both depend on X - Y: the mutual-avoidance coupling
    A2 = p[P.b12] * F / (V2 * V2) + p[P.b22] * G / (W2 * W2)
    dx = s[0] - s[4]
    dy = s[2] - s[6]
    g1 = (s[0] - p[P.p1c1]) * SV - (s[0] - p[P.p2c1]) * AV1 - dx * A2
    g3 = (s[2] - p[P.p1c2]) * SV - (s[2] - p[P.p2c2]) * AV1 - dy * A2
    h1 = (s[4] - p[P.p2c1]) * SW - (s[4] - p[P.p1c1]) * AW1 + dx * A2
    h3 = (s[6] - p[P.p2c2]) * SW - (s[6] - p[P.p1c2]) * AW1 + dy * A2
    return (g1, s[1], g3, s[3], h1, s[5], h3, s[7])


@register_jitable
def expert_control(s, p):
    """The Liapunov control law (3)-(6): ``(u1, u2, v1, v2)``."""
    g = gradient(s, p)
    return (
        -g[0] - p[P.a1x] * s[1],
        -g[2] - p[P.a1y] * s[3],
        -g[4] - p[P.a2x] * s[5],
        -g[6] - p[P.a2y] * s[7],
    )


@register_jitable
def steered_control(s, p, rho):
    """The control law with ``rho`` (four accelerations) added to it: for unit masses without
    saturation the same as a residual added after the law (the arms' differs)."""
    u = expert_control(s, p)
    return (u[0] + rho[0], u[1] + rho[1], u[2] + rho[2], u[3] + rho[3])


@register_jitable
def gripper(s, p):
    """Positions ``(X1, X2, Y1, Y2)`` of the two objects (the 'grippers' of this system)."""
    return (s[0], s[2], s[4], s[6])


@register_jitable
def target_distance(s, p):
    """Distances of object 1 to p1 and of object 2 to p2."""
    return (
        ((s[0] - p[P.p1c1]) ** 2 + (s[2] - p[P.p1c2]) ** 2) ** 0.5,
        ((s[4] - p[P.p2c1]) ** 2 + (s[6] - p[P.p2c2]) ** 2) ** 0.5,
    )



# ---------------------------------------------------------------------------- the task's view
#: the observation (documented in the env class), in :func:`observation` order
OBSERVATION = (
    "x1-p1c1", "x3-p1c2", "x2", "x4",          # object 1 relative to its target, velocity
    "y1-p2c1", "y3-p2c2", "y2", "y4",          # object 2 relative to its target, velocity
    "x1-p2c1", "x3-p2c2", "y1-p1c1", "y3-p1c2",  # each object relative to the other's target
    "y1-x1", "y3-x3",                          # object 2 relative to object 1
)


@register_jitable
def observation(s, p):
    """The task's observation of ``s`` (``OBSERVATION`` order)."""
    return (s[0] - p[P.p1c1], s[2] - p[P.p1c2], s[1], s[3], s[4] - p[P.p2c1], s[6] - p[P.p2c2], s[5], s[7],
            s[0] - p[P.p2c1], s[2] - p[P.p2c2], s[4] - p[P.p1c1], s[6] - p[P.p1c2], s[4] - s[0], s[6] - s[2])





def decode_observation(o: np.ndarray, params: np.ndarray) -> np.ndarray:
    """States ``(..., 8)`` reproducing observations ``o`` ``(..., 14)``; writes the targets into
    ``params`` ``(..., P)`` (a private copy). Translation invariant: ``p1`` at the origin."""
    s = np.empty(o.shape[:-1] + (8,))
    p2 = o[..., 0:2] - o[..., 8:10]  # X - p1 - (X - p2) = p2 - p1
    params[..., P.p1c1:P.p1c2 + 1] = 0.0
    params[..., P.p2c1:P.p2c2 + 1] = p2
    s[..., 0], s[..., 2] = o[..., 0], o[..., 1]
    s[..., 1], s[..., 3] = o[..., 2], o[..., 3]
    s[..., 4], s[..., 6] = o[..., 4] + p2[..., 0], o[..., 5] + p2[..., 1]
    s[..., 5], s[..., 7] = o[..., 6], o[..., 7]
    return s


@register_jitable
def speeds(s, p):
    """Each object's speed ``|velocity|``."""
    return ((s[1] * s[1] + s[3] * s[3]) ** 0.5, (s[5] * s[5] + s[7] * s[7]) ** 0.5)


def moving_disks(states: np.ndarray, params: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The avoidance disks (the antitargets V2/W2) of ``states`` ``(T, 8)``: centres
    ``(T, 2, 2)`` (the objects) and radii ``(T, 2)`` (``rap1``, ``rap2``)."""
    s = np.asarray(states, dtype=np.float64).reshape(-1, 8)
    centres = np.stack([s[:, [0, 2]], s[:, [4, 6]]], axis=1)
    rap = np.array([params[P.rap1], params[P.rap2]], dtype=np.float64)
    return centres, np.broadcast_to(rap, (len(s), 2))


def map_ranges(prm) -> tuple[tuple[float, float], tuple[float, float]]:
    """``findpath expert-map``'s default grid of object 1's position: the paper examples'
    arena."""
    return (-30.0, 30.0), (-20.0, 20.0)


# ---------------------------------------------------------------------------- real geometry
CLEARANCES = ("collision", "target")


@register_jitable
def clearances(s, p, object_radius):
    """``(collision, target)`` for the point masses (``CLEARANCES`` order): discs of radius
    ``object_radius``; ``target`` is how far each centre is outside the other's target disk."""
    collision = point_distance(s[0], s[2], s[4], s[6]) - 2.0 * object_radius
    target = np.minimum(point_distance(s[0], s[2], p[P.p2c1], p[P.p2c2]) - p[P.rp2],
                        point_distance(s[4], s[6], p[P.p1c1], p[P.p1c2]) - p[P.rp1])
    return (collision, target)


@register_jitable
def task_clearances(s, p, radius, arena_radius):
    """The real geometry's ``(collision, target)`` and the arena's ``out_of_bounds`` margin:
    ``arena_radius`` minus the farther object's distance from the targets' midpoint (a frame
    the observation carries, so the arena keeps the task Markov and translation invariant)."""
    c = clearances(s, p, radius)
    mx, my = 0.5 * (p[P.p1c1] + p[P.p2c1]), 0.5 * (p[P.p1c2] + p[P.p2c2])
    far = max(((s[0] - mx) ** 2 + (s[2] - my) ** 2) ** 0.5, ((s[4] - mx) ** 2 + (s[6] - my) ** 2) ** 0.5)
    return (c[0], c[1], arena_radius - far)


@register_jitable
def swept_collision(s0, s1, radius):
    """Collision clearance over the whole step, the relative position moving on a straight
    line from ``s0`` to ``s1``: fast objects cannot tunnel through each other between samples."""
    return point_segment_distance(0.0, 0.0, s0[4] - s0[0], s0[6] - s0[2],
                                  s1[4] - s1[0], s1[6] - s1[2]) - 2.0 * radius


# ---------------------------------------------------------------------------- scenario fields
#: the scenario YAML's ``parameters``: field -> (number of values, constraint)
SCENARIO_FIELDS = {
    "p1": (2, "any"), "p2": (2, "any"), "rp1": (1, "pos"), "rp2": (1, "pos"),
    "rap1": (1, "pos"), "rap2": (1, "pos"),
    "beta1": (2, "pos"), "beta2": (2, "pos"),
    "convergence": (4, "pos"),
}


def param_vector(prm) -> list[float]:
    """The ``PARAMS`` vector from validated scenario fields."""
    return [*prm["p1"], *prm["p2"], prm["rp1"], prm["rp2"], prm["rap1"], prm["rap2"],
            *prm["beta1"], *prm["beta2"], *prm["convergence"]]


@register_jitable
def target_margins(p):
    """``(targets_disjoint,)``: the target disks' centre distance minus their radii."""
    return (np.hypot(p[P.p1c1] - p[P.p2c1], p[P.p1c2] - p[P.p2c2]) - p[P.rp1] - p[P.rp2],)


# ---------------------------------------------------------------------------- compiled kernels
#: the tuple functions above, written into the kernels' arrays. The N-point maths with N = 2
#: performs the same floating-point operations in the same order (tests/test_npoint.py), but
#: its loops over the objects cost several times more per step at N = 2 than these tuples
KERNEL_MATHS = tuple_kernel_maths(sys.modules[__name__], object_state=4, object_control=2,
                                  clearance_names=CLEARANCES + ("out_of_bounds",))


SPEC = SystemSpec(
    name=NAME, maths=sys.modules[__name__], state_names=STATE,
    control_names=CONTROLS, params=PARAMS, P=P,
    object_names=("object_0", "object_1"), object_label="object",
    observation_names=OBSERVATION, observation_limit=1.0e3,
    # agent 1: (Y-p2, Ydot, X-p1, Xdot, Y-p1, X-p2, X-Y)
    agent_views=(((4, 5, 6, 7, 0, 1, 2, 3, 10, 11, 8, 9, 12, 13), (12, 13)),),
    # the task adds the arena (out_of_bounds: how far inside safety.arena_radius of the targets'
    # midpoint the farther object is)
    clearance_names=CLEARANCES, task_clearance_names=CLEARANCES + ("out_of_bounds",),
    safety_key="object_radius",
    # point masses are discs of this radius: a collision is centre distance < 2 * object_radius;
    # the arena: an object farther than arena_radius from the targets' midpoint is out of bounds
    # (the expert goes at most 29 from it on the paper examples and the random distribution)
    safety_defaults={"object_radius": 0.5, "arena_radius": 45.0},
    scenario_fields=SCENARIO_FIELDS, scenario_defaults={},
    target_condition_names=("targets_disjoint",),
    target_condition_labels={"targets_disjoint": "centre distance of T1 and T2 minus their radii"},
    # the trap thresholds: npoint's (the reasons are given there)
    success_defaults=(1.4, 1.0), trap_speed=npoint.TRAP_SPEED, trap_duration=npoint.TRAP_DURATION,
    env_id="FindPath2Point-v0", env_entry_point="findpath_env.envs.point:FindPath2PointEnv",
    pettingzoo_module="findpath_env.pettingzoo.two_point_v0",
    moving_disk_name="avoidance disk", moving_disk_alpha=0.6,
    position_labels=("x1", "x3"), map_ranges=map_ranges,
    observation=observation, speeds=speeds, clearances=clearances, task_clearances=task_clearances,
    swept_collision=swept_collision, target_margins=target_margins,
    moving_disks=moving_disks, decode_observation=decode_observation, param_vector=param_vector,
)
