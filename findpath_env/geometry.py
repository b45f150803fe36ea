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
environments' kernels. Each system's clearances are part of its maths module and spec
(``SystemSpec.clearances``, ``clearance_names``, ``safety_key``: ``point.clearances``,
``arm.clearances``), the distance primitives are :mod:`findpath_env.systems.shapes` (re-exported
here); :func:`clearances` is the ``(..., 8)`` array interface of any spec.
"""

from __future__ import annotations

import numpy as np

from findpath_env.systems import SystemSpec, get_system
from findpath_env.systems.shapes import point_distance, point_segment_distance, segment_distance


def _spec(system: "str | SystemSpec") -> SystemSpec:
    return get_system(system).spec if isinstance(system, str) else system


def clearance_names(system: "str | SystemSpec") -> tuple[str, ...]:
    """Names of the clearances of ``system``, in the order :func:`clearances` returns them."""
    return _spec(system).clearance_names


def clearances(system: "str | SystemSpec", states, params, radius: float) -> np.ndarray:
    """Real-geometry clearances ``(..., k)`` of ``states`` ``(..., 8)`` (``params`` ``(P,)`` or
    ``(..., P)``; ``radius`` is the scenario's ``safety`` radius, ``Scenario.safety_radius``).
    Negative is a violation."""
    spec = _spec(system)
    s = np.moveaxis(np.asarray(states, dtype=np.float64), -1, 0)
    p = np.moveaxis(np.asarray(params, dtype=np.float64), -1, 0)
    if s.shape[0] != spec.state_size or p.shape[0] != len(spec.params):
        raise ValueError(f"states must have shape (..., {spec.state_size}) and params (..., "
                         f"{len(spec.params)}), got {np.shape(states)} and {np.shape(params)}")
    return np.stack(np.broadcast_arrays(*spec.clearances(s, p, float(radius))), axis=-1)


__all__ = ["clearance_names", "clearances", "point_distance", "point_segment_distance",
           "segment_distance"]
