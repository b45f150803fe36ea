r"""Real-geometry clearances: how far the physical objects are from touching
(docs/corrections.md#real-geometry).

The Liapunov antitargets (:mod:`findpath_env.systems`) are the controller's *model* of the world;
the environments also check the real thing:

* **point masses** are discs of radius ``object_radius``: ``collision`` is the centre distance
  minus ``2 object_radius``; ``target`` is how far each object's centre is outside the *other*
  object's target disk (the smaller of the two);
* **arms** are capsules of radius ``link_radius`` around the segment from the base centre to the
  gripper: ``base`` is gripper vs the other arm's base disk (radius ``r``), ``segment`` gripper vs
  the other arm's segment, ``links`` segment vs segment; ``extension``, ``angular_speed`` and
  ``linear_speed`` are the joint and speed limits (metres, rad/s, m/s).

A clearance below 0 is a violation. Every function takes scalar components and uses only
arithmetic and ``np.minimum/np.maximum`` (the house style of :mod:`findpath_env.systems`), so the
same source runs on Python floats, on NumPy arrays of any shape and compiled by numba inside the
environments' kernels; :func:`clearances` is the ``(..., 8)`` array interface.
"""

from __future__ import annotations

import numpy as np
from numba.extending import register_jitable

from findpath_env.systems import arm, get_system

_TINY = 1e-300


@register_jitable
def point_distance(ax, ay, bx, by):
    """Distance between the points ``a`` and ``b``."""
    return ((ax - bx) ** 2 + (ay - by) ** 2) ** 0.5


@register_jitable
def point_segment_distance(px, py, ax, ay, bx, by):
    """Distance from the point ``p`` to the segment ``[a, b]`` (a point if ``a == b``)."""
    dx = bx - ax
    dy = by - ay
    t = ((px - ax) * dx + (py - ay) * dy) / np.maximum(dx * dx + dy * dy, _TINY)
    t = np.minimum(np.maximum(t, 0.0), 1.0)
    return point_distance(px, py, ax + t * dx, ay + t * dy)


@register_jitable
def segment_distance(ax, ay, bx, by, cx, cy, dx, dy):
    """Distance between the segments ``[a, b]`` and ``[c, d]``: 0 if they cross, else the
    smallest endpoint-to-segment distance (touching and collinear overlap give 0 that way)."""
    d = np.minimum(
        np.minimum(point_segment_distance(ax, ay, cx, cy, dx, dy),
                   point_segment_distance(bx, by, cx, cy, dx, dy)),
        np.minimum(point_segment_distance(cx, cy, ax, ay, bx, by),
                   point_segment_distance(dx, dy, ax, ay, bx, by)),
    )
    # orientation of c and d w.r.t. ab, and of a and b w.r.t. cd: opposite signs on both = crossing
    o1 = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)
    o2 = (bx - ax) * (dy - ay) - (by - ay) * (dx - ax)
    o3 = (dx - cx) * (ay - cy) - (dy - cy) * (ax - cx)
    o4 = (dx - cx) * (by - cy) - (dy - cy) * (bx - cx)
    crossing = (o1 * o2 < 0.0) & (o3 * o4 < 0.0)
    return d * (1.0 - crossing)


POINT_CLEARANCES = ("collision", "target")
ARM_CLEARANCES = ("base", "segment", "links", "extension", "angular_speed", "linear_speed")


@register_jitable
def point_clearances(s, p, object_radius):
    """``(collision, target)`` for the point masses (``POINT_CLEARANCES`` order)."""
    collision = point_distance(s[0], s[2], s[4], s[6]) - 2.0 * object_radius
    target = np.minimum(point_distance(s[0], s[2], p[2], p[3]) - p[5],
                        point_distance(s[4], s[6], p[0], p[1]) - p[4])
    return (collision, target)


@register_jitable
def arm_clearances(s, p, link_radius):
    """``ARM_CLEARANCES`` for the two arms; segments run from the base centres ``b1``, ``b2`` to
    the grippers ``P``, ``Q`` and are capsules of ``link_radius``."""
    P0, P1, Q0, Q1 = arm.gripper(s, p)
    b10, b11, b20, b21 = p[6], p[7], p[8], p[9]
    base = np.minimum(point_distance(P0, P1, b20, b21) - p[11],
                      point_distance(Q0, Q1, b10, b11) - p[10]) - link_radius
    segment = np.minimum(point_segment_distance(P0, P1, b20, b21, Q0, Q1),
                         point_segment_distance(Q0, Q1, b10, b11, P0, P1)) - 2.0 * link_radius
    links = segment_distance(b10, b11, P0, P1, b20, b21, Q0, Q1) - 2.0 * link_radius
    extension = np.minimum(np.minimum(s[2] - p[37], p[38] - s[2]),
                           np.minimum(s[6] - p[37], p[38] - s[6]))
    angular = p[36] - np.maximum(np.abs(s[1]), np.abs(s[5]))
    linear = p[39] - np.maximum(np.abs(s[3]), np.abs(s[7]))
    return (base, segment, links, extension, angular, linear)


#: system name -> (clearance names, component function, the ``Scenario.safety`` key it needs)
CLEARANCES = {
    "point": (POINT_CLEARANCES, point_clearances, "object_radius"),
    "arm": (ARM_CLEARANCES, arm_clearances, "link_radius"),
}


def clearance_names(system: str) -> tuple[str, ...]:
    """Names of the clearances of ``system``, in the order :func:`clearances` returns them."""
    get_system(system)  # validates the name
    return CLEARANCES[system][0]


def clearances(system: str, states, params, radius: float) -> np.ndarray:
    """Real-geometry clearances ``(..., k)`` of ``states`` ``(..., 8)`` (``params`` ``(P,)`` or
    ``(..., P)``; ``radius`` is the scenario's ``safety`` radius). Negative is a violation."""
    sys = get_system(system)
    names, fn, _ = CLEARANCES[system]
    s = np.moveaxis(np.asarray(states, dtype=np.float64), -1, 0)
    p = np.moveaxis(np.asarray(params, dtype=np.float64), -1, 0)
    if s.shape[0] != 8 or p.shape[0] != len(sys.param_names):
        raise ValueError(f"states must have shape (..., 8) and params (..., {len(sys.param_names)}), "
                         f"got {np.shape(states)} and {np.shape(params)}")
    return np.stack(np.broadcast_arrays(*fn(s, p, float(radius))), axis=-1)
