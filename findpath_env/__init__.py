"""findpath: the Liapunov findpath problem as RL environments.

Importing the package registers ``FindPath2Point-v0``, ``FindPath2Arm-v0`` and
``FindPathNPoint-v0`` (``num_objects`` 2..8) with Gymnasium;
``gymnasium.make("findpath_env:FindPath2Arm-v0")`` imports it on the fly. Every id has a
``vector_entry_point``: ``gymnasium.make_vec(id, num_envs=N)`` builds the native batched
:class:`~findpath_env.envs.vector.FindPathVectorEnv`.
"""

from gymnasium.envs.registration import register, registry

from findpath_env._version import __version__

__all__ = ["__version__"]

for _id, _single, _vector in (
    ("FindPath2Point-v0", "findpath_env.envs.point:FindPath2PointEnv", "FindPath2PointVectorEnv"),
    ("FindPath2Arm-v0", "findpath_env.envs.arm:FindPath2ArmEnv", "FindPath2ArmVectorEnv"),
    ("FindPathNPoint-v0", "findpath_env.envs.npoint:FindPathNPointEnv", "FindPathNPointVectorEnv"),
):
    if _id not in registry:
        register(id=_id, entry_point=_single,
                 vector_entry_point=f"findpath_env.envs.vector:{_vector}")
