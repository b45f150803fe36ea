"""Distances between points and segments: the primitives of the real-geometry clearances
(:mod:`findpath_env.geometry`, and each system's ``clearances``). Arithmetic and
``np.minimum/np.maximum`` only, so floats, NumPy arrays and numba run the same source."""

from __future__ import annotations

import numpy as np
from numba.extending import register_jitable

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
