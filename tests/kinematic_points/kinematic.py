r"""Two kinematic point masses in the plane: the paper's Section 3 construction for single
integrators, whose controls are velocities.

State ``s = (x1, x2, y1, y2)``: object 1 at ``X = (x1, x2)``, object 2 at ``Y = (y1, y2)``;
controls ``(u1, u2, v1, v2)``: ``X' = (u1, u2)``, ``Y' = (v1, v2)``. Attraction and antitargets
as for the point masses, without the kinetic terms::

    F  = |X - p1|^2 / 2,   V1 = (|X - p2|^2 - rp2^2) / 2,   V2 = (|X - Y|^2 - rap2^2) / 2
    G  = |Y - p2|^2 / 2,   W1 = (|Y - p1|^2 - rp1^2) / 2,   W2 = (|X - Y|^2 - rap1^2) / 2
    L  = F (1 + b11/V1 + b12/V2) + G (1 + b21/W1 + b22/W2)

The law is the gradient descent ``(u1, u2) = -a1 dL/dX``, ``(v1, v2) = -a2 dL/dY``, so
``dL/dt = -a1 |dL/dX|^2 - a2 |dL/dY|^2 <= 0``. The state holds no velocity: an object's speed is
its law's, ``a1 |dL/dX|`` (it rests where the law does; the success test's speed bound then says
the law has settled). Functions take indexable ``s`` and ``p`` and return tuples, as
``findpath_env.systems.point_masses.point`` does, so one source runs on floats, NumPy arrays and
inside the compiled kernels.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
from numba.extending import register_jitable

from findpath_env.systems.base import tuple_kernel_maths
from findpath_env.systems.point_masses import point
from findpath_env.systems.shapes import point_distance, point_segment_distance
from findpath_env.systems.spec import SystemSpec, param_index

NAME = "kinematic"
STATE = ("x1", "x2", "y1", "y2")
CONTROLS = ("u1", "u2", "v1", "v2")
#: the point masses' targets, radii and weights, then the law's gains (for their damping)
PARAMS = point.PARAMS[:12] + ("a1", "a2")
P = param_index(PARAMS)
#: the point masses' antitargets (the same disks, without the kinetic terms)
BARRIERS, BARRIER_LABELS = point.BARRIERS, point.BARRIER_LABELS


@register_jitable
def dynamics(s, u, p):
    """``s' = u``: the controls are the velocities."""
    return (u[0], u[1], u[2], u[3])


@register_jitable
def terms(s, p):
    """``(F, G, V1, V2, W1, W2)``."""
    F = 0.5 * ((s[0] - p[P.p1c1]) ** 2 + (s[1] - p[P.p1c2]) ** 2)
    G = 0.5 * ((s[2] - p[P.p2c1]) ** 2 + (s[3] - p[P.p2c2]) ** 2)
    dd = (s[0] - s[2]) ** 2 + (s[1] - s[3]) ** 2
    V1 = 0.5 * ((s[0] - p[P.p2c1]) ** 2 + (s[1] - p[P.p2c2]) ** 2 - p[P.rp2] ** 2)
    W1 = 0.5 * ((s[2] - p[P.p1c1]) ** 2 + (s[3] - p[P.p1c2]) ** 2 - p[P.rp1] ** 2)
    return (F, G, V1, 0.5 * (dd - p[P.rap2] ** 2), W1, 0.5 * (dd - p[P.rap1] ** 2))


@register_jitable
def barriers(s, p):
    """``(V1, V2, W1, W2)``: positive on the admissible states."""
    t = terms(s, p)
    return (t[2], t[3], t[4], t[5])


@register_jitable
def margins(s, p):
    """Signed distances outside each antitarget disk, in ``BARRIERS`` order."""
    d = point_distance(s[0], s[1], s[2], s[3])
    return (point_distance(s[0], s[1], p[P.p2c1], p[P.p2c2]) - p[P.rp2], d - p[P.rap2],
            point_distance(s[2], s[3], p[P.p1c1], p[P.p1c2]) - p[P.rp1], d - p[P.rap1])


@register_jitable
def liapunov(s, p):
    F, G, V1, V2, W1, W2 = terms(s, p)
    return F * (1.0 + p[P.b11] / V1 + p[P.b12] / V2) + G * (1.0 + p[P.b21] / W1 + p[P.b22] / W2)


@register_jitable
def gradient(s, p):
    """Exact ``dL/ds`` by the chain rule (the moving antitargets couple X and Y)."""
    F, G, V1, V2, W1, W2 = terms(s, p)
    SV = 1.0 + p[P.b11] / V1 + p[P.b12] / V2
    SW = 1.0 + p[P.b21] / W1 + p[P.b22] / W2
    AV1, AW1 = p[P.b11] * F / (V1 * V1), p[P.b21] * G / (W1 * W1)
    A2 = p[P.b12] * F / (V2 * V2) + p[P.b22] * G / (W2 * W2)
    dx, dy = s[0] - s[2], s[1] - s[3]
    return ((s[0] - p[P.p1c1]) * SV - (s[0] - p[P.p2c1]) * AV1 - dx * A2,
            (s[1] - p[P.p1c2]) * SV - (s[1] - p[P.p2c2]) * AV1 - dy * A2,
            (s[2] - p[P.p2c1]) * SW - (s[2] - p[P.p1c1]) * AW1 + dx * A2,
            (s[3] - p[P.p2c2]) * SW - (s[3] - p[P.p1c2]) * AW1 + dy * A2)


@register_jitable
def expert_control(s, p):
    """The gradient law ``-a dL/ds``, per object."""
    g = gradient(s, p)
    return (-p[P.a1] * g[0], -p[P.a1] * g[1], -p[P.a2] * g[2], -p[P.a2] * g[3])


@register_jitable
def steered_control(s, p, rho):
    """The law with ``rho`` added to its velocities."""
    u = expert_control(s, p)
    return (u[0] + rho[0], u[1] + rho[1], u[2] + rho[2], u[3] + rho[3])


@register_jitable
def gripper(s, p):
    return (s[0], s[1], s[2], s[3])


@register_jitable
def target_distance(s, p):
    return (point_distance(s[0], s[1], p[P.p1c1], p[P.p1c2]),
            point_distance(s[2], s[3], p[P.p2c1], p[P.p2c2]))


@register_jitable
def speeds(s, p):
    """Each object's speed under its law (the state holds no velocity)."""
    u = expert_control(s, p)
    return ((u[0] * u[0] + u[1] * u[1]) ** 0.5, (u[2] * u[2] + u[3] * u[3]) ** 0.5)


# ---------------------------------------------------------------------------- the task's view
OBSERVATION = ("x1-p1c1", "x2-p1c2", "y1-p2c1", "y2-p2c2",
               "x1-p2c1", "x2-p2c2", "y1-p1c1", "y2-p1c2", "y1-x1", "y2-x2")


@register_jitable
def observation(s, p):
    """Every position relative to the targets and to each other (translation invariant)."""
    return (s[0] - p[P.p1c1], s[1] - p[P.p1c2], s[2] - p[P.p2c1], s[3] - p[P.p2c2],
            s[0] - p[P.p2c1], s[1] - p[P.p2c2], s[2] - p[P.p1c1], s[3] - p[P.p1c2],
            s[2] - s[0], s[3] - s[1])


def decode_observation(o: np.ndarray, params: np.ndarray) -> np.ndarray:
    """States ``(..., 4)`` of observations ``(..., 10)``, ``p1`` at the origin (the targets
    are written into ``params``)."""
    p2 = o[..., 0:2] - o[..., 4:6]
    params[..., P.p1c1], params[..., P.p1c2] = 0.0, 0.0
    params[..., P.p2c1], params[..., P.p2c2] = p2[..., 0], p2[..., 1]
    return np.concatenate([o[..., 0:2], o[..., 2:4] + p2], axis=-1)


def moving_disks(states: np.ndarray, params: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The avoidance disks of ``states`` ``(T, 4)``: centres ``(T, 2, 2)``, radii ``(T, 2)``."""
    s = np.asarray(states, dtype=np.float64).reshape(-1, 4)
    rap = np.array([params[P.rap1], params[P.rap2]], dtype=np.float64)
    return s.reshape(-1, 2, 2), np.broadcast_to(rap, (len(s), 2))


def map_ranges(prm) -> tuple[tuple[float, float], tuple[float, float]]:
    return (-30.0, 30.0), (-20.0, 20.0)


# ---------------------------------------------------------------------------- real geometry
CLEARANCES = ("collision", "target")


@register_jitable
def clearances(s, p, object_radius):
    """``(collision, target)``: discs of ``object_radius``; each centre outside the other's
    target disk."""
    return (point_distance(s[0], s[1], s[2], s[3]) - 2.0 * object_radius,
            np.minimum(point_distance(s[0], s[1], p[P.p2c1], p[P.p2c2]) - p[P.rp2],
                       point_distance(s[2], s[3], p[P.p1c1], p[P.p1c2]) - p[P.rp1]))


@register_jitable
def task_clearances(s, p, radius, arena_radius):
    """:func:`clearances` and the arena's margin around the targets' midpoint."""
    c = clearances(s, p, radius)
    mx, my = 0.5 * (p[P.p1c1] + p[P.p2c1]), 0.5 * (p[P.p1c2] + p[P.p2c2])
    far = max(point_distance(s[0], s[1], mx, my), point_distance(s[2], s[3], mx, my))
    return (c[0], c[1], arena_radius - far)


@register_jitable
def swept_collision(s0, s1, radius):
    """Collision clearance along the straight line between two samples of the relative position."""
    return point_segment_distance(0.0, 0.0, s0[2] - s0[0], s0[3] - s0[1],
                                  s1[2] - s1[0], s1[3] - s1[1]) - 2.0 * radius


# ---------------------------------------------------------------------------- scenario fields
#: the point masses' targets, antitargets and weights, with the law's gains for their damping
SCENARIO_FIELDS = {**{f: v for f, v in point.SCENARIO_FIELDS.items() if f != "convergence"},
                   "gains": (2, "pos")}


def param_vector(prm) -> list[float]:
    """``PARAMS`` from the validated fields: each field's numbers in field order."""
    return [x for f in SCENARIO_FIELDS for x in np.atleast_1d(prm[f]).tolist()]


#: the point masses' condition on the targets (the targets are at the same places in PARAMS)
target_margins = point.target_margins


KERNEL_MATHS = tuple_kernel_maths(sys.modules[__name__], object_state=2, object_control=2,
                                  clearance_names=CLEARANCES + ("out_of_bounds",))

SPEC = SystemSpec(
    name=NAME, maths=sys.modules[__name__], state_names=STATE, control_names=CONTROLS,
    params=PARAMS, P=P, object_names=("object_0", "object_1"), object_label="object",
    observation_names=OBSERVATION, observation_limit=1.0e3,
    # agent 1: (Y-p2, X-p1, Y-p1, X-p2, X-Y)
    agent_views=(((2, 3, 0, 1, 6, 7, 4, 5, 8, 9), (8, 9)),),
    clearance_names=CLEARANCES, task_clearance_names=CLEARANCES + ("out_of_bounds",),
    safety_key="object_radius", safety_defaults={"object_radius": 0.5, "arena_radius": 45.0},
    scenario_fields=SCENARIO_FIELDS, scenario_defaults={},
    target_condition_names=("targets_disjoint",),
    target_condition_labels={"targets_disjoint": "centre distance of T1 and T2 minus their radii"},
    success_defaults=(1.4, 1.0), trap_speed=0.05, trap_duration=3.0,
    env_id="FindPath2Kinematic-v0", scenario_dir=str(Path(__file__).parent / "scenarios"),
    moving_disk_name="avoidance disk", position_labels=("x1", "x2"), map_ranges=map_ranges,
    observation=observation, speeds=speeds, clearances=clearances,
    task_clearances=task_clearances, swept_collision=swept_collision,
    target_margins=target_margins, moving_disks=moving_disks,
    decode_observation=decode_observation, param_vector=param_vector,
)
