"""findpath: the Liapunov findpath problem as RL environments.

Importing the package registers ``FindPath2Point-v0`` and ``FindPath2Arm-v0`` with Gymnasium;
``gymnasium.make("findpath_env:FindPath2Arm-v0")`` imports it on the fly. Both ids have a
``vector_entry_point``: ``gymnasium.make_vec(id, num_envs=N)`` builds the native batched
:class:`~findpath_env.envs.vector.FindPathVectorEnv`.
"""

from gymnasium.envs.registration import register, registry

from findpath_env._version import __version__

__all__ = ["__version__"]

for _id, _single, _system in (
    ("FindPath2Point-v0", "findpath_env.envs.point:FindPath2PointEnv", "point"),
    ("FindPath2Arm-v0", "findpath_env.envs.arm:FindPath2ArmEnv", "arm"),
):
    if _id not in registry:
        register(
            id=_id,
            entry_point=_single,
            vector_entry_point=f"findpath_env.envs.vector:FindPath{'2Point' if _system == 'point' else '2Arm'}VectorEnv",
        )
