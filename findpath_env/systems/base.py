"""What one compiled kernel needs of a system: :class:`KernelMaths`, the system's maths as jitable
functions on 1-D arrays, written once per system and inlined by the one simulator
(:mod:`findpath_env.integrate`) and the one task kernel (:mod:`findpath_env.envs.task`).

Every function reads its sizes from its arguments (``len(s)``), writes into a preallocated
``out`` and allocates nothing, so the same kernel source serves every system and every number of
objects. The state holds ``object_state`` entries per object, the control ``object_control``
(object ``k``'s block is ``s[k * object_state:(k + 1) * object_state]``); ``n = len(s) //
object_state`` objects.

The functions (``s``, ``s_old``: states; ``u``, ``rho``: controls; ``p``: parameters; ``work``:
scratch of at least the state's length)::

    dynamics(s, u, p, out)               ds/dt under the control u
    expert(s, p, work, out)              the Liapunov control law
    steered(s, p, rho, work, out)        the law with accelerations rho added inside it
    liapunov(s, p) -> float              L
    gradient(s, p, out)                  dL/ds
    barriers(s, p, out)                  the antitarget functions (> 0 is admissible)
    margins(s, p, out)                   signed distances outside each antitarget
    n_barriers(n) -> int                 how many barriers n objects have
    target_distances(s, p, out)          each object's distance to its own target centre
    speeds(s, out)                       each object's speed
    observe(s, p, lim, out)              the observation, clipped to [-lim, lim]
    clearances(s_old, s, p, radius, arena_radius, out)
                                         the task's clearances at s (collision swept from
                                         s_old; < 0 is a violation), ``clearance_names`` order

``tag`` names the build: numba keys its on-disk cache of a kernel on the names of the helpers
the kernel inlines, so two builds that inline different maths must not share helper names
(:func:`findpath_env.integrate.jitable_as`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable


@dataclass(frozen=True, eq=False)
class KernelMaths:
    """One system's maths for the compiled kernels (module docstring)."""

    tag: str
    object_state: int
    object_control: int
    clearance_names: tuple[str, ...]
    dynamics: Callable
    expert: Callable
    steered: Callable
    liapunov: Callable
    gradient: Callable
    barriers: Callable
    margins: Callable
    n_barriers: Callable
    target_distances: Callable
    speeds: Callable
    observe: Callable
    clearances: Callable

    def __repr__(self) -> str:
        return f"KernelMaths({self.tag!r})"
