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
    speeds(s, p, out)                    each object's speed (of its position: a system whose
                                         state holds no velocity gives its law's)
    observe(s, p, lim, out)              the observation, clipped to [-lim, lim]
    clearances(s_old, s, p, radius, arena_radius, out)
                                         the task's clearances at s (collision swept from
                                         s_old; < 0 is a violation), ``clearance_names`` order

``tag`` names the build: numba keys its on-disk cache of a kernel on the names of the helpers
the kernel inlines, so two builds that inline different maths must not share helper names
(:func:`findpath_env.integrate.jitable_as`). A system folder outside the package carries its
folder's source stamp in its tag (:func:`folder_stamp`), as the package's kernels carry the
package's.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from types import ModuleType
from typing import Callable

import numpy as np
from numba.extending import register_jitable

from findpath_env._numba import MATHS_STAMP, sources_stamp

#: the package's folder (a system module outside it stamps its own sources: :func:`folder_stamp`)
PACKAGE = Path(__file__).resolve().parents[1]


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


def jitable_as(tag: str):
    """``register_jitable`` under a per-build name that also carries the maths' source stamp
    (:data:`findpath_env._numba.MATHS_STAMP`). Helpers built by one factory for several systems
    would otherwise share their names, which numba uses to tell inlined helpers (and on-disk
    cache entries) apart; the stamp makes an edit of the maths invalidate the cache."""
    prefix = f"{tag}_{MATHS_STAMP}"

    def decorate(fn):
        fn.__name__ = f"{prefix}_{fn.__name__}"
        fn.__qualname__ = f"{prefix}_{fn.__qualname__}"
        return register_jitable(fn)
    return decorate


def folder_stamp(module: ModuleType) -> str:
    """``""`` for a module of this package (its edits already change
    :data:`~findpath_env._numba.MATHS_STAMP`), else ``"_"`` and the source stamp of the module's
    folder: a system folder outside the package keys the kernels' on-disk cache on its own
    sources too, so editing its maths compiles afresh."""
    folder = Path(module.__file__).resolve().parent
    if PACKAGE in folder.parents:
        return ""
    return "_" + sources_stamp(folder)


def tuple_kernel_maths(module: ModuleType, *, object_state: int, object_control: int,
                       clearance_names: tuple[str, ...]) -> KernelMaths:
    """The :class:`KernelMaths` of a system whose maths return tuples of floats (the paper's two
    systems: ``dynamics``, ``expert_control``, ``steered_control``, ``liapunov``, ``gradient``,
    ``barriers``, ``margins``, ``target_distance``, ``speeds``, ``observation``,
    ``task_clearances``, ``swept_collision`` and ``BARRIERS`` of ``module``): each written into
    the kernels' arrays. The floating-point operations are the tuple functions' own, so the
    compiled kernels and the NumPy interface agree bit for bit, and LLVM keeps the tuples in
    registers."""
    dynamics, expert_control, steered_control = (module.dynamics, module.expert_control,
                                                 module.steered_control)
    gradient, barriers, margins = module.gradient, module.barriers, module.margins
    target_distance, speeds, observation = module.target_distance, module.speeds, module.observation
    task_clearances, swept_collision = module.task_clearances, module.swept_collision
    n_barrier_values = len(module.BARRIERS)
    tag = module.NAME + folder_stamp(module)
    jitable = jitable_as(f"{tag}_maths")

    @jitable
    def store(t, out):
        for j in range(len(t)):
            out[j] = t[j]
        return out

    @jitable
    def dynamics_into(s, u, p, out):
        return store(dynamics(s, u, p), out)

    @jitable
    def expert_into(s, p, work, out):
        return store(expert_control(s, p), out)

    @jitable
    def steered_into(s, p, rho, work, out):
        return store(steered_control(s, p, rho), out)

    @jitable
    def gradient_into(s, p, out):
        return store(gradient(s, p), out)

    @jitable
    def barriers_into(s, p, out):
        return store(barriers(s, p), out)

    @jitable
    def margins_into(s, p, out):
        return store(margins(s, p), out)

    @jitable
    def n_barriers(n):
        return n_barrier_values

    @jitable
    def target_distances_into(s, p, out):
        return store(target_distance(s, p), out)

    @jitable
    def speeds_into(s, p, out):
        return store(speeds(s, p), out)

    @jitable
    def observe(s, p, lim, out):
        o = observation(s, p)
        for j in range(len(o)):
            out[j] = min(max(o[j], -lim), lim)

    @jitable
    def clearances_into(s_old, s, p, radius, arena_radius, out):
        """``task_clearances``, the first (collision) lowered to ``swept_collision`` where that
        is smaller: objects cannot tunnel through each other between samples."""
        store(task_clearances(s, p, radius, arena_radius), out)
        swept = swept_collision(s_old, s, radius)
        if swept < out[0]:
            out[0] = swept
        return out

    return KernelMaths(
        tag=tag, object_state=object_state, object_control=object_control,
        clearance_names=tuple(clearance_names), dynamics=dynamics_into, expert=expert_into,
        steered=steered_into, liapunov=module.liapunov, gradient=gradient_into,
        barriers=barriers_into, margins=margins_into, n_barriers=n_barriers,
        target_distances=target_distances_into, speeds=speeds_into, observe=observe,
        clearances=clearances_into)


def normalised_actions(u: np.ndarray, control_bound: np.ndarray) -> np.ndarray:
    """``clip(u / B, -1, 1)`` float32, a non-finite control (only on an antitarget's boundary)
    pushed to the bound: the expert's controls as actions, for every system."""
    with np.errstate(all="ignore"):
        u = u / control_bound
    return np.clip(np.nan_to_num(u, nan=0.0, posinf=1.0, neginf=-1.0), -1.0, 1.0).astype(np.float32)
