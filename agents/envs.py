"""Building the findpath envs for the commands, without importing SB3 or torch: the expert's
evaluation and ``findpath expert-map`` need neither, and importing them costs seconds on first
use (:mod:`agents.vec_adapter`, which adapts the envs to SB3, re-exports these).
"""

from __future__ import annotations

import math
import os

import gymnasium as gym

#: the env options that put the findpath envs in expert-in-the-loop residual mode
RESIDUAL_MODE_KWARG = "expert_in_the_loop"
RESIDUAL_SCALE_KWARG = "residual_scale"


def residual_env_kwargs(scale: float) -> dict:
    """Env options of the expert-in-the-loop mode with residual scale ``scale`` (> 0)."""
    if not (isinstance(scale, (int, float)) and math.isfinite(scale) and scale > 0):
        raise ValueError(f"residual_scale must be a positive number, got {scale!r}")
    return {RESIDUAL_MODE_KWARG: True, RESIDUAL_SCALE_KWARG: float(scale)}


def check_env_id(env_id: str) -> None:
    """A ``ValueError`` listing the findpath ids if ``env_id`` is not registered."""
    import findpath_env  # noqa: F401  (registers the ids)

    if env_id not in gym.registry:
        known = sorted(k for k in gym.registry if k.startswith("FindPath"))
        raise ValueError(f"unknown env {env_id!r}; valid ids: {known}")


def env_class(env_id: str) -> type:
    """The env class ``gymnasium.make(env_id)`` builds (the id's entry point)."""
    from gymnasium.envs.registration import load_env_creator

    return load_env_creator(gym.spec(env_id).entry_point)


def check_scenario(env_id: str, scenario: str | None, env_kwargs: dict | None = None) -> None:
    """A ``ValueError`` naming the problem if ``scenario`` (None: ``"random"``) is not a valid
    scenario of ``env_id``'s system: checked up front, before a run writes anything.
    The env class checks it (``check_scenario``: ``FindPathNPoint-v0``'s scenarios are N-point
    distributions for the ``num_objects`` and ``dim`` of ``env_kwargs``)."""
    check = getattr(env_class(env_id), "check_scenario", None)
    if check is not None:
        check(scenario or "random", env_kwargs)


def make_vector(env_id: str, num_envs: int, **env_kwargs) -> gym.vector.VectorEnv:
    """``gymnasium.make_vec`` through the id's native ``vector_entry_point`` (one batched call
    for all sub-envs); ids without one (Gymnasium's own) fall back to ``sync``.
    An unknown id is a ``ValueError`` listing the findpath ids."""
    check_env_id(env_id)
    spec = gym.spec(env_id)
    mode = "vector_entry_point" if spec.vector_entry_point is not None else "sync"
    return gym.make_vec(env_id, num_envs=int(num_envs), vectorization_mode=mode, **env_kwargs)


def one_numba_thread() -> None:
    """Run the vector env's parallel kernel on one thread, unless ``NUMBA_NUM_THREADS`` says
    otherwise. The kernel launches once per step, and on a machine whose cores are busy each
    launch waits for the second thread to be scheduled: ``findpath eval --policy expert
    --episodes 50`` with the other core loaded took 37 s with two threads, 12 s with one (the
    result is the same either way: rows are independent)."""
    if "NUMBA_NUM_THREADS" not in os.environ:
        import numba

        numba.set_num_threads(1)
